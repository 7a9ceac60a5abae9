// Conformance families: texture sampling. Positions as in basic.wgsl (w
// from uv.y), texture coordinates from the normal's xy, scaled and offset
// by overridable constants; one fragment entry point per sampling
// function.

override uv_scale: f32 = 1.0;
override uv_offset: f32 = 0.0;
override level: f32 = 0.0;
override bias: f32 = 0.0;
override grad_x: f32 = 0.0;
override grad_y: f32 = 0.0;

@group(0) @binding(0) var tex: texture_2d<f32>;
@group(0) @binding(1) var smp: sampler;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

@vertex
fn vs(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>, @location(2) uv: vec2<f32>) -> Varyings {
    let w = select(uv.y, 1.0, uv.y == 0.0);
    var out: Varyings;
    out.clip = vec4<f32>(position * w, w);
    out.uv = normal.xy * uv_scale + uv_offset;
    return out;
}

@fragment
fn fs_sample(in: Varyings) -> @location(0) vec4<f32> {
    return textureSample(tex, smp, in.uv);
}

@fragment
fn fs_level(in: Varyings) -> @location(0) vec4<f32> {
    return textureSampleLevel(tex, smp, in.uv, level);
}

@fragment
fn fs_bias(in: Varyings) -> @location(0) vec4<f32> {
    return textureSampleBias(tex, smp, in.uv, bias);
}

@fragment
fn fs_grad(in: Varyings) -> @location(0) vec4<f32> {
    return textureSampleGrad(tex, smp, in.uv, vec2<f32>(grad_x, grad_y * 0.25), vec2<f32>(grad_x * 0.5, grad_y));
}
