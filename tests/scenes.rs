//! Golden-image tests of every shipped scene (`shaders/scenes/*.toml`),
//! rendered through the library at a reduced size, plus determinism across
//! warp sizes and threading, and one run of `wgsim render`.
//!
//! **Tolerance.** wgsim is deterministic: the VM computes every float
//! operation itself (IEEE binary32, no fusion, no reassociation), and tiles
//! make the image independent of thread count and warp width. So a golden
//! should match bit for bit on any x86-64 or aarch64 machine. The only
//! outside dependence is a handful of libm calls (`powf`-style sRGB
//! conversions, `f64` helpers in texture generation and blending), whose
//! last-bit rounding may differ between C libraries; a last-bit change can
//! move an 8-bit channel by one step. So a golden matches when no channel
//! differs by more than [`MAX_CHANNEL_DIFF`] (1/255) and at most
//! [`MAX_DIFF_FRACTION`] (0.1%) of the pixels differ at all.
//!
//! `WGSIM_UPDATE_GOLDENS=1 cargo test --test scenes` rewrites the goldens
//! in `tests/goldens/<scene>-<target>.png`. On a mismatch the actual image
//! is written to `target/golden-diffs/<scene>-<target>.png`.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;
use wgsim_runtime::render::RenderOptions;
use wgsim_runtime::scene::{Scene, SceneOptions, SceneOutput, TargetImage};

/// The largest per-channel difference (in 8-bit steps) a golden tolerates.
const MAX_CHANNEL_DIFF: u8 = 1;
/// The largest fraction of pixels that may differ (by at most
/// [`MAX_CHANNEL_DIFF`]).
const MAX_DIFF_FRACTION: f64 = 0.001;
/// The long side of the reduced render size.
const LONG_SIDE: u32 = 128;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn scenes_dir() -> PathBuf {
    root().join("shaders/scenes")
}

fn goldens_dir() -> PathBuf {
    root().join("tests/goldens")
}

/// Where mismatching images go: `target/golden-diffs`.
fn diffs_dir() -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .unwrap()
        .join("golden-diffs")
}

/// Every scene file's stem, sorted.
fn scene_names() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// The scene's declared size scaled so its long side is [`LONG_SIDE`].
fn reduced_size(path: &Path) -> [u32; 2] {
    let text = std::fs::read_to_string(path).unwrap();
    let desc = wgsim_runtime::scene::file::parse(&text).unwrap();
    let [w, h] = desc.size.unwrap_or([512, 512]);
    let long = w.max(h);
    let scale = |s: u32| ((s as u64 * LONG_SIDE as u64 + long as u64 / 2) / long as u64).max(1);
    [scale(w) as u32, scale(h) as u32]
}

