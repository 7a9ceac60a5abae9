// Subgroup operations on warps of 8 (lavapipe's subgroup size): a
// workgroup of 16 is two subgroups, local indices 0..8 and 8..16. A
// reduction under divergence, a scan, a ballot, shuffles, broadcasts,
// quad operations, votes and the subgroup builtins; each buffer holds one
// or two quantities per invocation (lavapipe allows 8 storage buffers). The expected values are worked out by hand in
// the comments (f32: in lane order, each sum rounded).
//! subgroup-size 8
//! buffer 0:0 size 64
//! buffer 0:1 size 64
//! buffer 0:2 size 64
//! buffer 0:3 size 64
//! buffer 0:4 size 64
//! buffer 0:5 size 64
//! buffer 0:6 size 64
//! buffer 0:7 size 64
// Lanes with i % 3 != 0 add: 1+2+4+5+7 = 19, 8+10+11+13+14 = 56; others 999.
//! expect 0:0 u32 999 19 19 999 19 19 999 19 56 999 56 56 999 56 56 999
// Exclusive sums of i over each warp.
//! expect 0:1 u32 0 0 1 3 6 10 15 21 0 8 17 27 38 50 63 77
// Ballot of i % 3 == 0: lanes 0, 3, 6 (73); then i = 9, 12, 15: lanes 1, 4, 7
// (146); plus 1000 times the votes in the odd lanes: all(i odd) = 1 and
// any(i == 5) = 2 (in warp 0 only), 9 in the even lanes.
//! expect 0:2 u32 9073 3073 9073 3073 9073 3073 9073 3073 9146 1146 9146 1146 9146 1146 9146 1146
// Shuffle xor 5, within each warp.
//! expect 0:3 u32 5 4 7 6 1 0 3 2 13 12 15 14 9 8 11 10
// 10000 * num_subgroups + 1000 * subgroup_id + 100 * subgroup_size + lane.
//! expect 0:4 u32 20800 20801 20802 20803 20804 20805 20806 20807 21800 21801 21802 21803 21804 21805 21806 21807
// Inclusive f32 sums of 0.1 * i, in lane order.
//! expect 0:5 f32 0 0.1 0.3 0.6 1 1.5 2.1 2.8 0.8 1.7 2.7 3.8000002 5 6.3 7.7000003 9.200001
// quadBroadcast(i, 2) + 100 * quadSwapY(i) + 10000 * quadSwapDiagonal(i).
//! expect 0:6 u32 30202 20302 10002 102 70606 60706 50406 40506 111010 101110 90810 80910 151414 141514 131214 121314
// 10000 * subgroupBroadcastFirst(i) for i >= 3 (3, then 8; 0 below) plus
// 100 * subgroupMin(i - 5) + subgroupMax(i): -500 + 7, then 300 + 15.
//! expect 0:7 i32 -493 -493 -493 29507 29507 29507 29507 29507 80315 80315 80315 80315 80315 80315 80315 80315

enable subgroups;

@group(0) @binding(0) var<storage, read_write> divergent: array<u32>;
@group(0) @binding(1) var<storage, read_write> exclusive: array<u32>;
@group(0) @binding(2) var<storage, read_write> ballot: array<u32>;
@group(0) @binding(3) var<storage, read_write> shuffled: array<u32>;
@group(0) @binding(4) var<storage, read_write> ids: array<u32>;
@group(0) @binding(5) var<storage, read_write> sums: array<f32>;
@group(0) @binding(6) var<storage, read_write> quads: array<u32>;
@group(0) @binding(7) var<storage, read_write> signed: array<i32>;

@compute @workgroup_size(16)
fn main(
    @builtin(local_invocation_index) i: u32,
    @builtin(subgroup_invocation_id) lane: u32,
    @builtin(subgroup_size) size: u32,
    @builtin(subgroup_id) sid: u32,
    @builtin(num_subgroups) n: u32,
) {
    var d = 999u;
    if i % 3u != 0u {
        d = subgroupAdd(i);
    }
    divergent[i] = d;
    exclusive[i] = subgroupExclusiveAdd(i);
    shuffled[i] = subgroupShuffleXor(i, 5u);
    ids[i] = 10000u * n + 1000u * sid + 100u * size + lane;
    sums[i] = subgroupInclusiveAdd(0.1 * f32(i));
    quads[i] = quadBroadcast(i, 2u) + 100u * quadSwapY(i) + 10000u * quadSwapDiagonal(i);
    var f = 0;
    if i >= 3u {
        f = subgroupBroadcastFirst(i32(i));
    }
    var v = 9u;
    if i % 2u == 1u {
        v = u32(subgroupAll(i % 2u == 1u)) + 2u * u32(subgroupAny(i == 5u));
    }
    ballot[i] = subgroupBallot(i % 3u == 0u).x + 1000u * v;
    signed[i] = 10000 * f + 100 * subgroupMin(i32(i) - 5) + subgroupMax(i32(i));
    subgroupBarrier();
}
