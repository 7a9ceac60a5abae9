// The bitwise and exchange atomics, and storageBarrier between a store and
// a load by another invocation of the same workgroup.
//! buffer 0:0 u32 4294967295 0 0 0 0
//! buffer 0:1 size 64
//! expect 0:0 u32 4294901760 255 65535 15 16
//! expect 0:1 u32 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1

struct Words { and_: atomic<u32>, or_: atomic<u32>, xor_: atomic<u32>, xchg: atomic<u32>, count: atomic<u32> }
@group(0) @binding(0) var<storage, read_write> w: Words;
@group(0) @binding(1) var<storage, read_write> seen: array<u32, 16>;

@compute @workgroup_size(16)
fn main(@builtin(local_invocation_index) i: u32) {
    // Clear bit i of the low half: 0xffffffff & ~(1 << i) for i in 0..16.
    atomicAnd(&w.and_, ~(1u << i));
    if (i < 8u) { atomicOr(&w.or_, 1u << i); }
    // Each bit of the low half flipped once.
    atomicXor(&w.xor_, 1u << i);
    // Sixteen exchanges: the last one in lane order leaves 15.
    atomicExchange(&w.xchg, i);
    atomicAdd(&w.count, 1u);
    storageBarrier();
    seen[i] = select(0u, 1u, atomicLoad(&w.count) == 16u);
}
