// A compute pass plans an indirect dispatch, a second one (dispatched
// indirectly) paints a storage texture, and a render pass shows it.

struct Args { x: u32, y: u32, z: u32 }
@group(0) @binding(0) var<storage, read_write> args: Args;
@group(0) @binding(1) var<uniform> wanted: vec4<u32>;

@compute @workgroup_size(1)
fn plan() {
    args = Args(wanted.x, wanted.y, 1u);
}

@group(0) @binding(2) var canvas: texture_storage_2d<rgba8unorm, write>;

// Texel (x, y) gets (x / 15, y / 3, a mix of both, 1).
@compute @workgroup_size(4, 2)
fn paint(@builtin(global_invocation_id) id: vec3<u32>) {
    let c = vec2<f32>(id.xy) / vec2<f32>(15.0, 3.0);
    textureStore(canvas, id.xy, vec4<f32>(c, fract(c.x * 3.0 + c.y), 1.0));
}

@group(0) @binding(3) var painted: texture_2d<f32>;

@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
}

@fragment fn show(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    // Black outside the canvas (at another --size): a load out of bounds
    // may return any texel.
    let at = vec2<u32>(p.xy);
    if any(at >= textureDimensions(painted)) {
        return vec4<f32>(0.0);
    }
    return textureLoad(painted, at, 0);
}
