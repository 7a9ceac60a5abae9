// @builtin(clip_distances): two user clip planes per vertex — a tilted
// plane through the sphere and a wavy one (a sine of the vertex's
// position) — clipped with the view volume; the pieces keep their
// interpolated normals.
enable clip_distances;

struct V {
    @builtin(position) p: vec4<f32>,
    @builtin(clip_distances) clip: array<f32, 2>,
    @location(0) n: vec3<f32>,
}

@vertex
fn vs(@location(0) p: vec3<f32>, @location(1) n: vec3<f32>, @builtin(instance_index) i: u32) -> V {
    var out: V;
    let q = p * 0.8 + vec3<f32>(f32(i) * 0.9 - 0.45, 0.0, 0.0);
    out.p = vec4<f32>(q.x * 0.6, q.y * 0.9, q.z * 0.4 + 0.5, 1.0);
    out.clip[0] = dot(p, vec3<f32>(0.6, 0.7, 0.2)) + 0.15;
    out.clip[1] = sin(p.y * 9.0 + f32(i)) + 0.4 - p.x;
    out.n = n;
    return out;
}

@fragment
fn fs(@location(0) n: vec3<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(n * 0.5 + 0.5, 1.0);
}
