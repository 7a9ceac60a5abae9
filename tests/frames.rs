//! Multi-frame scenes (`--frames`): per-frame buffer fields, `swap` pairs
//! trading buffers and targets between frames (ping-pong), the last frame
//! written (or every frame with `--every`), and the errors of `swap`.

use std::process::Command;
use wgsim_runtime::scene::{Scene, SceneOptions, TargetImage};

fn scratch(test: &str, files: &[(&str, &str)]) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("frames")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    dir
}

/// next = prev + 1 with the frame's index and time logged (a compute
/// pass), and a feedback draw adding 1/255 to what the frame before left:
/// the shader of the conformance case `pingpong.toml`.
const SHADER: &str = include_str!("../conformance/tests/render/pingpong.wgsl");

const SCENE: &str = r#"
size = [4, 4]
frame-time = 0.5
swap = [["prev", "next"], ["old", "new"]]

[buffers.frame]
fields = [{ frame = "index" }, { frame = "time" }]

[buffers.prev]
size = 16

[buffers.next]
size = 16

[buffers.log]
size = 64

[targets.old]
format = "rgba8unorm"

[targets.new]
format = "rgba8unorm"

[[pass]]
kind = "compute"
shader = "shader.wgsl"
entry-point = "step"
dispatch = [1, 1, 1]
bind = { "0:0" = "frame", "0:1" = "prev", "0:2" = "next", "0:3" = "log" }

[[pass]]
color = [{ target = "new", clear = [0, 0, 0, 1] }]

[[pass.draw]]
shader = "shader.wgsl"
bind = { "0:4" = "old" }
"#;

