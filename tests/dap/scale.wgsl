// `wgsim dap` end-to-end test: a loop, a struct and an inlined call.
struct Pair {
    a: f32,
    b: vec2<f32>,
}

@group(0) @binding(0) var<storage, read_write> out: array<f32>;

fn scale(v: f32, k: f32) -> f32 {
    let s = v * k;
    return s + 1.0;
}

@compute @workgroup_size(8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    var acc = 0.0;
    for (var i = 0u; i < gid.x; i++) {
        acc += f32(i);
    }
    let p = Pair(acc, vec2<f32>(acc * 2.0, f32(gid.x)));
    let r = scale(p.a, 3.0);
    out[gid.x] = r + p.b.x;
}
