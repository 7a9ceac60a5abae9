// Two warps of 4 lanes exchange values through workgroup memory.
@group(0) @binding(0) var<storage, read_write> out: array<u32>;
var<workgroup> tile: array<u32, 8>;

@compute @workgroup_size(8)
fn main(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    tile[li] = li * 10u + wg.x;
    workgroupBarrier();
    let other = tile[7u - li];
    out[wg.x * 8u + li] += other;
    let again = out[wg.x * 8u + li];
    out[wg.x * 8u + li] = again;
}
