// Tree reduction of 64 floats per workgroup in workgroup memory. Correct:
// the barrier inside the loop orders each round's writes before the next
// round's reads. The race tests delete the line marked `inner barrier`.
@group(0) @binding(0) var<storage, read> input: array<f32>;
@group(0) @binding(1) var<storage, read_write> sums: array<f32>;

var<workgroup> partial: array<f32, 64>;

@compute @workgroup_size(64)
fn main(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
    partial[li] = input[wg.x * 64u + li];
    workgroupBarrier();
    for (var stride = 32u; stride > 0u; stride /= 2u) {
        if (li < stride) {
            partial[li] += partial[li + stride];
        }
        workgroupBarrier(); // inner barrier
    }
    if (li == 0u) {
        sums[wg.x] = partial[0];
    }
}
