// Synthetic benchmark shaders (`wgsim bench render`): one quad covering
// 96% of the target in each direction, and fragment entry points that share
// the same arithmetic (`shade`) and differ in one pipeline effect each, so
// that the time of a scene divided by the time of `minimal` is the cost of
// that effect.
//
// - `fs_minimal`: opaque colour, no derivatives, no discard, no texture
//   (also used by depth.toml and msaa4.toml, whose effect is pipeline state).
// - `fs_blend`: the same colour with alpha 0.6 (blend.toml blends it).
// - `fs_derivatives`: `fwidth` and `dpdx`, so quads carry helper lanes.
// - `fs_discard`: discards a quarter of the fragments, in 64 thin vertical
//   stripes (so most warps diverge).
// - `fs_texture`: one trilinear sample at an explicit fractional level
//   (`textureSampleLevel`: no derivatives, so no helper lanes).
// - `fs_all`: all of the above.

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(2) uv: vec2<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

@group(0) @binding(0) var albedo: texture_2d<f32>;
@group(0) @binding(1) var albedo_sampler: sampler;

@vertex
fn vs(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = vec4<f32>(v.position.xy * 0.96, 0.5, 1.0);
    out.uv = v.uv;
    return out;
}

// The arithmetic every entry point does: concentric rings fading outwards.
fn shade(uv: vec2<f32>) -> vec3<f32> {
    let d = uv - vec2<f32>(0.5, 0.5);
    let r = dot(d, d);
    let ring = 0.5 + 0.5 * cos(r * 40.0);
    let warm = vec3<f32>(0.9, 0.7, 0.3);
    let cold = vec3<f32>(0.1, 0.2, 0.4);
    return mix(cold, warm, ring) * (1.0 - r);
}

// A term of the derivative variants: how fast the rings change across the
// quad, as an anti-aliasing factor.
fn edge(uv: vec2<f32>) -> f32 {
    let w = fwidth(uv.x * 8.0) + abs(dpdx(uv.y));
    return clamp(1.0 - w, 0.0, 1.0);
}

// Whether a fragment of the discard variants is discarded.
fn cut(uv: vec2<f32>) -> bool {
    return fract(uv.x * 64.0) < 0.25;
}

// The trilinear sample of the texture variants: level 0.5 blends mips 0 and 1.
fn texel(uv: vec2<f32>) -> vec3<f32> {
    return textureSampleLevel(albedo, albedo_sampler, uv * 4.0, 0.5).rgb;
}

@fragment
fn fs_minimal(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(shade(in.uv), 1.0);
}

@fragment
fn fs_blend(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(shade(in.uv), 0.6);
}

@fragment
fn fs_derivatives(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(shade(in.uv) * edge(in.uv), 1.0);
}

@fragment
fn fs_discard(in: VertexOut) -> @location(0) vec4<f32> {
    if (cut(in.uv)) {
        discard;
    }
    return vec4<f32>(shade(in.uv), 1.0);
}

@fragment
fn fs_texture(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(shade(in.uv) * texel(in.uv), 1.0);
}

@fragment
fn fs_all(in: VertexOut) -> @location(0) vec4<f32> {
    if (cut(in.uv)) {
        discard;
    }
    return vec4<f32>(shade(in.uv) * texel(in.uv) * edge(in.uv), 0.6);
}
