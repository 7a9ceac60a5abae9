//! Colour output families: every blend factor and operation (into
//! rgba8unorm and rgba16float), colour write masks, and every colour
//! format the scene format supports.

use super::case::*;
use super::scene_text::*;
use crate::compare::Tolerance;
use std::fmt::Write as _;

pub(super) const FACTORS: [&str; 13] = [
    "zero",
    "one",
    "src",
    "one-minus-src",
    "src-alpha",
    "one-minus-src-alpha",
    "dst",
    "one-minus-dst",
    "dst-alpha",
    "one-minus-dst-alpha",
    "src-alpha-saturated",
    "constant",
    "one-minus-constant",
];

/// Every blend factor (as source and as destination) and operation,
/// into rgba8unorm and rgba16float.
pub(super) fn blending() -> RenderFamily {
    let mut cases = Vec::new();
    let background = [
        v(0.0, 0.0).color([0.9, 0.1, 0.2]).alpha(0.2),
        v(64.0, 0.0).color([0.1, 0.8, 0.3]).alpha(0.9),
        v(0.0, 64.0).color([0.2, 0.3, 0.7]).alpha(0.5),
        v(64.0, 0.0).color([0.1, 0.8, 0.3]).alpha(0.9),
        v(64.0, 64.0).color([0.6, 0.6, 0.1]).alpha(0.0),
        v(0.0, 64.0).color([0.2, 0.3, 0.7]).alpha(0.5),
    ];
    let top = [
        v(4.0, 6.0).color([1.0, 0.5, 0.0]).alpha(0.8),
        v(60.0, 12.0).color([0.0, 0.7, 0.9]).alpha(0.3),
        v(20.0, 60.0).color([0.6, 0.2, 1.0]).alpha(0.55),
    ];
    let meshes = mesh("bg", &background, None) + &mesh("top", &top, None);
    let blended = |format: &str, blend: String| {
        let mut s = meshes.clone();
        let _ = writeln!(
            s,
            "[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\n\
             [[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"bg\"\n\n\
             [[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"top\"\nblend = {blend}\n\
             blend-constant = [0.3, 0.55, 0.7, 0.4]\n"
        );
        scene("blend", &[("color", format)], &s)
    };
    for (format, tol) in [("rgba8unorm", BLEND), ("rgba16float", BLEND_F16)] {
        let short = if format == "rgba8unorm" {
            "unorm8"
        } else {
            "f16"
        };
        for f in FACTORS {
            for (role, b) in [
                (
                    "src",
                    format!("{{ color = {{ src = \"{f}\", dst = \"one-minus-src-alpha\" }}, alpha = {{ src = \"{f}\", dst = \"one-minus-src-alpha\" }} }}"),
                ),
                (
                    "dst",
                    format!("{{ color = {{ src = \"src-alpha\", dst = \"{f}\" }}, alpha = {{ src = \"one\", dst = \"{f}\" }} }}"),
                ),
            ] {
                cases.push(case(
                    format!("{short}-{role}-{f}"),
                    blended(format, b),
                    tol,
                ));
            }
        }
        for op in ["add", "subtract", "reverse-subtract", "min", "max"] {
            let (src, dst) = if op == "min" || op == "max" {
                ("one", "one")
            } else {
                ("src-alpha", "one-minus-dst-alpha")
            };
            let b = format!(
                "{{ color = {{ src = \"{src}\", dst = \"{dst}\", operation = \"{op}\" }}, alpha = {{ src = \"{src}\", dst = \"{dst}\", operation = \"{op}\" }} }}"
            );
            cases.push(case(format!("{short}-op-{op}"), blended(format, b), tol));
        }
    }
    // Narrowing the rgba16float differences: constant colours (no
    // interpolation differences), dyadic (every product exact in f16) and
    // decimal (products rounded).
    for (label, bg, bg_alpha, top, top_alpha) in [
        (
            "dyadic",
            [0.5, 0.25, 0.75],
            0.625,
            [0.875, 0.375, 0.125],
            0.3125,
        ),
        ("decimal", [0.7, 0.3, 0.9], 0.45, [0.35, 0.85, 0.6], 0.65),
    ] {
        let flat_bg = mesh(
            "bg",
            &[
                v(0.0, 0.0).color(bg).alpha(bg_alpha),
                v(64.0, 0.0).color(bg).alpha(bg_alpha),
                v(0.0, 64.0).color(bg).alpha(bg_alpha),
                v(64.0, 0.0).color(bg).alpha(bg_alpha),
                v(64.0, 64.0).color(bg).alpha(bg_alpha),
                v(0.0, 64.0).color(bg).alpha(bg_alpha),
            ],
            None,
        );
        let flat_top = mesh(
            "top",
            &[
                v(4.0, 6.0).color(top).alpha(top_alpha),
                v(60.0, 12.0).color(top).alpha(top_alpha),
                v(20.0, 60.0).color(top).alpha(top_alpha),
            ],
            None,
        );
        for f in ["dst", "dst-alpha", "src", "constant"] {
            let mut sc = flat_bg.clone() + &flat_top;
            let _ = writeln!(
                sc,
                "[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\n\
                 [[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"bg\"\n\n\
                 [[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"top\"\n\
                 blend = {{ color = {{ src = \"src-alpha\", dst = \"{f}\" }}, alpha = {{ src = \"one\", dst = \"{f}\" }} }}\n\
                 blend-constant = [0.3, 0.55, 0.7, 0.4]\n"
            );
            cases.push(case(
                format!("f16-constant-{label}-dst-{f}"),
                scene("blend", &[("color", "rgba16float")], &sc),
                BLEND_F16,
            ));
        }
    }
    // sRGB targets: blending happens on linear values.
    for preset in ["alpha", "premultiplied", "additive"] {
        cases.push(case(
            format!("srgb-{preset}"),
            blended("rgba8unorm-srgb", format!("\"{preset}\"")),
            BLEND,
        ));
    }
    RenderFamily {
        name: "blending",
        covers: "all 13 factors as source and destination, all 5 operations, into rgba8unorm and rgba16float; presets into rgba8unorm-srgb",
        tolerance: "unorm8: 2 LSB (llvmpipe blends in 8-bit fixed point); rgba16float: 2^-9",
        cases,
    }
}

