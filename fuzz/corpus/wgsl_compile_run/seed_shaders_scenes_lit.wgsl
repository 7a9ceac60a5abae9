// A general lit shader for the simpler scenes: one object uniform (its
// matrices and colour), Lambert diffuse from a directional light, and a few
// variants: a flat colour, rim lighting, and the inverted hull of an
// outline (the mesh pushed out along its normals).

struct Object {
    mvp: mat4x4<f32>,
    model: mat4x4<f32>,
    normal: mat4x4<f32>,
    color: vec4<f32>,
    eye: vec3<f32>,
}

@group(0) @binding(0) var<uniform> object: Object;

override outline_width: f32 = 0.04;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

@vertex
fn vs(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = object.mvp * vec4<f32>(v.position, 1.0);
    out.world = (object.model * vec4<f32>(v.position, 1.0)).xyz;
    out.normal = (object.normal * vec4<f32>(v.normal, 0.0)).xyz;
    return out;
}

/// The inverted hull: the mesh grown along its normals (drawn with
/// front faces culled, only its back shows around the silhouette).
@vertex
fn vs_hull(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    let grown = v.position + normalize(v.normal) * outline_width;
    out.clip = object.mvp * vec4<f32>(grown, 1.0);
    out.world = (object.model * vec4<f32>(grown, 1.0)).xyz;
    out.normal = (object.normal * vec4<f32>(v.normal, 0.0)).xyz;
    return out;
}

fn lambert(n: vec3<f32>) -> f32 {
    let l = normalize(vec3<f32>(0.5, 0.8, 0.6));
    return 0.2 + 0.8 * max(dot(n, l), 0.0);
}

@fragment
fn fs_lit(in: VertexOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    return vec4<f32>(object.color.rgb * lambert(n), object.color.a);
}

@fragment
fn fs_color(in: VertexOut) -> @location(0) vec4<f32> {
    return object.color;
}

/// Rim lighting: light grazing the silhouette, where the surface turns
/// away from the viewer.
@fragment
fn fs_rim(in: VertexOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let v = normalize(object.eye - in.world);
    let rim = pow(1.0 - max(dot(n, v), 0.0), 3.0);
    let base = object.color.rgb * lambert(n) * 0.7;
    return vec4<f32>(base + vec3<f32>(0.35, 0.7, 1.0) * rim * 1.5, 1.0);
}
