// A dissolve effect: fragments whose noise value lies below a threshold are
// discarded, and a glowing band burns along the edge of the holes.

struct Object {
    mvp: mat4x4<f32>,
    normal: mat4x4<f32>,
    threshold: f32,
}

@group(0) @binding(0) var<uniform> object: Object;
@group(0) @binding(1) var noise: texture_2d<f32>;
@group(0) @binding(2) var noise_sampler: sampler;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) uv: vec2<f32>,
}

@vertex
fn vs(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = object.mvp * vec4<f32>(v.position, 1.0);
    out.normal = (object.normal * vec4<f32>(v.normal, 0.0)).xyz;
    out.uv = v.uv * vec2<f32>(4.0, 2.0);
    return out;
}

@fragment
fn fs(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let value = textureSample(noise, noise_sampler, in.uv).r;
    if (value < object.threshold) {
        discard;
    }
    let l = normalize(vec3<f32>(0.4, 0.8, 0.5));
    var n = normalize(in.normal);
    if (!front) {
        n = -n;
    }
    let base = vec3<f32>(0.25, 0.5, 0.9) * (0.25 + 0.75 * max(dot(n, l), 0.0));
    let glow = 1.0 - smoothstep(0.0, 0.06, value - object.threshold);
    return vec4<f32>(mix(base, vec3<f32>(1.0, 0.55, 0.1) * 2.0, glow), 1.0);
}
