// expect: const_index_out_of_bounds.wgsl:6:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(1)
fn main() {
    var a = array<f32, 4>();
    out[0] = a[5];
}
