//! Compute passes in scene files: a dispatch writing a storage texture
//! that a later render pass reads, indirect dispatches whose counts an
//! earlier pass wrote, buffers carried from pass to pass (and every render
//! starting from the scene's contents), the checks of `--check` inside
//! compute passes, and the errors of compute-pass keys, each at its line.

use wgsim_runtime::check::{Checks, RaceKind};
use wgsim_runtime::scene::run::PassReport;
use wgsim_runtime::scene::{Scene, SceneOptions, TargetImage};

/// A fresh directory holding `files` (each helper names its own, as tests
/// run in parallel).
fn scratch(test: &str, files: &[(&str, &str)]) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("compute-passes")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    dir
}

fn load(test: &str, scene: &str, shader: &str, options: &SceneOptions) -> Scene {
    let dir = scratch(
        &format!("load-{test}"),
        &[("scene.toml", scene), ("shader.wgsl", shader)],
    );
    Scene::load(&dir.join("scene.toml"), options).unwrap_or_else(|e| panic!("{test}: {e}"))
}

/// The words of buffer `name` after the render.
fn words(bytes: &[u8]) -> Vec<u32> {
    bytes
        .chunks(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

const GRADIENT: &str = "
@group(0) @binding(0) var canvas: texture_storage_2d<rgba8unorm, write>;
@group(0) @binding(1) var painted: texture_2d<f32>;

// Texel (x, y) of an 8x4 texture gets (x / 255, y / 255, 0.5, 1).
@compute @workgroup_size(4, 2)
fn paint(@builtin(global_invocation_id) id: vec3<u32>) {
    textureStore(canvas, id.xy, vec4<f32>(f32(id.x) / 255.0, f32(id.y) / 255.0, 0.5, 1.0));
}

@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
}

@fragment fn show(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return textureLoad(painted, vec2<i32>(p.xy), 0);
}
";

const GRADIENT_SCENE: &str = r#"
size = [8, 4]

[textures.canvas]
kind = "checker"
size = [8, 4]
cells = 1
colors = [[0, 0, 0, 0], [0, 0, 0, 0]]

[targets.color]
format = "rgba8unorm"

[[pass]]
name = "paint"
kind = "compute"
shader = "shader.wgsl"
dispatch = [2, 2, 1]
bind = { "0:0" = "canvas" }

[[pass]]
name = "show"
color = [{ target = "color", clear = [0, 0, 0, 0] }]

[[pass.draw]]
shader = "shader.wgsl"
fragment-entry = "show"
bind = { "0:1" = "canvas" }
"#;

#[test]
fn a_compute_pass_paints_a_texture_that_a_render_pass_then_reads() {
    let options = SceneOptions::default();
    let scene = load("gradient", GRADIENT_SCENE, GRADIENT, &options);
    let out = scene.render(&options).unwrap_or_else(|e| panic!("{e}"));
    let TargetImage::Color(c) = &out.targets["color"] else {
        panic!("color target")
    };
    for y in 0..4u32 {
        for x in 0..8u32 {
            assert_eq!(
                c.texel(x, y, 0).unwrap(),
                &[x as u8, y as u8, 128, 255],
                "({x}, {y})"
            );
        }
    }
    let (label, groups, report) = out.passes[0].dispatch.as_ref().unwrap();
    assert_eq!(label, "shader.wgsl: paint");
    assert_eq!(*groups, Some([2, 2, 1]));
    assert_eq!(report.invocations, 32);
    assert!(out.passes[1].dispatch.is_none());
    assert_eq!(out.passes[1].draws.len(), 1);
    // The scene's own texture is untouched: a second render starts from
    // the same (black) canvas and gives the same image.
    let again = scene.render(&options).unwrap();
    let TargetImage::Color(d) = &again.targets["color"] else {
        panic!("color target")
    };
    assert_eq!(c.to_rgba8(), d.to_rgba8());
}

const COUNTERS: &str = "
struct Args { x: u32, y: u32, z: u32 }
@group(0) @binding(0) var<storage, read_write> args: Args;
@group(0) @binding(1) var<storage, read_write> hits: array<atomic<u32>, 4>;
@group(0) @binding(2) var<storage, read_write> total: atomic<u32>;

// Pass 1: ask for as many workgroups as the scene's `wanted` buffer says.
@group(0) @binding(3) var<uniform> wanted: vec4<u32>;
@compute @workgroup_size(1)
fn plan() {
    args = Args(wanted.x, wanted.y, 1u);
}

// Pass 2 (indirect): every invocation counts itself.
@compute @workgroup_size(2)
fn count(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) li: u32) {
    atomicAdd(&hits[wg.x % 4u], 1u);
    atomicAdd(&total, 1u);
}

