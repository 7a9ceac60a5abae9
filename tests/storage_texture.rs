//! `textureStore` from a fragment shader through a scene: pass 1 writes a
//! storage texture (one texel per fragment, from its position), pass 2
//! samples it into the output, so the written texels can be read back.
//! Helper lanes never write (the writing shader takes no derivatives, and
//! the fragments it shades are exactly the covered pixels).

use wgsim_runtime::scene::{Scene, SceneOptions, TargetImage};

const SHADER: &str = "
@group(0) @binding(0) var canvas: texture_storage_2d<rgba8unorm, write>;
@group(0) @binding(1) var painted: texture_2d<f32>;

struct V { @builtin(position) p: vec4<f32> }

@vertex fn vs(@builtin(vertex_index) i: u32) -> V {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return V(vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0));
}

// Pass 1: paint texel (x, y) with (x, y) / 255, colour output unused.
@fragment fn paint(in: V) -> @location(0) vec4<f32> {
    let p = vec2<u32>(in.p.xy);
    textureStore(canvas, p, vec4<f32>(f32(p.x) / 255.0, f32(p.y) / 255.0, 0.5, 1.0));
    return vec4<f32>(0.0);
}

// Pass 2: copy the painted texture to the target, mirrored in x.
@fragment fn show(in: V) -> @location(0) vec4<f32> {
    let p = vec2<i32>(in.p.xy);
    let size = vec2<i32>(textureDimensions(painted));
    return textureLoad(painted, vec2<i32>(size.x - 1 - p.x, p.y), 0);
}
";

#[test]
fn fragment_shaders_store_into_storage_textures() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("storage-texture");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("paint.wgsl"), SHADER).unwrap();
    let text = r#"
size = [8, 4]

[textures.canvas]
kind = "checker"
size = [8, 4]
cells = 1
colors = [[0, 0, 0, 0], [0, 0, 0, 0]]

[targets.scratch]
format = "rgba8unorm"

[targets.color]
format = "rgba8unorm"

[[pass]]
color = [{ target = "scratch", clear = [0, 0, 0, 0] }]

[[pass.draw]]
shader = "paint.wgsl"
fragment-entry = "paint"
write-mask = ""
bind = { "0:0" = "canvas" }

[[pass]]
color = [{ target = "color", clear = [0, 0, 0, 0] }]

[[pass.draw]]
shader = "paint.wgsl"
fragment-entry = "show"
bind = { "0:1" = "canvas" }
"#;
    let scene = Scene::from_text("paint.toml", text, &dir, &SceneOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let out = scene
        .render(&SceneOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let TargetImage::Color(c) = &out.targets["color"] else {
        panic!("color target")
    };
    for y in 0..4u32 {
        for x in 0..8u32 {
            let src = 7 - x;
            assert_eq!(
                c.texel(x, y, 0).unwrap(),
                &[src as u8, y as u8, 128, 255],
                "({x}, {y})"
            );
        }
    }
}
