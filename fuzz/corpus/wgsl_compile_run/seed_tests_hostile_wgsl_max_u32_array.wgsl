// expect: max_u32_array.wgsl:3:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
var<private> big: array<vec4<f32>, 4294967295>;
@compute @workgroup_size(1)
fn main() {
    out[0] = big[0].x;
}
