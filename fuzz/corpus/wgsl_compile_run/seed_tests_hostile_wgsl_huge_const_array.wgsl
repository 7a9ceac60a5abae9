// expect: huge_const_array.wgsl:
// exit: clean
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
const T = array<f32, 100000000>();
@compute @workgroup_size(1)
fn main() {
    out[0] = T[3];
}
