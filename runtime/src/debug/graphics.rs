//! Choosing a graphics invocation to debug: a fragment by pixel (and
//! sample), a vertex by index and instance, and the pixel's history.
//!
//! The frame (a scene, or a bare shader's one draw) is rendered exactly as
//! `wgsim render` renders it, with [`DrawHooks`](crate::render::capture::DrawHooks)
//! that record every fragment at the pixel and keep the starting state of
//! the warps that shade them (or of the vertex's warp). The session then
//! replays the chosen warp alone: same lanes, same masks, helper lanes in
//! quads, the memories as they were when it started. Graphics warps have
//! no barriers, so nothing else needs to run beside them.
//!
//! By default the fragment debugged is the **last one that passed** the
//! depth and stencil tests at that pixel (and was not discarded), like
//! RenderDoc's pixel history; `--pass`/`--draw` restrict the choice to one
//! draw. Fragments rejected by early tests never ran, so they cannot be
//! debugged, but the history lists them.

use super::error::DebugError;
use super::session::{Invocation, Limits, Session};
use crate::render::attachment::ColorAttachment;
use crate::render::capture::{DrawHooks, FragmentRecord};
use crate::render::merge::DsOutcome;
use crate::render::{draw_bare_with, RenderOptions};
use crate::scene::run::{DrawCapture, Scene, SceneHooks, SceneOptions, VertexTarget};
use std::fmt::Write as _;
use wgsim_vm::bytecode::{Program, ScalarKind};

/// A bare shader drawn as `wgsim render SHADER.wgsl` draws it.
#[derive(Clone)]
pub struct BareShader<'a> {
    pub vertex: &'a Program,
    pub fragment: &'a Program,
    /// Vertices of the triangle list.
    pub vertices: u32,
    /// Target size and samples per pixel.
    pub size: [u32; 2],
    pub samples: u32,
    pub options: RenderOptions,
}

/// What is rendered: a scene, or a bare shader (one pass of one draw).
#[derive(Clone)]
pub enum Frame<'a> {
    Scene {
        scene: &'a Scene,
        options: &'a SceneOptions,
    },
    Bare(BareShader<'a>),
}

/// Which fragment to debug.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FragmentQuery {
    /// Framebuffer pixel `x, y` (0, 0 is the top-left).
    pub pixel: [u32; 2],
    /// The sample (0 unless multisampled).
    pub sample: u32,
    /// Only fragments of this pass (index in the scene) ...
    pub pass: Option<usize>,
    /// ... and this draw (index in the pass).
    pub draw: Option<usize>,
}

/// A pass: its name, target size, samples and number of draws.
struct PassInfo {
    name: String,
    target: String,
    size: [u32; 2],
    samples: u32,
    draws: usize,
}

impl<'a> Frame<'a> {
    /// The limits the frame renders under, for the session's own runs.
    fn limits(&self) -> Limits {
        let render = match self {
            Frame::Bare(b) => &b.options,
            Frame::Scene { options, .. } => &options.render,
        };
        Limits {
            budget: render.budget,
            stop: render.stop.clone(),
            races: false,
        }
    }

    fn passes(&self) -> Vec<PassInfo> {
        match self {
            Frame::Bare(b) => vec![PassInfo {
                name: "pass 0".into(),
                target: "the target".into(),
                size: b.size,
                samples: b.samples,
                draws: 1,
            }],
            Frame::Scene { scene, .. } => scene
                .desc
                .passes
                .iter()
                .enumerate()
                .map(|(p, pass)| {
                    let target = pass
                        .color
                        .first()
                        .map(|c| c.target.get_ref().clone())
                        .or_else(|| pass.depth.as_ref().map(|d| d.target.get_ref().clone()))
                        .unwrap_or_default();
                    let info = scene.targets.get(&target);
                    PassInfo {
                        name: pass.name.clone().unwrap_or_else(|| format!("pass {p}")),
                        size: info.map_or([0, 0], |t| t.size),
                        samples: info.map_or(1, |t| t.samples),
                        target: format!("`{target}`"),
                        draws: scene.passes.get(p).map_or(0, Vec::len),
                    }
                })
                .collect(),
        }
    }

