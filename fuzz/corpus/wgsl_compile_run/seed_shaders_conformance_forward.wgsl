// A forward renderer's main pass, in the style of a small engine: a frame
// uniform with the camera and an array of point lights, an object uniform
// with its transforms and a material struct, an albedo texture; per pixel
// a loop over the lights with distance attenuation and Blinn-Phong
// specular, in helper functions.

struct PointLight {
    // xyz: world position, w: range.
    position: vec4<f32>,
    // rgb: colour, a: intensity.
    color: vec4<f32>,
}

const MAX_LIGHTS: u32 = 4u;

struct Frame {
    view_proj: mat4x4<f32>,
    eye: vec3<f32>,
    light_count: u32,
    ambient: vec4<f32>,
    lights: array<PointLight, MAX_LIGHTS>,
}

struct Material {
    albedo: vec4<f32>,
    specular: vec3<f32>,
    shininess: f32,
}

struct Object {
    model: mat4x4<f32>,
    normal: mat4x4<f32>,
    material: Material,
    uv_scale: vec2<f32>,
}

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<uniform> object: Object;
@group(0) @binding(2) var albedo_map: texture_2d<f32>;
@group(0) @binding(3) var albedo_sampler: sampler;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
}

@vertex
fn vs(v: VertexIn) -> VertexOut {
    let world = object.model * vec4<f32>(v.position, 1.0);
    var out: VertexOut;
    out.clip = frame.view_proj * world;
    out.world = world.xyz;
    out.normal = (object.normal * vec4<f32>(v.normal, 0.0)).xyz;
    out.uv = v.uv * object.uv_scale;
    return out;
}

// Smooth window falloff (as in UE4's point lights).
fn attenuation(distance: f32, range: f32) -> f32 {
    let x = saturate(1.0 - pow(distance / range, 4.0));
    return x * x / (distance * distance + 1.0);
}

fn blinn_phong(light: PointLight, world: vec3<f32>, n: vec3<f32>, v: vec3<f32>, base: vec3<f32>) -> vec3<f32> {
    let to_light = light.position.xyz - world;
    let distance = length(to_light);
    let l = to_light / distance;
    let h = normalize(l + v);
    let diffuse = max(dot(n, l), 0.0) * base;
    let specular = pow(max(dot(n, h), 0.0), object.material.shininess) * object.material.specular;
    let radiance = light.color.rgb * light.color.a * attenuation(distance, light.position.w);
    return (diffuse + specular) * radiance;
}

@fragment
fn fs(in: VertexOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let v = normalize(frame.eye - in.world);
    let base = object.material.albedo.rgb * textureSample(albedo_map, albedo_sampler, in.uv).rgb;
    var color = frame.ambient.rgb * base;
    for (var i = 0u; i < min(frame.light_count, MAX_LIGHTS); i++) {
        color += blinn_phong(frame.lights[i], in.world, n, v, base);
    }
    // Reinhard tone mapping before the sRGB target encodes it.
    return vec4<f32>(color / (color + vec3<f32>(1.0)), object.material.albedo.a);
}
