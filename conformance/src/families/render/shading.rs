//! Shading families: interpolation (perspective, linear, flat; centre,
//! centroid, sample), derivatives (fine, coarse, default) and texture
//! sampling (filters, address modes, mip selection, comparison, cube
//! maps).

use super::case::*;
use super::scene_text::*;
use std::fmt::Write as _;

/// Interpolation: perspective, linear and flat; centre, centroid, sample.
pub(super) fn interpolation() -> RenderFamily {
    let mut cases = Vec::new();
    let vs = [
        v(3.0, 5.0).color([0.9, 0.1, 0.3]).alpha(0.2).w(0.6),
        v(61.0, 20.0).color([0.1, 0.8, 0.6]).alpha(0.9).w(2.5),
        v(15.0, 60.0).color([0.4, 0.3, 0.95]).alpha(0.5).w(1.0),
        v(61.0, 20.0).color([0.3, 0.5, 0.1]).alpha(0.7).w(1.5),
        v(62.0, 62.0).color([0.7, 0.2, 0.8]).alpha(0.1).w(0.8),
        v(15.0, 60.0).color([0.2, 0.9, 0.4]).alpha(0.4).w(1.2),
    ];
    let m = mesh("m", &vs, None);
    for mode in [
        "perspective",
        "linear",
        "flat",
        "perspective_centroid",
        "perspective_sample",
        "linear_centroid",
        "linear_sample",
    ] {
        let draw = format!("[[pass.draw]]\nshader = \"interp.wgsl\"\nmesh = \"m\"\nfragment-entry = \"fs_{mode}\"\n");
        let single = format!(
            "{m}[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\n{draw}"
        );
        let label = mode.replace('_', "-");
        cases.push(case(
            format!("{label}-1x"),
            scene("interpolation", &[("color", "rgba32float")], &single),
            SHADING_F32,
        ));
        let multi = format!(
            "{m}[[pass]]\ncolor = [{{ target = \"ms\", clear = [0, 0, 0, 0], resolve = \"color\" }}]\n\n{draw}"
        );
        cases.push(case(
            format!("{label}-4x"),
            scene(
                "interpolation",
                &[
                    ("ms", "format = \"rgba16float\"\nsamples = 4"),
                    ("color", "rgba16float"),
                ],
                &multi,
            ),
            SHADING_F16,
        ));
    }
    // The same triangles with one w for every vertex: perspective and
    // linear interpolation then agree, so where 1/w is evaluated cannot
    // matter (narrows the perspective centroid/sample difference).
    let flat_w: Vec<V> = vs.iter().map(|v| v.w(1.7)).collect();
    let m = mesh("m", &flat_w, None);
    for mode in ["perspective_centroid", "perspective_sample"] {
        let draw = format!("[[pass.draw]]\nshader = \"interp.wgsl\"\nmesh = \"m\"\nfragment-entry = \"fs_{mode}\"\n");
        let multi = format!(
            "{m}[[pass]]\ncolor = [{{ target = \"ms\", clear = [0, 0, 0, 0], resolve = \"color\" }}]\n\n{draw}"
        );
        cases.push(case(
            format!("{}-4x-constant-w", mode.replace('_', "-")),
            scene(
                "interpolation",
                &[
                    ("ms", "format = \"rgba16float\"\nsamples = 4"),
                    ("color", "rgba16float"),
                ],
                &multi,
            ),
            SHADING_F16,
        ));
    }
    RenderFamily {
        name: "interpolation",
        covers: "perspective, linear, flat x centre, centroid, sample; 1 sample (rgba32float) and 4 samples resolved (rgba16float); perspective w from 0.6 to 2.5",
        tolerance: "f32 2^-20; resolved f16 1 ULP",
        cases,
    }
}

