//! Depth and stencil families: every depth compare function with and
//! without writes, and every stencil operation on pass, fail and
//! depth-fail, front and back faces, masks and reference values.

use super::case::*;
use super::scene_text::*;
use crate::compare::Tolerance;
use std::fmt::Write as _;

/// Every depth compare function, with and without depth writes.
pub(super) fn depth() -> RenderFamily {
    let mut cases = Vec::new();
    // A flat triangle at 0.5 first, then a sloped one (0.1 to 0.9, so it
    // cuts through) and a flat one exactly at 0.5 (equal depths).
    let first = [
        v(2.0, 2.0).z(0.5).color([0.5, 0.0, 0.0]),
        v(62.0, 2.0).z(0.5).color([0.5, 0.0, 0.0]),
        v(2.0, 62.0).z(0.5).color([0.5, 0.0, 0.0]),
    ];
    let second = [
        v(6.0, 10.0).z(0.1).color([0.0, 0.5, 0.0]),
        v(60.0, 30.0).z(0.9).color([0.0, 0.5, 0.0]),
        v(16.0, 60.0).z(0.6).color([0.0, 0.5, 0.0]),
        v(30.0, 4.0).z(0.5).color([0.0, 0.0, 0.5]),
        v(60.0, 4.0).z(0.5).color([0.0, 0.0, 0.5]),
        v(45.0, 40.0).z(0.5).color([0.0, 0.0, 0.5]),
    ];
    let targets = [("color", "rgba8unorm"), ("depth", "depth32float")];
    for compare in COMPARES {
        for write in [true, false] {
            let mut s = mesh("a", &first, None) + &mesh("b", &second, None);
            let _ = writeln!(
                s,
                "[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\
                 depth = {{ target = \"depth\", clear = 0.7 }}\n\n\
                 [[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"a\"\ndepth-compare = \"always\"\n\n\
                 [[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"b\"\nblend = \"additive\"\n\
                 depth-compare = \"{compare}\"\ndepth-write = {write}\n"
            );
            let name = format!("{compare}{}", if write { "" } else { "-no-write" });
            cases.push(case(name, scene("depth", &targets, &s), EXACT));
        }
    }
    // Depth bias: a constant and a slope-scaled bias on a sloped
    // triangle, tested against an equal-depth one.
    for (label, bias) in [
        ("constant", "{ constant = 1000 }"),
        ("slope", "{ slope-scale = 2.0 }"),
        (
            "clamped",
            "{ constant = 100000, slope-scale = 1.0, clamp = 0.01 }",
        ),
    ] {
        let mut s = mesh("a", &second[..3], None);
        let _ = writeln!(
            s,
            "[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\
             depth = {{ target = \"depth\", clear = 1.0 }}\n\n\
             [[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"a\"\ndepth-compare = \"always\"\n\
             depth-bias = {bias}\n"
        );
        cases.push(case(
            format!("bias-{label}"),
            scene("depth bias", &targets, &s),
            Tolerance {
                max_channel: 1e-6,
                max_fraction_over: 0.0,
                why: "depth bias: Vulkan's r (minimum resolvable difference) for a float depth buffer is 2^(e-23) of the primitive's largest exponent; the slope is measured from the snapped vertices; a few ULP of depth",
            },
        ));
    }
    RenderFamily {
        name: "depth",
        covers: "all 8 compare functions (with and without depth writes, equal depths), depth bias (constant, slope, clamp); depth32float compared",
        tolerance: "exact (bias: 1e-6)",
        cases,
    }
}

pub(super) const STENCIL_OPS: [&str; 8] = [
    "keep",
    "zero",
    "replace",
    "invert",
    "increment-clamp",
    "decrement-clamp",
    "increment-wrap",
    "decrement-wrap",
];

/// Values the stencil visualisation distinguishes: `(value, colour)`.
pub(super) const STENCIL_VALUES: [u32; 14] =
    [0, 1, 2, 3, 4, 5, 6, 7, 0x0c, 0x13, 0xf3, 0xfc, 0xfe, 0xff];

