// Conformance families: one varying under every interpolation mode (the
// vertex shader writes the same value to each location), and derivatives.
// Positions as in basic.wgsl (w from uv.y), the value from the normal and
// uv.x.

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) persp: vec4<f32>,
    @location(1) @interpolate(linear) lin: vec4<f32>,
    @location(2) @interpolate(flat) flat_first: vec4<f32>,
    @location(3) @interpolate(perspective, centroid) persp_centroid: vec4<f32>,
    @location(4) @interpolate(perspective, sample) persp_sample: vec4<f32>,
    @location(5) @interpolate(linear, centroid) lin_centroid: vec4<f32>,
    @location(6) @interpolate(linear, sample) lin_sample: vec4<f32>,
}

@vertex
fn vs(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>, @location(2) uv: vec2<f32>) -> Varyings {
    let w = select(uv.y, 1.0, uv.y == 0.0);
    let v = vec4<f32>(normal, uv.x);
    var out: Varyings;
    out.clip = vec4<f32>(position * w, w);
    out.persp = v;
    out.lin = v;
    out.flat_first = v;
    out.persp_centroid = v;
    out.persp_sample = v;
    out.lin_centroid = v;
    out.lin_sample = v;
    return out;
}

@fragment
fn fs_perspective(in: Varyings) -> @location(0) vec4<f32> {
    return in.persp;
}

@fragment
fn fs_linear(in: Varyings) -> @location(0) vec4<f32> {
    return in.lin;
}

@fragment
fn fs_flat(in: Varyings) -> @location(0) vec4<f32> {
    return in.flat_first;
}

@fragment
fn fs_perspective_centroid(in: Varyings) -> @location(0) vec4<f32> {
    return in.persp_centroid;
}

@fragment
fn fs_perspective_sample(in: Varyings) -> @location(0) vec4<f32> {
    return in.persp_sample;
}

@fragment
fn fs_linear_centroid(in: Varyings) -> @location(0) vec4<f32> {
    return in.lin_centroid;
}

@fragment
fn fs_linear_sample(in: Varyings) -> @location(0) vec4<f32> {
    return in.lin_sample;
}

// A function of the pixel position that f32 evaluates exactly (pixel
// centres are k + 0.5), so its derivatives are exact on both sides and
// only the quad structure (which lanes are differenced) can differ.
fn exact_field(p: vec2<f32>) -> f32 {
    return p.x * p.x + 3.0 * p.y * p.y + p.x * p.y;
}

@fragment
fn fs_deriv_fine(in: Varyings) -> @location(0) vec4<f32> {
    let f = exact_field(in.clip.xy);
    return vec4<f32>(dpdxFine(f), dpdyFine(f), fwidthFine(f), 1.0) / 256.0;
}

@fragment
fn fs_deriv_coarse(in: Varyings) -> @location(0) vec4<f32> {
    let f = exact_field(in.clip.xy);
    return vec4<f32>(dpdxCoarse(f), dpdyCoarse(f), fwidthCoarse(f), 1.0) / 256.0;
}

@fragment
fn fs_deriv_default(in: Varyings) -> @location(0) vec4<f32> {
    let f = exact_field(in.clip.xy);
    return vec4<f32>(dpdx(f), dpdy(f), fwidth(f), 1.0) / 256.0;
}

// Fine derivatives of an interpolated (perspective) varying, scaled to
// the size of a pixel's change.
@fragment
fn fs_deriv_varying(in: Varyings) -> @location(0) vec4<f32> {
    let v = in.persp.xy;
    return vec4<f32>(dpdxFine(v.x), dpdyFine(v.y), dpdxFine(v.y), fwidthFine(v.x)) * 16.0;
}
