// Scalar arithmetic with WGSL semantics: integer division and remainder,
// shifts, comparisons (a > b is lowered as b < a), conversions, bit ops.
@group(0) @binding(0) var<storage, read_write> out: array<u32, 16>;

@compute @workgroup_size(1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = i32(id.x) - 3;
    let u = id.x * 7u + 1u;
    let f = f32(i) * 0.5;
    out[0] = u32(i / 2) + u / 3u;
    out[1] = u32(i % 4) + (u % 5u);
    out[2] = u32(i << 3u) ^ (u >> 2u) ^ u32(i >> 1u);
    out[3] = select(0u, 1u, f > 1.5) | select(0u, 2u, i >= 0) | select(0u, 4u, u <= 8u);
    out[4] = bitcast<u32>(f % 1.25) + u32(-f) + u32(bool(i));
    out[5] = u32(f32(u) / 3.0) + countOneBits(u) + reverseBits(u);
    out[6] = u32(abs(i)) + u32(max(i, -1)) + clamp(u, 2u, 9u) + firstLeadingBit(u);
    out[7] = extractBits(u, 1u, 3u) + insertBits(u, 5u, 4u, 2u) + u32(extractBits(i, 0u, 4u));
}
