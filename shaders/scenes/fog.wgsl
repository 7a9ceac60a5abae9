// Distance and height fog with volumetric scattering: every fragment
// marches the ray from the eye to its surface through a fog whose density
// falls off with height and varies with a 3D noise texture, accumulating
// transmittance (Beer-Lambert) and the sunlight the fog scatters towards
// the eye (a Rayleigh-like phase function), so the sun's side glows and
// distant pillars fade.

struct Object {
    mvp: mat4x4<f32>,
    model: mat4x4<f32>,
    normal: mat4x4<f32>,
    color: vec4<f32>,
    eye: vec3<f32>,
}

@group(0) @binding(0) var<uniform> object: Object;
@group(0) @binding(1) var noise: texture_3d<f32>;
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

const TO_SUN: vec3<f32> = vec3<f32>(-0.55, 0.35, -0.76);
const SUN: vec3<f32> = vec3<f32>(1.3, 1.05, 0.8);
const STEPS: i32 = 24;

// Fog density at `p`: thinner with height, patchy with the noise.
fn density(p: vec3<f32>) -> f32 {
    let patches = textureSampleLevel(noise, linear, p * vec3<f32>(0.08, 0.16, 0.08), 0.0).r;
    let height = exp(-max(p.y, 0.0) * 1.2);
    return 0.045 * height * (0.2 + 1.6 * patches);
}

@fragment
fn fs(in: Varyings) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let diffuse = max(dot(n, TO_SUN), 0.0);
    let surface = object.color.rgb * (SUN * diffuse + vec3<f32>(0.18, 0.2, 0.25));

    // March from the eye to the surface.
    let ray = in.world - object.eye;
    let length_ = length(ray);
    let dir = ray / length_;
    let ds = length_ / f32(STEPS);
    let cos_sun = dot(dir, TO_SUN);
    let phase = 0.75 * (1.0 + cos_sun * cos_sun) + 2.0 * max(cos_sun, 0.0) * max(cos_sun, 0.0) * max(cos_sun, 0.0);
    var transmittance = 1.0;
    var scattered = vec3<f32>(0.0);
    for (var i = 0; i < STEPS; i++) {
        let p = object.eye + dir * ((f32(i) + 0.5) * ds);
        let d = density(p);
        let absorbed = exp(-d * ds);
        // Light scattered here, of what still reaches the eye.
        scattered += transmittance * (1.0 - absorbed) * (SUN * phase * 0.45 + vec3<f32>(0.16, 0.19, 0.26));
        transmittance *= absorbed;
    }
    return vec4<f32>(surface * transmittance + scattered, 1.0);
}
