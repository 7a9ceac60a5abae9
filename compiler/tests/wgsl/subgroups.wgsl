// Subgroup operations: one instruction per component, the reduction's
// operation chosen by the component type; quad swaps are xor shuffles; a
// fragment shader with subgroup operations runs on quads (helpers).
enable subgroups;

@group(0) @binding(0) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(64)
fn cs(@builtin(local_invocation_index) i: u32, @builtin(subgroup_size) size: u32) {
    let v = vec2<f32>(f32(i), 1.0);
    let s = subgroupInclusiveAdd(v);
    let m = subgroupMin(i32(i) - 3);
    let b = subgroupBallot(i < size / 2u);
    var x = 0u;
    if subgroupAny(i == 7u) {
        x = subgroupShuffleUp(i, 1u) + subgroupBroadcast(i, 3u) + quadSwapDiagonal(i);
    }
    subgroupBarrier();
    out[i] = vec4<f32>(s, f32(m + i32(b.x)), f32(x + subgroupBroadcastFirst(i)));
}

@fragment
fn fs(@builtin(position) p: vec4<f32>, @builtin(subgroup_invocation_id) lane: u32) -> @location(0) vec4<f32> {
    return vec4<f32>(quadBroadcast(p.x, 1u), quadSwapX(p.y), f32(lane), subgroupMax(p.z));
}
