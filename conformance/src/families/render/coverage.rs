//! Coverage families: rasterization (shared edges, top-left ties,
//! sub-pixel offsets, tiny and huge triangles), topologies, clipping and
//! culling, viewports and scissor, and 4x MSAA. Constant colours with
//! additive blending, so every case compares exactly.

use super::case::*;
use super::scene_text::*;
use std::fmt::Write as _;

/// Coverage of triangles: shared edges and vertices, top-left ties,
/// vertices on pixel centres and at sub-pixel offsets, tiny and huge
/// triangles.
pub(super) fn rasterization() -> RenderFamily {
    let mut cases = Vec::new();
    let draw = |name: &str, vs: &[V], ix: Option<&[u32]>| {
        one_pass(name, &mesh("m", vs, ix), "", &[additive("m", "")])
    };
    let (vs, ix) = fan(32.3, 31.7, 28.0, 12);
    cases.push(case("fan-12", draw("fan", &vs, Some(&ix)), EXACT));
    let (vs, ix) = fan(32.5, 32.5, 24.0, 7);
    cases.push(case(
        "fan-7-centre-on-pixel-centre",
        draw("fan", &vs, Some(&ix)),
        EXACT,
    ));
    // Vertices on pixel centres: edges through centres, ties everywhere.
    let (vs, ix) = split_squares(4.5, 4.5, 7.0, 8);
    cases.push(case(
        "squares-vertices-on-pixel-centres",
        draw("sq", &vs, Some(&ix)),
        EXACT,
    ));
    // Vertices on pixel corners: edges between centres.
    let (vs, ix) = split_squares(4.0, 4.0, 7.0, 8);
    cases.push(case(
        "squares-vertices-on-pixel-corners",
        draw("sq", &vs, Some(&ix)),
        EXACT,
    ));
    // Horizontal and vertical edges exactly through pixel centres (the
    // top-left rule decides every pixel on them).
    let (vs, ix) = split_squares(0.5, 0.5, 9.0, 7);
    cases.push(case(
        "squares-axis-edges-through-centres",
        draw("sq", &vs, Some(&ix)),
        EXACT,
    ));
    // Sub-pixel offsets: the same fan moved by k/256 pixel (k = 1/2 is
    // below the 8-bit grid and must snap like lavapipe).
    for (label, k) in [
        ("0", 0.0),
        ("half-grid-step", 0.5),
        ("1", 1.0),
        ("3", 3.0),
        ("128", 128.0),
        ("255", 255.0),
    ] {
        let d = k / 256.0;
        let (vs, ix) = fan(32.5 + d, 32.5 + d * 0.75, 20.0, 9);
        cases.push(case(
            format!("fan-offset-{label}-of-256"),
            draw("fan", &vs, Some(&ix)),
            EXACT,
        ));
    }
    // Tiny triangles: 300 of them, under a pixel each.
    let mut rng = Lcg(7);
    let mut vs = Vec::new();
    for _ in 0..300 {
        let (x, y) = (rng.next() * 62.0 + 1.0, rng.next() * 62.0 + 1.0);
        let s = 0.2 + rng.next() * 0.8;
        vs.extend([
            v(x, y),
            v(x + s * rng.next(), y + s),
            v(x + s, y + s * rng.next()),
        ]);
    }
    cases.push(case("tiny-sub-pixel", draw("tiny", &vs, None), EXACT));
    // Slivers: long thin triangles.
    let mut vs = Vec::new();
    for i in 0..16 {
        let y = 2.0 + i as f32 * 3.9;
        vs.extend([
            v(1.0, y),
            v(63.0, y + 0.3 + i as f32 * 0.07),
            v(1.2, y + 0.9),
        ]);
    }
    cases.push(case("slivers", draw("sliver", &vs, None), EXACT));
    // Huge triangles: vertices far outside the viewport, beyond any
    // guard band; clipping must keep the visible part exact.
    // Up to 1e30: wgsim clips in f32 step for step as lavapipe does, so
    // even where f32 loses the visible part's precision both lose it alike.
    for (label, r) in [
        ("10x", 10.0),
        ("1000x", 1000.0),
        ("1e5x", 1.0e5),
        ("1e7x", 1.0e7),
        ("1e10x", 1.0e10),
        ("1e20x", 1.0e20),
        ("1e30x", 1.0e30),
    ] {
        let s = SIZE * r;
        let vs = [v(-s, 40.0), v(s, -s * 0.7), v(31.3, s)];
        cases.push(case(
            format!("huge-{label}"),
            draw("huge", &vs, None),
            EXACT,
        ));
    }
    // A huge triangle with small w (vertices scaled up after division).
    let vs = [
        v(-300.0, 10.0).w(0.05),
        v(400.0, 20.0).w(0.02),
        v(30.0, 500.0).w(0.5),
    ];
    cases.push(case("huge-small-w", draw("huge", &vs, None), EXACT));
    RenderFamily {
        name: "rasterization",
        covers: "shared edges/vertices, top-left ties, vertices on centres and corners, sub-pixel offsets, tiny, sliver and huge triangles",
        tolerance: "exact",
        cases,
    }
}