/// Derivatives: fine, coarse and default, of an exactly computed field
/// (bit-exact) and of a varying.
pub(super) fn derivatives() -> RenderFamily {
    let mut cases = Vec::new();
    let vs = [
        v(1.0, 1.0).color([0.9, 0.1, 0.3]).w(0.6),
        v(63.0, 3.0).color([0.1, 0.8, 0.6]).w(2.5),
        v(2.0, 63.0).color([0.4, 0.3, 0.95]).w(1.0),
        v(63.0, 3.0).color([0.3, 0.5, 0.1]).w(2.5),
        v(62.0, 62.0).color([0.7, 0.2, 0.8]).w(0.8),
        v(2.0, 63.0).color([0.4, 0.3, 0.95]).w(1.0),
    ];
    // A triangle whose edges cut through quads (partially covered quads
    // run helper lanes), and the full square.
    let partial = [
        v(5.3, 3.7).w(1.0),
        v(58.1, 20.2).w(1.0),
        v(21.6, 59.9).w(1.0),
    ];
    for (shape, m) in [
        ("square", mesh("m", &vs, None)),
        ("partial-quads", mesh("m", &partial, None)),
    ] {
        for (entry, tol) in [
            ("fs_deriv_fine", EXACT),
            ("fs_deriv_coarse", EXACT),
            ("fs_deriv_default", EXACT),
            ("fs_deriv_varying", DERIVATIVE),
        ] {
            let s = format!(
                "{m}[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\n\
                 [[pass.draw]]\nshader = \"interp.wgsl\"\nmesh = \"m\"\nfragment-entry = \"{entry}\"\n"
            );
            let label = entry.trim_start_matches("fs_deriv_");
            cases.push(case(
                format!("{label}-{shape}"),
                scene("derivatives", &[("color", "rgba32float")], &s),
                tol,
            ));
        }
    }
    RenderFamily {
        name: "derivatives",
        covers: "dpdx, dpdy, fwidth: fine, coarse, default, of an exact function of position and (fine) of a perspective varying; full and partially covered quads",
        tolerance: "exact for the exact field; 2^-12 for varyings (WGSL: no bound)",
        cases,
    }
}