    /// The vertex (or fragment) program of draw `draw` of pass `pass`.
    fn program(&self, pass: usize, draw: usize, fragment: bool) -> Option<&'a Program> {
        match self {
            Frame::Bare(b) => Some(if fragment { b.fragment } else { b.vertex }),
            Frame::Scene { scene, .. } => {
                let plan = scene.passes.get(pass)?.get(draw)?;
                if fragment {
                    plan.fragment.as_ref()
                } else {
                    Some(&plan.vertex)
                }
            }
        }
    }

    /// The WGSL file and source of draw `draw` of pass `pass` (a scene's;
    /// a bare shader's caller has its own).
    pub fn shader(&self, pass: usize, draw: usize) -> Option<(String, &'a str)> {
        match *self {
            Frame::Bare(_) => None,
            Frame::Scene { scene, .. } => {
                let plan = scene.passes.get(pass)?.get(draw)?;
                Some((
                    plan.shader_path.display().to_string(),
                    plan.shader_source.as_str(),
                ))
            }
        }
    }

    /// Render the frame with `hooks`; what they recorded, per draw.
    pub fn render(&self, hooks: &SceneHooks) -> Result<Vec<DrawCapture>, DebugError> {
        match self {
            Frame::Scene { scene, options } => Ok(scene.render_with(options, hooks)?.1),
            Frame::Bare(b) => {
                let mut target = ColorAttachment::new(
                    wgpu_types::TextureFormat::Rgba8Unorm,
                    b.size[0],
                    b.size[1],
                    b.samples,
                )?;
                let draw_hooks = DrawHooks {
                    pixel: hooks.pixel,
                    capture_fragments: hooks.capture_fragments,
                    vertex: hooks
                        .vertex
                        .filter(|v| (v.pass, v.draw) == (0, 0))
                        .map(|v| (v.index, v.instance)),
                    fragment_runner: hooks.fragment_runner,
                    ..DrawHooks::none()
                };
                draw_bare_with(
                    b.vertex,
                    b.fragment,
                    b.vertices,
                    &mut target,
                    &b.options,
                    &draw_hooks,
                )?;
                Ok(vec![DrawCapture {
                    pass: 0,
                    draw: 0,
                    captured: draw_hooks.take(),
                    vertex_textures: None,
                    fragment_textures: None,
                }])
            }
        }
    }

    /// Check `--pass` and `--draw` against the frame.
    fn check_draw(&self, pass: Option<usize>, draw: Option<usize>) -> Result<(), DebugError> {
        let passes = self.passes();
        if let Some(p) = pass {
            if p >= passes.len() {
                return Err(DebugError(format!(
                    "--pass {p}: the frame has {} pass{} (0 to {})",
                    passes.len(),
                    if passes.len() == 1 { "" } else { "es" },
                    passes.len().saturating_sub(1)
                )));
            }
        }
        if let Some(d) = draw {
            let p = pass.unwrap_or(0);
            if pass.is_none() && passes.len() > 1 {
                return Err(DebugError(format!(
                    "--draw {d}: the frame has {} passes; say which with --pass",
                    passes.len()
                )));
            }
            let n = passes.get(p).map_or(0, |i| i.draws);
            if d >= n {
                return Err(DebugError(format!(
                    "--draw {d}: pass {p} (`{}`) has {n} draw{}{}",
                    passes.get(p).map_or("", |i| i.name.as_str()),
                    if n == 1 { "" } else { "s" },
                    if n == 0 {
                        String::new()
                    } else {
                        format!(" (0 to {})", n - 1)
                    }
                )));
            }
        }
        Ok(())
    }

    /// Check that `pixel` and `sample` lie in the targets of `pass` (or of
    /// some pass).
    fn check_pixel(
        &self,
        pixel: [u32; 2],
        sample: u32,
        pass: Option<usize>,
    ) -> Result<(), DebugError> {
        let passes = self.passes();
        let chosen: Vec<&PassInfo> = match pass {
            Some(p) => passes.get(p).into_iter().collect(),
            None => passes.iter().collect(),
        };
        let inside = |i: &&PassInfo| pixel[0] < i.size[0] && pixel[1] < i.size[1];
        if !chosen.iter().any(inside) {
            let sizes: Vec<String> = chosen
                .iter()
                .map(|i| format!("{} {}x{}", i.target, i.size[0], i.size[1]))
                .collect();
            return Err(DebugError(format!(
                "pixel {},{} is outside the render target ({})",
                pixel[0],
                pixel[1],
                sizes.join(", ")
            )));
        }
        let samples = chosen
            .iter()
            .filter(|i| inside(i))
            .map(|i| i.samples)
            .max()
            .unwrap_or(1);
        if sample >= samples {
            return Err(DebugError(format!(
                "--sample {sample}: the target has {samples} sample{} per pixel",
                if samples == 1 { "" } else { "s" }
            )));
        }
        Ok(())
    }
}

