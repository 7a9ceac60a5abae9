// textureLoad of every texture class, textureStore and the queries.
@group(0) @binding(0) var t2: texture_2d<f32>;
@group(0) @binding(1) var ti: texture_2d_array<i32>;
@group(0) @binding(2) var tm: texture_multisampled_2d<u32>;
@group(0) @binding(3) var td: texture_depth_2d;
@group(0) @binding(4) var out_img: texture_storage_2d<rgba8unorm, write>;
@group(0) @binding(5) var rw: texture_storage_1d<r32uint, read_write>;
@group(0) @binding(6) var t3: texture_3d<f32>;
@group(1) @binding(0) var<storage, read_write> sizes: array<u32, 8>;

fn fetch(t: texture_2d<f32>, p: vec2<u32>) -> vec4<f32> {
    return textureLoad(t, p, 0);
}

@compute @workgroup_size(4, 4)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let p = vec2<i32>(id.xy);
    var c = fetch(t2, id.xy);
    c += vec4<f32>(textureLoad(ti, p, 2, 0));
    c += vec4<f32>(textureLoad(tm, id.xy, 3u));
    c.x += textureLoad(td, p, 0);
    c += textureLoad(t3, vec3<i32>(p, 1), 0);
    textureStore(out_img, p, c);
    let old = textureLoad(rw, i32(id.x));
    textureStore(rw, id.x, old + vec4<u32>(1u));
    let size = textureDimensions(t2);
    let size1 = textureDimensions(t2, id.x);
    sizes[0] = size.x + size1.y;
    sizes[1] = textureNumLevels(t2);
    sizes[2] = textureNumLayers(ti);
    sizes[3] = textureNumSamples(tm);
    sizes[4] = textureDimensions(rw);
    sizes[5] = textureDimensions(t3).z;
}
