//! End-to-end tests of the first render pipeline slice: `render::draw` on
//! the shaders in `shaders/render/` (coverage, interpolation, flat
//! varyings, `discard`, warp-width independence) and `wgsim render`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::raster::coverage::rasterize_reference;
use wgsim_runtime::raster::setup::setup_triangle;
use wgsim_runtime::raster::{RasterState, SubpixelBits};
use wgsim_runtime::render::attachment::ColorAttachment;
use wgsim_runtime::render::fragment_processing::FragmentLayout;
use wgsim_runtime::render::{draw_bare, DrawReport, RenderOptions};
use wgsim_runtime::RuntimeError;
use wgsim_vm::bytecode::Program;
use wgsim_vm::exec::WIDTHS;

/// An `rgba8unorm` target, read back pixel by pixel.
#[derive(PartialEq, Debug)]
struct Target(ColorAttachment);

impl Target {
    fn new(w: u32, h: u32) -> Target {
        Target(ColorAttachment::new(wgpu_types::TextureFormat::Rgba8Unorm, w, h, 1).unwrap())
    }

    fn filled(w: u32, h: u32, rgba: [u8; 4]) -> Target {
        let mut t = Target::new(w, h);
        t.0.clear(rgba.map(|c| c as f64 / 255.0));
        t
    }

    fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        self.0.texel(x, y, 0).unwrap().try_into().unwrap()
    }

    fn pixels(&self) -> &[u8] {
        self.0.bytes()
    }
}

fn draw(
    vs: &Program,
    fs: &Program,
    vertices: u32,
    target: &mut Target,
    options: &RenderOptions,
) -> Result<DrawReport, RuntimeError> {
    draw_bare(vs, fs, vertices, &mut target.0, options)
}