// A racy variant of pass 2: every invocation writes the same word.
@group(0) @binding(4) var<storage, read_write> last: u32;
@compute @workgroup_size(2)
fn racy(@builtin(local_invocation_index) li: u32) {
    last = li;
}

@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    return vec4<f32>(0.0, 0.0, 0.0, 1.0);
}
@fragment fn fs() -> @location(0) vec4<f32> {
    return vec4<f32>(1.0);
}
";

fn counters_scene(second_entry: &str, wanted: [u32; 2]) -> String {
    format!(
        r#"
size = [4, 4]

[buffers.args]
size = 12

[buffers.hits]
size = 16

[buffers.total]
size = 4

[buffers.last]
size = 4

[buffers.wanted]
fields = [{{ vec4u = [{}, {}, 0, 0] }}]

[targets.color]
format = "rgba8unorm"

[[pass]]
name = "plan"
kind = "compute"
shader = "shader.wgsl"
entry-point = "plan"
dispatch = [1, 1, 1]
bind = {{ "0:0" = "args", "0:3" = "wanted" }}

[[pass]]
name = "count"
kind = "compute"
shader = "shader.wgsl"
entry-point = "{second_entry}"
dispatch-indirect = {{ buffer = "args", offset = 0 }}
bind = {{ "0:1" = "hits", "0:2" = "total", "0:4" = "last" }}

[[pass]]
color = [{{ target = "color", clear = [0, 0, 0, 1] }}]

[[pass.draw]]
shader = "shader.wgsl"
vertices = 3
"#,
        wanted[0], wanted[1]
    )
}

#[test]
fn an_indirect_dispatch_runs_the_counts_an_earlier_pass_wrote() {
    let options = SceneOptions::default();
    let scene = load(
        "indirect",
        &counters_scene("count", [5, 3]),
        COUNTERS,
        &options,
    );
    let out = scene.render(&options).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(out.passes[1].dispatch.as_ref().unwrap().1, Some([5, 3, 1]));
    // 15 workgroups of 2: workgroup x = 0..5 in each of 3 rows.
    assert_eq!(words(&out.buffers["total"]), [30]);
    assert_eq!(words(&out.buffers["hits"]), [12, 6, 6, 6]);
    assert_eq!(words(&out.buffers["args"]), [5, 3, 1]);
    // Every render starts from the declared (zeroed) contents.
    let again = scene.render(&options).unwrap();
    assert_eq!(words(&again.buffers["total"]), [30]);
    // The scene's buffers themselves are never written.
    assert_eq!(words(&scene.buffers["total"].bytes()), [0]);
}

#[test]
fn an_indirect_dispatch_over_the_limit_does_nothing() {
    let options = SceneOptions::default();
    let scene = load(
        "over",
        &counters_scene("count", [70_000, 1]),
        COUNTERS,
        &options,
    );
    let out = scene.render(&options).unwrap_or_else(|e| panic!("{e}"));
    let (_, groups, report) = out.passes[1].dispatch.as_ref().unwrap();
    assert_eq!(*groups, None, "skipped");
    assert_eq!(report.invocations, 0);
    assert_eq!(words(&out.buffers["total"]), [0]);
}

