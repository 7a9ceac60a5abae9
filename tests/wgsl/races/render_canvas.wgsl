// Fragments of one or two draws paint texels of a 16x16 storage texture.
// Each draw is a quad (two triangles sharing a diagonal) over columns
// x0..x1.

override x0: f32 = 0.0;
override x1: f32 = 16.0;

@group(0) @binding(0) var canvas: texture_storage_2d<rgba8unorm, write>;
@group(0) @binding(1) var picture: texture_2d<f32>;

fn corner(i: u32) -> vec2f {
    let order = array<u32, 6>(0u, 1u, 2u, 2u, 1u, 3u);
    let c = order[i];
    let x = select(x0, x1, (c & 1u) == 1u);
    let y = select(0.0, 16.0, (c & 2u) == 2u);
    return vec2f(x / 8.0 - 1.0, 1.0 - y / 8.0);
}

@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4f {
    return vec4f(corner(i), 0.0, 1.0);
}

// Each fragment paints its own texel.
@fragment
fn paint(@builtin(position) p: vec4f) -> @location(0) vec4f {
    textureStore(canvas, vec2<u32>(p.xy), vec4f(1.0, 0.5, 0.0, 1.0));
    return vec4f(0.0);
}

// Each fragment paints the texel to its right and reads the one above:
// the last column stores outside the texture, the first row loads outside.
@fragment
fn shifted(@builtin(position) p: vec4f) -> @location(0) vec4f {
    let q = vec2<i32>(p.xy);
    textureStore(canvas, q + vec2<i32>(1, 0), vec4f(1.0));
    return textureLoad(picture, q - vec2<i32>(0, 1), 0);
}
