// Per-pixel Blinn-Phong lighting of a bumpy plane, one invocation per pixel
// of a 1024x1024 image, written as packed RGBA8 (one u32 per pixel).
//
// Two point lights, a procedural bump from sin/cos, normalize and pow: the
// math a typical lit fragment shader does, run as a compute kernel.
//
//   wgsim compute shaders/compute/blinn_phong.wgsl --dispatch 128,128 \
//       --buffer 0:0:4194304 --stats

const WIDTH: u32 = 1024u;
const HEIGHT: u32 = 1024u;

@group(0) @binding(0) var<storage, read_write> image: array<u32>;

struct Light {
    position: vec3<f32>,
    color: vec3<f32>,
}

fn bumped_normal(p: vec2<f32>) -> vec3<f32> {
    let dx = cos(p.x * 12.0) * sin(p.y * 9.0);
    let dy = sin(p.x * 7.0) * cos(p.y * 14.0);
    return normalize(vec3<f32>(0.35 * dx, 0.35 * dy, 1.0));
}

fn blinn_phong(light: Light, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, albedo: vec3<f32>) -> vec3<f32> {
    let to_light = light.position - p;
    let d2 = dot(to_light, to_light);
    let l = to_light * inverseSqrt(d2);
    let h = normalize(l + v);
    let diffuse = max(dot(n, l), 0.0);
    let specular = pow(max(dot(n, h), 0.0), 48.0);
    let attenuation = 1.0 / (1.0 + 0.15 * d2);
    return (albedo * diffuse + vec3<f32>(specular)) * light.color * attenuation;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= WIDTH || id.y >= HEIGHT) {
        return;
    }
    let uv = (vec2<f32>(id.xy) + 0.5) / vec2<f32>(f32(WIDTH), f32(HEIGHT));
    let p = vec3<f32>(uv * 2.0 - 1.0, 0.0);
    let n = bumped_normal(p.xy);
    let v = normalize(vec3<f32>(0.0, 0.0, 3.0) - p);
    let albedo = vec3<f32>(0.8, 0.55, 0.35);

    let key = Light(vec3<f32>(-0.6, 0.7, 1.2), vec3<f32>(1.0, 0.95, 0.85));
    let fill = Light(vec3<f32>(0.9, -0.4, 0.8), vec3<f32>(0.3, 0.4, 0.9));
    var color = vec3<f32>(0.03) * albedo;
    color += blinn_phong(key, p, n, v, albedo);
    color += blinn_phong(fill, p, n, v, albedo);

    image[id.y * WIDTH + id.x] = pack4x8unorm(vec4<f32>(color, 1.0));
}
