// A compute pass writes drawIndexedIndirect's arguments; the draw reads
// per-instance offsets and colours from an instance buffer.

struct Args {
    index_count: u32,
    instance_count: u32,
    first_index: u32,
    base_vertex: i32,
    first_instance: u32,
}
@group(0) @binding(0) var<storage, read_write> args: Args;
@group(0) @binding(1) var<uniform> wanted: vec4<u32>;

@compute @workgroup_size(1)
fn plan() {
    args = Args(wanted.x, wanted.y, 0u, 0, 0u);
}

struct Out {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) color: vec3<f32>,
}

// The mesh's positions (a unit quad) at location 0, the instance's
// offset and scale at 4 and colour at 5.
@vertex
fn vs(@location(0) p: vec3<f32>, @location(4) place: vec4<f32>, @location(5) color: vec4<f32>) -> Out {
    return Out(vec4<f32>(p.xy * place.z + place.xy, 0.0, 1.0), color.rgb);
}

@fragment
fn fs(v: Out) -> @location(0) vec4<f32> {
    return vec4<f32>(v.color, 1.0);
}
