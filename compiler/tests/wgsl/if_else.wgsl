// If/else chains, an if without else (no Else instruction), a short-circuit
// `&&` (naga lowers it to an if over a temporary), and an early return whose
// skip target is the end of the program.
@group(0) @binding(0) var<storage, read_write> out: array<i32>;

@compute @workgroup_size(8)
fn main(@builtin(local_invocation_index) li: u32) {
    let x = i32(li) - 4;
    if (li == 7u) {
        return;
    }
    var r = 0;
    if (x < 0) {
        r = -x;
    } else if (x == 0) {
        r = 100;
    } else {
        r = x * 10;
    }
    if (x > -2 && (li & 1u) == 1u) {
        r += 1000;
    }
    out[li] = r;
}