fn words(bytes: &[u8]) -> Vec<u32> {
    bytes
        .chunks(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

#[test]
fn frames_advance_their_fields_and_swap_buffers_and_targets() {
    let dir = scratch(
        "ping-pong",
        &[("scene.toml", SCENE), ("shader.wgsl", SHADER)],
    );
    for frames in [1u32, 2, 5] {
        let options = SceneOptions {
            frames,
            ..SceneOptions::default()
        };
        let scene =
            Scene::load(&dir.join("scene.toml"), &options).unwrap_or_else(|e| panic!("{e}"));
        let out = scene.render(&options).unwrap_or_else(|e| panic!("{e}"));
        // `next` was written last: the frame count; `prev` one less.
        assert_eq!(words(&out.buffers["next"]), [frames; 4], "{frames} frames");
        assert_eq!(
            words(&out.buffers["prev"]),
            [frames - 1; 4],
            "{frames} frames"
        );
        // Every frame logged its index and time (0.5 s apart).
        let log: Vec<f32> = words(&out.buffers["log"])
            .into_iter()
            .map(f32::from_bits)
            .collect();
        for k in 0..frames as usize {
            assert_eq!(
                [log[2 * k], log[2 * k + 1]],
                [k as f32, k as f32 * 0.5],
                "frame {k}"
            );
        }
        // The feedback target: `frames` steps of 1/255 (with clears of the
        // target rendered into, the value comes only through the swap).
        let TargetImage::Color(c) = &out.targets["new"] else {
            panic!("color")
        };
        assert_eq!(
            c.texel(1, 2, 0).unwrap(),
            &[frames as u8, frames as u8, frames as u8, 255]
        );
    }
}

/// The error of loading `SCENE` with `swap` replaced by `swap`.
fn swap_error(test: &str, swap: &str) -> String {
    let scene = SCENE.replace(r#"swap = [["prev", "next"], ["old", "new"]]"#, swap);
    let dir = scratch(test, &[("scene.toml", &scene), ("shader.wgsl", SHADER)]);
    match Scene::load(&dir.join("scene.toml"), &SceneOptions::default()) {
        Ok(_) => panic!("{test}: loaded"),
        Err(e) => e
            .to_string()
            .replace(&dir.join("scene.toml").display().to_string(), "scene.toml"),
    }
}

#[test]
fn swap_mistakes_are_errors_at_their_line() {
    let cases = [
        (
            "cycle",
            r#"swap = [["prev", "next"], ["next", "log"]]"#,
            "scene.toml:4:27: swap: `next` is in pair 0 already (each name trades places with one other)",
        ),
        (
            "sizes",
            r#"swap = [["prev", "log"]]"#,
            "scene.toml:4:9: swap: `prev` (a buffer of 16 bytes) and `log` (a buffer of 64 bytes) cannot trade places",
        ),
        (
            "kinds",
            r#"swap = [["prev", "old"]]"#,
            "scene.toml:4:9: swap: `prev` (a buffer of 16 bytes) and `old` (a 4x4 Rgba8Unorm target with 1 samples) cannot trade places",
        ),
        (
            "unknown",
            r#"swap = [["prev", "nxet"]]"#,
            "scene.toml:4:9: swap: `nxet` is no buffer, target or texture of the scene",
        ),
        (
            "itself",
            r#"swap = [["prev", "prev"]]"#,
            "scene.toml:4:9: swap: `prev` is in pair 0 already (each name trades places with one other)",
        ),
    ];
    for (test, swap, want) in cases {
        assert_eq!(swap_error(test, swap), want, "{test}");
    }
    let scene = SCENE.replace("frame-time = 0.5", "frame-time = -1");
    let dir = scratch(
        "frame-time",
        &[("scene.toml", &scene), ("shader.wgsl", SHADER)],
    );
    let err = Scene::load(&dir.join("scene.toml"), &SceneOptions::default())
        .err()
        .unwrap();
    assert!(
        err.to_string()
            .ends_with("frame-time = -1: seconds between frames, finite and not negative"),
        "{err}"
    );
}

#[test]
fn the_render_command_writes_the_last_frame_or_every_frame() {
    let dir = scratch("cli", &[("scene.toml", SCENE), ("shader.wgsl", SHADER)]);
    let wgsim = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_wgsim"))
            .args(args)
            .current_dir(&dir)
            .output()
            .unwrap()
    };
    let o = wgsim(&["render", "scene.toml", "--frames", "3", "-o", "last.png"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let last = image::open(dir.join("last.png")).unwrap().to_rgba8();
    assert_eq!(last.get_pixel(0, 0).0, [3, 3, 3, 255]);
    let o = wgsim(&[
        "render",
        "scene.toml",
        "--frames",
        "3",
        "--every",
        "-o",
        "all",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for k in 0..3u8 {
        let f = image::open(dir.join(format!("all/scene-new-f{k}.png")))
            .unwrap()
            .to_rgba8();
        assert_eq!(f.get_pixel(0, 0).0, [k + 1, k + 1, k + 1, 255], "frame {k}");
    }
    assert!(!dir.join("all/scene-new.png").exists());
    let err = |args: &[&str]| {
        String::from_utf8_lossy(&wgsim(args).stderr)
            .trim()
            .to_string()
    };
    assert_eq!(
        err(&["render", "scene.toml", "--frames", "0"]),
        "error: --frames 0: at least one frame"
    );
    assert_eq!(
        err(&["render", "scene.toml", "--every"]),
        "error: --every writes each of several frames: give --frames N with N > 1"
    );
    assert_eq!(
        err(&[
            "render",
            "scene.toml",
            "--frames",
            "2",
            "--every",
            "-o",
            "x.png"
        ]),
        "error: --every writes a file per frame: -o names a directory"
    );
}

#[test]
fn a_scene_may_say_how_many_frames_it_renders() {
    let scene = SCENE.replace("frame-time = 0.5", "frame-time = 0.5\nframes = 4");
    let dir = scratch(
        "scene-frames",
        &[("scene.toml", &scene), ("shader.wgsl", SHADER)],
    );
    let options = SceneOptions::default();
    let loaded = Scene::load(&dir.join("scene.toml"), &options).unwrap();
    assert_eq!(loaded.frames(&options), 4);
    let out = loaded.render(&options).unwrap();
    assert_eq!(words(&out.buffers["next"]), [4; 4]);
    // `--frames` wins.
    let two = SceneOptions {
        frames: 2,
        ..SceneOptions::default()
    };
    assert_eq!(words(&loaded.render(&two).unwrap().buffers["next"]), [2; 4]);
    let zero = SCENE.replace("frame-time = 0.5", "frame-time = 0.5\nframes = 0");
    let dir = scratch(
        "zero-frames",
        &[("scene.toml", &zero), ("shader.wgsl", SHADER)],
    );
    let err = Scene::load(&dir.join("scene.toml"), &options)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.ends_with("scene.toml:4:10: frames = 0: at least one frame"),
        "{err}"
    );
}