/// Every topology, with and without index buffers, strips with restart.
pub(super) fn topology() -> RenderFamily {
    let mut cases = Vec::new();
    let mut rng = Lcg(11);
    let pts: Vec<V> = (0..24)
        .map(|i| {
            let t = i as f32 / 24.0 * std::f32::consts::TAU;
            let r = 12.0 + rng.next() * 18.0;
            v(32.0 + r * t.cos(), 32.0 + r * t.sin()).color(CODED)
        })
        .collect();
    let reversed: Vec<u32> = (0..pts.len() as u32).rev().collect();
    for topology in [
        "point-list",
        "line-list",
        "line-strip",
        "triangle-list",
        "triangle-strip",
    ] {
        for indexed in [false, true] {
            let ix = indexed.then_some(reversed.as_slice());
            let s = one_pass(
                topology,
                &mesh("m", &pts, ix),
                "",
                &[additive("m", &format!("topology = \"{topology}\""))],
            );
            let name = format!("{topology}{}", if indexed { "-indexed" } else { "" });
            cases.push(case(name, s, EXACT));
        }
    }
    // Pixel-exact points and axis-aligned lines on pixel centres.
    let centres: Vec<V> = (0..32)
        .map(|i| v(1.5 + i as f32 * 2.0, 1.5 + (i * 7 % 31) as f32 * 2.0))
        .collect();
    cases.push(case(
        "point-list-on-pixel-centres",
        one_pass(
            "points",
            &mesh("m", &centres, None),
            "",
            &[additive("m", "topology = \"point-list\"")],
        ),
        EXACT,
    ));
    // Strips with primitive restart are not expressible yet: an inline
    // mesh rejects the restart index (it is past the positions), and its
    // index buffer is always uint32.
    RenderFamily {
        name: "topology",
        covers: "point-list, line-list, line-strip, triangle-list, triangle-strip; non-indexed and indexed; points on pixel centres",
        tolerance: "exact",
        cases,
    }
}

/// Clipping at the near and far planes, and culling.
pub(super) fn clipping_and_culling() -> RenderFamily {
    let mut cases = Vec::new();
    let targets = [("color", "rgba8unorm"), ("depth", "depth32float")];
    let body = |meshes: String, draws: &[String]| {
        let mut s = meshes;
        s.push_str(
            "[[pass]]\ncolor = [{ target = \"color\", clear = [0, 0, 0, 0] }]\n\
             depth = { target = \"depth\", clear = 1.0 }\n\n",
        );
        for d in draws {
            let _ = writeln!(s, "[[pass.draw]]\n{d}depth-compare = \"always\"\n");
        }
        s
    };
    // Depth crosses z = 0 (near) and z = 1 (far) inside the triangle,
    // with w = 1 and with perspective w.
    for (label, ws) in [("w1", [1.0, 1.0, 1.0]), ("perspective", [0.5, 2.0, 1.3])] {
        let vs = [
            v(4.0, 6.0).z(-0.6).w(ws[0]).color([0.6, 0.2, 0.1]),
            v(60.0, 20.0).z(0.5).w(ws[1]).color([0.1, 0.6, 0.2]),
            v(20.0, 60.0).z(1.7).w(ws[2]).color([0.2, 0.1, 0.6]),
        ];
        cases.push(case(
            format!("near-and-far-{label}"),
            scene(
                "clipping",
                &targets,
                &body(mesh("m", &vs, None), &[additive("m", "")]),
            ),
            SHADING,
        ));
    }
    // Behind the eye: negative w on one vertex.
    let vs = [
        v(10.0, 10.0).z(0.3).w(1.0),
        v(50.0, 12.0).z(0.4).w(-0.5),
        v(30.0, 55.0).z(0.5).w(2.0),
    ];
    cases.push(case(
        "negative-w",
        scene(
            "clipping",
            &targets,
            &body(mesh("m", &vs, None), &[additive("m", "")]),
        ),
        SHADING,
    ));
    // Culling: a counter-clockwise and a clockwise triangle (in
    // framebuffer coordinates, y down, a CCW triangle on screen is CW
    // in NDC) under every cull mode and front face.
    let tris = [
        v(4.0, 4.0),
        v(4.0, 40.0),
        v(30.0, 20.0),
        v(34.0, 24.0),
        v(60.0, 60.0),
        v(60.0, 24.0),
    ];
    for cull in ["none", "front", "back"] {
        for front in ["ccw", "cw"] {
            // No `cull` key: nothing is culled.
            let extra = if cull == "none" {
                format!("front-face = \"{front}\"\n")
            } else {
                format!("front-face = \"{front}\"\ncull = \"{cull}\"\n")
            };
            cases.push(case(
                format!("cull-{cull}-front-{front}"),
                one_pass(
                    "cull",
                    &mesh("m", &tris, None),
                    "",
                    &[additive("m", &extra)],
                ),
                EXACT,
            ));
        }
    }
    RenderFamily {
        name: "clipping-culling",
        covers: "near and far planes (w = 1 and perspective), negative w, cull none/front/back x front face ccw/cw",
        tolerance: "culling exact; clipped triangles 1 LSB (colour and depth interpolated at new vertices)",
        cases,
    }
}

