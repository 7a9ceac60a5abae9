// expect: unknown_attribute.wgsl:3:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(1) @frobnicate
fn main() {
    out[0] = 1.0;
}
