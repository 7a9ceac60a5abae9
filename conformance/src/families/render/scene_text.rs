//! The scene text of the render cases: 64x64 targets, meshes given in
//! pixel coordinates (converted to NDC), full-screen quads, one-pass
//! scenes with additive blending (so coverage shows as accumulated
//! colour), fans and grids of split squares, and a tiny deterministic
//! random sequence.

use super::case::{families_dir, RenderCase};
use crate::compare::Tolerance;
use std::fmt::Write as _;

/// The side of every family's targets, in pixels.
pub(super) const SIZE: f32 = 64.0;

/// A vertex: pixel position (x right, y down, from the target's top left;
/// fractional), depth, colour, alpha (`uv.x`) and clip w (`uv.y`).
#[derive(Clone, Copy, Debug)]
pub(super) struct V {
    pub(super) x: f32,
    pub(super) y: f32,
    pub(super) z: f32,
    pub(super) color: [f32; 3],
    pub(super) alpha: f32,
    pub(super) w: f32,
}

/// A vertex at pixel position `(x, y)`, depth 0, grey 0.25, alpha 1, w 1.
pub(super) fn v(x: f32, y: f32) -> V {
    V {
        x,
        y,
        z: 0.0,
        color: [0.25; 3],
        alpha: 1.0,
        w: 1.0,
    }
}

impl V {
    pub(super) fn z(self, z: f32) -> V {
        V { z, ..self }
    }
    pub(super) fn color(self, color: [f32; 3]) -> V {
        V { color, ..self }
    }
    pub(super) fn alpha(self, alpha: f32) -> V {
        V { alpha, ..self }
    }
    pub(super) fn w(self, w: f32) -> V {
        V { w, ..self }
    }
}

/// A colour whose channels are whole multiples of 1/255 (51, 76, 102),
/// so that an interpolated constant a few ULP off cannot cross an 8-bit
/// rounding boundary: coverage cases compare exactly.
pub(super) const CODED: [f32; 3] = [51.0 / 255.0, 76.0 / 255.0, 102.0 / 255.0];

/// A TOML float (Rust's shortest round-trip form, which TOML reads back).
pub(super) fn num(x: f32) -> String {
    let s = format!("{x:?}");
    if s.contains(['.', 'e', 'n', 'i']) {
        s
    } else {
        format!("{s}.0")
    }
}

/// `[meshes.NAME]` with vertices in pixel coordinates (converted to NDC)
/// and optional indices.
pub(super) fn mesh(name: &str, vs: &[V], indices: Option<&[u32]>) -> String {
    let list = |f: &dyn Fn(&V) -> String| vs.iter().map(f).collect::<Vec<_>>().join(", ");
    let positions = list(&|v| {
        format!(
            "[{}, {}, {}]",
            num(v.x / (SIZE / 2.0) - 1.0),
            num(1.0 - v.y / (SIZE / 2.0)),
            num(v.z)
        )
    });
    let normals = list(&|v| {
        format!(
            "[{}, {}, {}]",
            num(v.color[0]),
            num(v.color[1]),
            num(v.color[2])
        )
    });
    let uvs = list(&|v| format!("[{}, {}]", num(v.alpha), num(v.w)));
    let mut s = format!(
        "[meshes.{name}]\nkind = \"inline\"\npositions = [{positions}]\nnormals = [{normals}]\nuvs = [{uvs}]\n"
    );
    if let Some(ix) = indices {
        let ix: Vec<String> = ix.iter().map(u32::to_string).collect();
        let _ = writeln!(s, "indices = [{}]", ix.join(", "));
    }
    s.push('\n');
    s
}

/// The two triangles covering the whole target (at depth `z`), colour
/// `color`.
pub(super) fn fullscreen(name: &str, z: f32, color: [f32; 3]) -> String {
    let c = |x, y| v(x, y).z(z).color(color);
    mesh(
        name,
        &[
            c(0.0, 0.0),
            c(64.0, 0.0),
            c(0.0, 64.0),
            c(64.0, 0.0),
            c(64.0, 64.0),
            c(0.0, 64.0),
        ],
        None,
    )
}

