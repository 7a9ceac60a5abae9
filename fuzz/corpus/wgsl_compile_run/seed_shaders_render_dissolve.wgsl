// `discard` from the fragment position: a full-screen triangle whose
// fragments on odd checkerboard squares (4x4 pixels) are discarded, and
// whose colour comes from the (perspective-correct) varying `uv`.
//
//   wgsim render shaders/render/dissolve.wgsl

struct VertexOut {
    @builtin(position) position: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

@vertex
fn vs(@builtin(vertex_index) index: u32) -> VertexOut {
    // One triangle covering the target: (-1,-1), (3,-1), (-1,3).
    let uv = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    var out: VertexOut;
    out.position = vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
    out.uv = uv;
    return out;
}

@fragment
fn fs(in: VertexOut) -> @location(0) vec4<f32> {
    let cell = (u32(in.position.x) / 4u + u32(in.position.y) / 4u) & 1u;
    if (cell == 1u) {
        discard;
    }
    return vec4<f32>(in.uv * 0.5, 1.0 - in.uv.x * 0.5, 1.0);
}
