// 256-bin histogram of the bytes of `data`: each workgroup counts into
// workgroup memory with atomicAdd, then adds its non-zero bins to the global
// histogram with atomicAdd on storage. Invocations stride over the input,
// so any dispatch size covers it.
//
//   wgsim compute shaders/compute/histogram.wgsl --dispatch 8 \
//       --buffer 0:0:65536 --buffer 0:1:1024 --stats

@group(0) @binding(0) var<storage, read> data: array<u32>;
@group(0) @binding(1) var<storage, read_write> bins: array<atomic<u32>, 256>;

var<workgroup> local_bins: array<atomic<u32>, 256>;

@compute @workgroup_size(64)
fn main(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    let stride = groups.x * 64u;
    for (var w = gid.x; w < arrayLength(&data); w += stride) {
        let word = data[w];
        for (var b = 0u; b < 32u; b += 8u) {
            atomicAdd(&local_bins[(word >> b) & 0xffu], 1u);
        }
    }
    workgroupBarrier();
    for (var k = li; k < 256u; k += 64u) {
        let n = atomicLoad(&local_bins[k]);
        if (n != 0u) {
            atomicAdd(&bins[k], n);
        }
    }
}