impl Session {
    /// Debug the fragment `query` picks: render `frame`, keep the warps
    /// that shaded the pixel, and start at the first instruction of the
    /// chosen one (see the module documentation for which).
    pub fn fragment(frame: &Frame, query: FragmentQuery) -> Result<Session, DebugError> {
        frame.check_draw(query.pass, query.draw)?;
        frame.check_pixel(query.pixel, query.sample, query.pass)?;
        let hooks = SceneHooks {
            pixel: Some(query.pixel),
            capture_fragments: true,
            ..SceneHooks::default()
        };
        let captures = frame.render(&hooks)?;
        let history: Vec<FragmentRecord> = captures
            .iter()
            .flat_map(|c| c.captured.fragments.iter().map(|f| f.record.clone()))
            .collect();
        let s = query.sample;
        let wanted = |c: &DrawCapture| {
            query.pass.is_none_or(|p| p == c.pass) && query.draw.is_none_or(|d| d == c.draw)
        };
        let covers =
            |r: &FragmentRecord| r.sample.is_none_or(|x| x == s) && r.covered >> s & 1 == 1;
        // The last shaded fragment that passed; else the last one shaded.
        let mut chosen = None;
        for pass_only in [true, false] {
            for (ci, c) in captures.iter().enumerate().filter(|(_, c)| wanted(c)) {
                for (fi, f) in c.captured.fragments.iter().enumerate() {
                    let ok =
                        f.warp.is_some() && covers(&f.record) && (!pass_only || f.record.passed(s));
                    if ok {
                        chosen = Some((ci, fi));
                    }
                }
            }
            if chosen.is_some() {
                break;
            }
        }
        let where_ = match (query.pass, query.draw) {
            (Some(p), Some(d)) => format!(" in draw {d} of pass {p}"),
            (Some(p), None) => format!(" in pass {p}"),
            (None, Some(d)) => format!(" in draw {d}"),
            (None, None) => String::new(),
        };
        let [x, y] = query.pixel;
        let Some((ci, fi)) = chosen else {
            let any = captures
                .iter()
                .filter(|c| wanted(c))
                .any(|c| c.captured.fragments.iter().any(|f| covers(&f.record)));
            return Err(DebugError(if any {
                format!(
                    "no fragment at pixel {x},{y} (sample {s}){where_} ran the fragment shader: all were rejected by early depth or stencil tests (see --history)"
                )
            } else {
                format!("no fragment covers pixel {x},{y} (sample {s}){where_}: nothing was drawn there")
            }));
        };
        let mut captures = captures;
        let capture = captures.swap_remove(ci);
        let (pass, draw) = (capture.pass, capture.draw);
        let fragment = capture.captured.fragments.into_iter().nth(fi);
        let Some((record, Some(start))) = fragment.map(|f| (f.record, f.warp)) else {
            return Err(DebugError("the chosen fragment has no warp".into()));
        };
        let program = frame
            .program(pass, draw, true)
            .ok_or_else(|| {
                DebugError(format!("draw {draw} of pass {pass} has no fragment shader"))
            })?
            .clone();
        let invocation = Invocation::Fragment {
            pixel: query.pixel,
            sample: s,
            pass,
            draw,
            primitive: record.primitive,
        };
        Session::graphics(
            program,
            start,
            capture.fragment_textures,
            invocation,
            history,
            frame.limits(),
        )
    }

