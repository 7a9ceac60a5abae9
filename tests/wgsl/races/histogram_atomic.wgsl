// A histogram built with atomics in workgroup memory, merged with
// atomics into storage by every workgroup: atomics never race.
@group(0) @binding(0) var<storage, read> values: array<u32>;
@group(0) @binding(1) var<storage, read_write> bins: array<atomic<u32>, 16>;

var<workgroup> local_bins: array<atomic<u32>, 16>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) li: u32) {
    atomicAdd(&local_bins[values[gid.x] % 16u], 1u);
    workgroupBarrier();
    if (li < 16u) {
        atomicAdd(&bins[li], atomicLoad(&local_bins[li]));
    }
}
