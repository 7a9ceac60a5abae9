// A plain compute shader the argument cases run: 4 invocations per
// workgroup, each writing `scale * gid.x` to `out[gid.x]` when it fits.
override scale: f32 = 1.0;

@group(0) @binding(0) var<storage, read_write> out: array<f32>;

@compute @workgroup_size(4)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x < arrayLength(&out) {
        out[gid.x] = scale * f32(gid.x);
    }
}
