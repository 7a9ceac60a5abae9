// expect: assign_to_let.wgsl:6:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(1)
fn main() {
    let x = 1.0;
    x = 2.0;
    out[0] = x;
}
