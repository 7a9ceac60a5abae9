// Each invocation writes its own storage element, then reads its
// neighbour's: correct with `storageBarrier()` between. The race tests
// replace it with `workgroupBarrier()`, which orders workgroup memory only.
struct Data {
    count: atomic<u32>,
    values: array<u32, 64>,
}
@group(0) @binding(0) var<storage, read_write> data: Data;
@group(0) @binding(1) var<storage, read_write> out: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(local_invocation_index) li: u32) {
    data.values[li] = li * 3u;
    atomicAdd(&data.count, 1u);
    storageBarrier();
    out[li] = data.values[(li + 1u) % 64u];
}
