// Conformance families: positions in clip space (xyz scaled by w, w from
// the mesh's uv.y, 1 where it is 0), the normal as a per-vertex colour and
// alpha from uv.x (1 where it is 0), scaled by overridable constants.

override red: f32 = 1.0;
override green: f32 = 1.0;
override blue: f32 = 1.0;
override alpha: f32 = 1.0;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
}

@vertex
fn vs(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>, @location(2) uv: vec2<f32>) -> Varyings {
    let w = select(uv.y, 1.0, uv.y == 0.0);
    let a = select(uv.x, 1.0, uv.x == 0.0);
    var out: Varyings;
    out.clip = vec4<f32>(position * w, w);
    out.color = vec4<f32>(normal * vec3<f32>(red, green, blue), a * alpha);
    return out;
}

@fragment
fn fs(in: Varyings) -> @location(0) vec4<f32> {
    return in.color;
}
