// Focused render-conformance cases: positions straight from the mesh (clip
// space, w = 1), the mesh's normal as a per-vertex colour, scaled by
// pipeline-overridable constants.

override red: f32 = 1.0;
override green: f32 = 1.0;
override blue: f32 = 1.0;
override alpha: f32 = 1.0;

struct Varyings {
    @builtin(position) position: vec4<f32>,
    @location(0) color: vec3<f32>,
}

@vertex
fn vs(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> Varyings {
    var out: Varyings;
    out.position = vec4<f32>(position, 1.0);
    out.color = normal;
    return out;
}

@fragment
fn fs(in: Varyings) -> @location(0) vec4<f32> {
    return vec4<f32>(in.color * vec3<f32>(red, green, blue), alpha);
}
