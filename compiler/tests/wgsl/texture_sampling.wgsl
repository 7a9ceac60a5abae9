// Every textureSample* form, with offsets, array layers, depth and cubes.
@group(0) @binding(0) var t2: texture_2d<f32>;
@group(0) @binding(1) var s: sampler;
@group(0) @binding(2) var ta: texture_2d_array<f32>;
@group(0) @binding(3) var tc: texture_cube<f32>;
@group(0) @binding(4) var td: texture_depth_2d;
@group(0) @binding(5) var sc: sampler_comparison;
@group(0) @binding(6) var tda: texture_depth_2d_array;
@group(0) @binding(7) var t3: texture_3d<f32>;

@fragment
fn main(@location(0) uv: vec2<f32>, @location(1) dir: vec3<f32>, @location(2) @interpolate(flat) layer: i32) -> @location(0) vec4<f32> {
    var c = textureSample(t2, s, uv);
    c += textureSample(t2, s, uv, vec2<i32>(1, -1));
    c += textureSampleBias(t2, s, uv, 0.5);
    c += textureSampleLevel(t2, s, uv, 2.0);
    c += textureSampleGrad(t2, s, uv, vec2<f32>(0.1, 0.0), vec2<f32>(0.0, 0.1));
    c += textureSample(ta, s, uv, layer);
    c += textureSampleLevel(ta, s, uv, 1u, 0.0, vec2<i32>(2, 3));
    c += textureSample(tc, s, dir);
    c += textureSampleBaseClampToEdge(t2, s, uv);
    c += textureSampleLevel(t3, s, dir, 0.0);
    let d0 = textureSample(td, s, uv);
    let d1 = textureSampleLevel(td, s, uv, 1);
    let d2 = textureSampleCompare(td, sc, uv, 0.5);
    let d3 = textureSampleCompareLevel(tda, sc, uv, layer, 0.25);
    return c + vec4<f32>(d0, d1, d2, d3);
}
