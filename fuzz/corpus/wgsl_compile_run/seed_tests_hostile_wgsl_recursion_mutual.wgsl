// expect: recursion_mutual.wgsl:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
fn a(x: f32) -> f32 {
    return b(x);
}
fn b(x: f32) -> f32 {
    return a(x);
}
@compute @workgroup_size(1)
fn main() {
    out[0] = a(3.0);
}
