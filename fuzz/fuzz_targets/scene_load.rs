//! Scene file text -> `Scene::load` -> `Scene::render` at 16x16.
//!
//! The scene is written as `scene.toml` into a scratch directory that also
//! holds the scene shaders of `shaders/scenes/` (under their own names) and
//! a plain vertex + fragment shader `shader.wgsl`, so the checked-in scenes
//! load as they do from `shaders/scenes/`. Loading may fail with an error,
//! never a panic. A loaded scene is rendered when that is cheap: every
//! target at most 64x64 pixel-samples and every draw at most 65 536 vertex
//! invocations (a file may ask for far more within wgsim's limits, which is
//! slow, not wrong). For the same reason a file whose generated textures
//! or meshes are large (a texture over 128x128 texels a layer, a mesh
//! over 128x128 segments) is not loaded at all: building them is correct
//! and linear, and under the sanitizer too slow to fuzz.

#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;
use wgsim_runtime::scene::{Scene, SceneOptions};

/// A shader with one `@vertex` and one `@fragment` entry point reading a
/// position at `@location(0)`, and no bindings.
const PLAIN: &str = "\
@vertex fn vs(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> {
    return vec4(p, 1.0);
}
@fragment fn fs() -> @location(0) vec4<f32> {
    return vec4(1.0);
}
";

/// The shaders next to the scene: `shaders/scenes/*.wgsl` and `shader.wgsl`.
const SHADERS: &[(&str, &str)] = &[
    ("shader.wgsl", PLAIN),
    ("cube.wgsl", include_str!("../../shaders/scenes/cube.wgsl")),
    (
        "dissolve.wgsl",
        include_str!("../../shaders/scenes/dissolve.wgsl"),
    ),
    (
        "envmap.wgsl",
        include_str!("../../shaders/scenes/envmap.wgsl"),
    ),
    ("lit.wgsl", include_str!("../../shaders/scenes/lit.wgsl")),
    (
        "normal_map.wgsl",
        include_str!("../../shaders/scenes/normal_map.wgsl"),
    ),
    ("pbr.wgsl", include_str!("../../shaders/scenes/pbr.wgsl")),
    ("post.wgsl", include_str!("../../shaders/scenes/post.wgsl")),
    (
        "shading.wgsl",
        include_str!("../../shaders/scenes/shading.wgsl"),
    ),
    (
        "shadow.wgsl",
        include_str!("../../shaders/scenes/shadow.wgsl"),
    ),
    (
        "textured.wgsl",
        include_str!("../../shaders/scenes/textured.wgsl"),
    ),
];

/// The most pixel-samples of one target that a render is run with.
const MAX_TARGET_SAMPLES: u64 = 64 * 64;

/// The most vertex invocations of one draw that a render is run with.
const MAX_DRAW_INVOCATIONS: u64 = 1 << 16;

/// The scratch directory of this process, with the shaders written.
fn scratch() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("wgsim-fuzz-scene-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("create the scratch directory");
        for (name, text) in SHADERS {
            std::fs::write(dir.join(name), text).expect("write a shader");
        }
        dir
    })
}

/// The most texels of one layer of a generated texture that a file may
/// ask for and still be loaded.
const MAX_TEXTURE_TEXELS: i64 = 128 * 128;

/// The most segments x rings of a generated mesh a loaded file may ask for.
const MAX_MESH_FACES: i64 = 128 * 128;

/// Whether the textures and meshes `text` asks for are small (or the text
/// is not TOML, which `Scene::load` reports quickly).
fn small_resources(text: &[u8]) -> bool {
    let Some(table) = std::str::from_utf8(text)
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
    else {
        return true;
    };
    let int = |v: Option<&toml::Value>| v.and_then(toml::Value::as_integer).unwrap_or(1);
    let product = |v: Option<&toml::Value>| match v {
        Some(toml::Value::Array(a)) => a
            .iter()
            .take(2)
            .map(|x| x.as_integer().unwrap_or(1))
            .fold(1i64, |p, x| p.saturating_mul(x.max(1))),
        Some(toml::Value::Integer(n)) => n.saturating_mul(*n),
        _ => 1,
    };
    let tables = |key: &str| {
        table
            .get(key)
            .and_then(toml::Value::as_table)
            .map(|t| t.values().filter_map(toml::Value::as_table).collect::<Vec<_>>())
            .unwrap_or_default()
    };
    tables("textures")
        .iter()
        .all(|t| product(t.get("size")) <= MAX_TEXTURE_TEXELS)
        && tables("meshes").iter().all(|m| {
            int(m.get("segments")).saturating_mul(int(m.get("rings"))) <= MAX_MESH_FACES
        })
}

/// Whether rendering `scene` stays within the fuzzer's small budgets.
fn cheap(scene: &Scene) -> bool {
    let targets = scene
        .targets
        .values()
        .all(|t| t.size[0] as u64 * t.size[1] as u64 * t.samples as u64 <= MAX_TARGET_SAMPLES);
    let draws = scene.passes.iter().flatten().all(|d| {
        let vertices = d.vertices.end.saturating_sub(d.vertices.start) as u64;
        vertices * d.instances as u64 <= MAX_DRAW_INVOCATIONS
    });
    targets && draws
}

fuzz_target!(|data: &[u8]| {
    if !small_resources(data) {
        return;
    }
    let path = scratch().join("scene.toml");
    std::fs::write(&path, data).expect("write scene.toml");
    let options = SceneOptions {
        size: Some([16, 16]),
        ..SceneOptions::default()
    };
    let Ok(scene) = Scene::load(&path, &options) else {
        return;
    };
    if cheap(&scene) {
        let _ = scene.render(&options);
    }
});
