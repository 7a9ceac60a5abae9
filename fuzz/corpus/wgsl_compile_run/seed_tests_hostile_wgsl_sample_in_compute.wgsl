// expect: Entry point main
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@group(0) @binding(1) var t: texture_2d<f32>;
@group(0) @binding(2) var s: sampler;
@compute @workgroup_size(1)
fn main() {
    out[0] = textureSample(t, s, vec2(0.5)).x;
}
