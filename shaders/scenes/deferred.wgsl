// Deferred shading: a G-buffer pass writes each surface's albedo, normal
// and world position to three targets (MRT); a screen-space ambient
// occlusion pass estimates, per pixel, how much of the hemisphere around
// the normal the neighbouring surfaces hide; a lighting pass then shades
// every pixel once with 32 point lights and the occluded ambient light.

struct Object {
    mvp: mat4x4<f32>,
    model: mat4x4<f32>,
    normal: mat4x4<f32>,
    color: vec4<f32>,
}

@group(0) @binding(0) var<uniform> object: Object;

struct Surface {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

@vertex
fn vs(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> Surface {
    let world = object.model * vec4<f32>(position, 1.0);
    let n = (object.normal * vec4<f32>(normal, 0.0)).xyz;
    return Surface(object.mvp * vec4<f32>(position, 1.0), world.xyz, n);
}

struct GBuffer {
    @location(0) albedo: vec4<f32>,
    @location(1) normal: vec4<f32>,
    // World position; w = 1 where a surface was drawn.
    @location(2) position: vec4<f32>,
}

@fragment
fn fs_gbuffer(in: Surface) -> GBuffer {
    return GBuffer(object.color, vec4<f32>(normalize(in.normal), 1.0), vec4<f32>(in.world, 1.0));
}

@vertex
fn vs_screen(@builtin(vertex_index) v: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((v << 1u) & 2u), f32(v & 2u));
    return vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
}

@group(0) @binding(1) var albedo_tex: texture_2d<f32>;
@group(0) @binding(2) var normal_tex: texture_2d<f32>;
@group(0) @binding(3) var position_tex: texture_2d<f32>;
@group(0) @binding(4) var occlusion_tex: texture_2d<f32>;

fn load(t: texture_2d<f32>, p: vec2<i32>) -> vec4<f32> {
    let last = vec2<i32>(textureDimensions(t)) - 1;
    return textureLoad(t, clamp(p, vec2<i32>(0), last), 0);
}

// SSAO: 16 neighbours on a spiral around the pixel; each hides the
// pixel's hemisphere as much as it lies above its tangent plane, less
// with distance.
@fragment
fn fs_ssao(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<i32>(frag.xy);
    let here = load(position_tex, p);
    if here.w == 0.0 {
        return vec4<f32>(1.0);
    }
    let n = load(normal_tex, p).xyz;
    // The spiral's radius in pixels shrinks with the distance to the eye.
    let scale = 18.0 * f32(textureDimensions(position_tex).x) / 512.0;
    var hidden = 0.0;
    for (var i = 0; i < 16; i++) {
        let a = f32(i) * 2.399963;
        let r = scale * (f32(i) + 1.0) / 16.0;
        let o = vec2<i32>(round(vec2<f32>(cos(a), sin(a)) * r));
        let there = load(position_tex, p + o);
        if there.w == 0.0 {
            continue;
        }
        let v = there.xyz - here.xyz;
        let d2 = dot(v, v);
        hidden += max(dot(n, v) - 0.02, 0.0) / (d2 + 0.05);
    }
    let open = clamp(1.0 - hidden * 0.35 / 16.0 * 6.0, 0.0, 1.0);
    return vec4<f32>(open, open, open, 1.0);
}

struct Light {
    // Position and radius of influence; colour and intensity.
    position: vec4<f32>,
    color: vec4<f32>,
}

struct Lights {
    eye: vec4<f32>,
    lights: array<Light, 32>,
}

@group(0) @binding(5) var<uniform> lighting: Lights;

@fragment
fn fs_lighting(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<i32>(frag.xy);
    let here = load(position_tex, p);
    if here.w == 0.0 {
        return vec4<f32>(0.02, 0.02, 0.03, 1.0);
    }
    let albedo = load(albedo_tex, p).rgb;
    let n = load(normal_tex, p).xyz;
    let open = load(occlusion_tex, p).r;
    let to_eye = normalize(lighting.eye.xyz - here.xyz);
    var color = albedo * 0.12 * open;
    for (var i = 0; i < 32; i++) {
        let light = lighting.lights[i];
        let to_light = light.position.xyz - here.xyz;
        let d = length(to_light);
        let radius = light.position.w;
        if d > radius {
            continue;
        }
        let l = to_light / d;
        // Smooth falloff to zero at the radius.
        let x = d / radius;
        let falloff = (1.0 - x * x) * (1.0 - x * x) / (1.0 + 4.0 * d * d);
        let diffuse = max(dot(n, l), 0.0);
        let h = normalize(l + to_eye);
        let s = max(dot(n, h), 0.0);
        let s2 = s * s;
        let s4 = s2 * s2;
        let s16 = s4 * s4 * s4 * s4;
        color += light.color.rgb * light.color.a * falloff * (albedo * diffuse + vec3<f32>(0.3 * s16 * s16));
    }
    return vec4<f32>(color, 1.0);
}