/// Texture sampling: filters, address modes, mip selection, comparison,
/// cube maps.
pub(super) fn sampling() -> RenderFamily {
    let mut cases = Vec::new();
    // A quad whose uv (from the normal) runs 0..1 across the target; w
    // from the uv.y so a perspective variant minifies unevenly.
    let quad = |w: [f32; 4]| {
        let c = |x: f32, y: f32, w: f32| v(x, y).color([x / 64.0, y / 64.0, 0.0]).w(w);
        mesh(
            "quad",
            &[
                c(0.0, 0.0, w[0]),
                c(64.0, 0.0, w[1]),
                c(0.0, 64.0, w[2]),
                c(64.0, 0.0, w[1]),
                c(64.0, 64.0, w[3]),
                c(0.0, 64.0, w[2]),
            ],
            None,
        )
    };
    let textures = "[textures.checker]\nkind = \"checker\"\nsize = [16, 16]\ncells = 4\n\
                    colors = [[0.9, 0.7, 0.2, 1.0], [0.1, 0.2, 0.5, 0.6]]\nmips = true\n\n\
                    [textures.noise]\nkind = \"noise\"\nsize = [64, 64]\nseed = 5\nmips = true\n\n";
    let sampled = |texture: &str, sampler: &str, entry: &str, overrides: &str, w: [f32; 4]| {
        let s = format!(
            "{textures}[samplers.s]\n{sampler}\n\n{}[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\n\
             [[pass.draw]]\nshader = \"sample.wgsl\"\nmesh = \"quad\"\nfragment-entry = \"{entry}\"\n\
             overrides = {{ {overrides} }}\nbind = {{ \"0:0\" = \"{texture}\", \"0:1\" = \"s\" }}\n",
            quad(w)
        );
        scene("sampling", &[("color", "rgba8unorm")], &s)
    };
    let flat = [1.0; 4];
    let persp = [1.0, 1.0, 4.0, 4.0];
    // Filters at magnification (the 16x16 checker over 64 pixels) and
    // minification (the 64x64 noise repeated 4 times: LOD 2).
    for (label, filter) in [
        ("nearest", "filter = \"nearest\""),
        ("linear", "filter = \"linear\""),
        (
            "linear-mip-nearest",
            "filter = \"linear\"\nmipmap-filter = \"nearest\"",
        ),
        (
            "linear-mip-linear",
            "filter = \"linear\"\nmipmap-filter = \"linear\"",
        ),
        (
            "nearest-mip-linear",
            "filter = \"nearest\"\nmipmap-filter = \"linear\"",
        ),
    ] {
        let sampler = format!("{filter}\naddress = \"repeat\"");
        cases.push(case(
            format!("magnify-{label}"),
            sampled("checker", &sampler, "fs_sample", "uv_scale = 1.0", flat),
            FILTER,
        ));
        cases.push(case(
            format!("minify-{label}"),
            // Offset so that sample points do not land on texel centres
            // (where every filter weight is 0 or 1).
            sampled(
                "noise",
                &sampler,
                "fs_sample",
                "uv_scale = 4.0, uv_offset = 0.0137",
                flat,
            ),
            FILTER,
        ));
        cases.push(case(
            format!("minify-perspective-{label}"),
            sampled("noise", &sampler, "fs_sample", "uv_scale = 2.0", persp),
            FILTER,
        ));
    }
    // Address modes: uv from -1.5 to 2.5.
    for address in ["repeat", "mirror-repeat", "clamp-to-edge"] {
        for filter in ["nearest", "linear"] {
            let sampler = format!("filter = \"{filter}\"\naddress = \"{address}\"");
            cases.push(case(
                format!("address-{address}-{filter}"),
                sampled(
                    "checker",
                    &sampler,
                    "fs_level",
                    "uv_scale = 4.0, uv_offset = -1.4873",
                    flat,
                ),
                FILTER,
            ));
        }
    }
    // wgpu-types spells border colours in Rust case (`TransparentBlack`).
    for border in ["TransparentBlack", "OpaqueBlack", "OpaqueWhite"] {
        let sampler =
            format!("filter = \"linear\"\naddress = \"clamp-to-border\"\nborder = \"{border}\"");
        cases.push(case(
            format!("address-clamp-to-border-{border}"),
            sampled(
                "checker",
                &sampler,
                "fs_level",
                "uv_scale = 2.0, uv_offset = -0.5",
                flat,
            ),
            FILTER,
        ));
    }
    // Mip selection: explicit levels, bias, gradients, LOD clamps.
    let trilinear = "filter = \"linear\"\nmipmap-filter = \"linear\"\naddress = \"repeat\"";
    for level in ["0.0", "0.5", "1.0", "1.25", "2.75", "9.0"] {
        cases.push(case(
            format!("level-{level}"),
            sampled(
                "noise",
                trilinear,
                "fs_level",
                &format!("uv_scale = 1.0, level = {level}"),
                flat,
            ),
            FILTER,
        ));
    }
    for bias in ["-1.0", "0.5", "1.5", "3.0"] {
        cases.push(case(
            format!("bias-{bias}"),
            sampled(
                "noise",
                trilinear,
                "fs_bias",
                &format!("uv_scale = 2.0, bias = {bias}"),
                flat,
            ),
            FILTER,
        ));
    }
    for (label, gx, gy) in [
        ("isotropic-lod-1", 2.0 / 64.0, 2.0 / 64.0),
        ("lod-2.5", 5.66 / 64.0, 1.0 / 64.0),
        ("magnify", 0.25 / 64.0, 0.25 / 64.0),
    ] {
        cases.push(case(
            format!("grad-{label}"),
            sampled(
                "noise",
                trilinear,
                "fs_grad",
                &format!("uv_scale = 1.0, grad_x = {gx}, grad_y = {gy}"),
                flat,
            ),
            FILTER,
        ));
    }
    cases.push(case(
        "lod-clamp-1-to-1.5",
        sampled(
            "noise",
            &format!("{trilinear}\nlod-min = 1.0\nlod-max = 1.5"),
            "fs_sample",
            "uv_scale = 8.0",
            persp,
        ),
        FILTER,
    ));
    // Anisotropy (the explanation of textured.toml): a footprint 8 times
    // longer in v than in u, with and without anisotropic filtering.
    let grazing = [1.0, 1.0, 8.0, 8.0];
    for aniso in [1, 16] {
        cases.push(case(
            format!("anisotropy-{aniso}-grazing"),
            sampled(
                "noise",
                &format!("{trilinear}\nanisotropy = {aniso}"),
                "fs_sample",
                "uv_scale = 3.0, uv_offset = 0.0137",
                grazing,
            ),
            FILTER,
        ));
    }
    // Comparison sampling of a depth map drawn by a first pass.
    for compare in COMPARES {
        for filter in ["nearest", "linear"] {
            let slope = [
                v(0.0, 0.0).z(0.2),
                v(64.0, 0.0).z(0.8),
                v(0.0, 64.0).z(0.5),
                v(64.0, 0.0).z(0.8),
                v(64.0, 64.0).z(0.3),
                v(0.0, 64.0).z(0.5),
            ];
            let mut s = mesh("slope", &slope, None) + &quad(flat);
            let _ = writeln!(
                s,
                "[samplers.cmp]\nfilter = \"{filter}\"\ncompare = \"{compare}\"\n\n\
                 [[pass]]\ndepth = {{ target = \"shadow\", clear = 1.0 }}\n\n\
                 [[pass.draw]]\nshader = \"basic.wgsl\"\nmesh = \"slope\"\ndepth-compare = \"less\"\n\n\
                 [[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\n\
                 [[pass.draw]]\nshader = \"compare.wgsl\"\nmesh = \"quad\"\n\
                 overrides = {{ ref_scale = 0.5, ref_offset = 0.3 }}\n\
                 bind = {{ \"0:0\" = \"shadow\", \"0:1\" = \"cmp\" }}\n"
            );
            cases.push(case(
                format!("compare-{compare}-{filter}"),
                scene(
                    "comparison sampling",
                    &[("color", "rgba8unorm"), ("shadow", "depth32float")],
                    &s,
                ),
                FILTER,
            ));
        }
    }
    // Cube maps: each face's neighbourhood, crossing edges and corners.
    for (face, tie) in (0..6u32).map(|f| (f, false)).chain([(4, true), (2, true)]) {
        for (label, sampler, lvl) in [
            ("nearest", "filter = \"nearest\"", "-1.0"),
            (
                "linear",
                "filter = \"linear\"\nmipmap-filter = \"linear\"",
                "-1.0",
            ),
            (
                "level-1.5",
                "filter = \"linear\"\nmipmap-filter = \"linear\"",
                "1.5",
            ),
            // Narrowing level-1.5: each of its two levels alone, bilinear.
            ("level-1", "filter = \"linear\"", "1.0"),
            ("level-2", "filter = \"linear\"", "2.0"),
        ] {
            let full = fullscreen("full", 0.0, [0.0; 3]);
            let s = format!(
                "[textures.sky]\nkind = \"sky\"\nsize = 16\nmips = true\n\n[samplers.s]\n{sampler}\n\n{full}\
                 [[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n\n\
                 [[pass.draw]]\nshader = \"cube.wgsl\"\nmesh = \"full\"\n\
                 overrides = {{ face = {face}, level = {lvl}, tie_offset = {} }}\n\
                 bind = {{ \"0:0\" = \"sky\", \"0:1\" = \"s\" }}\n",
                if tie { 0.0 } else { 1.0 / 512.0 }
            );
            let kind = if tie { "corner-ties" } else { "face" };
            cases.push(case(
                format!("cube-{kind}-{face}-{label}"),
                scene("cube", &[("color", "rgba8unorm")], &s),
                FILTER,
            ));
        }
    }
    RenderFamily {
        name: "sampling",
        covers: "filters (nearest, linear, mip nearest/linear) at magnification and minification, perspective minification; address modes (repeat, mirror, clamp, border x3); explicit level, bias, grad, LOD clamps; anisotropy 1 and 16 at a grazing footprint; comparison samplers (8 compares x 2 filters); cube maps (6 faces, seams, levels)",
        tolerance: "2 LSB (8-bit filter weights in llvmpipe)",
        cases,
    }
}