fn render_scene(name: &str, render: RenderOptions) -> SceneOutput {
    let path = scenes_dir().join(format!("{name}.toml"));
    let options = SceneOptions {
        size: Some(reduced_size(&path)),
        render,
        ..SceneOptions::default()
    };
    let scene = Scene::load(&path, &options).unwrap_or_else(|e| panic!("{name}: {e}"));
    scene
        .render(&options)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// A target as the RGBA8 image its PNG holds.
fn as_rgba(image: &TargetImage, name: &str) -> image::RgbaImage {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("scenes");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.png"));
    image.save_png(&path).unwrap();
    image::open(&path).unwrap().to_rgba8()
}

/// Compare `actual` with the golden `name`; `Err` describes a mismatch.
fn check_golden(name: &str, actual: &image::RgbaImage) -> Result<(), String> {
    let golden_path = goldens_dir().join(format!("{name}.png"));
    if std::env::var_os("WGSIM_UPDATE_GOLDENS").is_some() {
        std::fs::create_dir_all(goldens_dir()).unwrap();
        actual.save(&golden_path).unwrap();
        return Ok(());
    }
    let golden = image::open(&golden_path)
        .map_err(|e| format!("{name}: cannot read {}: {e}", golden_path.display()))?
        .to_rgba8();
    compare(name, &golden, actual)
}

/// Compare `actual` with `golden` under the tolerance; on a mismatch write
/// `actual` to the diffs directory and describe the difference.
fn compare(name: &str, golden: &image::RgbaImage, actual: &image::RgbaImage) -> Result<(), String> {
    let save_actual = || {
        std::fs::create_dir_all(diffs_dir()).unwrap();
        let p = diffs_dir().join(format!("{name}.png"));
        actual.save(&p).unwrap();
        p
    };
    if golden.dimensions() != actual.dimensions() {
        let p = save_actual();
        return Err(format!(
            "{name}: size {:?}, golden {:?} (actual in {})",
            actual.dimensions(),
            golden.dimensions(),
            p.display()
        ));
    }
    let mut max_diff = 0u8;
    let mut differing = 0usize;
    for (a, g) in actual.pixels().zip(golden.pixels()) {
        let d = (0..4).map(|c| a.0[c].abs_diff(g.0[c])).max().unwrap();
        max_diff = max_diff.max(d);
        differing += (d > 0) as usize;
    }
    let pixels = (actual.width() * actual.height()) as usize;
    if max_diff > MAX_CHANNEL_DIFF || differing as f64 > MAX_DIFF_FRACTION * pixels as f64 {
        let p = save_actual();
        return Err(format!(
            "{name}: {differing} of {pixels} pixels differ, by up to {max_diff} (actual in {})",
            p.display()
        ));
    }
    Ok(())
}

#[test]
fn the_tolerance_admits_rare_one_step_differences_only() {
    let golden = image::RgbaImage::from_pixel(100, 100, image::Rgba([100, 150, 200, 255]));
    let bump = |n: usize, by: u8| {
        let mut img = golden.clone();
        for (i, p) in img.pixels_mut().take(n).enumerate() {
            p.0[i % 3] += by;
        }
        img
    };
    assert!(compare("tolerance-same", &golden, &golden).is_ok());
    // 0.1% of 10000 pixels is 10.
    assert!(compare("tolerance-ten", &golden, &bump(10, 1)).is_ok());
    let err = compare("tolerance-eleven", &golden, &bump(11, 1)).unwrap_err();
    assert!(
        err.contains("11 of 10000 pixels differ, by up to 1"),
        "{err}"
    );
    let err = compare("tolerance-two", &golden, &bump(1, 2)).unwrap_err();
    assert!(err.contains("by up to 2"), "{err}");
    assert!(diffs_dir().join("tolerance-two.png").exists());
    let small = image::RgbaImage::new(10, 10);
    assert!(compare("tolerance-size", &golden, &small).is_err());
}

#[test]
fn every_scene_matches_its_goldens() {
    let mut failures = Vec::new();
    for scene in scene_names() {
        let out = render_scene(&scene, RenderOptions::default());
        assert!(!out.outputs.is_empty(), "{scene}: no outputs");
        for target in &out.outputs {
            let name = format!("{scene}-{target}");
            let actual = as_rgba(&out.targets[target], &name);
            if let Err(e) = check_golden(&name, &actual) {
                failures.push(e);
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The golden names every scene's outputs need.
fn expected_goldens() -> BTreeSet<String> {
    let mut names = BTreeSet::new();
    for scene in scene_names() {
        let path = scenes_dir().join(format!("{scene}.toml"));
        let options = SceneOptions {
            size: Some(reduced_size(&path)),
            render: RenderOptions::default(),
            ..SceneOptions::default()
        };
        let loaded = Scene::load(&path, &options).unwrap_or_else(|e| panic!("{e}"));
        for target in &loaded.outputs {
            names.insert(format!("{scene}-{target}"));
        }
    }
    names
}

#[test]
fn every_scene_has_goldens_and_every_golden_a_scene() {
    let expected = expected_goldens();
    let present: BTreeSet<String> = std::fs::read_dir(goldens_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    let missing: Vec<_> = expected.difference(&present).collect();
    let stray: Vec<_> = present.difference(&expected).collect();
    assert!(
        missing.is_empty(),
        "scene outputs without a golden: {missing:?}"
    );
    assert!(
        stray.is_empty(),
        "goldens without a scene output: {stray:?}"
    );
}

/// Every output target's raw bytes.
fn target_bytes(out: &SceneOutput) -> Vec<(String, Vec<u8>)> {
    out.outputs
        .iter()
        .map(|t| {
            let bytes = match &out.targets[t] {
                TargetImage::Color(c) => c.bytes().to_vec(),
                TargetImage::Depth(d) => d
                    .depth()
                    .iter()
                    .flat_map(|z| z.to_bits().to_le_bytes())
                    .chain(d.stencil().iter().copied())
                    .collect(),
            };
            (t.clone(), bytes)
        })
        .collect()
}

/// `textured` samples with derivatives (mip selection), `dissolve`
/// discards, `transparency` blends.
#[test]
fn scenes_are_bit_identical_across_warp_sizes_and_threading() {
    for scene in ["textured", "dissolve", "transparency"] {
        let reference = target_bytes(&render_scene(
            scene,
            RenderOptions {
                warp_size: 1,
                parallel: false,
                ..RenderOptions::default()
            },
        ));
        for warp_size in [4, 32, 64] {
            for parallel in [false, true] {
                let out = target_bytes(&render_scene(
                    scene,
                    RenderOptions {
                        warp_size,
                        parallel,
                        ..RenderOptions::default()
                    },
                ));
                for ((t, a), (_, b)) in out.iter().zip(&reference) {
                    assert!(
                        a == b,
                        "{scene}: target `{t}` differs at warp size {warp_size}, parallel {parallel}"
                    );
                }
            }
        }
    }
}

#[test]
fn cli_renders_a_scene_with_stats() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("scenes-cli");
    let _ = std::fs::remove_dir_all(&dir);
    let o = Command::new(env!("CARGO_BIN_EXE_wgsim"))
        .args([
            "render",
            "shaders/scenes/cube.toml",
            "-o",
            dir.to_str().unwrap(),
            "--size",
            "64x64",
            "--stats",
        ])
        .current_dir(root())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stdout}\n{stderr}");
    let png = dir.join("cube-color.png");
    let lines: Vec<&str> = stdout.lines().collect();
    assert!(
        lines[0].starts_with(&format!("wrote {}", png.display()))
            && lines[0].contains("target `color`, 64x64 Rgba8Unorm"),
        "{stdout}"
    );
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with("scene shaders/scenes/cube.toml: loaded")
                && l.contains("warp size 32")),
        "{stdout}"
    );
    assert!(lines.iter().any(|l| l.starts_with("pass `")), "{stdout}");
    assert!(lines.iter().any(|l| l.contains("cube.wgsl")), "{stdout}");
    let image = image::open(&png).unwrap();
    assert_eq!((image.width(), image.height()), (64, 64));
}

#[test]
fn heat_maps_show_overdraw_simd_and_cost() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("scenes-heat");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for kind in ["overdraw", "simd", "cost"] {
        let heat = dir.join(format!("{kind}.png"));
        let o = Command::new(env!("CARGO_BIN_EXE_wgsim"))
            .args(["render", "shaders/scenes/transparency.toml", "-o"])
            .arg(dir.join("t.png"))
            .args(["--size", "64x64", "--heatmap", kind])
            .arg(&heat)
            .current_dir(root())
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{stdout}{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(stdout.contains("heat map, maximum"), "{stdout}");
        let image = image::open(&heat).unwrap().to_rgba8();
        assert_eq!(image.dimensions(), (64, 64));
        // The sky is never shaded (black); the floor is.
        assert_eq!(image.get_pixel(1, 1).0, [0, 0, 0, 255], "{kind}");
        assert_ne!(image.get_pixel(32, 60).0, [0, 0, 0, 255], "{kind}");
        if kind == "overdraw" {
            // Panes over the floor are shaded more than the bare floor.
            let max = image.pixels().map(|p| p.0[0] as u32 + p.0[1] as u32).max();
            assert!(
                max > Some(image.get_pixel(2, 62).0[0] as u32 + image.get_pixel(2, 62).0[1] as u32)
            );
        }
    }
    let o = Command::new(env!("CARGO_BIN_EXE_wgsim"))
        .args(["render", "shaders/scenes/cube.toml", "-o"])
        .arg(dir.join("c.png"))
        .args(["--heatmap", "heat", "x.png"])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown heat map `heat`"));
}

#[test]
fn an_obj_mesh_draws_through_a_scene() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("scenes-obj");
    std::fs::create_dir_all(&dir).unwrap();
    // A square of two triangles facing +z, without normals.
    std::fs::write(
        dir.join("square.obj"),
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("flat.wgsl"),
        "@vertex fn vs(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> {\n\
             return vec4<f32>(p * 0.5, 1.0);\n}\n\
         @fragment fn fs() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }\n",
    )
    .unwrap();
    let text = r#"
size = [8, 8]

[meshes.square]
kind = "obj"
file = "square.obj"

[targets.color]
format = "rgba8unorm"

[[pass]]
color = [{ target = "color", clear = [0, 0, 0, 1] }]

[[pass.draw]]
shader = "flat.wgsl"
mesh = "square"
cull = "back"
"#;
    let scene = Scene::from_text("obj.toml", text, &dir, &SceneOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let out = scene.render(&SceneOptions::default()).unwrap();
    let TargetImage::Color(c) = &out.targets["color"] else {
        panic!()
    };
    // The square covers the middle 4x4 pixels, front-facing.
    let lit: Vec<(u32, u32)> = (0..64)
        .map(|i| (i % 8, i / 8))
        .filter(|&(x, y)| c.texel(x, y, 0).unwrap()[0] == 255)
        .collect();
    let want: Vec<(u32, u32)> = (0..64)
        .map(|i| (i % 8, i / 8))
        .filter(|&(x, y)| (2..6).contains(&x) && (2..6).contains(&y))
        .collect();
    assert_eq!(lit, want);
}

/// The shading techniques of `lit.toml` draw the same sphere three ways:
/// each technique's image is its own (they differ), the scene's default
/// is Phong, and `--shading` on the command line selects the same image
/// as the library option.
#[test]
fn shading_techniques_light_the_same_object_three_ways() {
    use wgsim_runtime::scene::run::ShadingTechnique;
    let path = scenes_dir().join("lit.toml");
    let image = |shading: Option<ShadingTechnique>| {
        let options = SceneOptions {
            size: Some([64, 64]),
            shading,
            ..SceneOptions::default()
        };
        let out = Scene::load(&path, &options)
            .and_then(|s| s.render(&options))
            .unwrap();
        as_rgba(&out.targets["color"], "lit").into_raw()
    };
    let [flat, gouraud, phong] = ShadingTechnique::ALL.map(|t| image(Some(t)));
    assert_ne!(flat, gouraud);
    assert_ne!(gouraud, phong);
    assert_ne!(flat, phong);
    assert_eq!(image(None), phong);
    // The same sphere: the same pixels are covered (background elsewhere).
    let covered = |img: &[u8]| -> Vec<bool> {
        let background = &img[..4];
        img.chunks(4).map(|p| p != background).collect()
    };
    let (f, g, p) = (covered(&flat), covered(&gouraud), covered(&phong));
    let differ = |a: &[bool], b: &[bool]| a.iter().zip(b).filter(|(x, y)| x != y).count();
    assert!(p.iter().filter(|&&c| c).count() > 500, "no sphere");
    assert!(
        differ(&f, &p) < 40 && differ(&g, &p) < 40,
        "the silhouettes differ"
    );
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("lit-cli");
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("flat.png");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_wgsim"))
        .args([
            "render",
            path.to_str().unwrap(),
            "--size",
            "64x64",
            "--shading",
            "flat",
            "-o",
        ])
        .arg(&png)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(image::open(&png).unwrap().to_rgba8().into_raw(), flat);
}
