// A cube turned by its model matrix and seen through a perspective camera:
// the model/view/projection chain, per-face normals and a directional light.

struct Object {
    mvp: mat4x4<f32>,
    model: mat4x4<f32>,
    normal: mat4x4<f32>,
}

@group(0) @binding(0) var<uniform> object: Object;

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
    out.uv = v.uv;
    return out;
}

@fragment
fn fs(in: VertexOut) -> @location(0) vec4<f32> {
    let light = normalize(vec3<f32>(0.4, 0.9, 0.6));
    let n = normalize(in.normal);
    // Each face gets its own tint from its normal; the uv draws a border.
    let tint = abs(n) * 0.6 + vec3<f32>(0.3);
    let edge = min(min(in.uv.x, 1.0 - in.uv.x), min(in.uv.y, 1.0 - in.uv.y));
    let border = select(1.0, 0.35, edge < 0.04);
    let diffuse = max(dot(n, light), 0.0);
    return vec4<f32>(tint * (0.25 + 0.75 * diffuse) * border, 1.0);
}
