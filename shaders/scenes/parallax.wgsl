// Parallax occlusion mapping: a flat plane that looks carved. Per
// fragment, the view ray is marched through a height field (32 layers in
// tangent space, refined by interpolating between the last two), the
// texture is read where the ray meets the surface, and a second march
// towards the light gives soft self-shadowing.

struct Object {
    mvp: mat4x4<f32>,
    model: mat4x4<f32>,
    eye: vec3<f32>,
    // How deep the carving looks, in texture units.
    depth: f32,
}

@group(0) @binding(0) var<uniform> object: Object;
@group(0) @binding(1) var height: texture_2d<f32>;
@group(0) @binding(2) var albedo: texture_2d<f32>;
@group(0) @binding(3) var linear: sampler;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) uv: vec2<f32>,
}

@vertex
fn vs(@location(0) position: vec3<f32>, @location(2) uv: vec2<f32>) -> Varyings {
    let world = object.model * vec4<f32>(position, 1.0);
    return Varyings(object.mvp * vec4<f32>(position, 1.0), world.xyz, uv * 4.0);
}

// Texel `t` of the height map, repeating.
fn height_texel(t: vec2<i32>) -> f32 {
    let n = vec2<i32>(textureDimensions(height));
    return textureLoad(height, ((t % n) + n) % n, 0).r;
}

// How deep the surface is at `uv`: 0 at the top, 1 at the bottom. The
// height map is filtered here, bilinearly in f32, rather than by the
// sampler: the march compares these depths 64 times per fragment, and
// Vulkan lets a device filter with fixed-point weights of its own choice,
// which such a march would amplify into visible differences.
fn depth_at(uv: vec2<f32>) -> f32 {
    let p = uv * vec2<f32>(textureDimensions(height)) - 0.5;
    let i = vec2<i32>(floor(p));
    let f = p - floor(p);
    let top = mix(height_texel(i), height_texel(i + vec2<i32>(1, 0)), f.x);
    let bottom = mix(height_texel(i + vec2<i32>(0, 1)), height_texel(i + vec2<i32>(1, 1)), f.x);
    return 1.0 - mix(top, bottom, f.y);
}

@fragment
fn fs(in: Varyings) -> @location(0) vec4<f32> {
    // The plane lies in xz with u along x and v along z: its tangent
    // frame is the world's, up to the model's uniform scale.
    let to_eye = normalize(object.eye - in.world);
    let view = vec3<f32>(to_eye.x, to_eye.z, to_eye.y);
    // March the view ray down through the layers.
    let layers = 32.0;
    let step_uv = -view.xy / view.z * object.depth / layers;
    var uv = in.uv;
    var layer = 0.0;
    var d = depth_at(uv);
    var prev_uv = uv;
    var prev_gap = 0.0;
    for (var i = 0; i < 32; i++) {
        if layer >= d {
            break;
        }
        prev_uv = uv;
        prev_gap = d - layer;
        uv += step_uv;
        layer += 1.0 / layers;
        d = depth_at(uv);
    }
    // Between the last two layers, where the ray crosses the surface.
    let after = layer - d;
    let t = prev_gap / max(prev_gap + after, 1e-6);
    uv = mix(prev_uv, uv, t);
    let surface = depth_at(uv);

    // Self-shadowing: march towards the light from the surface point.
    let to_light = normalize(vec3<f32>(0.8, 0.45, -0.5));
    let light = vec3<f32>(to_light.x, to_light.z, to_light.y);
    let light_step = light.xy / light.z * object.depth / layers;
    // The deepest the light ray passes under the surface darkens the
    // point smoothly (a soft penumbra rather than a hard test).
    var under = 0.0;
    var s_uv = uv;
    var s_layer = surface;
    for (var i = 0; i < 32; i++) {
        s_uv += light_step;
        s_layer -= 1.0 / layers;
        if s_layer <= 0.0 {
            break;
        }
        under = max(under, s_layer - depth_at(s_uv));
    }
    let shadow = mix(1.0, 0.3, clamp(under * 10.0, 0.0, 1.0));
    // Normal from the height field's slopes at the hit.
    let e = 1.0 / 256.0;
    let dx = depth_at(uv + vec2<f32>(e, 0.0)) - depth_at(uv - vec2<f32>(e, 0.0));
    let dz = depth_at(uv + vec2<f32>(0.0, e)) - depth_at(uv - vec2<f32>(0.0, e));
    let n = normalize(vec3<f32>(dx * 8.0, 1.0, dz * 8.0));
    let base = textureSampleLevel(albedo, linear, uv, 0.0).rgb * mix(1.0, 0.55, surface);
    let diffuse = max(dot(n, to_light), 0.0) * shadow;
    return vec4<f32>(base * (0.2 + 1.1 * diffuse), 1.0);
}
