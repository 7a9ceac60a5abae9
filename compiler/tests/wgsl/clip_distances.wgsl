// @builtin(clip_distances): an array output of the vertex stage, one
// register per plane after the position; the runtime's clipper reads them.
enable clip_distances;

struct Out {
    @builtin(position) p: vec4<f32>,
    @builtin(clip_distances) d: array<f32, 2>,
    @location(0) uv: vec2<f32>,
}

@vertex
fn vs(@location(0) p: vec3<f32>) -> Out {
    var out: Out;
    out.p = vec4<f32>(p, 1.0);
    out.d[0] = dot(p, vec3<f32>(0.0, 1.0, 0.0)) + 0.25;
    out.d[1] = 1.0 - length(p.xy);
    out.uv = p.xy;
    return out;
}
