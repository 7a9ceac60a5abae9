// A full-screen quad: two triangles (6 vertices) sharing the diagonal, each
// a flat colour (the provoking vertex's triangle number). Every pixel is
// covered exactly once.
//
//   wgsim render shaders/render/fullscreen.wgsl --vertices 6

struct VertexOut {
    @builtin(position) position: vec4<f32>,
    @location(0) @interpolate(flat) triangle: u32,
}

@vertex
fn vs(@builtin(vertex_index) index: u32) -> VertexOut {
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0),
        vec2<f32>(1.0, -1.0),
        vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0),
        vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, 1.0),
    );
    var out: VertexOut;
    out.position = vec4<f32>(corners[index], 0.5, 1.0);
    out.triangle = index / 3u;
    return out;
}

@fragment
fn fs(in: VertexOut) -> @location(0) vec4<f32> {
    if (in.triangle == 0u) {
        return vec4<f32>(1.0, 0.5, 0.0, 1.0);
    }
    return vec4<f32>(0.0, 0.5, 1.0, 1.0);
}
