// expect: f16_without_enable.wgsl:5:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(1)
fn main() {
    let h = 1.0h;
    out[0] = f32(h);
}
