// expect: struct_recursive.wgsl:3:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
struct A {
    a: A,
}
@compute @workgroup_size(1)
fn main() {
    out[0] = 1.0;
}
