// Divergent control flow: per-invocation loop trip counts, break, continue,
// continuing with break-if, switch with default and multiple selectors,
// early return from a helper function.
//! dispatch 2
//! buffer 0:0 size 256
//! expect 0:0 u32 0 1 3 6 10 15 21 28 36 45 55 66 78 91 105 120 100 100 100 100 100 100 100 100 100 100 100 100 100 100 100 100 
//! expect 0:1 u32 7 20 20 30 99 99 99 99 99 99 99 99 99 99 99 99 7 20 20 30 99 99 99 99 99 99 99 99 99 99 99 99
//! buffer 0:1 size 128
//! buffer 0:2 size 128
//! expect 0:2 u32 0 1 2 3 4 5 6 7 8 9 1000 1000 1000 1000 1000 1000 0 1 2 3 4 5 6 7 8 9 1000 1000 1000 1000 1000 1000

@group(0) @binding(0) var<storage, read_write> sums: array<u32>;
@group(0) @binding(1) var<storage, read_write> cases: array<u32>;
@group(0) @binding(2) var<storage, read_write> early: array<u32>;

fn clamp_or_flag(x: u32) -> u32 {
    if (x >= 10u) {
        return 1000u;
    }
    return x;
}

@compute @workgroup_size(16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) li: u32) {
    let i = gid.x;
    // Triangular numbers for the first workgroup; the second caps at 100.
    var sum = 0u;
    var k = 0u;
    loop {
        if (k > i) {
            break;
        }
        if (i >= 16u) {
            sum = 100u;
            break;
        }
        sum += k;
        continuing {
            k += 1u;
            break if k > 1000u;
        }
    }
    sums[i] = sum;

    var c = 99u;
    switch (li) {
        case 0u: { c = 7u; }
        case 1u, 2u: { c = 20u; }
        case 3u: {
            c = 30u;
            if (li == 3u) { break; }
            c = 31u;
        }
        default: {}
    }
    cases[i] = c;

    var n = 0u;
    for (var j = 0u; j < 4u; j++) {
        if (j == 2u) { continue; }
        n += 1u;
    }
    early[i] = clamp_or_flag(li) + (n - 3u);
}
