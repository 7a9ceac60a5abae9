// The same sphere lit four ways, left to right: flat (one normal per
// triangle, from screen-space derivatives of the position), Gouraud
// (lighting per vertex, colour interpolated), Phong (normal interpolated,
// lighting per fragment) and Blinn-Phong (Phong with the half vector).
// Each draw places its sphere with the `offset_x` override.

struct Camera {
    view_proj: mat4x4<f32>,
    eye: vec3<f32>,
}

@group(0) @binding(0) var<uniform> camera: Camera;

override offset_x: f32 = 0.0;

const BASE = vec3<f32>(0.85, 0.32, 0.18);
const AMBIENT = 0.12;
const SHININESS = 48.0;

fn light_dir() -> vec3<f32> {
    return normalize(vec3<f32>(-0.4, 0.8, 0.7));
}

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

struct Smooth {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

struct Gouraud {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec3<f32>,
}

/// Lambert diffuse plus Phong (`blinn == false`) or Blinn-Phong specular.
fn shade(n: vec3<f32>, world: vec3<f32>, blinn: bool) -> vec3<f32> {
    let l = light_dir();
    let v = normalize(camera.eye - world);
    let diffuse = max(dot(n, l), 0.0);
    var specular = 0.0;
    if (diffuse > 0.0) {
        if (blinn) {
            let h = normalize(l + v);
            specular = pow(max(dot(n, h), 0.0), SHININESS * 4.0);
        } else {
            let r = reflect(-l, n);
            specular = pow(max(dot(r, v), 0.0), SHININESS);
        }
    }
    return BASE * (AMBIENT + diffuse) + vec3<f32>(0.6 * specular);
}

fn place(p: vec3<f32>) -> vec3<f32> {
    return p + vec3<f32>(offset_x, 0.0, 0.0);
}

@vertex
fn vs_smooth(v: VertexIn) -> Smooth {
    let world = place(v.position);
    var out: Smooth;
    out.clip = camera.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    out.normal = v.normal;
    return out;
}

@vertex
fn vs_gouraud(v: VertexIn) -> Gouraud {
    let world = place(v.position);
    var out: Gouraud;
    out.clip = camera.view_proj * vec4<f32>(world, 1.0);
    out.color = shade(normalize(v.normal), world, false);
    return out;
}

@fragment
fn fs_flat(in: Smooth) -> @location(0) vec4<f32> {
    // The triangle's plane from how the position changes across the screen.
    let n = normalize(cross(dpdx(in.world), dpdy(in.world)));
    return vec4<f32>(shade(-n, in.world, false), 1.0);
}

@fragment
fn fs_gouraud(in: Gouraud) -> @location(0) vec4<f32> {
    return vec4<f32>(in.color, 1.0);
}

@fragment
fn fs_phong(in: Smooth) -> @location(0) vec4<f32> {
    return vec4<f32>(shade(normalize(in.normal), in.world, false), 1.0);
}

@fragment
fn fs_blinn(in: Smooth) -> @location(0) vec4<f32> {
    return vec4<f32>(shade(normalize(in.normal), in.world, true), 1.0);
}
