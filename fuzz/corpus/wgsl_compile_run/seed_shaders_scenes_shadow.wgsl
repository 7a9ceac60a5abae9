// Two-pass shadow mapping: a depth-only pass renders the scene from the
// light into a depth texture; the main pass projects each fragment into the
// light's clip space and compares its depth with the map, averaging a 3x3
// neighbourhood of bilinear comparisons (percentage-closer filtering).

struct Object {
    mvp: mat4x4<f32>,
    model: mat4x4<f32>,
    normal: mat4x4<f32>,
    light_mvp: mat4x4<f32>,
    color: vec4<f32>,
}

@group(0) @binding(0) var<uniform> object: Object;
@group(0) @binding(1) var shadow_map: texture_depth_2d;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

/// The depth pass: positions in the light's clip space, no fragment stage.
@vertex
fn vs_depth(v: VertexIn) -> @builtin(position) vec4<f32> {
    return object.light_mvp * vec4<f32>(v.position, 1.0);
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) light_clip: vec4<f32>,
}

@vertex
fn vs(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = object.mvp * vec4<f32>(v.position, 1.0);
    out.normal = (object.normal * vec4<f32>(v.normal, 0.0)).xyz;
    out.light_clip = object.light_mvp * vec4<f32>(v.position, 1.0);
    return out;
}

const LIGHT_DIR = vec3<f32>(0.45, 0.8, 0.4);

fn lit_fraction(light_clip: vec4<f32>, n_dot_l: f32) -> f32 {
    let ndc = light_clip.xyz / light_clip.w;
    let uv = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
    // Slope-scaled bias against shadow acne.
    let bias = 0.002 + 0.004 * (1.0 - n_dot_l);
    let texel = 1.0 / vec2<f32>(textureDimensions(shadow_map));
    var sum = 0.0;
    for (var y = -1; y <= 1; y++) {
        for (var x = -1; x <= 1; x++) {
            let at = uv + vec2<f32>(f32(x), f32(y)) * texel;
            sum += textureSampleCompareLevel(shadow_map, shadow_sampler, at, ndc.z - bias);
        }
    }
    return sum / 9.0;
}

@fragment
fn fs(in: VertexOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let l = normalize(LIGHT_DIR);
    let n_dot_l = max(dot(n, l), 0.0);
    let lit = lit_fraction(in.light_clip, n_dot_l);
    let light = 0.18 + 0.82 * n_dot_l * lit;
    return vec4<f32>(object.color.rgb * light, 1.0);
}