fn shader_file(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("shaders/render")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn programs(source: &str) -> (Program, Program) {
    let module = ShaderModule::parse("test.wgsl", source).unwrap_or_else(|d| panic!("{d}"));
    let o = CompileOptions::default();
    let vs = compile(&module, Some("vs"), &o).unwrap_or_else(|d| panic!("{d}"));
    let fs = compile(&module, Some("fs"), &o).unwrap_or_else(|d| panic!("{d}"));
    (vs, fs)
}

fn try_render(
    source: &str,
    vertices: u32,
    target: &mut Target,
    warp_size: usize,
) -> Result<DrawReport, RuntimeError> {
    let (vs, fs) = programs(source);
    let options = RenderOptions {
        warp_size,
        ..RenderOptions::default()
    };
    draw(&vs, &fs, vertices, target, &options)
}

fn render(source: &str, vertices: u32, w: u32, h: u32, warp_size: usize) -> (Target, DrawReport) {
    let mut target = Target::new(w, h);
    let report =
        try_render(source, vertices, &mut target, warp_size).unwrap_or_else(|e| panic!("{e}"));
    (target, report)
}

/// The triangle of `triangle.wgsl` in window coordinates of a `size` x
/// `size` target (NDC y up, window y down).
fn triangle_window(size: u32) -> [[f32; 2]; 3] {
    let s = size as f32;
    [[0.0, 0.75], [-0.75, -0.75], [0.75, -0.75]]
        .map(|[x, y]: [f32; 2]| [(x + 1.0) * 0.5 * s, (1.0 - y) * 0.5 * s])
}

#[test]
fn triangle_coverage_matches_the_rasterizer_and_colours_interpolate() {
    let (target, report) = render(&shader_file("triangle.wgsl"), 3, 64, 64, 32);
    for (x, y) in [(0, 0), (63, 0), (0, 63), (63, 63), (5, 40), (58, 40)] {
        assert_eq!(target.pixel(x, y), [0, 0, 0, 0], "({x}, {y})");
    }
    // Coverage: the brute-force edge test of the same window triangle.
    let state = RasterState::new(64, 64, 1, SubpixelBits::LAVAPIPE).unwrap();
    let setup = setup_triangle(triangle_window(64), &state).unwrap();
    let mut expected = vec![false; 64 * 64];
    rasterize_reference(
        &setup.edges,
        state.region().unwrap(),
        state.pattern(),
        |q| {
            for i in 0..4 {
                if q.masks[i] != 0 {
                    let (x, y) = q.pixel(i);
                    expected[(y * 64 + x) as usize] = true;
                }
            }
        },
    );
    let covered: Vec<bool> = (0..64 * 64)
        .map(|i| target.pixel(i % 64, i / 64)[3] != 0)
        .collect();
    let n = expected.iter().filter(|&&c| c).count();
    assert!(n > 500, "{n}");
    assert_eq!(covered, expected);
    assert_eq!(report.fragments, n as u64);
    assert_eq!(report.samples_written, n as u64);
    assert_eq!(
        (report.vertices, report.primitives, report.rasterized),
        (3, 1, 1)
    );
    // Every covered pixel is opaque and a convex combination of red,
    // green and blue: the channels sum to 255 (each rounded once).
    for y in 0..64 {
        for x in 0..64 {
            let [r, g, b, a] = target.pixel(x, y);
            if a != 0 {
                assert_eq!(a, 255);
                let sum = r as i32 + g as i32 + b as i32;
                assert!((254..=256).contains(&sum), "({x}, {y}): {r} {g} {b}");
            }
        }
    }
    // The centroid, window (32, 40), is the common corner of four pixels
    // whose centres are symmetric around it; colour is affine in screen
    // space here (w = 1), so their average is the centroid's colour, a
    // third of each primary.
    let mut avg = [0f32; 3];
    for (x, y) in [(31, 39), (32, 39), (31, 40), (32, 40)] {
        let p = target.pixel(x, y);
        for c in 0..3 {
            avg[c] += p[c] as f32 / 4.0;
        }
    }
    for (c, v) in avg.iter().enumerate() {
        assert!((v - 255.0 / 3.0).abs() <= 1.0, "channel {c}: {v}");
    }
    // The vertices' own colours near them.
    let top = target.pixel(32, 12);
    assert!(top[0] > 200 && top[1] < 40 && top[2] < 40, "{top:?}");
}

#[test]
fn every_warp_width_gives_the_same_bytes() {
    let overlapping = "
struct V { @builtin(position) p: vec4<f32>, @location(0) c: vec4<f32>, @location(1) @interpolate(flat) id: u32 }
@vertex fn vs(@builtin(vertex_index) i: u32) -> V {
    let t = f32(i / 3u);
    let k = f32(i % 3u);
    let a = t * 0.7 + k * 2.0944;
    let w = 1.0 + 0.3 * k;
    return V(vec4<f32>((0.2 * t - 0.5 + 0.6 * cos(a)) * w, (0.6 * sin(a)) * w, 0.5, w),
             vec4<f32>(k * 0.5, 1.0 - k * 0.4, t * 0.1, 1.0), i / 3u);
}
@fragment fn fs(in: V) -> @location(0) vec4<f32> {
    if ((in.id & 1u) == 1u && in.c.x > 0.6) { discard; }
    return vec4<f32>(in.c.xyz, f32(in.id) * 0.1 + in.p.z);
}";
    let cases = [
        (shader_file("triangle.wgsl"), 3, 61, 47),
        (shader_file("fullscreen.wgsl"), 6, 33, 30),
        (shader_file("dissolve.wgsl"), 3, 40, 40),
        (overlapping.to_string(), 31, 64, 48),
    ];
    for (source, vertices, w, h) in &cases {
        let (reference, r0) = render(source, *vertices, *w, *h, 1);
        assert!(r0.samples_written > 0);
        if *vertices == 31 {
            // The overlapping case does exercise overdraw and discard.
            let drawn = reference
                .pixels()
                .chunks(4)
                .filter(|p| p != &[0; 4])
                .count();
            assert!(
                r0.samples_written > drawn as u64,
                "{} <= {drawn}",
                r0.samples_written
            );
            assert!(r0.discarded > 0 && r0.primitives == 10);
        }
        for &width in &WIDTHS[1..] {
            let (target, report) = render(source, *vertices, *w, *h, width);
            assert!(
                target == reference,
                "warp size {width} differs ({vertices} vertices)"
            );
            assert_eq!(report.fragments, r0.fragments);
            assert_eq!(report.discarded, r0.discarded);
        }
    }
}

#[test]
fn a_full_screen_quad_covers_every_pixel_exactly_once() {
    for (w, h) in [(64, 64), (61, 47), (1, 1), (2, 3)] {
        let (target, report) = render(&shader_file("fullscreen.wgsl"), 6, w, h, 16);
        // Exactly once: as many fragments as pixels, and none missing.
        assert_eq!(report.fragments, u64::from(w * h), "{w}x{h}");
        assert_eq!(report.rasterized, 2);
        let mut counts = [0u32; 2];
        for y in 0..h {
            for x in 0..w {
                let p = target.pixel(x, y);
                assert_eq!(p[3], 255, "({x}, {y}) of {w}x{h}");
                match p {
                    [255, 128, 0, 255] => counts[0] += 1,
                    [0, 128, 255, 255] => counts[1] += 1,
                    other => panic!("({x}, {y}): {other:?}"),
                }
            }
        }
        if w * h >= 16 {
            // The diagonal splits the target: both flat colours appear.
            assert!(counts[0] > 0 && counts[1] > 0, "{counts:?}");
        }
    }
}

#[test]
fn later_triangles_win_even_when_they_share_a_warp() {
    // Twelve copies of one small triangle (a few quads each), so that with
    // wide warps several copies share a warp: the last one must win.
    let source = "
struct V { @builtin(position) p: vec4<f32>, @location(0) @interpolate(flat) id: u32 }
@vertex fn vs(@builtin(vertex_index) i: u32) -> V {
    var pos = array<vec2<f32>, 3>(vec2<f32>(-0.5, -0.5), vec2<f32>(0.5, -0.5), vec2<f32>(-0.5, 0.5));
    return V(vec4<f32>(pos[i % 3u], 0.0, 1.0), i / 3u);
}
@fragment fn fs(in: V) -> @location(0) vec4<f32> {
    return vec4<f32>(f32(in.id + 1u) / 255.0, 0.0, 0.0, 1.0);
}";
    for &width in &WIDTHS {
        let (target, report) = render(source, 36, 8, 8, width);
        assert_eq!(report.primitives, 12);
        let drawn: Vec<&[u8]> = target.pixels().chunks(4).filter(|p| p[3] != 0).collect();
        assert!(!drawn.is_empty());
        assert!(
            drawn.iter().all(|p| p == &[12, 0, 0, 255]),
            "warp size {width}: {drawn:?}"
        );
    }
}

#[test]
fn discard_leaves_pixels_untouched() {
    let mut target = Target::filled(32, 32, [10, 20, 30, 40]);
    let report = try_render(&shader_file("dissolve.wgsl"), 3, &mut target, 32).unwrap();
    assert_eq!(report.fragments, 32 * 32);
    assert_eq!(report.discarded, 32 * 32 / 2);
    assert_eq!(report.samples_written, 32 * 32 / 2);
    for y in 0..32 {
        for x in 0..32 {
            let p = target.pixel(x, y);
            if (x / 4 + y / 4) % 2 == 1 {
                assert_eq!(p, [10, 20, 30, 40], "({x}, {y}) was discarded");
            } else {
                assert_eq!(p[3], 255, "({x}, {y}) was written");
            }
        }
    }
}

#[test]
fn fragment_position_is_the_pixel_centre_depth_and_one_over_w() {
    // Clip w = 2 everywhere: NDC z = 0.25, fragment position.w = 1/2.
    let source = "
@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    var pos = array<vec2<f32>, 3>(vec2<f32>(-1.0, -1.0), vec2<f32>(3.0, -1.0), vec2<f32>(-1.0, 3.0));
    return vec4<f32>(pos[i] * 2.0, 0.5, 2.0);
}
@fragment fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(p.z, p.w, fract(p.x) + fract(p.y), (p.x + 8.0 * p.y) / 255.0);
}";
    let (target, _) = render(source, 3, 8, 8, 8);
    for y in 0..8 {
        for x in 0..8 {
            // (x + 0.5) + 8 (y + 0.5) = x + 8y + 4.5, rounded up.
            let a = (x + 8 * y + 5) as u8;
            assert_eq!(target.pixel(x, y), [64, 128, 255, a], "({x}, {y})");
        }
    }
}

