// expect: several entry points
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(1)
fn a() {
    out[0] = 1.0;
}
@compute @workgroup_size(1)
fn b() {
    out[0] = 2.0;
}
