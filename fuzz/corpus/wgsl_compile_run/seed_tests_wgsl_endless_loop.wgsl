// An endless loop ends with an error naming the entry point, the
// invocation and the line, not a hang.
//! budget 100000
//! buffer 0:0 size 4
//! error entry point `spin`, invocation global_invocation_id = (0, 0, 0): ran more than 100000 instructions and was still looping in the loop at line 12

@group(0) @binding(0) var<storage, read_write> out: array<u32>;

@compute @workgroup_size(4)
fn spin(@builtin(local_invocation_index) li: u32) {
    var i = 0u;
    loop {
        if (li == 9u) { break; }
        i += 1u;
    }
    out[0] = i;
}