#[test]
fn perspective_varyings_are_perspective_correct_and_linear_ones_are_not() {
    // The varying is each vertex's clip w; perspective-correct, it
    // interpolates to exactly 1 / position.w, the interpolated 1/w.
    let source = "
struct V { @builtin(position) p: vec4<f32>, @location(0) w: f32, @location(1) @interpolate(linear) lw: f32 }
@vertex fn vs(@builtin(vertex_index) i: u32) -> V {
    var pos = array<vec3<f32>, 3>(vec3<f32>(-1.0, -1.0, 1.0), vec3<f32>(1.0, -1.0, 4.0), vec3<f32>(-1.0, 1.0, 2.0));
    let c = pos[i];
    return V(vec4<f32>(c.xy * c.z, 0.5, c.z), c.z, c.z);
}
@fragment fn fs(in: V) -> @location(0) vec4<f32> {
    return vec4<f32>(abs(in.w * in.p.w - 1.0) * 100.0, abs(in.lw * in.p.w - 1.0), 0.0, 1.0);
}";
    let (target, report) = render(source, 3, 32, 32, 16);
    assert!(report.fragments > 400);
    let mut linear_off = 0;
    for y in 0..32 {
        for x in 0..32 {
            let [r, g, _, a] = target.pixel(x, y);
            if a != 0 {
                assert_eq!(r, 0, "({x}, {y}): perspective error {r}/25500");
                linear_off += u32::from(g > 10);
            }
        }
    }
    assert!(linear_off > 100, "{linear_off}");
}

