// expect: missing value for override `k`, which has no default
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
override k: f32;
@compute @workgroup_size(1)
fn main() {
    out[0] = k;
}
