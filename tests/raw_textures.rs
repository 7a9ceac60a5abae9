//! Textures from raw bytes in scene files (`kind = "raw"`): every mip
//! level and layer of any supported format, as a captured program's
//! textures are written; a file of the wrong size is an error naming the
//! sizes, read only after its size is checked.

use wgsim_runtime::scene::{Scene, SceneOptions, TargetImage};

fn scratch(test: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("raw-textures")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const SHADER: &str = r#"
@group(0) @binding(0) var t: texture_2d_array<f32>;

@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
}

// Pixel (x, y): texel (x, y) of layer 1 at level 0 in red, level 1's texel
// (0, 0) of layer 0 in green.
@fragment fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let a = textureLoad(t, vec2<i32>(p.xy), 1, 0);
    let b = textureLoad(t, vec2<i32>(0, 0), 0, 1);
    return vec4<f32>(a.r, b.g, 0.0, 1.0);
}
"#;

fn scene(dir: &std::path::Path, bytes: usize) -> Result<Scene, String> {
    std::fs::write(dir.join("shader.wgsl"), SHADER).unwrap();
    // rgba8unorm 4x4, 2 layers, 2 levels: level 0 is 4*4*2 texels, level 1
    // is 2*2*2.
    let mut texels = Vec::new();
    for level in 0..2u8 {
        let side = 4 >> level;
        for layer in 0..2u8 {
            for y in 0..side {
                for x in 0..side {
                    texels.extend_from_slice(&[16 * x + 64 * layer, 10 * level + 100, y, 255]);
                }
            }
        }
    }
    texels.truncate(bytes);
    std::fs::write(dir.join("texels.bin"), &texels).unwrap();
    std::fs::write(
        dir.join("scene.toml"),
        r#"
size = [4, 4]

[textures.raw]
kind = "raw"
file = "texels.bin"
format = "rgba8unorm"
size = [4, 4, 2]
mip-levels = 2

[targets.color]
format = "rgba8unorm"

[[pass]]
color = [{ target = "color", clear = [0, 0, 0, 0] }]

[[pass.draw]]
shader = "shader.wgsl"
bind = { "0:0" = "raw" }
"#,
    )
    .unwrap();
    Scene::load(&dir.join("scene.toml"), &SceneOptions::default()).map_err(|e| e.to_string())
}

#[test]
fn raw_textures_hold_every_level_and_layer_of_the_file() {
    let dir = scratch("levels");
    let scene = scene(&dir, usize::MAX).unwrap();
    let out = scene.render(&SceneOptions::default()).unwrap();
    let TargetImage::Color(c) = &out.targets["color"] else {
        panic!("not a colour target")
    };
    let px = |x: u32, y: u32| c.texel(x, y, 0).unwrap().to_vec();
    // Layer 1 of level 0: red 16x + 64; level 1: green 110.
    assert_eq!(px(0, 0), vec![64, 110, 0, 255]);
    assert_eq!(px(3, 2), vec![112, 110, 0, 255]);
}

#[test]
fn a_raw_file_of_the_wrong_size_is_an_error_naming_the_sizes() {
    let dir = scratch("short");
    let e = scene(&dir, 100).err().expect("an error");
    assert!(
        e.contains("texels.bin has 100 bytes") && e.contains("need 160"),
        "{e}"
    );
    assert!(e.contains("scene.toml"), "{e}");
}