/// Stencil: every operation on pass, fail and depth-fail, front and back
/// faces, read and write masks, reference values.
pub(super) fn stencil() -> RenderFamily {
    let mut cases = Vec::new();
    let tri_ccw = [v(4.0, 4.0), v(4.0, 50.0), v(44.0, 20.0)];
    let tri_cw = [v(20.0, 30.0), v(60.0, 60.0), v(60.0, 14.0)];
    let mut shapes = mesh("ccw", &tri_ccw, None);
    shapes += &mesh("cw", &tri_cw, None);
    shapes += &fullscreen("full", 0.5, [1.0, 1.0, 1.0]);
    // A stencil scene: clear stencil to `clear`, run `draws` (colour
    // writes off), then one full-screen draw per value in
    // STENCIL_VALUES with `equal` and that reference, writing a colour
    // that encodes the value.
    let stencil_scene = |clear: u32, depth_clear: f32, draws: &[String]| {
        let mut s = shapes.clone();
        let _ = writeln!(
            s,
            "[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\
             depth = {{ target = \"ds\", clear = {}, stencil-clear = {clear} }}\n",
            num(depth_clear)
        );
        for d in draws {
            let _ = writeln!(
                s,
                "[[pass.draw]]\nshader = \"basic.wgsl\"\nwrite-mask = \"\"\n{d}"
            );
        }
        for (i, value) in STENCIL_VALUES.iter().enumerate() {
            let k = (i + 1) as f64 / 16.0;
            let _ = writeln!(
                s,
                "[[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"full\"\n\
                 overrides = {{ red = {k}, green = {}, blue = 0.5 }}\n\
                 stencil = {{ front = {{ compare = \"equal\" }}, reference = {value} }}\n",
                1.0 - k
            );
        }
        scene(
            "stencil",
            &[("color", "rgba8unorm"), ("ds", "depth24plus-stencil8")],
            &s,
        )
    };
    let both = "mesh = \"ccw\"\n";
    for op in STENCIL_OPS {
        for clear in [3u32, 0, 255] {
            if clear != 3 && !op.contains("crement") {
                continue;
            }
            // Each op applied by two overlapping draws (so increments
            // accumulate where they overlap).
            let d = format!(
                "{both}stencil = {{ front = {{ compare = \"always\", pass = \"{op}\" }}, reference = 5 }}\n"
            );
            let d2 = format!(
                "mesh = \"cw\"\nstencil = {{ front = {{ compare = \"always\", pass = \"{op}\" }}, back = {{ compare = \"always\", pass = \"{op}\" }}, reference = 5 }}\n"
            );
            cases.push(case(
                format!("pass-{op}-from-{clear}"),
                stencil_scene(clear, 1.0, &[d, d2]),
                EXACT,
            ));
        }
        let d = format!(
            "{both}stencil = {{ front = {{ compare = \"never\", fail = \"{op}\", pass = \"zero\" }}, reference = 5 }}\n"
        );
        cases.push(case(
            format!("fail-{op}"),
            stencil_scene(3, 1.0, &[d]),
            EXACT,
        ));
        // The depth test fails (depth cleared to 0, `less`).
        let d = format!(
            "{both}depth-compare = \"less\"\nstencil = {{ front = {{ compare = \"always\", depth-fail = \"{op}\", pass = \"zero\" }}, reference = 5 }}\n"
        );
        cases.push(case(
            format!("depth-fail-{op}"),
            stencil_scene(3, 0.0, &[d]),
            EXACT,
        ));
    }
    // Front and back faces with different operations.
    for (front_face, label) in [("ccw", "front-ccw"), ("cw", "front-cw")] {
        let st = "stencil = { front = { compare = \"always\", pass = \"increment-clamp\" }, back = { compare = \"always\", pass = \"invert\" }, reference = 5 }";
        let d1 = format!("mesh = \"ccw\"\nfront-face = \"{front_face}\"\n{st}\n");
        let d2 = format!("mesh = \"cw\"\nfront-face = \"{front_face}\"\n{st}\n");
        cases.push(case(
            format!("faces-{label}"),
            stencil_scene(3, 1.0, &[d1, d2]),
            EXACT,
        ));
    }
    // Masks and references.
    for (label, st) in [
        (
            "write-mask-0f-invert",
            "{ front = { compare = \"always\", pass = \"invert\" }, write-mask = 15 }",
        ),
        (
            "write-mask-f0-replace",
            "{ front = { compare = \"always\", pass = \"replace\" }, reference = 255, write-mask = 240 }",
        ),
        (
            "read-mask-equal",
            "{ front = { compare = \"equal\", pass = \"increment-clamp\" }, reference = 19, read-mask = 15 }",
        ),
        (
            "read-mask-not-equal",
            "{ front = { compare = \"equal\", pass = \"increment-clamp\" }, reference = 19, read-mask = 31 }",
        ),
        (
            "reference-less",
            "{ front = { compare = \"less\", pass = \"replace\" }, reference = 2 }",
        ),
        (
            "reference-greater",
            "{ front = { compare = \"greater\", pass = \"replace\", fail = \"zero\" }, reference = 2 }",
        ),
        (
            "reference-greater-equal",
            "{ front = { compare = \"greater-equal\", pass = \"decrement-clamp\" }, reference = 3 }",
        ),
        (
            "reference-not-equal",
            "{ front = { compare = \"not-equal\", pass = \"replace\", fail = \"increment-wrap\" }, reference = 6 }",
        ),
    ] {
        let d = format!("{both}stencil = {st}\n");
        cases.push(case(label, stencil_scene(3, 1.0, &[d]), EXACT));
    }
    RenderFamily {
        name: "stencil",
        covers: "all 8 operations on pass (from 3, 0, 255), fail and depth-fail; front/back faces; read and write masks; reference with each kind of compare",
        tolerance: "exact (colour targets; the stencil aspect through its effect)",
        cases,
    }
}
