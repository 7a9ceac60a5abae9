// expect: huge_array_of_arrays.wgsl:3:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
var<private> big: array<array<f32, 65536>, 65536>;
@compute @workgroup_size(1)
fn main() {
    out[0] = big[1][1];
}