#[test]
fn flat_varyings_take_the_provoking_vertex() {
    // Each vertex of one triangle gives another flat value; the first wins.
    let source = "
struct V { @builtin(position) p: vec4<f32>, @location(0) @interpolate(flat) v: u32 }
@vertex fn vs(@builtin(vertex_index) i: u32) -> V {
    var pos = array<vec2<f32>, 3>(vec2<f32>(-1.0, -1.0), vec2<f32>(3.0, -1.0), vec2<f32>(-1.0, 3.0));
    return V(vec4<f32>(pos[i], 0.0, 1.0), 100u + 50u * i);
}
@fragment fn fs(in: V) -> @location(0) vec4<f32> {
    return vec4<f32>(f32(in.v) / 255.0, 0.0, 0.0, 1.0);
}";
    let (target, _) = render(source, 3, 8, 8, 4);
    for y in 0..8 {
        for x in 0..8 {
            assert_eq!(target.pixel(x, y), [100, 0, 0, 255]);
        }
    }
}

#[test]
fn only_varyings_the_fragment_shader_reads_are_interpolated() {
    let source = "
struct V { @builtin(position) p: vec4<f32>, @location(0) a: vec4<f32>, @location(1) b: vec2<f32> }
@vertex fn vs(@builtin(vertex_index) i: u32) -> V {
    return V(vec4<f32>(f32(i), 0.0, 0.0, 1.0), vec4<f32>(1.0), vec2<f32>(2.0));
}
@fragment fn fs(in: V) -> @location(0) vec4<f32> {
    return vec4<f32>(in.a.y, in.a.w, 0.0, 1.0);
}";
    let (vs, fs) = programs(source);
    let layout = FragmentLayout::new(&vs, Some(&fs)).unwrap();
    assert_eq!(layout.smooth.len(), 2, "{layout:?}");
    assert!(layout.flat.is_empty());
    assert_eq!(layout.smooth[0].fragment_reg, fs.inputs[1].first.offset(1));
}

#[test]
fn clipping_drops_triangles_outside_and_cuts_those_through_the_near_plane() {
    let source = "
@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    var pos = array<vec4<f32>, 6>(
        vec4<f32>(2.0, 2.0, 0.5, 1.0), vec4<f32>(3.0, 2.0, 0.5, 1.0), vec4<f32>(2.0, 3.0, 0.5, 1.0),
        vec4<f32>(-1.0, -1.0, 0.5, 1.0), vec4<f32>(1.0, -1.0, 0.5, 1.0), vec4<f32>(0.0, 1.0, -1.5, -0.5));
    return pos[i];
}
@fragment fn fs() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }";
    let (target, report) = render(source, 6, 16, 16, 8);
    assert_eq!(
        (report.primitives, report.clip_rejected, report.clipped),
        (2, 1, 1)
    );
    let drawn = target.pixels().chunks(4).filter(|p| p == &[255; 4]).count();
    assert!(
        drawn > 0 && (drawn as u64) == report.samples_written,
        "{drawn}"
    );
    // Only the visible part, below the cut at a quarter of the way up.
    assert!((0..16).all(|x| target.pixel(x, 0) == [0; 4]));
}

