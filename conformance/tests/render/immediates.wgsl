// Immediate data (`var<immediate>`, push constants): each draw's tint and
// scale from its own range of a buffer, and a compute pass's offset.

struct Tint {
    color: vec4<f32>,
    scale: vec2<f32>,
}

var<immediate> tint: Tint;

@vertex
fn vs(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> {
    return vec4<f32>(p.xy * tint.scale, 0.0, 1.0);
}

@fragment
fn fs() -> @location(0) vec4<f32> {
    return tint.color;
}

var<immediate> step: vec4<u32>;

@group(0) @binding(0) var<storage, read_write> counts: array<u32>;

@compute @workgroup_size(8)
fn count(@builtin(global_invocation_id) id: vec3<u32>) {
    counts[id.x] = id.x * step.x + step.w;
}
