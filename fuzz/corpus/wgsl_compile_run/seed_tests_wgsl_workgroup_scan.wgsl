// Workgroup memory and barriers: an inclusive prefix sum over 64 values by
// Hillis-Steele doubling. Warps of every width must synchronise at each
// barrier for this to come out right.
//! dispatch 2
//! buffer 0:0 size 512
//! expect 0:0 u32 1 3 6 10 15 21 28 36 45 55 66 78 91 105 120 136 153 171 190 210 231 253 276 300 325 351 378 406 435 465 496 528 561 595 630 666 703 741 780 820 861 903 946 990 1035 1081 1128 1176 1225 1275 1326 1378 1431 1485 1540 1596 1653 1711 1770 1830 1891 1953 2016 2080 1

var<workgroup> scratch: array<u32, 64>;

@group(0) @binding(0) var<storage, read_write> out: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(local_invocation_id) lid: vec3<u32>, @builtin(workgroup_id) wg: vec3<u32>) {
    let i = lid.x;
    scratch[i] = i + 1u;
    workgroupBarrier();
    for (var offset = 1u; offset < 64u; offset *= 2u) {
        var v = scratch[i];
        if (i >= offset) {
            v += scratch[i - offset];
        }
        workgroupBarrier();
        scratch[i] = v;
        workgroupBarrier();
    }
    out[wg.x * 64u + i] = scratch[i];
}
