// A textured floor receding to the horizon: texture coordinates
// interpolated with perspective correction, mip-mapped and anisotropic
// sampling with implicit level of detail (from the quad's derivatives).

struct Object {
    mvp: mat4x4<f32>,
    uv_scale: vec2<f32>,
}

@group(0) @binding(0) var<uniform> object: Object;
@group(0) @binding(1) var albedo: texture_2d<f32>;
@group(0) @binding(2) var albedo_sampler: sampler;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(2) uv: vec2<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

@vertex
fn vs(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = object.mvp * vec4<f32>(v.position, 1.0);
    out.uv = v.uv * object.uv_scale;
    return out;
}

@fragment
fn fs(in: VertexOut) -> @location(0) vec4<f32> {
    return textureSample(albedo, albedo_sampler, in.uv);
}
