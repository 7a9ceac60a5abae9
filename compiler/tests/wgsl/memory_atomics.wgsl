// Memory: a storage buffer with a runtime-sized array (clamped against
// arrayLength), a uniform, atomics on storage and workgroup memory, a
// compare-exchange, workgroup memory with barriers and workgroupUniformLoad.
struct Params { scale: f32, offset: vec3<f32> }
struct Data { count: atomic<u32>, values: array<vec2<f32>> }

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> data: Data;

var<workgroup> tile: array<f32, 4>;
var<workgroup> hits: atomic<i32>;
var<workgroup> first: u32;

@compute @workgroup_size(4)
fn main(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    let i = wg.x * 4u + li;
    tile[li] = data.values[i].x * params.scale + params.offset.y;
    if (li == 0u) {
        first = arrayLength(&data.values);
    }
    workgroupBarrier();
    let n = workgroupUniformLoad(&first);
    atomicAdd(&hits, i32(li));
    let swapped = atomicCompareExchangeWeak(&data.count, 0u, n);
    data.values[i].y = tile[(li + 1u) % 4u] + f32(swapped.old_value) + f32(atomicLoad(&hits));
    atomicMax(&data.count, u32(swapped.exchanged));
}
