// Conformance families: depth comparison sampling of a depth32float
// target drawn by an earlier pass (basic.wgsl), against a reference that
// ramps across the image.

override ref_scale: f32 = 1.0;
override ref_offset: f32 = 0.0;

@group(0) @binding(0) var depth: texture_depth_2d;
@group(0) @binding(1) var cmp: sampler_comparison;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

@vertex
fn vs(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> Varyings {
    var out: Varyings;
    out.clip = vec4<f32>(position, 1.0);
    out.uv = normal.xy;
    return out;
}

@fragment
fn fs(in: Varyings) -> @location(0) vec4<f32> {
    let reference = in.uv.x * ref_scale + ref_offset;
    let lit = textureSampleCompare(depth, cmp, in.uv, reference);
    let lit_level = textureSampleCompareLevel(depth, cmp, in.uv * 0.75 + 0.1, reference);
    return vec4<f32>(lit, lit_level, 0.0, 1.0);
}
