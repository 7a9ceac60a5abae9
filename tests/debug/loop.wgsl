// A loop with an accumulator, a divergent `if` and an inlined helper.
@group(0) @binding(0) var<storage, read_write> out: array<f32>;

fn scale(v: f32, k: f32) -> f32 {
    let doubled = v * k;
    return doubled + 1.0;
}

@compute @workgroup_size(8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    var acc = 0.0;
    for (var n = 0u; n < 4u; n = n + 1u) {
        acc = acc + f32(n);
    }
    var flag = false;
    if (i % 2u == 1u) {
        flag = true;
        acc = acc * 2.0;
    }
    let s = scale(acc, 3.0);
    out[i] = s;
}
