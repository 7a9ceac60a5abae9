// expect: huge_private_array.wgsl:3:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
var<private> big: array<f32, 1000000000>;
@compute @workgroup_size(1)
fn main() {
    big[7] = 1.0;
    out[0] = big[7];
}
