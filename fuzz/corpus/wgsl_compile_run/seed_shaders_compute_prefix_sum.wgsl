// Inclusive prefix sum of each 256-element block, in workgroup memory with
// barriers (Hillis-Steele: 8 rounds over two ping-pong rows), and each
// block's total in `totals` (scan `totals` again for a full-array scan).
//
//   wgsim compute shaders/compute/prefix_sum.wgsl --dispatch 16 \
//       --buffer 0:0:16384 --buffer 0:1:16384 --buffer 0:2:64 --stats

const BLOCK: u32 = 256u;

@group(0) @binding(0) var<storage, read> input: array<u32>;
@group(0) @binding(1) var<storage, read_write> output: array<u32>;
@group(0) @binding(2) var<storage, read_write> totals: array<u32>;

var<workgroup> rows: array<array<u32, BLOCK>, 2>;

@compute @workgroup_size(256)
fn main(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let i = wg.x * BLOCK + li;
    // Past the end of the input, scan zeros.
    rows[0][li] = select(0u, input[i], i < arrayLength(&input));
    workgroupBarrier();

    var src = 0u;
    for (var offset = 1u; offset < BLOCK; offset *= 2u) {
        var sum = rows[src][li];
        if (li >= offset) {
            sum += rows[src][li - offset];
        }
        rows[1u - src][li] = sum;
        src = 1u - src;
        workgroupBarrier();
    }

    let scanned = rows[src][li];
    if (i < arrayLength(&output)) {
        output[i] = scanned;
    }
    if (li == BLOCK - 1u) {
        totals[wg.x] = scanned;
    }
}
