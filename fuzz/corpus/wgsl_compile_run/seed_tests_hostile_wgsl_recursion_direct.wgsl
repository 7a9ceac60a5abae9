// expect: recursion_direct.wgsl:3:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
fn f(x: f32) -> f32 {
    return f(x - 1.0);
}
@compute @workgroup_size(1)
fn main() {
    out[0] = f(3.0);
}