    /// Debug vertex `index` (its `@builtin(vertex_index)`) of instance
    /// `instance` in draw `draw` of pass `pass`.
    pub fn vertex(
        frame: &Frame,
        pass: usize,
        draw: usize,
        index: u32,
        instance: u32,
    ) -> Result<Session, DebugError> {
        frame.check_draw(Some(pass), Some(draw))?;
        let hooks = SceneHooks {
            vertex: Some(VertexTarget {
                pass,
                draw,
                index,
                instance,
            }),
            ..SceneHooks::default()
        };
        let mut captures = frame.render(&hooks)?;
        let found = captures
            .iter()
            .position(|c| (c.pass, c.draw) == (pass, draw) && c.captured.vertex.is_some());
        let Some(ci) = found else {
            return Err(DebugError(format!(
                "draw {draw} of pass {pass} does not shade vertex {index} of instance {instance}"
            )));
        };
        let capture = captures.swap_remove(ci);
        let Some(start) = capture.captured.vertex else {
            return Err(DebugError("the vertex has no warp".into()));
        };
        let program = frame
            .program(pass, draw, false)
            .ok_or_else(|| DebugError(format!("no draw {draw} in pass {pass}")))?
            .clone();
        let invocation = Invocation::Vertex {
            index,
            instance,
            pass,
            draw,
        };
        Session::graphics(
            program,
            start,
            capture.vertex_textures,
            invocation,
            Vec::new(),
            frame.limits(),
        )
    }
}

/// Every fragment that touched `pixel` while rendering `frame`, in the
/// order the output merger saw them.
pub fn pixel_history(frame: &Frame, pixel: [u32; 2]) -> Result<Vec<FragmentRecord>, DebugError> {
    frame.check_pixel(pixel, 0, None)?;
    let hooks = SceneHooks {
        pixel: Some(pixel),
        ..SceneHooks::default()
    };
    Ok(frame
        .render(&hooks)?
        .into_iter()
        .flat_map(|c| c.captured.fragments.into_iter().map(|f| f.record))
        .collect())
}

/// A float in WGSL syntax.
fn float(bits: u32) -> String {
    super::value::format_scalar(ScalarKind::Float, bits)
}

/// The depth/stencil outcome of a fragment, in words.
fn tests_text(r: &FragmentRecord) -> String {
    if r.tests.is_empty() {
        return "no depth/stencil test".into();
    }
    let word = |o: DsOutcome| match o {
        DsOutcome::Passed => "passed",
        DsOutcome::DepthFailed => "failed the depth test",
        DsOutcome::StencilFailed => "failed the stencil test",
    };
    let early = if r.early_tests { " (early)" } else { "" };
    let first = r.tests[0];
    if r.tests.len() == 1 {
        return format!(
            "depth {} {}{early}",
            float(first.depth.to_bits()),
            word(first.outcome)
        );
    }
    let each: Vec<String> = r
        .tests
        .iter()
        .map(|t| {
            format!(
                "sample {} depth {} {}",
                t.sample,
                float(t.depth.to_bits()),
                word(t.outcome)
            )
        })
        .collect();
    format!("{}{early}", each.join("; "))
}

/// Pixel history as text: one line per fragment, numbered.
pub fn format_history(pixel: [u32; 2], records: &[FragmentRecord]) -> String {
    if records.is_empty() {
        return format!("no fragment touched pixel {},{}\n", pixel[0], pixel[1]);
    }
    let mut out = format!(
        "{} fragment{} at pixel {},{}:\n",
        records.len(),
        if records.len() == 1 { "" } else { "s" },
        pixel[0],
        pixel[1]
    );
    for (i, r) in records.iter().enumerate() {
        let sample = r.sample.map_or(String::new(), |s| format!(" sample {s}"));
        let shader = if !r.shaded {
            "not shaded".to_string()
        } else if r.discarded {
            "discarded".to_string()
        } else {
            let color = r.color.map_or("no colour output".to_string(), |c| {
                format!(
                    "colour vec4<f32>({}, {}, {}, {})",
                    float(c[0]),
                    float(c[1]),
                    float(c[2]),
                    float(c[3])
                )
            });
            let n = r.written.count_ones();
            format!(
                "{color}, {n} sample{} written",
                if n == 1 { "" } else { "s" }
            )
        };
        let _ = writeln!(
            out,
            "  #{i} pass {} draw {} primitive {}{sample}: {}, {shader}",
            r.pass,
            r.draw,
            r.primitive,
            tests_text(r)
        );
    }
    out
}