#[test]
fn checks_run_inside_compute_passes() {
    let options = SceneOptions {
        checks: Checks {
            races: true,
            bounds: true,
        },
        ..SceneOptions::default()
    };
    let scene = load("racy", &counters_scene("racy", [2, 1]), COUNTERS, &options);
    let out = scene.render(&options).unwrap_or_else(|e| panic!("{e}"));
    let pass: &PassReport = &out.passes[1];
    let races = pass.races.as_ref().unwrap();
    let text = races.to_text();
    assert!(!races.races.is_empty(), "{text}");
    assert!(races.races.iter().all(|r| r.variable == "last"), "{text}");
    assert_eq!(races.races[0].kind, RaceKind::WriteWrite, "{text}");
    assert!(pass.bounds.as_ref().unwrap().violations.is_empty());
    // The atomics of the correct variant do not race.
    let scene = load(
        "atomic",
        &counters_scene("count", [2, 1]),
        COUNTERS,
        &options,
    );
    let out = scene.render(&options).unwrap();
    for pass in &out.passes {
        let races = pass.races.as_ref().unwrap();
        assert!(races.races.is_empty(), "{}: {}", pass.name, races.to_text());
    }
}

/// The error of loading `scene` (with the `COUNTERS` shader).
fn error(test: &str, scene: &str) -> String {
    let dir = scratch(
        &format!("pass-{test}"),
        &[("scene.toml", scene), ("shader.wgsl", COUNTERS)],
    );
    match Scene::load(&dir.join("scene.toml"), &SceneOptions::default()) {
        Ok(_) => panic!("{test}: loaded"),
        Err(e) => e
            .to_string()
            .replace(&dir.join("scene.toml").display().to_string(), "scene.toml"),
    }
}

#[test]
fn compute_pass_mistakes_are_errors_at_their_line() {
    let base = counters_scene("count", [1, 1]);
    let cases: [(&str, String, &str); 7] = [
        (
            "both",
            base.replace(
                "dispatch-indirect = { buffer = \"args\", offset = 0 }",
                "dispatch = [1, 1, 1]\ndispatch-indirect = { buffer = \"args\", offset = 0 }",
            ),
            "scene.toml:35:12: compute pass 1: `dispatch` or `dispatch-indirect`, not both",
        ),
        (
            "misaligned",
            base.replace("offset = 0 }", "offset = 2 }"),
            "scene.toml:35:21: dispatch-indirect: offset 2 of buffer `args` (12 bytes) must be a multiple of 4 with 12 bytes after it",
        ),
        (
            "no-buffer",
            base.replace("buffer = \"args\", offset", "buffer = \"argz\", offset"),
            "scene.toml:35:21: dispatch-indirect: no buffer named `argz` (buffers: args, hits, last, total, wanted)",
        ),
        (
            "no-entry",
            base.replace("entry-point = \"count\"", "entry-point = \"tally\""),
            "scene.toml:34:15: compute entry point `tally` not found (found: plan, count, racy)",
        ),
        (
            "too-many",
            base.replace("dispatch = [1, 1, 1]", "dispatch = [1, 70000, 1]"),
            "scene.toml:27:12: compute pass 0: the dispatch's workgroup count in y is 70000, beyond WebGPU's maxComputeWorkgroupsPerDimension of 65535",
        ),
        (
            "color",
            base.replace(
                "name = \"plan\"\nkind = \"compute\"",
                "name = \"plan\"\nkind = \"compute\"\ncolor = [{ target = \"color\" }]",
            ),
            "scene.toml:25:21: pass 0 is a compute pass: it has no `color` (only render passes do)",
        ),
        (
            "render-dispatch",
            base.replace(
                "[[pass]]\ncolor",
                "[[pass]]\ndispatch = [1, 1, 1]\ncolor",
            ),
            "scene.toml:39:12: pass 2: `dispatch` belongs to a compute pass (add kind = \"compute\"; a render pass's draws name their shaders)",
        ),
    ];
    for (test, scene, want) in cases {
        assert_eq!(error(test, &scene), want, "{test}");
    }
    let unbound = base.replace(
        "bind = { \"0:0\" = \"args\", \"0:3\" = \"wanted\" }",
        "bind = { \"0:0\" = \"args\" }",
    );
    assert_eq!(
        error("unbound", &unbound),
        "scene.toml:25:10: the shader needs @group(0) @binding(3) `wanted: vec4<u32>`, but the pass binds nothing there (add it to `bind`)"
    );
}

const TEXELS: &str = "
@group(0) @binding(0) var canvas: texture_storage_2d<r32float, read_write>;

