// Post-processing passes over a high-dynamic-range image: a bright-pass
// filter with a separable Gaussian blur (bloom), ACES filmic tone mapping
// of the image plus its bloom, and Sobel edge detection on the result.
// The first entry points draw the HDR scene itself: lit spheres, some of
// them emissive far beyond 1.0.

struct Camera {
    view_proj: mat4x4<f32>,
    eye: vec3<f32>,
}

@group(0) @binding(0) var<uniform> camera: Camera;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

struct SceneOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) @interpolate(flat) index: u32,
}

@vertex
fn vs_scene(v: VertexIn, @builtin(instance_index) instance: u32) -> SceneOut {
    let x = (f32(instance) - 2.0) * 1.6;
    let world = v.position * 0.65 + vec3<f32>(x, 0.0, 0.0);
    var out: SceneOut;
    out.clip = camera.view_proj * vec4<f32>(world, 1.0);
    out.normal = v.normal;
    out.index = instance;
    return out;
}

@fragment
fn fs_scene(in: SceneOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let l = normalize(vec3<f32>(0.3, 0.8, 0.6));
    let diffuse = max(dot(n, l), 0.0);
    var colors = array<vec3<f32>, 5>(
        vec3<f32>(0.8, 0.2, 0.1), vec3<f32>(0.9, 0.9, 0.8), vec3<f32>(0.1, 0.6, 0.9),
        vec3<f32>(0.9, 0.9, 0.8), vec3<f32>(0.3, 0.8, 0.2),
    );
    let emissive = select(0.0, 6.0, in.index % 2u == 1u);
    let c = colors[in.index];
    return vec4<f32>(c * (0.05 + 1.5 * diffuse) + c * emissive, 1.0);
}

// ---- full-screen passes -------------------------------------------------

@group(1) @binding(0) var source: texture_2d<f32>;
@group(1) @binding(1) var source_sampler: sampler;
@group(1) @binding(2) var bloom: texture_2d<f32>;

override horizontal: bool = true;

struct ScreenOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

@vertex
fn vs_screen(@builtin(vertex_index) index: u32) -> ScreenOut {
    let uv = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    var out: ScreenOut;
    out.clip = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
    out.uv = uv;
    return out;
}

fn luminance(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
}

/// One direction of a 13-tap Gaussian (sigma 3 texels); with `bright`,
/// only what exceeds a luminance of 1 contributes.
fn blur(uv: vec2<f32>, bright: bool) -> vec3<f32> {
    let texel = 1.0 / vec2<f32>(textureDimensions(source, 0));
    let step = select(vec2<f32>(0.0, texel.y), vec2<f32>(texel.x, 0.0), horizontal);
    var sum = vec3<f32>(0.0);
    var total = 0.0;
    for (var i = -6; i <= 6; i++) {
        let w = exp(-f32(i * i) / 18.0);
        var c = textureSampleLevel(source, source_sampler, uv + step * f32(i), 0.0).rgb;
        if (bright) {
            c = c * max(luminance(c) - 1.0, 0.0) / max(luminance(c), 1e-4);
        }
        sum += c * w;
        total += w;
    }
    return sum / total;
}

@fragment
fn fs_bright_blur(in: ScreenOut) -> @location(0) vec4<f32> {
    return vec4<f32>(blur(in.uv, true), 1.0);
}

@fragment
fn fs_blur(in: ScreenOut) -> @location(0) vec4<f32> {
    return vec4<f32>(blur(in.uv, false), 1.0);
}

/// Narkowicz's fit of the ACES filmic curve.
fn aces(x: vec3<f32>) -> vec3<f32> {
    let a = 2.51;
    let b = 0.03;
    let c = 2.43;
    let d = 0.59;
    let e = 0.14;
    return saturate((x * (a * x + b)) / (x * (c * x + d) + e));
}

@fragment
fn fs_tonemap(in: ScreenOut) -> @location(0) vec4<f32> {
    let hdr = textureSampleLevel(source, source_sampler, in.uv, 0.0).rgb;
    let glow = textureSampleLevel(bloom, source_sampler, in.uv, 0.0).rgb;
    return vec4<f32>(aces((hdr + glow * 0.8) * 0.6), 1.0);
}

@fragment
fn fs_sobel(in: ScreenOut) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(source, 0));
    let p = vec2<i32>(in.clip.xy);
    var l: array<f32, 9>;
    for (var y = -1; y <= 1; y++) {
        for (var x = -1; x <= 1; x++) {
            let q = clamp(p + vec2<i32>(x, y), vec2<i32>(0), size - 1);
            l[(y + 1) * 3 + x + 1] = luminance(textureLoad(source, q, 0).rgb);
        }
    }
    let gx = (l[2] + 2.0 * l[5] + l[8]) - (l[0] + 2.0 * l[3] + l[6]);
    let gy = (l[6] + 2.0 * l[7] + l[8]) - (l[0] + 2.0 * l[1] + l[2]);
    let edge = saturate(sqrt(gx * gx + gy * gy));
    return vec4<f32>(vec3<f32>(edge), 1.0);
}
