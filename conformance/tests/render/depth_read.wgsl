// A depth texture read without a comparison: textureLoad, textureSample
// and textureSampleLevel with a non-filtering sampler, and textureGather of
// the depth values, written out as colours.

@group(0) @binding(0) var depth: texture_depth_2d;
@group(0) @binding(1) var smp: sampler;

struct V {
    @builtin(position) p: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

fn corner(i: u32) -> vec2<f32> {
    return vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
}

@vertex
fn vs(@builtin(vertex_index) i: u32) -> V {
    let uv = corner(i);
    return V(vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0), uv);
}

// A depth ramp, across x and down y.
@vertex
fn ramp(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = corner(i);
    return vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, uv.x * 0.5 + uv.y * 0.25, 1.0);
}

struct Out {
    @location(0) read: vec4<f32>,
    @location(1) gathered: vec4<f32>,
}

@fragment
fn fs(v: V) -> Out {
    let size = vec2<f32>(textureDimensions(depth));
    let loaded = textureLoad(depth, vec2<i32>(v.uv * size), 0);
    let sampled = textureSample(depth, smp, v.uv);
    let level = textureSampleLevel(depth, smp, v.uv, 0);
    let g = textureGather(depth, smp, v.uv);
    return Out(vec4<f32>(loaded, sampled, level, 1.0), vec4<f32>(g.x, g.y, g.z + g.w * 0.5, 1.0));
}