/// Colour write masks.
pub(super) fn write_masks() -> RenderFamily {
    let mut cases = Vec::new();
    let bg = fullscreen("bg", 0.0, [0.2, 0.4, 0.6]);
    // Channels on whole multiples of 1/255 (see CODED).
    let c = [200.0 / 255.0, 150.0 / 255.0, 100.0 / 255.0];
    let a = 50.0 / 255.0;
    let top = mesh(
        "top",
        &[
            v(4.0, 4.0).color(c).alpha(a),
            v(60.0, 10.0).color(c).alpha(a),
            v(10.0, 60.0).color(c).alpha(a),
        ],
        None,
    );
    for mask in ["", "r", "g", "b", "a", "rg", "ba", "rgb", "rgba"] {
        let s = one_pass(
            "write mask",
            &(bg.clone() + &top),
            "",
            &[
                "shader = \"basic.wgsl\"\nmesh = \"bg\"\noverrides = { alpha = 0.8 }\n".into(),
                format!("shader = \"basic.wgsl\"\nmesh = \"top\"\nwrite-mask = \"{mask}\"\n"),
            ],
        );
        let label = if mask.is_empty() { "none" } else { mask };
        cases.push(case(format!("mask-{label}"), s, EXACT));
    }
    RenderFamily {
        name: "write-masks",
        covers: "colour write masks: none, each channel, pairs, rgb, all",
        tolerance: "exact",
        cases,
    }
}

/// Every colour format the scene format supports.
pub(super) fn formats() -> RenderFamily {
    let mut cases = Vec::new();
    let tri = mesh(
        "m",
        &[
            v(2.0, 2.0).color([1.0, 0.0, 0.25]).alpha(1.0),
            v(62.0, 8.0).color([0.0, 1.0, 0.5]).alpha(0.0),
            v(8.0, 62.0).color([0.5, 0.25, 1.0]).alpha(0.5),
        ],
        None,
    );
    let float_formats: [(&str, Tolerance); 10] = [
        ("rgba8unorm", SHADING),
        ("rgba8unorm-srgb", SHADING),
        ("bgra8unorm", SHADING),
        ("bgra8unorm-srgb", SHADING),
        ("r8unorm", SHADING),
        ("rg8unorm", SHADING),
        ("rgba16float", SHADING_F16),
        ("rgba32float", SHADING_F32),
        ("r32float", SHADING_F32),
        ("rg32float", SHADING_F32),
    ];
    let draw = |shader: &str, entry: &str| {
        format!("shader = \"{shader}\"\nmesh = \"m\"\nfragment-entry = \"{entry}\"\n")
    };
    for (format, tol) in float_formats {
        let mut s = tri.clone();
        let _ = writeln!(
            s,
            "[[pass]]\ncolor = [{{ target = \"color\", clear = [0.1, 0.2, 0.3, 0.4] }}]\n\n[[pass.draw]]\n{}",
            draw("basic.wgsl", "fs")
        );
        cases.push(case(format, scene("format", &[("color", format)], &s), tol));
    }
    for (format, entry) in [
        ("rgba8uint", "fs_uint"),
        ("rgba16uint", "fs_uint"),
        ("r32uint", "fs_uint"),
        ("rgba8sint", "fs_sint"),
        ("r32sint", "fs_sint"),
    ] {
        let mut s = tri.clone();
        let _ = writeln!(
            s,
            "[[pass]]\ncolor = [{{ target = \"color\", clear = [1, 2, 3, 4] }}]\n\n[[pass.draw]]\n{}",
            draw("basic_int.wgsl", entry)
        );
        cases.push(case(
            format,
            scene("format", &[("color", format)], &s),
            EXACT,
        ));
    }
    RenderFamily {
        name: "formats",
        covers: "every colour target format of the scene format: unorm8 (rgba, bgra, r, rg), sRGB (rgba, bgra), f16, f32 (rgba, r, rg), uint and sint",
        tolerance: "integers exact; unorm 1 LSB, f16 1 ULP, f32 2^-20 (interpolated colour)",
        cases,
    }
}
