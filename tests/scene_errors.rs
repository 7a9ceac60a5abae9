//! Bad scene files: every mistake is an error naming the file (and, where
//! the mistake has a place in it, `file:line:col`), never a panic; and
//! `wgsim render` prints it as one `error: ...` line with exit code 1.

use std::path::{Path, PathBuf};
use std::process::Command;
use wgsim_runtime::scene::{Scene, SceneOptions};

/// A scratch directory unique to `test`, holding `files` (name, contents).
fn scratch(test: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("scene_errors")
        .join(test);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, contents) in files {
        std::fs::write(dir.join(name), contents).unwrap();
    }
    dir
}

/// Load (and, if that works, render) `scene.toml` with `shader.wgsl`;
/// the error's text.
fn error_of(test: &str, scene: &str, shader: &str) -> (String, String) {
    let dir = scratch(test, &[("scene.toml", scene), ("shader.wgsl", shader)]);
    let path = dir.join("scene.toml");
    let options = SceneOptions {
        size: Some([8, 8]),
        ..SceneOptions::default()
    };
    let result = std::panic::catch_unwind(|| {
        Scene::load(&path, &options).and_then(|s| s.render(&options).map(|_| ()))
    });
    let err = match result {
        Ok(Ok(())) => panic!("{test}: the scene loaded and rendered"),
        Ok(Err(e)) => e.to_string(),
        Err(_) => panic!("{test}: panicked"),
    };
    (err, path.display().to_string())
}

/// The error of `scene`, checked to start with `file:line:col` at `line`.
fn error_at(test: &str, scene: &str, shader: &str, line: usize) -> String {
    let (err, file) = error_of(test, scene, shader);
    let prefix = format!("{file}:{line}:");
    assert!(
        err.starts_with(&prefix),
        "{test}: want `{prefix}COL:`: {err}"
    );
    let col = err[prefix.len()..].split(':').next().unwrap();
    assert!(
        col.parse::<u32>().is_ok_and(|c| c > 0),
        "{test}: no column: {err}"
    );
    err
}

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

/// A scene around one draw, `draw` being extra lines of `[[pass.draw]]`.
fn scene_with(head: &str, draw: &str) -> String {
    format!(
        "{head}\n\
[meshes.tri]\n\
kind = \"inline\"\n\
positions = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\n\
\n\
[targets.color]\n\
format = \"rgba8unorm\"\n\
\n\
[[pass]]\n\
color = [{{ target = \"color\", clear = [0, 0, 0, 1] }}]\n\
\n\
[[pass.draw]]\n\
shader = \"shader.wgsl\"\n\
mesh = \"tri\"\n\
{draw}\n"
    )
}

/// The line (1-based) of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("no `{needle}` in\n{text}"))
        + 1
}

#[test]
fn a_valid_scene_renders() {
    let dir = scratch(
        "valid",
        &[("scene.toml", &scene_with("", "")), ("shader.wgsl", PLAIN)],
    );
    let options = SceneOptions {
        size: Some([8, 8]),
        ..SceneOptions::default()
    };
    let scene = Scene::load(&dir.join("scene.toml"), &options).unwrap();
    scene.render(&options).unwrap();
}

#[test]
fn a_missing_file_is_named() {
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("no/such/scene.toml");
    let err = Scene::load(&path, &SceneOptions::default())
        .err()
        .unwrap()
        .to_string();
    assert!(err.starts_with(&path.display().to_string()), "{err}");
    assert!(err.contains("cannot read"), "{err}");
}

