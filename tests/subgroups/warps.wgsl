// Subgroup operations at every warp width: a workgroup of 96
// invocations is split into warps of consecutive local invocation indices
// (at width 64 the second warp has 32 lanes), each warp one subgroup.
// `tests/subgroups.rs` works out what such warps give and compares.

enable subgroups;

const K: u32 = 16u;

@group(0) @binding(0) var<storage, read_write> out: array<u32>;

@compute @workgroup_size(96)
fn main(
    @builtin(local_invocation_index) li: u32,
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(subgroup_invocation_id) lane: u32,
    @builtin(subgroup_size) size: u32,
    @builtin(subgroup_id) sid: u32,
    @builtin(num_subgroups) count: u32,
) {
    let g = wg.x * 96u + li;
    let x = (g * 2654435761u) >> 24u;
    let base = g * K;

    // A reduction under divergence.
    var sum = 0u;
    if x % 3u != 0u {
        sum = subgroupAdd(x);
    }
    out[base + 0u] = sum;
    out[base + 1u] = subgroupExclusiveAdd(x);
    let votes = subgroupBallot(x % 2u == 1u);
    out[base + 2u] = votes.x;
    out[base + 3u] = votes.y;
    out[base + 4u] = subgroupShuffleXor(x, 3u);
    out[base + 5u] = subgroupShuffleDown(x, 5u);
    out[base + 6u] = size;
    out[base + 7u] = lane;
    out[base + 8u] = sid;
    out[base + 9u] = count;
    out[base + 10u] = bitcast<u32>(subgroupMax(i32(x) - 100));
    out[base + 11u] = bitcast<u32>(subgroupAdd(f32(x) * 0.37));
    var first = 0u;
    if x % 2u == 0u {
        first = subgroupBroadcastFirst(x);
    }
    out[base + 12u] = first;
    out[base + 13u] = u32(subgroupAll(x < 200u)) + 2u * u32(subgroupAny(x == 7u));
    out[base + 14u] = quadSwapX(x) + (quadBroadcast(x, 3u) << 16u);
    // Inside a loop the lanes drop out one trip at a time.
    var trips = 0u;
    for (var k = 0u; k < (x & 3u); k++) {
        trips += subgroupAdd(1u) << (8u * k);
    }
    out[base + 15u] = trips;
}
