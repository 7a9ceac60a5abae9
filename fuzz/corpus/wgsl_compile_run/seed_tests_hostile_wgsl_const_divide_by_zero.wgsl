// expect: const_divide_by_zero.wgsl:3:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
const z = 1 / 0;
@compute @workgroup_size(1)
fn main() {
    out[0] = f32(z);
}
