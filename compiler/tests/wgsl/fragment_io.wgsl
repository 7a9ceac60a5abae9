// Vertex and fragment stages: struct inputs and outputs become one IoSlot
// per member (builtins and locations, with interpolation); `discard` is Kill.
struct VertexOut {
    @builtin(position) position: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) @interpolate(flat) id: u32,
}

@vertex
fn vs(@builtin(vertex_index) vi: u32) -> VertexOut {
    let uv = vec2<f32>(f32(vi & 1u), f32(vi >> 1u));
    return VertexOut(vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0), uv, vi);
}

@fragment
fn fs(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    if (in.uv.x > 0.9) {
        discard;
    }
    let shade = select(0.5, 1.0, front);
    return vec4<f32>(in.uv * shade, f32(in.id), 1.0);
}
