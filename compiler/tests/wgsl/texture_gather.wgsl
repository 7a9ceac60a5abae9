// textureGather of each component, with an offset, from an array and a
// cube, of an integer texture, and textureGatherCompare.

@group(0) @binding(0) var color: texture_2d<f32>;
@group(0) @binding(1) var layers: texture_2d_array<f32>;
@group(0) @binding(2) var sky: texture_cube<f32>;
@group(0) @binding(3) var ids: texture_2d<u32>;
@group(0) @binding(4) var shadow: texture_depth_2d;
@group(0) @binding(5) var smp: sampler;
@group(0) @binding(6) var cmp: sampler_comparison;
@group(0) @binding(7) var<storage, read_write> out: array<vec4<f32>, 6>;
@group(0) @binding(8) var<storage, read_write> out_ids: vec4<u32>;

@compute @workgroup_size(1)
fn main() {
    let uv = vec2<f32>(0.3, 0.6);
    out[0] = textureGather(0, color, smp, uv);
    out[1] = textureGather(3, color, smp, uv, vec2<i32>(-1, 2));
    out[2] = textureGather(1, layers, smp, uv, 2);
    out[3] = textureGather(2, sky, smp, vec3<f32>(0.2, -1.0, 0.4));
    out[4] = textureGather(shadow, smp, uv);
    out[5] = textureGatherCompare(shadow, cmp, uv, 0.5);
    out_ids = textureGather(0, ids, smp, uv);
}