#[cfg(test)]
mod tests_support {
    pub(super) use super::*;
    use wgsim_compiler::{compile, CompileOptions, ShaderModule};

    /// A triangle over the left part of 8x8 pixels (x < 4 - y / 4), colour from
    /// the pixel: `(x / 8, y / 8, 0.25, 1)` at the centre `(x + .5, y + .5)`.
    const SHADER: &str = r#"
@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    var p = array<vec2<f32>, 3>(vec2(-1.0, -3.0), vec2(0.0, 1.0), vec2(-1.0, 1.0));
    return vec4<f32>(p[i], 0.5, 1.0);
}
@fragment fn fs(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let c = vec4<f32>(pos.x / 8.0, pos.y / 8.0, 0.25, 1.0);
    return c;
}
"#;

    pub(super) fn programs() -> (Program, Program) {
        let module = ShaderModule::parse("t.wgsl", SHADER).unwrap();
        let options = CompileOptions::default();
        (
            compile(&module, Some("vs"), &options).unwrap(),
            compile(&module, Some("fs"), &options).unwrap(),
        )
    }

    pub(super) fn frame<'a>(vs: &'a Program, fs: &'a Program, warp_size: usize) -> Frame<'a> {
        Frame::Bare(BareShader {
            vertex: vs,
            fragment: fs,
            vertices: 3,
            size: [8, 8],
            samples: 1,
            options: RenderOptions {
                warp_size,
                ..RenderOptions::default()
            },
        })
    }

    pub(super) fn query(x: u32, y: u32) -> FragmentQuery {
        FragmentQuery {
            pixel: [x, y],
            sample: 0,
            pass: None,
            draw: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::tests_support::*;
    use crate::render::capture::SampleTest;
    use crate::render::draw_bare;

    #[test]
    fn a_replayed_fragment_ends_with_the_colour_the_draw_wrote() {
        let (vs, fs) = programs();
        let mut target =
            ColorAttachment::new(wgpu_types::TextureFormat::Rgba8Unorm, 8, 8, 1).unwrap();
        draw_bare(&vs, &fs, 3, &mut target, &RenderOptions::default()).unwrap();
        let out = fs.outputs[0].first;
        for warp_size in [1, 4, 32] {
            for (x, y) in [(0u32, 0u32), (2, 5), (1, 7)] {
                let mut s = Session::fragment(&frame(&vs, &fs, warp_size), query(x, y)).unwrap();
                while s.advance().is_some() {}
                assert!(s.trap().is_none());
                let lane = s.selection().lane;
                let colour: Vec<f32> = (0..4)
                    .map(|c| f32::from_bits(s.reg(out.offset(c))[lane]))
                    .collect();
                // Independently of the shader: the pixel centre over 8.
                let expected = [(x as f32 + 0.5) / 8.0, (y as f32 + 0.5) / 8.0, 0.25, 1.0];
                assert_eq!(colour, expected, "pixel {x},{y} at width {warp_size}");
                let unorm = expected.map(|v| (v * 255.0 + 0.5).floor() as u8);
                let i = ((y * 8 + x) * 4) as usize;
                assert_eq!(&target.bytes()[i..i + 4], &unorm, "pixel {x},{y}");
            }
        }
    }

    #[test]
    fn the_session_knows_its_pixel_lanes_and_history() {
        let (vs, fs) = programs();
        let s = Session::fragment(&frame(&vs, &fs, 8), query(2, 1)).unwrap();
        let Invocation::Fragment { pixel, draw, .. } = s.selection().invocation else {
            panic!("not a fragment: {:?}", s.selection());
        };
        assert_eq!((pixel, draw), ([2, 1], 0));
        assert_eq!(s.lane_label(s.selection().lane), "pixel 2,1");
        assert_eq!(s.history().len(), 1);
        assert_eq!(s.helper_lanes(), 0, "no derivatives: no helpers");
    }

    #[test]
    fn pixel_history_records_each_fragment_once() {
        let (vs, fs) = programs();
        let h = pixel_history(&frame(&vs, &fs, 4), [1, 1]).unwrap();
        assert_eq!(h.len(), 1);
        assert!(h[0].shaded && !h[0].discarded && h[0].tests.is_empty());
        assert_eq!(h[0].written, 1);
        let c = h[0].color.unwrap().map(f32::from_bits);
        assert_eq!(c, [1.5 / 8.0, 1.5 / 8.0, 0.25, 1.0]);
        // Right of the triangle: nothing.
        assert!(pixel_history(&frame(&vs, &fs, 4), [6, 1])
            .unwrap()
            .is_empty());
        let err = pixel_history(&frame(&vs, &fs, 4), [8, 0]).unwrap_err();
        assert_eq!(
            err.0,
            "pixel 8,0 is outside the render target (the target 8x8)"
        );
    }

    #[test]
    fn a_vertex_session_starts_with_its_index() {
        let (vs, fs) = programs();
        let mut s = Session::vertex(&frame(&vs, &fs, 32), 0, 0, 2, 0).unwrap();
        assert_eq!(s.selection().lane, 2);
        assert_eq!(s.lane_label(0), "vertex 0 instance 0");
        assert_eq!(s.valid_lanes(), 0b111);
        while s.advance().is_some() {}
        let pos = vs.outputs[0].first;
        let out: Vec<f32> = (0..4)
            .map(|c| f32::from_bits(s.reg(pos.offset(c))[2]))
            .collect();
        assert_eq!(out, [-1.0, 1.0, 0.5, 1.0]);
        let err = Session::vertex(&frame(&vs, &fs, 32), 0, 0, 3, 0)
            .err()
            .unwrap();
        assert_eq!(
            err.0,
            "draw 0 of pass 0 does not shade vertex 3 of instance 0"
        );
        let err = Session::vertex(&frame(&vs, &fs, 32), 0, 1, 0, 0)
            .err()
            .unwrap();
        assert_eq!(err.0, "--draw 1: pass 0 (`pass 0`) has 1 draw (0 to 0)");
    }

    #[test]
    fn history_text_names_outcomes() {
        let record = FragmentRecord {
            pass: 1,
            draw: 2,
            primitive: 3,
            sample: None,
            covered: 1,
            early_tests: false,
            tests: vec![SampleTest {
                sample: 0,
                depth: 0.75,
                outcome: DsOutcome::StencilFailed,
            }],
            shaded: true,
            discarded: true,
            color: None,
            written: 0,
        };
        assert_eq!(
            format_history([4, 5], &[record]),
            "1 fragment at pixel 4,5:\n  #0 pass 1 draw 2 primitive 3: depth 0.75 failed the stencil test, discarded\n"
        );
        assert_eq!(
            format_history([0, 0], &[]),
            "no fragment touched pixel 0,0\n"
        );
    }
}

#[cfg(test)]
mod props {
    use super::tests_support::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(16))]
        /// Going back to step `n` of a fragment's warp gives the
        /// registers, masks and stack that going forward to `n` gave.
        #[test]
        fn rewinding_a_fragment_reproduces_every_state(x in 0u32..3, y in 0u32..8, fraction in 0.0f64..1.0) {
            let (vs, fs) = programs();
            let f = frame(&vs, &fs, 4);
            let Ok(mut s) = Session::fragment(&f, query(x, y)) else {
                return Ok(());
            };
            while s.advance().is_some() {}
            let n = (s.steps() as f64 * fraction) as u64;
            let mut forward = Session::fragment(&f, query(x, y)).unwrap();
            while forward.steps() < n {
                forward.advance();
            }
            s.rewind(n);
            prop_assert_eq!(s.trace(), forward.trace());
            prop_assert_eq!(s.warp().exec_mask(), forward.warp().exec_mask());
            prop_assert_eq!(s.warp().frames(), forward.warp().frames());
            for r in 0..s.program().num_regs {
                let r = wgsim_vm::bytecode::Reg(r);
                prop_assert_eq!(s.reg(r), forward.reg(r));
            }
        }
    }
}
