// expect: huge_workgroup_array.wgsl:3:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
var<workgroup> big: array<f32, 1000000000>;
@compute @workgroup_size(1)
fn main() {
    big[0] = 1.0;
    out[0] = big[0];
}