#[test]
fn toml_syntax_errors_name_the_line() {
    let scene = scene_with("", "instances = = 2");
    let err = error_at("syntax", &scene, PLAIN, line_of(&scene, "= ="));
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn unknown_fields_name_the_line_and_field() {
    let scene = scene_with("", "cul = \"back\"");
    let err = error_at("unknown_field", &scene, PLAIN, line_of(&scene, "cul ="));
    assert!(err.contains("cul"), "{err}");
}

#[test]
fn wrong_types_name_the_line() {
    let scene = scene_with("", "instances = \"two\"");
    error_at("wrong_type", &scene, PLAIN, line_of(&scene, "instances"));
    let scene = scene_with("", "cull = \"sideways\"");
    let err = error_at("wrong_enum", &scene, PLAIN, line_of(&scene, "sideways"));
    assert!(err.contains("sideways"), "{err}");
}

#[test]
fn unknown_names_are_reported_where_they_are_used() {
    let scene = scene_with("", "").replace("mesh = \"tri\"", "mesh = \"ball\"");
    let err = error_at("unknown_mesh", &scene, PLAIN, line_of(&scene, "\"ball\""));
    assert!(err.contains("ball") && err.contains("tri"), "{err}");

    let scene = scene_with("", "").replace("target = \"color\"", "target = \"colour\"");
    let err = error_at("unknown_target", &scene, PLAIN, line_of(&scene, "colour"));
    assert!(err.contains("colour"), "{err}");

    let scene = scene_with("", "bind = { \"0:0\" = \"object\" }");
    let err = error_at("unknown_buffer", &scene, PLAIN, line_of(&scene, "object"));
    assert!(err.contains("object"), "{err}");

    let scene = scene_with("output = [\"final\"]", "");
    let err = error_at("unknown_output", &scene, PLAIN, 1);
    assert!(err.contains("final"), "{err}");
}

#[test]
fn target_names_that_are_not_file_names_are_reported_at_their_line() {
    // Target names become output file names (`SCENE-TARGET.png`): a path
    // separator, `..` or an empty name would write outside the output
    // directory, or nowhere.
    for (case, name) in [
        ("slash", "a/b"),
        ("dotdot", ".."),
        ("escape", "../escape"),
        ("backslash", "a\\\\b"),
        ("empty", ""),
    ] {
        let toml_name = format!("\"{name}\"");
        let scene = scene_with("", "")
            .replace("[targets.color]", &format!("[targets.{toml_name}]"))
            .replace("target = \"color\"", &format!("target = {toml_name}"));
        let test = format!("target_name_{case}");
        let line = line_of(&scene, "[targets.");
        let err = error_at(&test, &scene, PLAIN, line);
        assert!(err.contains("cannot name an output file"), "{case}: {err}");
    }
    // In an inline table too, at the key.
    let scene = scene_with("targets = { \"x/y\" = { format = \"rgba8unorm\" } }", "")
        .replace("[targets.color]\nformat = \"rgba8unorm\"\n", "")
        .replace("target = \"color\"", "target = \"x/y\"");
    let err = error_at("target_name_inline", &scene, PLAIN, 1);
    assert!(err.contains("\"x/y\""), "{err}");
}

#[test]
fn an_unknown_camera_names_it() {
    let head = "[buffers.object]\nfields = [{ mat4 = { view-projection = \"side\" } }]\n";
    let (err, file) = error_of("unknown_camera", &scene_with(head, ""), PLAIN);
    assert!(err.starts_with(&file), "{err}");
    assert!(err.contains("side"), "{err}");
}

#[test]
fn a_binding_the_shader_needs_must_be_bound() {
    let shader = "\
@group(0) @binding(0) var<uniform> tint: vec4<f32>;
@vertex fn vs(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> {
    return vec4(p, 1.0);
}
@fragment fn fs() -> @location(0) vec4<f32> {
    return tint;
}
";
    let scene = scene_with("", "");
    let err = error_at("unbound", &scene, shader, line_of(&scene, "shader.wgsl"));
    assert!(err.contains("@group(0) @binding(0)"), "{err}");
    assert!(err.contains("tint"), "{err}");
}

#[test]
fn a_buffer_bound_where_a_texture_is_needed() {
    let shader = "\
@group(0) @binding(0) var tex: texture_2d<f32>;
@vertex fn vs(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> {
    return vec4(p, 1.0);
}
@fragment fn fs(@builtin(position) c: vec4<f32>) -> @location(0) vec4<f32> {
    return textureLoad(tex, vec2<i32>(c.xy), 0);
}
";
    let head = "[buffers.data]\nfields = [{ vec4 = [1, 2, 3, 4] }]\n";
    let scene = scene_with(head, "bind = { \"0:0\" = \"data\" }");
    let err = error_at(
        "buffer_as_texture",
        &scene,
        shader,
        line_of(&scene, "shader.wgsl"),
    );
    assert!(err.contains("texture") && err.contains("tex"), "{err}");
}

#[test]
fn a_vertex_format_that_does_not_match_the_shader_input() {
    let shader = PLAIN.replace(
        "@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> {\n    return vec4(p, 1.0);",
        "@location(0) p: vec3<u32>) -> @builtin(position) vec4<f32> {\n    return vec4(vec3<f32>(p), 1.0);",
    );
    let scene = scene_with("", "");
    let err = error_at("vertex_format", &scene, &shader, line_of(&scene, "mesh = "));
    assert!(err.contains("@location(0)") && err.contains("u32"), "{err}");
}

#[test]
fn shader_parse_errors_carry_naga_s_line() {
    let shader = "@vertex fn vs() -> @builtin(position) vec4<f32> {\n    return vec4(1.0)\n}\n";
    let scene = scene_with("", "");
    let err = error_at("parse", &scene, shader, line_of(&scene, "shader.wgsl"));
    assert!(err.contains("shader.wgsl:"), "{err}");
    let wgsl_line = err.split("shader.wgsl:").nth(1).unwrap();
    assert!(
        wgsl_line.starts_with("2:") || wgsl_line.starts_with("3:"),
        "{err}"
    );
}

#[test]
fn a_missing_entry_point_is_named() {
    let scene = scene_with("", "fragment-entry = \"fs_main\"");
    let err = error_at("entry", &scene, PLAIN, line_of(&scene, "shader.wgsl"));
    assert!(err.contains("fs_main") && err.contains("fs"), "{err}");
}

#[test]
fn a_depth_format_used_as_colour() {
    let scene = scene_with("", "").replace("\"rgba8unorm\"", "\"depth32float\"");
    let err = error_at(
        "depth_as_colour",
        &scene,
        PLAIN,
        line_of(&scene, "target = \"color\""),
    );
    assert!(
        err.contains("Depth32Float") && err.contains("colour"),
        "{err}"
    );
}

#[test]
fn sampling_a_target_in_the_pass_that_renders_into_it() {
    let shader = "\
@group(0) @binding(0) var tex: texture_2d<f32>;
@vertex fn vs(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> {
    return vec4(p, 1.0);
}
@fragment fn fs(@builtin(position) c: vec4<f32>) -> @location(0) vec4<f32> {
    return textureLoad(tex, vec2<i32>(c.xy), 0);
}
";
    let scene = scene_with("", "bind = { \"0:0\" = \"color\" }");
    let err = error_at("feedback", &scene, shader, line_of(&scene, "bind ="));
    assert!(
        err.contains("color") && err.contains("rendering into it"),
        "{err}"
    );
}

#[test]
fn a_zero_size_is_rejected() {
    let dir = scratch(
        "zero_size",
        &[
            ("scene.toml", &scene_with("size = [0, 8]", "")),
            ("shader.wgsl", PLAIN),
        ],
    );
    let path = dir.join("scene.toml");
    let err = Scene::load(&path, &SceneOptions::default())
        .err()
        .unwrap()
        .to_string();
    assert!(err.starts_with(&path.display().to_string()), "{err}");
    assert!(err.contains("0x8"), "{err}");
}

#[test]
fn the_cli_prints_one_error_line_and_exits_with_1() {
    let scene = scene_with("", "cul = \"back\"");
    let dir = scratch("cli", &[("bad.toml", &scene), ("shader.wgsl", PLAIN)]);
    let path = dir.join("bad.toml");
    let o = Command::new(env!("CARGO_BIN_EXE_wgsim"))
        .args(["render", path.to_str().unwrap(), "-o"])
        .arg(dir.join("out.png"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    let want = format!("error: {}:{}:", path.display(), line_of(&scene, "cul ="));
    assert!(lines[0].starts_with(&want), "{stderr}");
    assert!(!dir.join("out.png").exists());
}

/// A shader offering two fragment entry points, for shading techniques.
const TWO_FRAGMENTS: &str = "\
@vertex fn vs(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> {
    return vec4(p, 1.0);
}
@fragment fn fs_a() -> @location(0) vec4<f32> {
    return vec4(1.0);
}
@fragment fn fs_b() -> @location(0) vec4<f32> {
    return vec4(0.5);
}
";

#[test]
fn a_shading_technique_the_draw_does_not_offer_is_named() {
    let scene = scene_with(
        "shading = \"gouraud\"",
        "techniques.flat = { fragment-entry = \"fs_a\" }\n\
         techniques.phong = { fragment-entry = \"fs_b\" }",
    );
    let err = error_at(
        "no_technique",
        &scene,
        TWO_FRAGMENTS,
        line_of(&scene, "shader ="),
    );
    assert!(
        err.contains("no `gouraud` shading technique") && err.contains("flat, phong"),
        "{err}"
    );
}

#[test]
fn shading_without_techniques_is_an_error() {
    let (err, file) = error_of(
        "no_techniques",
        &scene_with("shading = \"flat\"", ""),
        PLAIN,
    );
    assert!(err.starts_with(&file), "{err}");
    assert!(
        err.contains("no draw of this scene offers shading techniques"),
        "{err}"
    );
}

#[test]
fn an_unknown_technique_is_an_error_at_its_place() {
    let scene = scene_with("", "techniques.blinn = { fragment-entry = \"fs_a\" }");
    let err = error_at(
        "unknown_technique",
        &scene,
        TWO_FRAGMENTS,
        line_of(&scene, "techniques."),
    );
    assert!(err.contains("blinn") && err.contains("phong"), "{err}");
}

#[test]
fn a_technique_with_a_missing_entry_point_is_named() {
    let scene = scene_with("", "techniques.phong = { fragment-entry = \"fs_c\" }");
    let err = error_at(
        "missing_entry",
        &scene,
        TWO_FRAGMENTS,
        line_of(&scene, "shader ="),
    );
    assert!(err.contains("`fs_c` not found"), "{err}");
}

/// Sizes beyond WebGPU's limits (or wgsim's, where WebGPU sets none) are
/// refused when the scene loads, naming the limit, before anything of
/// that size is allocated.
#[test]
fn sizes_beyond_the_limits_are_refused_before_allocating() {
    let cases: &[(&str, String, &str)] = &[
        (
            "instances",
            scene_with("", "instances = 4000000000"),
            "wgsim's limit on vertex invocations per draw",
        ),
        (
            "vertices",
            scene_with("", "vertices = 4000000000").replace("mesh = \"tri\"\n", ""),
            "wgsim's limit on vertex invocations per draw",
        ),
        (
            "buffer",
            scene_with("[buffers.big]\nsize = 1000000000000\n", ""),
            "WebGPU's maxBufferSize of 268435456",
        ),
        (
            "target",
            scene_with("", "").replace(
                "format = \"rgba8unorm\"\n",
                "format = \"rgba8unorm\"\nsize = [65536, 8]\n",
            ),
            "maxTextureDimension2D",
        ),
        (
            "texture",
            scene_with(
                "[textures.t]\nkind = \"checker\"\nsize = [100000, 100000]\n",
                "",
            ),
            "maxTextureDimension2D",
        ),
        (
            "sphere",
            scene_with(
                "[meshes.s]\nkind = \"sphere\"\nsegments = 4096\nrings = 4096\n",
                "",
            ),
            "wgsim's limit on vertices of a generated mesh",
        ),
        (
            "attachments",
            scene_with("", "").replace(
                "color = [{ target = \"color\", clear = [0, 0, 0, 1] }]",
                &format!("color = [{}]", ["{ target = \"color\" }"; 9].join(", ")),
            ),
            "maxColorAttachments of 8",
        ),
    ];
    for (test, scene, want) in cases {
        let (err, file) = error_of(&format!("limit_{test}"), scene, PLAIN);
        assert!(err.starts_with(&file), "{test}: {err}");
        assert!(err.contains(want), "{test}: {err}");
    }
}

#[test]
fn dual_source_factors_need_the_second_colour_and_one_target() {
    let blend = "blend = { color = { src = \"one\", dst = \"one-minus-src1\" }, alpha = { src = \"one\", dst = \"zero\" } }";
    let (err, _) = error_of("dual-no-src1", &scene_with("", blend), PLAIN);
    assert!(
        err.contains("OneMinusSrc1") && err.contains("@blend_src(1)"),
        "{err}"
    );
    let dual = "enable dual_source_blending;
@vertex fn vs(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> { return vec4(p, 1.0); }
struct Out { @location(0) @blend_src(0) a: vec4<f32>, @location(0) @blend_src(1) b: vec4<f32> }
@fragment fn fs() -> Out { return Out(vec4(1.0), vec4(0.5)); }
";
    let two = scene_with("", &format!("color-targets = [{{ {blend} }}, {{}}]"))
        .replace(
            "color = [{ target = \"color\", clear = [0, 0, 0, 1] }]",
            "color = [{ target = \"color\", clear = [0, 0, 0, 1] }, { target = \"more\", clear = [0, 0, 0, 1] }]",
        )
        .replace("[targets.color]", "[targets.more]\nformat = \"rgba8unorm\"\n\n[targets.color]");
    let (err, _) = error_of("dual-two-targets", &two, dual);
    assert!(err.contains("one colour target, not 2"), "{err}");
    // With the second colour and one target it renders.
    let dir = scratch(
        "dual-ok",
        &[
            ("scene.toml", &scene_with("", blend)),
            ("shader.wgsl", dual),
        ],
    );
    let options = SceneOptions {
        size: Some([8, 8]),
        ..SceneOptions::default()
    };
    Scene::load(&dir.join("scene.toml"), &options)
        .unwrap()
        .render(&options)
        .unwrap();
}

#[test]
fn immediates_are_a_buffer_range_the_shader_needs() {
    let shader = "var<immediate> k: vec4<f32>;
@vertex fn vs(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> { return vec4(p, 1.0); }
@fragment fn fs() -> @location(0) vec4<f32> { return k; }
";
    let (err, _) = error_of("immediates-missing", &scene_with("", ""), shader);
    assert!(
        err.contains("var<immediate> `k: vec4<f32>`") && err.contains("`immediates`"),
        "{err}"
    );
    let head = "[buffers.push]\nsize = 32\n";
    let scene = scene_with(head, "immediates = { buffer = \"push\", offset = 2 }");
    let line = line_of(&scene, "immediates =");
    let err = error_at("immediates-unaligned", &scene, shader, line);
    assert!(err.contains("multiples of 4"), "{err}");
    let scene = scene_with(head, "immediates = { buffer = \"push\", size = 8 }");
    let (err, _) = error_of("immediates-short", &scene, shader);
    assert!(
        err.contains("8 bytes") && err.contains("needs at least 16"),
        "{err}"
    );
    let scene = scene_with(head, "immediates = { buffer = \"nothing\" }");
    let err = error_at(
        "immediates-unknown",
        &scene,
        shader,
        line_of(&scene, "immediates ="),
    );
    assert!(err.contains("no buffer named `nothing`"), "{err}");
}
