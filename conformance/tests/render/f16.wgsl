// `enable f16;` through the render pipeline: vertex attributes read as
// f16 (positions and normals, float32x3 in the buffer), f16 varyings
// interpolated (perspective and linear), Lambert and Blinn-Phong shading
// in f16, converted to f32 for a float16 target and a unorm8 one (wgpu 30
// refuses vec4<f16> colour outputs, which WebGPU allows and wgsim takes).
enable f16;

struct Varyings {
    @builtin(position) position: vec4<f32>,
    @location(0) normal: vec3<f16>,
    @location(1) @interpolate(linear) height: f16,
}

@vertex
fn vs(@location(0) p: vec3<f16>, @location(1) n: vec3<f16>) -> Varyings {
    var out: Varyings;
    let q = p * 0.8h;
    out.position = vec4<f32>(vec3<f32>(vec3<f16>(q.x, q.y, q.z * 0.5h + 0.5h)), 1.0);
    out.normal = n;
    out.height = q.y * 0.5h + 0.5h;
    return out;
}

struct Targets {
    @location(0) hdr: vec4<f32>,
    @location(1) color: vec4<f32>,
}

@fragment
fn fs(in: Varyings) -> Targets {
    let n = normalize(in.normal);
    let l = normalize(vec3<f16>(0.4h, 0.7h, 0.6h));
    let h = normalize(l + vec3<f16>(0.0h, 0.0h, 1.0h));
    let diffuse = max(dot(n, l), 0.0h);
    let specular = pow(max(dot(n, h), 0.0h), 24.0h);
    let base = vec3<f16>(0.9h, 0.5h, 0.2h) * in.height;
    let c = base * diffuse + vec3<f16>(specular);
    return Targets(vec4<f32>(vec4<f16>(c * 4.0h, 1.0h)), vec4<f32>(vec4<f16>(c, 1.0h)));
}
