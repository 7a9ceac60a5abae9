// Triplanar texture mapping: a mesh without usable texture coordinates
// textured by projecting a texture along the three world axes and
// blending the three projections by the surface normal (sharpened so each
// face takes mostly one), here a stone-like noise tinted per axis.

struct Object {
    mvp: mat4x4<f32>,
    model: mat4x4<f32>,
    normal: mat4x4<f32>,
    eye: vec3<f32>,
    // World units per repeat of the texture.
    scale: f32,
}

@group(0) @binding(0) var<uniform> object: Object;
@group(0) @binding(1) var stone: texture_2d<f32>;
@group(0) @binding(2) var linear: sampler;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

@vertex
fn vs(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> Varyings {
    let world = object.model * vec4<f32>(position, 1.0);
    let n = (object.normal * vec4<f32>(normal, 0.0)).xyz;
    return Varyings(object.mvp * vec4<f32>(position, 1.0), world.xyz, n);
}

@fragment
fn fs(in: Varyings) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    // Blend weights: |n| to the fourth power, normalised.
    var w = abs(n);
    w = w * w;
    w = w * w;
    w = w / (w.x + w.y + w.z);
    let p = in.world / object.scale;
    let x = textureSample(stone, linear, p.zy).r;
    let y = textureSample(stone, linear, p.xz).r;
    let z = textureSample(stone, linear, p.xy).r;
    // Each projection tinted, so the blend shows.
    let albedo = x * w.x * vec3<f32>(0.85, 0.55, 0.4)
        + y * w.y * vec3<f32>(0.5, 0.75, 0.45)
        + z * w.z * vec3<f32>(0.45, 0.55, 0.85);
    let to_light = normalize(vec3<f32>(0.4, 0.8, 0.5));
    let to_eye = normalize(object.eye - in.world);
    let diffuse = max(dot(n, to_light), 0.0);
    let half_way = normalize(to_light + to_eye);
    let specular = pow(max(dot(n, half_way), 0.0), 32.0) * 0.25;
    let color = albedo * (0.25 + 1.1 * diffuse) + vec3<f32>(specular);
    return vec4<f32>(color, 1.0);
}
