// Racy by design: every invocation of every workgroup stores into
// `result.last`, and workgroup 1 reads what workgroup 0 wrote.
struct Result {
    last: u32,
    seen: array<u32, 8>,
}
@group(0) @binding(0) var<storage, read_write> result: Result;

@compute @workgroup_size(8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(workgroup_id) wg: vec3<u32>) {
    result.last = gid.x;
    if (wg.x == 1u) {
        result.seen[gid.x % 8u] = result.last;
    }
}
