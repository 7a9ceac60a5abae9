// expect: @workgroup_size z is 256
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(256, 256, 256)
fn main() {
    out[0] = 1.0;
}
