// expect: huge_function_array.wgsl:5:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(1)
fn main() {
    var big: array<f32, 1000000000>;
    big[3] = 1.0;
    out[0] = big[3];
}
