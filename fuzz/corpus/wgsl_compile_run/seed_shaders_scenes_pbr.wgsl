// A 5 x 5 grid of spheres lit with the Cook-Torrance microfacet BRDF:
// GGX (Trowbridge-Reitz) normal distribution, Smith-Schlick geometry term
// and Schlick's Fresnel. Metallic grows left to right, roughness bottom
// to top; the instance index picks the sphere.

struct Camera {
    view_proj: mat4x4<f32>,
    eye: vec3<f32>,
}

@group(0) @binding(0) var<uniform> camera: Camera;

const PI = 3.14159265;
const ALBEDO = vec3<f32>(0.9, 0.55, 0.25);
const GRID = 5u;
const SPACING = 2.4;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) @interpolate(flat) material: vec2<f32>,
}

@vertex
fn vs(v: VertexIn, @builtin(instance_index) instance: u32) -> VertexOut {
    let col = instance % GRID;
    let row = instance / GRID;
    let centre = (vec2<f32>(f32(col), f32(row)) - f32(GRID - 1u) * 0.5) * SPACING;
    let world = v.position + vec3<f32>(centre, 0.0);
    var out: VertexOut;
    out.clip = camera.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    out.normal = v.normal;
    let metallic = f32(col) / f32(GRID - 1u);
    let roughness = clamp(f32(row) / f32(GRID - 1u), 0.06, 1.0);
    out.material = vec2<f32>(metallic, roughness);
    return out;
}

fn distribution_ggx(n_dot_h: f32, roughness: f32) -> f32 {
    let a = roughness * roughness;
    let a2 = a * a;
    let d = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    return a2 / (PI * d * d);
}

fn geometry_schlick(n_dot_x: f32, roughness: f32) -> f32 {
    let r = roughness + 1.0;
    let k = r * r / 8.0;
    return n_dot_x / (n_dot_x * (1.0 - k) + k);
}

fn fresnel_schlick(cos_theta: f32, f0: vec3<f32>) -> vec3<f32> {
    return f0 + (1.0 - f0) * pow(clamp(1.0 - cos_theta, 0.0, 1.0), 5.0);
}

@fragment
fn fs(in: VertexOut) -> @location(0) vec4<f32> {
    let metallic = in.material.x;
    let roughness = in.material.y;
    let n = normalize(in.normal);
    let v = normalize(camera.eye - in.world);
    let f0 = mix(vec3<f32>(0.04), ALBEDO, metallic);
    var color = vec3<f32>(0.03) * ALBEDO;
    // Two directional lights.
    var lights = array<vec3<f32>, 2>(vec3<f32>(0.5, 0.7, 0.8), vec3<f32>(-0.7, 0.2, 0.5));
    var radiance = array<f32, 2>(3.0, 1.2);
    for (var i = 0; i < 2; i++) {
        let l = normalize(lights[i]);
        let h = normalize(v + l);
        let n_dot_l = max(dot(n, l), 0.0);
        let n_dot_v = max(dot(n, v), 1e-4);
        let d = distribution_ggx(max(dot(n, h), 0.0), roughness);
        let g = geometry_schlick(n_dot_v, roughness) * geometry_schlick(n_dot_l, roughness);
        let f = fresnel_schlick(max(dot(h, v), 0.0), f0);
        let specular = d * g * f / (4.0 * n_dot_v * max(n_dot_l, 1e-4));
        let diffuse = (vec3<f32>(1.0) - f) * (1.0 - metallic) * ALBEDO / PI;
        color += (diffuse + specular) * radiance[i] * n_dot_l;
    }
    // Reinhard tone mapping; the sRGB target encodes the gamma.
    color = color / (color + vec3<f32>(1.0));
    return vec4<f32>(color, 1.0);
}
