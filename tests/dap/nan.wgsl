// Lane 2 divides zero by zero; lane 0 takes the square root of -3.
@group(0) @binding(0) var<storage, read_write> out: array<f32>;

@compute @workgroup_size(4)
fn main(@builtin(local_invocation_index) li: u32) {
    let x = f32(li);
    let y = x - 2.0;
    var q = 1.0;
    q = y / y;
    let r = sqrt(x - 3.0);
    out[li] = q + r;
}