/// Viewports (offset, sub-rectangle, fractional, depth range) and scissor.
pub(super) fn viewport_and_scissor() -> RenderFamily {
    let mut cases = Vec::new();
    let vs = [
        v(2.0, 3.0).z(0.1).color([0.6, 0.3, 0.1]),
        v(62.0, 10.0).z(0.5).color([0.1, 0.6, 0.3]),
        v(14.0, 61.0).z(0.9).color([0.3, 0.1, 0.6]),
    ];
    let targets = [("color", "rgba8unorm"), ("depth", "depth32float")];
    let with = |pass_extra: &str| {
        let mut s = mesh("m", &vs, None);
        let _ = writeln!(
            s,
            "[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\
             depth = {{ target = \"depth\", clear = 1.0 }}\n{pass_extra}\n\
             [[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"m\"\ndepth-compare = \"always\"\n"
        );
        scene("viewport", &targets, &s)
    };
    for (name, extra, tol) in [
        ("full", String::new(), SHADING),
        (
            "offset",
            "viewport = { x = 8, y = 4, width = 48, height = 40 }".to_string(),
            SHADING,
        ),
        (
            "sub-rect-non-square",
            "viewport = { x = 20, y = 30, width = 30, height = 12 }".to_string(),
            SHADING,
        ),
        (
            "fractional",
            "viewport = { x = 3.5, y = 2.25, width = 50.75, height = 41.5 }".to_string(),
            SHADING,
        ),
        (
            "larger-than-target",
            "viewport = { x = -16, y = -8, width = 96, height = 80 }".to_string(),
            SHADING,
        ),
        (
            "depth-range",
            "viewport = { x = 0, y = 0, width = 64, height = 64, min-depth = 0.25, max-depth = 0.75 }"
                .to_string(),
            SHADING,
        ),
        // (min-depth > max-depth is a WebGPU validation error; wgsim
        // rejects it too.)
        ("scissor", "scissor = [5, 9, 40, 30]".to_string(), SHADING),
        (
            "scissor-and-viewport",
            "scissor = [10, 0, 20, 64]\nviewport = { x = 8, y = 4, width = 48, height = 40 }"
                .to_string(),
            SHADING,
        ),
    ] {
        cases.push(case(format!("viewport-{name}"), with(&extra), tol));
    }
    RenderFamily {
        name: "viewport-scissor",
        covers: "viewport offset, sub-rectangle, fractional, larger than the target, depth range, scissor, scissor with viewport",
        tolerance: "coverage exact; colour 1 LSB (interpolated)",
        cases,
    }
}

/// 4x MSAA coverage, resolved.
pub(super) fn msaa() -> RenderFamily {
    let mut cases = Vec::new();
    let ms = |meshes: String, draws: &[String]| {
        let mut s = meshes;
        s.push_str(
            "[[pass]]\ncolor = [{ target = \"ms\", clear = [0, 0, 0, 0], resolve = \"color\" }]\n\n",
        );
        for d in draws {
            let _ = writeln!(s, "[[pass.draw]]\n{d}");
        }
        scene(
            "msaa",
            &[
                ("ms", "format = \"rgba8unorm\"\nsamples = 4"),
                ("color", "rgba8unorm"),
            ],
            &s,
        )
    };
    let (vs, ix) = fan(32.3, 31.7, 28.0, 12);
    cases.push(case(
        "fan-12",
        ms(mesh("m", &vs, Some(&ix)), &[additive("m", "")]),
        EXACT,
    ));
    let (vs, ix) = split_squares(4.5, 4.5, 7.0, 8);
    cases.push(case(
        "squares-on-pixel-centres",
        ms(mesh("m", &vs, Some(&ix)), &[additive("m", "")]),
        EXACT,
    ));
    let (vs, ix) = split_squares(4.375, 4.125, 7.0, 8);
    cases.push(case(
        "squares-on-sample-positions",
        ms(mesh("m", &vs, Some(&ix)), &[additive("m", "")]),
        EXACT,
    ));
    let mut rng = Lcg(3);
    let mut vs = Vec::new();
    for _ in 0..200 {
        let (x, y) = (rng.next() * 62.0 + 1.0, rng.next() * 62.0 + 1.0);
        vs.extend([
            v(x, y),
            v(x + 0.7, y + rng.next()),
            v(x + rng.next(), y + 0.8),
        ]);
    }
    cases.push(case(
        "tiny",
        ms(mesh("m", &vs, None), &[additive("m", "")]),
        EXACT,
    ));
    let vs = [
        v(-640.0, 40.0),
        v(6400.0, -4480.0),
        v(31.3, 6400.0),
        v(3.0, 3.0),
        v(61.0, 17.0),
        v(9.0, 59.0),
    ];
    cases.push(case(
        "huge-and-slanted",
        ms(mesh("m", &vs, None), &[additive("m", "")]),
        EXACT,
    ));
    RenderFamily {
        name: "msaa",
        covers: "4 samples: shared edges, edges through pixel centres and through sample positions, tiny and huge triangles, resolved",
        tolerance: "exact",
        cases,
    }
}