// Each invocation its own texel.
@compute @workgroup_size(4, 4)
fn own(@builtin(global_invocation_id) id: vec3<u32>) {
    textureStore(canvas, id.xy, vec4<f32>(f32(id.x)));
}

// Every invocation the same texel.
@compute @workgroup_size(4, 4)
fn same(@builtin(global_invocation_id) id: vec3<u32>) {
    textureStore(canvas, vec2<u32>(0u, 0u), vec4<f32>(f32(id.x)));
}

// The texel to the right: past the texture's edge in the last column.
@compute @workgroup_size(4, 4)
fn right(@builtin(global_invocation_id) id: vec3<u32>) {
    textureStore(canvas, id.xy + vec2<u32>(1u, 0u), vec4<f32>(1.0));
}

// Write its texel, then read its neighbour's in the same workgroup.
@compute @workgroup_size(4, 4)
fn neighbour(@builtin(local_invocation_id) l: vec3<u32>, @builtin(workgroup_id) wg: vec3<u32>) {
    let base = wg.xy * 4u;
    textureStore(canvas, base + l.xy, vec4<f32>(1.0));
    textureBarrier(); // the barrier
    let v = textureLoad(canvas, base + vec2<u32>((l.x + 1u) % 4u, l.y));
    // Before the texel is written again.
    textureBarrier();
    textureStore(canvas, base + l.xy, v + 1.0);
}

@vertex fn vs() -> @builtin(position) vec4<f32> { return vec4<f32>(0.0, 0.0, 0.0, 1.0); }
@fragment fn fs() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }
";

/// The checks' reports of a compute pass running `entry` over an 8x8
/// r32float storage texture (`shader`: `TEXELS`, or a variant).
fn texel_reports(
    test: &str,
    shader: &str,
    entry: &str,
) -> (
    wgsim_runtime::check::RaceReport,
    wgsim_runtime::check::BoundsReport,
) {
    let scene = format!(
        r#"
size = [4, 4]

[textures.canvas]
kind = "zeroed"
size = [8, 8]
format = "r32float"

[targets.color]
format = "rgba8unorm"

[[pass]]
name = "texels"
kind = "compute"
shader = "shader.wgsl"
entry-point = "{entry}"
dispatch = [2, 2, 1]
bind = {{ "0:0" = "canvas" }}

[[pass]]
color = [{{ target = "color" }}]

[[pass.draw]]
shader = "shader.wgsl"
vertices = 3
"#
    );
    let options = SceneOptions {
        checks: Checks {
            races: true,
            bounds: true,
        },
        ..SceneOptions::default()
    };
    let scene = load(test, &scene, shader, &options);
    let mut out = scene
        .render(&options)
        .unwrap_or_else(|e| panic!("{test}: {e}"));
    let pass = out.passes.remove(0);
    (pass.races.unwrap(), pass.bounds.unwrap())
}

#[test]
fn storage_texels_race_in_compute_passes_unless_a_texture_barrier_orders_them() {
    let (races, bounds) = texel_reports("own", TEXELS, "own");
    assert!(races.races.is_empty(), "{}", races.to_text());
    assert!(bounds.violations.is_empty(), "{}", bounds.to_text());

    let (races, _) = texel_reports("same", TEXELS, "same");
    let text = races.to_text();
    assert!(
        races
            .races
            .iter()
            .all(|r| r.element == "canvas(0, 0)" && r.texture),
        "{text}"
    );
    assert!(
        races.races.iter().any(|r| !r.between_workgroups()),
        "{text}"
    );
    assert!(races.races.iter().any(|r| r.between_workgroups()), "{text}");

    let (races, _) = texel_reports("barrier", TEXELS, "neighbour");
    assert!(races.races.is_empty(), "{}", races.to_text());
    let racy = TEXELS.replace("textureBarrier(); // the barrier", "");
    let (races, _) = texel_reports("no-barrier", &racy, "neighbour");
    let text = races.to_text();
    assert!(
        races
            .races
            .iter()
            .any(|r| r.kind == RaceKind::WriteRead && !r.between_workgroups()),
        "{text}"
    );
    assert!(
        text.contains("textureBarrier()") || text.contains("storage texture"),
        "{text}"
    );

    let (_, bounds) = texel_reports("right", TEXELS, "right");
    let text = bounds.to_text();
    assert_eq!(bounds.violations.len(), 1, "{text}");
    let v = &bounds.violations[0];
    assert_eq!(
        (v.operand, v.index, v.len, v.count),
        (Some("x coordinate"), 8, 8, 8),
        "{text}"
    );
}

