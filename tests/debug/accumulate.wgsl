// A compute pass that adds a sampled texture's texels into a read-write
// storage texture, run twice: the second run starts from what the first
// one left.

@group(0) @binding(0) var source: texture_2d<f32>;
@group(0) @binding(1) var smp: sampler;
@group(0) @binding(2) var acc: texture_storage_2d<r32float, read_write>;

@compute @workgroup_size(4, 2)
fn add(@builtin(global_invocation_id) id: vec3<u32>) {
    let texel = textureLoad(source, id.xy, 0).r;
    let uv = (vec2<f32>(id.xy) + 0.5) / vec2<f32>(textureDimensions(source));
    let filtered = textureSampleLevel(source, smp, uv, 0.0).r;
    let before = textureLoad(acc, id.xy).r;
    textureStore(acc, id.xy, vec4<f32>(before + texel + filtered, 0.0, 0.0, 0.0));
    let after = textureLoad(acc, id.xy).r;
    textureStore(acc, id.xy, vec4<f32>(after * 2.0, 0.0, 0.0, 0.0));
}

@group(0) @binding(3) var shown: texture_2d<f32>;

@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
}

@fragment fn show(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(textureLoad(shown, vec2<i32>(p.xy), 0).r / 16.0, 0.0, 0.0, 1.0);
}
