// Inclusive scan of 32 values per workgroup (Hillis-Steele) with a
// barrier between reading and writing each round: correct.
@group(0) @binding(0) var<storage, read_write> data: array<u32>;

var<workgroup> s: array<u32, 32>;

@compute @workgroup_size(32)
fn main(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let base = wg.x * 32u;
    s[li] = data[base + li];
    workgroupBarrier();
    for (var d = 1u; d < 32u; d *= 2u) {
        var v = s[li];
        if (li >= d) {
            v += s[li - d];
        }
        workgroupBarrier(); // between read and write
        s[li] = v;
        workgroupBarrier();
    }
    data[base + li] = s[li];
}