#[test]
fn a_trailing_incomplete_triangle_is_dropped() {
    let (target, report) = render(&shader_file("triangle.wgsl"), 2, 16, 16, 8);
    assert_eq!(report.vertices, 2);
    assert_eq!(report.primitives, 0);
    assert!(target.pixels().iter().all(|&b| b == 0));
    let (_, report) = render(&shader_file("fullscreen.wgsl"), 8, 16, 16, 8);
    assert_eq!(report.primitives, 2);
    assert_eq!(report.fragments, 256);
}

#[test]
fn bad_pipelines_are_errors_naming_the_place() {
    let mut target = Target::new(8, 8);
    let missing = "
@vertex fn vs() -> @builtin(position) vec4<f32> { return vec4<f32>(0.0, 0.0, 0.0, 1.0); }
@fragment fn fs(@location(2) c: vec4<f32>) -> @location(0) vec4<f32> { return c; }";
    let e = try_render(missing, 3, &mut target, 4)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`fs`") && e.contains("@location(2)") && e.contains("`vs`"),
        "{e}"
    );
    let bound = "
@group(0) @binding(1) var<uniform> u: vec4<f32>;
@vertex fn vs() -> @builtin(position) vec4<f32> { return vec4<f32>(0.0, 0.0, 0.0, 1.0); }
@fragment fn fs() -> @location(0) vec4<f32> { return u; }";
    let e = try_render(bound, 3, &mut target, 4)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("@group(0) @binding(1)") && e.contains("`fs`"),
        "{e}"
    );
    let (vs, fs) = programs(missing);
    let e = draw(&fs, &vs, 3, &mut target, &RenderOptions::default()).unwrap_err();
    assert!(matches!(e, RuntimeError::ExpectedStage { .. }), "{e}");
}

// ---- the command line -------------------------------------------------

fn wgsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wgsim"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run wgsim")
}

fn scratch_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("render");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A failed run with a one-line `error:` message containing `needle`.
fn assert_one_line_error(o: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "succeeded: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.starts_with("error: ") && err.contains(needle), "{err}");
}