const INDIRECT: &str = "
struct Args { a: u32, b: u32, c: u32, d: u32, e: u32 }
@group(0) @binding(0) var<storage, read_write> args: Args;
@group(0) @binding(1) var<uniform> wanted: array<vec4<u32>, 2>;

@compute @workgroup_size(1)
fn plan() {
    args = Args(wanted[0].x, wanted[0].y, wanted[0].z, wanted[0].w, wanted[1].x);
}

@vertex
fn vs(@location(0) p: vec3<f32>, @location(4) place: vec4<f32>) -> @builtin(position) vec4<f32> {
    return vec4<f32>(p.xy * place.z + place.xy, 0.0, 1.0);
}

@fragment
fn fs() -> @location(0) vec4<f32> {
    return vec4<f32>(1.0);
}
";

/// A scene whose compute pass writes `args` (five words) for its draw
/// `draw` (the draw's keys), over a 16x16 target.
fn indirect_scene(args: [u32; 5], draw: &str) -> String {
    let [a, b, c, d, e] = args;
    format!(
        r#"
size = [16, 16]

[meshes.quad]
kind = "quad"

[meshes.strip]
kind = "inline"
positions = [[-1, -1, 0], [1, -1, 0], [-1, 1, 0], [1, 1, 0], [0, 1, 0], [0, -1, 0]]

[buffers.args]
size = 20

[buffers.wanted]
fields = [{{ vec4u = [{a}, {b}, {c}, {d}] }}, {{ vec4u = [{e}, 0, 0, 0] }}]

[buffers.instances]
fields = [{{ array-vec4 = [[-0.5, -0.5, 0.4, 0.0], [0.5, 0.5, 0.4, 0.0]] }}]

[targets.color]
format = "rgba8unorm"

[[pass]]
kind = "compute"
shader = "shader.wgsl"
entry-point = "plan"
dispatch = [1, 1, 1]
bind = {{ "0:0" = "args", "0:1" = "wanted" }}

[[pass]]
color = [{{ target = "color", clear = [0, 0, 0, 1] }}]

[[pass.draw]]
shader = "shader.wgsl"
instance-buffer = {{ buffer = "instances", stride = 16, attributes = [{{ location = 4, format = "float32x4" }}] }}
{draw}
"#
    )
}

/// Render `scene`: the draw's report and the number of lit pixels.
fn indirect_run(test: &str, scene: &str) -> (Option<String>, usize) {
    let options = SceneOptions::default();
    let scene = load(test, scene, INDIRECT, &options);
    let out = scene
        .render(&options)
        .unwrap_or_else(|e| panic!("{test}: {e}"));
    let TargetImage::Color(c) = &out.targets["color"] else {
        panic!("color")
    };
    let lit = c.to_rgba8().chunks(4).filter(|p| p[0] == 255).count();
    (out.passes[1].draws[0].1.skipped.clone(), lit)
}

