// Atomics on storage and workgroup memory: a histogram of i % 5 over 100
// invocations, the workgroup's count, max and min, and a compare-exchange.
//! dispatch 4
//! buffer 0:0 size 32
//! buffer 0:1 size 16
//! expect 0:0 u32 20 20 20 20 20
//! expect 0:1 u32 4 99 0 1

@group(0) @binding(0) var<storage, read_write> hist: array<atomic<u32>, 5>;
struct Summary { groups: atomic<u32>, biggest: atomic<u32>, smallest: atomic<i32>, claimed: atomic<u32> }
@group(0) @binding(1) var<storage, read_write> summary: Summary;

var<workgroup> local_count: atomic<u32>;

@compute @workgroup_size(25)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) li: u32) {
    let i = gid.x;
    atomicAdd(&hist[i % 5u], 1u);
    atomicMax(&summary.biggest, i);
    atomicMin(&summary.smallest, i32(i) - 0);
    let before = atomicAdd(&local_count, 1u);
    workgroupBarrier();
    if (li == 0u) {
        if (atomicLoad(&local_count) == 25u) {
            atomicAdd(&summary.groups, 1u);
        }
    }
    // Exactly one invocation of all wins the claim.
    let r = atomicCompareExchangeWeak(&summary.claimed, 0u, 1u);
    if (r.exchanged && before > 1000u) {
        atomicStore(&summary.claimed, 7u);
    }
}
