// Loops: a `for` with `continue` (its update is the continuing block), a
// `while` with `break`, and `loop` with `continuing` and `break if`.
@group(0) @binding(0) var<storage, read_write> out: array<u32>;

@compute @workgroup_size(8)
fn main(@builtin(local_invocation_index) li: u32) {
    var sum = 0u;
    for (var i = 0u; i < li; i++) {
        if (i % 3u == 1u) {
            continue;
        }
        sum += i;
    }
    var n = li;
    while (true) {
        if (n <= 1u) {
            break;
        }
        n = select(n / 2u, 3u * n + 1u, (n & 1u) == 1u);
        sum += 1u;
    }
    var k = 0u;
    loop {
        k += 2u;
        continuing {
            sum += k;
            break if k >= 6u;
        }
    }
    out[li] = sum;
}