#[test]
fn indirect_draws_run_what_the_buffer_says_and_skip_what_webgpu_skips() {
    let indexed = "mesh = \"quad\"\ndraw-indexed-indirect = { buffer = \"args\", offset = 0 }";
    // Two instances of the quad's six indices: two squares, each a fifth
    // of the target wide, apart.
    let (skipped, lit) = indirect_run("two", &indirect_scene([6, 2, 0, 0, 0], indexed));
    assert_eq!(skipped, None);
    let (_, one) = indirect_run("one", &indirect_scene([6, 1, 0, 0, 0], indexed));
    assert!(one > 0 && lit == 2 * one, "{one} and {lit} pixels");
    // The first triangle only: first index 0, three indices.
    let (_, half) = indirect_run("half", &indirect_scene([3, 1, 0, 0, 0], indexed));
    assert!(half > 0 && half < one, "{half} of {one}");
    let cases: [(&str, [u32; 5], &str); 3] = [
        (
            "first-instance",
            [6, 1, 0, 0, 1],
            "indirect first instance 1: without the indirect-first-instance feature (`indirect-first-instance = true`) a draw must start at instance 0",
        ),
        (
            "past-indices",
            [6, 1, 3, 0, 0],
            "indirect indices 3..9 reach past the mesh's 6 indices",
        ),
        (
            "past-instances",
            [6, 3, 0, 0, 0],
            "indirect instance count 3 reaches past the 2 elements of instance buffer `instances`",
        ),
    ];
    for (test, args, why) in cases {
        let (skipped, lit) = indirect_run(test, &indirect_scene(args, indexed));
        assert_eq!(skipped.as_deref(), Some(why), "{test}");
        assert_eq!(lit, 0, "{test}: a skipped draw draws nothing");
    }
    // Non-indexed: the strip mesh's vertices.
    let plain = "mesh = \"strip\"\ntopology = \"triangle-strip\"\ndraw-indirect = { buffer = \"args\", offset = 4 }";
    // Words 1.. of the args: 4 vertices, 1 instance, first vertex 0, first instance 0.
    let (skipped, lit) = indirect_run("strip", &indirect_scene([0, 4, 1, 0, 0], plain));
    assert_eq!((skipped, lit > 0), (None, true));
    let (skipped, _) = indirect_run("strip-past", &indirect_scene([0, 4, 1, 3, 0], plain));
    assert_eq!(
        skipped.as_deref(),
        Some("indirect vertices 3..7 reach past the mesh's 6 vertices")
    );
}

#[test]
fn indirect_draw_mistakes_are_errors_at_their_line() {
    let err = |test: &str, draw: &str| {
        let scene = indirect_scene([6, 1, 0, 0, 0], draw);
        let dir = scratch(
            &format!("draw-{test}"),
            &[("scene.toml", &scene), ("shader.wgsl", INDIRECT)],
        );
        match Scene::load(&dir.join("scene.toml"), &SceneOptions::default()) {
            Ok(_) => panic!("{test}: loaded"),
            Err(e) => e
                .to_string()
                .replace(&dir.join("scene.toml").display().to_string(), "scene.toml"),
        }
    };
    let line = 36; // the draw's first line, after `instance-buffer`
    let cases = [
        (
            "both",
            "mesh = \"quad\"\ndraw-indirect = { buffer = \"args\" }\ndraw-indexed-indirect = { buffer = \"args\" }",
            format!("scene.toml:{}:17: draw-indirect or draw-indexed-indirect, not both", line + 1),
        ),
        (
            "not-indexed",
            "mesh = \"strip\"\ndraw-indexed-indirect = { buffer = \"args\" }",
            format!("scene.toml:{}:25: draw-indexed-indirect needs a mesh with indices or an index-buffer", line + 1),
        ),
        (
            "indexed",
            "mesh = \"quad\"\ndraw-indirect = { buffer = \"args\" }",
            format!("scene.toml:{}:17: the mesh has indices: use draw-indexed-indirect", line + 1),
        ),
        (
            "short",
            "mesh = \"quad\"\ndraw-indexed-indirect = { buffer = \"args\", offset = 4 }",
            format!("scene.toml:{}:25: draw-indexed-indirect: offset 4 of buffer `args` (20 bytes) must be a multiple of 4 with 20 bytes after it", line + 1),
        ),
        (
            "counts",
            "mesh = \"quad\"\ninstances = 2\ndraw-indexed-indirect = { buffer = \"args\" }",
            format!("scene.toml:{}:13: draw-indexed-indirect gives the counts: no `instances`", line + 1),
        ),
        (
            "few-instances",
            "mesh = \"quad\"\ninstances = 3",
            format!("scene.toml:{}:19: instance-buffer `instances` holds 2 elements of 16 bytes, fewer than the draw's 3 instances", line - 1),
        ),
    ];
    for (test, draw, want) in cases {
        assert_eq!(err(test, draw), want, "{test}");
    }
}

