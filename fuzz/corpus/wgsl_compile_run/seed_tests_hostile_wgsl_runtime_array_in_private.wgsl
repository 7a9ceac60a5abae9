// expect: runtime_array_in_private.wgsl:3:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
var<private> a: array<f32>;
@compute @workgroup_size(1)
fn main() {
    out[0] = a[0];
}
