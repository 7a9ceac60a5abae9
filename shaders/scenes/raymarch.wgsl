// A signed-distance-field scene ray-marched in a full-screen fragment
// shader: a sphere, a rounded box and a torus on a floor, lit by a sun
// with soft shadows (penumbrae from the closest miss along the shadow
// ray) and ambient occlusion from five distance samples along the normal.

struct Camera {
    // Clip space to world space, and the world-space eye.
    inverse_view_projection: mat4x4<f32>,
    eye: vec3<f32>,
}

@group(0) @binding(0) var<uniform> camera: Camera;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    // The pixel's position on the screen in [-1, 1].
    @location(0) ndc: vec2<f32>,
}

@vertex
fn vs(@builtin(vertex_index) v: u32) -> Varyings {
    let uv = vec2<f32>(f32((v << 1u) & 2u), f32(v & 2u));
    let p = vec2<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0);
    return Varyings(vec4<f32>(p, 0.0, 1.0), p);
}

fn sd_sphere(p: vec3<f32>, r: f32) -> f32 {
    return length(p) - r;
}

fn sd_round_box(p: vec3<f32>, half: vec3<f32>, r: f32) -> f32 {
    let q = abs(p) - half;
    return length(max(q, vec3<f32>(0.0))) + min(max(q.x, max(q.y, q.z)), 0.0) - r;
}

fn sd_torus(p: vec3<f32>, major: f32, minor: f32) -> f32 {
    let q = vec2<f32>(length(p.xz) - major, p.y);
    return length(q) - minor;
}

// The scene's distance (x) and material (y: 0 floor, 1 sphere, 2 box, 3 torus).
fn scene(p: vec3<f32>) -> vec2<f32> {
    var d = vec2<f32>(p.y, 0.0);
    let s = sd_sphere(p - vec3<f32>(-1.1, 0.6, 0.0), 0.6);
    if s < d.x { d = vec2<f32>(s, 1.0); }
    let b = sd_round_box(p - vec3<f32>(0.35, 0.45, -0.6), vec3<f32>(0.35, 0.35, 0.35), 0.1);
    if b < d.x { d = vec2<f32>(b, 2.0); }
    let t = sd_torus(p - vec3<f32>(1.1, 0.25, 0.7), 0.45, 0.18);
    if t < d.x { d = vec2<f32>(t, 3.0); }
    return d;
}

fn normal_at(p: vec3<f32>) -> vec3<f32> {
    let e = vec2<f32>(0.001, 0.0);
    return normalize(vec3<f32>(
        scene(p + e.xyy).x - scene(p - e.xyy).x,
        scene(p + e.yxy).x - scene(p - e.yxy).x,
        scene(p + e.yyx).x - scene(p - e.yyx).x,
    ));
}

// Soft shadow: how much of the sun `p` sees, from the closest miss.
fn soft_shadow(p: vec3<f32>, to_sun: vec3<f32>) -> f32 {
    var lit = 1.0;
    var t = 0.02;
    for (var i = 0; i < 48; i++) {
        let h = scene(p + to_sun * t).x;
        if h < 0.0005 {
            return 0.0;
        }
        lit = min(lit, 10.0 * h / t);
        t += clamp(h, 0.01, 0.25);
        if t > 8.0 {
            break;
        }
    }
    return clamp(lit, 0.0, 1.0);
}

fn occlusion(p: vec3<f32>, n: vec3<f32>) -> f32 {
    var hidden = 0.0;
    var weight = 1.0;
    for (var i = 1; i <= 5; i++) {
        let h = 0.04 * f32(i);
        hidden += weight * (h - scene(p + n * h).x);
        weight *= 0.7;
    }
    return clamp(1.0 - 3.0 * hidden, 0.0, 1.0);
}

fn albedo(material: f32, p: vec3<f32>) -> vec3<f32> {
    if material < 0.5 {
        // A checkered floor.
        let c = (i32(floor(p.x * 2.0)) + i32(floor(p.z * 2.0))) & 1;
        return select(vec3<f32>(0.75), vec3<f32>(0.35), c == 1);
    }
    if material < 1.5 {
        return vec3<f32>(0.85, 0.25, 0.2);
    }
    if material < 2.5 {
        return vec3<f32>(0.2, 0.55, 0.85);
    }
    return vec3<f32>(0.9, 0.75, 0.25);
}

@fragment
fn fs(in: Varyings) -> @location(0) vec4<f32> {
    // The ray through the pixel: from the eye to the pixel's far point.
    let far = camera.inverse_view_projection * vec4<f32>(in.ndc, 1.0, 1.0);
    let dir = normalize(far.xyz / far.w - camera.eye);
    let sky = mix(vec3<f32>(0.55, 0.7, 0.9), vec3<f32>(0.2, 0.35, 0.65), clamp(dir.y, 0.0, 1.0));
    var t = 0.0;
    var hit = vec2<f32>(-1.0, 0.0);
    for (var i = 0; i < 128; i++) {
        let d = scene(camera.eye + dir * t);
        if d.x < 0.0005 * t {
            hit = vec2<f32>(t, d.y);
            break;
        }
        t += d.x;
        if t > 20.0 {
            break;
        }
    }
    if hit.x < 0.0 {
        return vec4<f32>(sky, 1.0);
    }
    let p = camera.eye + dir * hit.x;
    let n = normal_at(p);
    let to_sun = normalize(vec3<f32>(0.6, 0.8, 0.35));
    let shadow = soft_shadow(p + n * 0.002, to_sun);
    let diffuse = max(dot(n, to_sun), 0.0) * shadow;
    let ao = occlusion(p, n);
    let color = albedo(hit.y, p) * (vec3<f32>(1.3, 1.2, 1.0) * diffuse + sky * 0.25 * ao);
    // Distance fog towards the sky.
    let fog = 1.0 - exp(-0.004 * hit.x * hit.x);
    return vec4<f32>(mix(color, sky, fog), 1.0);
}