/// The words of buffer `buffer` of a scene whose buffers are `buffers`
/// (TOML), loaded from `dir` (which may hold data files).
fn buffer_words(test: &str, buffers: &str, files: &[(&str, &[u8])]) -> Result<Vec<u32>, String> {
    let scene = format!(
        "{buffers}\n[targets.color]\nformat = \"rgba8unorm\"\n\n[[pass]]\ncolor = [{{ target = \"color\" }}]\n"
    );
    let dir = scratch(&format!("buffer-{test}"), &[("scene.toml", &scene)]);
    for (name, bytes) in files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let scene = Scene::load(&dir.join("scene.toml"), &SceneOptions::default()).map_err(|e| {
        e.to_string()
            .replace(&dir.join("scene.toml").display().to_string(), "scene.toml")
            .replace(&dir.display().to_string(), "DIR")
    })?;
    Ok(words(&scene.buffers["b"].bytes()))
}

#[test]
fn buffers_are_filled_by_formula_or_read_from_a_file() {
    let fill = |f: &str, size: u32| {
        buffer_words(f, &format!("[buffers.b]\nsize = {size}\nfill = {f}\n"), &[]).unwrap()
    };
    assert_eq!(
        fill("{ kind = \"constant-u32\", value = 7 }", 12),
        [7, 7, 7]
    );
    assert_eq!(
        fill("{ kind = \"constant-f32\", value = 1.5 }", 8),
        [1.5f32.to_bits(); 2]
    );
    assert_eq!(
        fill("{ kind = \"sequence-u32\", start = 10, step = 3 }", 16),
        [10, 13, 16, 19]
    );
    let random = fill(
        "{ kind = \"random-f32\", seed = 4, min = -2.0, max = 2.0 }",
        4096,
    );
    let values: Vec<f32> = random.iter().map(|&w| f32::from_bits(w)).collect();
    assert!(values.iter().all(|v| (-2.0..2.0).contains(v)), "in range");
    let mean = values.iter().sum::<f32>() / values.len() as f32;
    assert!(mean.abs() < 0.1, "uniform: mean {mean}");
    assert_eq!(
        random,
        fill(
            "{ kind = \"random-f32\", seed = 4, min = -2.0, max = 2.0 }",
            4096
        ),
        "the same every time"
    );
    assert_ne!(
        random,
        fill(
            "{ kind = \"random-f32\", seed = 5, min = -2.0, max = 2.0 }",
            4096
        )
    );
    let bytes: Vec<u8> = (1u32..=3).flat_map(|w| w.to_le_bytes()).collect();
    let from_file = buffer_words(
        "file",
        "[buffers.b]\nfile = \"data.bin\"\nsize = 16\n",
        &[("data.bin", &bytes)],
    );
    assert_eq!(from_file.unwrap(), [1, 2, 3, 0], "zero-padded to its size");

    let err = |test: &str, b: &str| buffer_words(test, b, &[("data.bin", &bytes)]).unwrap_err();
    assert_eq!(
        err(
            "fill-no-size",
            "[buffers.b]\nfill = { kind = \"random-u32\" }\n"
        ),
        "scene.toml:2:8: buffer `b`: `fill` needs a `size`"
    );
    assert_eq!(
        err(
            "fill-odd",
            "[buffers.b]\nsize = 6\nfill = { kind = \"random-u32\" }\n"
        ),
        "scene.toml:3:8: buffer `b`: `fill` writes words: size 6 must be a multiple of 4"
    );
    assert_eq!(
        err(
            "both",
            "[buffers.b]\nfields = [{ u32 = 1 }]\nfile = \"data.bin\"\n"
        ),
        "scene.toml:3:8: buffer `b`: `fields` or `file`, not both"
    );
    assert_eq!(
        err("small", "[buffers.b]\nfile = \"data.bin\"\nsize = 8\n"),
        "scene.toml: buffer `b`: size 8 is smaller than its 12 bytes of contents"
    );
    let missing = err("missing", "[buffers.b]\nfile = \"nope.bin\"\n");
    assert!(
        missing.starts_with("scene.toml:2:8: buffer `b`: cannot read DIR/nope.bin: "),
        "{missing}"
    );
    assert_eq!(
        err("huge", "[buffers.b]\nsize = 4294967296000\nfill = { kind = \"random-u32\" }\n"),
        "scene.toml:3:8: buffer `b`: its size is 4294967296000, beyond WebGPU's maxBufferSize of 268435456"
    );
}
