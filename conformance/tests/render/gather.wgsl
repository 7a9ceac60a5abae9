// textureGather and textureGatherCompare: the four texels of each
// footprint, one component each, written out unfiltered.

@group(0) @binding(0) var noise: texture_2d<f32>;
@group(0) @binding(1) var smp: sampler;
@group(0) @binding(2) var shadow: texture_depth_2d;
@group(0) @binding(3) var cmp: sampler_comparison;
@group(0) @binding(4) var sky: texture_cube<f32>;
@group(0) @binding(5) var layers: texture_2d_array<f32>;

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

// A depth ramp across x for the comparisons.
@vertex
fn ramp(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = corner(i);
    return vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, uv.x * 0.5, 1.0);
}

struct Out {
    @location(0) gathered: vec4<f32>,
    @location(1) compared: vec4<f32>,
    @location(2) cubed: vec4<f32>,
}

@fragment
fn fs(v: V) -> Out {
    let red = textureGather(0, noise, smp, v.uv);
    let green = textureGather(1, noise, smp, v.uv, vec2<i32>(1, -1));
    let c = textureGatherCompare(shadow, cmp, v.uv, 0.4);
    // Across the +z, +x and -x faces of the cube, and layer 1 of an array.
    let dir = vec3<f32>(v.uv.x * 4.0 - 2.0, v.uv.y * 2.0 - 1.0, 1.0 - v.uv.x * 2.0);
    let face = textureGather(2, sky, smp, dir);
    let layer = textureGather(0, layers, smp, v.uv, 1);
    return Out(
        vec4<f32>(red.x, red.w, green.y, 1.0),
        vec4<f32>(c.x, c.y * 0.5 + c.z * 0.25, c.w, 1.0),
        vec4<f32>(face.x, face.z, layer.y, 1.0),
    );
}