#[test]
fn cli_render_writes_a_png_of_the_size_asked() {
    let out = scratch_dir().join("t.png");
    let _ = std::fs::remove_file(&out);
    let o = wgsim(&[
        "render",
        "shaders/render/triangle.wgsl",
        "-o",
        out.to_str().unwrap(),
        "--size",
        "32x32",
        "--stats",
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains(out.to_str().unwrap()), "{stdout}");
    assert!(
        stdout.contains("fragment processing") && stdout.contains("SIMD efficiency"),
        "{stdout}"
    );
    let image = image::open(&out).unwrap().to_rgba8();
    assert_eq!(image.dimensions(), (32, 32));
    assert_eq!(image.get_pixel(0, 0).0, [0, 0, 0, 0]);
    assert_eq!(image.get_pixel(16, 20).0[3], 255);
    // The same bytes as the library draws.
    let (target, _) = render(&shader_file("triangle.wgsl"), 3, 32, 32, 32);
    assert_eq!(image.as_raw().as_slice(), target.pixels());
}

#[test]
fn cli_render_rejects_bad_input_with_one_line() {
    let dir = scratch_dir();
    let out = dir.join("bad.png");
    let out = out.to_str().unwrap();
    for size in ["0x5", "32", "axb", "32x-1", "99999x2"] {
        let o = wgsim(&[
            "render",
            "shaders/render/triangle.wgsl",
            "--size",
            size,
            "-o",
            out,
        ]);
        assert_one_line_error(&o, "--size");
    }
    let no_fragment = dir.join("no_fragment.wgsl");
    std::fs::write(
        &no_fragment,
        "@vertex fn vs() -> @builtin(position) vec4<f32> { return vec4<f32>(0.0); }\n",
    )
    .unwrap();
    let o = wgsim(&["render", no_fragment.to_str().unwrap(), "-o", out]);
    assert_one_line_error(&o, "no @fragment entry point");
    let bound = dir.join("bound.wgsl");
    std::fs::write(
        &bound,
        "@group(1) @binding(0) var<uniform> c: vec4<f32>;\n\
         @vertex fn vs() -> @builtin(position) vec4<f32> { return vec4<f32>(0.0); }\n\
         @fragment fn fs() -> @location(0) vec4<f32> { return c; }\n",
    )
    .unwrap();
    let o = wgsim(&["render", bound.to_str().unwrap(), "-o", out]);
    assert_one_line_error(&o, "@group(1) @binding(0)");
    let o = wgsim(&[
        "render",
        "shaders/render/triangle.wgsl",
        "-o",
        dir.join("no/such/dir/t.png").to_str().unwrap(),
    ]);
    assert_one_line_error(&o, "cannot write");
    let o = wgsim(&[
        "render",
        "shaders/render/triangle.wgsl",
        "--warp-size",
        "3",
        "-o",
        out,
    ]);
    assert_one_line_error(&o, "--warp-size");
    let o = wgsim(&[
        "render",
        "shaders/render/triangle.wgsl",
        "--vertices",
        "99999999",
        "-o",
        out,
    ]);
    assert_one_line_error(&o, "--vertices");
    let two = dir.join("two_fragments.wgsl");
    std::fs::write(
        &two,
        "@vertex fn vs() -> @builtin(position) vec4<f32> { return vec4<f32>(0.0); }\n\
         @fragment fn a() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }\n\
         @fragment fn b() -> @location(0) vec4<f32> { return vec4<f32>(0.5); }\n",
    )
    .unwrap();
    let o = wgsim(&["render", two.to_str().unwrap(), "-o", out]);
    assert_one_line_error(&o, "--fragment-entry");
    let o = wgsim(&[
        "render",
        two.to_str().unwrap(),
        "--fragment-entry",
        "b",
        "-o",
        out,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn f16_varyings_and_colour_outputs_round_to_f16_and_reach_the_target() {
    // WebGPU allows an f16 colour output for a float target (wgpu 30
    // refuses it; wgsim takes it). The varying is interpolated in f32 and
    // rounded to f16 when the fragment shader reads it.
    let source = "
enable f16;
struct V {
    @builtin(position) p: vec4<f32>,
    @location(0) @interpolate(flat) c: vec4<f16>,
}
@vertex fn vs(@builtin(vertex_index) i: u32) -> V {
    let x = f32(i & 1u) * 4.0 - 1.0;
    let y = f32(i >> 1u) * 4.0 - 1.0;
    return V(vec4<f32>(x, y, 0.0, 1.0), vec4<f16>(0.5h, 0.25h, 1.0h / 3.0h, 1.0h));
}
@fragment fn fs(in: V) -> @location(0) vec4<f16> {
    return in.c * 2.0h - vec4<f16>(0.0h, 0.0h, 0.0h, 1.0h);
}
";
    let (target, report) = render(source, 3, 4, 4, 32);
    assert_eq!(report.fragments, 16);
    // (1.0, 0.5, 2 * f16(1/3), 1.0) in unorm8.
    let b = (half::f16::from_f32(1.0 / 3.0).to_f32() * 2.0 * 255.0).round() as u8;
    for y in 0..4 {
        for x in 0..4 {
            assert_eq!(target.pixel(x, y), [255, 128, b, 255], "({x}, {y})");
        }
    }
}

#[test]
fn a_colour_output_of_the_wrong_scalar_type_is_an_error() {
    let source = "
@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    return vec4<f32>(f32(i & 1u) * 4.0 - 1.0, f32(i >> 1u) * 4.0 - 1.0, 0.0, 1.0);
}
@fragment fn fs() -> @location(0) vec4<u32> { return vec4<u32>(7u); }
";
    let mut target = Target::new(4, 4);
    let err = try_render(source, 3, &mut target, 32)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("colour target 0 (Rgba8Unorm) takes f32 or f16 values")
            && err.contains("output is u32"),
        "{err}"
    );
    assert!(target.pixels().iter().all(|&b| b == 0), "nothing is drawn");
}