/// A scene of 64x64 targets: `targets` (`NAME = FORMAT` or a full
/// table body), meshes and the rest of the text.
pub(super) fn scene(description: &str, targets: &[(&str, &str)], body: &str) -> String {
    let mut s = format!("description = \"{description}\"\nsize = [64, 64]\n");
    let readable: Vec<String> = targets.iter().map(|t| format!("\"{}\"", t.0)).collect();
    let _ = writeln!(s, "output = [{}]\n", readable.join(", "));
    for (name, spec) in targets {
        if spec.contains('=') {
            let _ = writeln!(s, "[targets.{name}]\n{spec}\n");
        } else {
            let _ = writeln!(s, "[targets.{name}]\nformat = \"{spec}\"\n");
        }
    }
    s + body
}

/// A one-pass scene: `meshes` drawn by `draws` (each a `[[pass.draw]]`
/// body) into a cleared rgba8unorm target `color`.
pub(super) fn one_pass(
    description: &str,
    meshes: &str,
    pass_extra: &str,
    draws: &[String],
) -> String {
    let mut body = meshes.to_string();
    let _ = writeln!(
        body,
        "[[pass]]\ncolor = [{{ target = \"color\", clear = [0, 0, 0, 0] }}]\n{pass_extra}"
    );
    for d in draws {
        let _ = writeln!(body, "[[pass.draw]]\n{d}");
    }
    scene(description, &[("color", "rgba8unorm")], &body)
}

/// A basic.wgsl draw of `mesh` with additive blending (coverage shows as
/// accumulated colour) and `extra` keys.
pub(super) fn additive(mesh: &str, extra: &str) -> String {
    format!("shader = \"basic.wgsl\"\nmesh = \"{mesh}\"\nblend = \"additive\"\n{extra}")
}

pub(super) fn case(name: impl Into<String>, scene: String, tolerance: Tolerance) -> RenderCase {
    RenderCase {
        name: name.into(),
        scene,
        dir: families_dir(),
        tolerance,
    }
}

/// A deterministic pseudo-random sequence in [0, 1) (an LCG; no
/// dependency).
pub(super) struct Lcg(pub(super) u32);

impl Lcg {
    pub(super) fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (self.0 >> 8) as f32 / 16_777_216.0
    }
}

/// A fan of `n` triangles around `(cx, cy)` with radius `r` (pixels),
/// indexed: shared edges and a shared vertex.
pub(super) fn fan(cx: f32, cy: f32, r: f32, n: u32) -> (Vec<V>, Vec<u32>) {
    let mut vs = vec![v(cx, cy)];
    for i in 0..n {
        let t = i as f32 / n as f32 * std::f32::consts::TAU;
        vs.push(v(cx + r * t.cos(), cy + r * t.sin()));
    }
    let mut ix = Vec::new();
    for i in 0..n {
        ix.extend([0, 1 + i, 1 + (i + 1) % n]);
    }
    (vs, ix)
}

/// A grid of `n` x `n` squares of `cell` pixels from `(x0, y0)`, each
/// split along a diagonal (alternating), as an indexed mesh.
pub(super) fn split_squares(x0: f32, y0: f32, cell: f32, n: u32) -> (Vec<V>, Vec<u32>) {
    let mut vs = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            vs.push(v(x0 + i as f32 * cell, y0 + j as f32 * cell));
        }
    }
    let at = |i: u32, j: u32| j * (n + 1) + i;
    let mut ix = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            if (i + j) % 2 == 0 {
                ix.extend([a, b, d, a, d, c]);
            } else {
                ix.extend([a, b, c, b, d, c]);
            }
        }
    }
    (vs, ix)
}

/// Every depth (and sampler) compare function.
pub(super) const COMPARES: [&str; 8] = [
    "never",
    "less",
    "equal",
    "less-equal",
    "greater",
    "not-equal",
    "greater-equal",
    "always",
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixel_coordinates_become_ndc() {
        let m = mesh("m", &[v(0.0, 0.0), v(64.0, 64.0), v(32.0, 16.0)], None);
        assert!(
            m.contains("[-1.0, 1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 0.5, 0.0]"),
            "{m}"
        );
        assert_eq!(num(2.0), "2.0");
        assert_eq!(num(1e-7), "1e-7");
    }

    #[test]
    fn fans_share_the_centre_and_close() {
        let (vs, ix) = fan(10.0, 10.0, 5.0, 4);
        assert_eq!(vs.len(), 5);
        assert_eq!(ix, vec![0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 1]);
        let (vs, ix) = split_squares(0.0, 0.0, 1.0, 2);
        assert_eq!(vs.len(), 9);
        assert_eq!(ix.len(), 24);
    }
}
