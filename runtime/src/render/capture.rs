//! Hooks a debugger sets on a draw: record every fragment at one pixel
//! (pixel history), keep the starting state of the warps that shade that
//! pixel or one vertex (so a debugging session can replay them exactly),
//! and run fragment warps with a caller's runner (visual probes).
//!
//! None of this is on the normal path: [`super::draw`] passes
//! [`DrawHooks::none`], and each hook is an `Option` tested once per warp.

use super::depth_stencil::DsOutcome;
use crate::texture::{BoundTexture, Sampler, Texture, TextureBindings, TextureError};
use std::sync::Mutex;
use wgsim_vm::bytecode::{Program, Reg};
use wgsim_vm::exec::{ExecOptions, Memory, Trap, Warp};
use wgsim_vm::precision::MathMode;
use wgsim_vm::texture::TextureUnit;

/// What one lane of a captured warp holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LaneId {
    /// No invocation (past the last quad or vertex of the warp).
    Empty,
    /// The fragment (or helper) at pixel `(x, y)`.
    Pixel { x: u32, y: u32 },
    /// The vertex `index` of instance `instance`.
    Vertex { index: u32, instance: u32 },
}

/// A warp as it was about to run: enough to run it again, identically.
#[derive(Clone, Debug, PartialEq)]
pub struct WarpStart {
    /// Lanes of the warp.
    pub width: usize,
    /// The initial exec mask (including helper lanes).
    pub active: u64,
    /// Helper lanes (never write memory).
    pub helpers: u64,
    /// Every register's lanes after input setup (`Program::num_regs` of
    /// them, in order).
    pub registers: Vec<Vec<u32>>,
    /// The lane of the invocation asked for.
    pub lane: usize,
    /// What each lane holds.
    pub lanes: Vec<LaneId>,
    /// The words of each of the program's memories (`Program::memories`
    /// order) when the warp started.
    pub memories: Vec<Vec<u32>>,
    /// How the warp computes float built-ins.
    pub math: MathMode,
}

impl WarpStart {
    /// Snapshot `warp` (started, inputs set) with `memories`.
    pub(crate) fn capture(
        warp: &Warp,
        program: &Program,
        memories: &[Memory],
        lane: usize,
        lanes: Vec<LaneId>,
        math: MathMode,
    ) -> WarpStart {
        use std::sync::atomic::Ordering;
        WarpStart {
            width: warp.width(),
            active: warp.exec_mask(),
            helpers: warp.helpers(),
            registers: (0..program.num_regs)
                .map(|r| warp.reg(Reg(r)).to_vec())
                .collect(),
            lane,
            lanes,
            memories: memories
                .iter()
                .map(|m| m.iter().map(|w| w.load(Ordering::Relaxed)).collect())
                .collect(),
            math,
        }
    }

    /// A fresh warp for `program` in this state.
    pub fn restore(&self, program: &Program) -> Result<Warp, Trap> {
        let mut warp = Warp::new(program, self.width)?;
        warp.set_math_mode(self.math);
        if self.helpers != 0 || program.uses_derivatives {
            warp.start_with_helpers(self.active, self.helpers);
        } else {
            warp.start(self.active);
        }
        for (r, lanes) in self.registers.iter().enumerate() {
            warp.reg_mut(Reg(r as u32)).copy_from_slice(lanes);
        }
        Ok(warp)
    }
}

/// One sample's depth/stencil test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleTest {
    pub sample: u32,
    /// The depth tested (with depth bias, or the shader's `frag_depth`).
    pub depth: f32,
    pub outcome: DsOutcome,
}

/// One fragment that touched the recorded pixel (pixel history).
#[derive(Clone, Debug, PartialEq)]
pub struct FragmentRecord {
    /// Index of the pass in the scene and of the draw in its pass (set by
    /// the scene; 0 for a single draw).
    pub pass: usize,
    pub draw: usize,
    /// The rasterized primitive (fan triangle, line or point) of the draw.
    pub primitive: u32,
    /// With per-sample shading: the sample this invocation shaded.
    pub sample: Option<u32>,
    /// Samples covered (after the pipeline's sample mask).
    pub covered: u16,
    /// The depth and stencil tests ran before shading.
    pub early_tests: bool,
    /// Every tested sample, in order (empty: no depth/stencil work).
    pub tests: Vec<SampleTest>,
    /// The fragment shader ran (false: rejected by early tests, or a
    /// depth-only pipeline, whose `written` samples are depth writes).
    pub shaded: bool,
    /// The shader executed `discard`.
    pub discarded: bool,
    /// The shader's `@location(0)` output (RGBA, raw bits), when shaded.
    pub color: Option<[u32; 4]>,
    /// Samples written by the output merger.
    pub written: u16,
}

impl FragmentRecord {
    /// Whether sample `s` passed the depth and stencil tests (a fragment
    /// without tests passes every covered sample) and was not discarded.
    pub fn passed(&self, s: u32) -> bool {
        if self.discarded || self.covered >> s & 1 == 0 {
            return false;
        }
        self.tests
            .iter()
            .find(|t| t.sample == s)
            .is_none_or(|t| t.outcome == DsOutcome::Passed)
    }
}

/// A recorded fragment and, when asked and shaded, its warp.
#[derive(Clone, Debug, PartialEq)]
pub struct FragmentCapture {
    pub record: FragmentRecord,
    pub warp: Option<WarpStart>,
}

/// What the hooks of one draw recorded.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Captured {
    /// Fragments at the recorded pixel, in the order the merger saw them.
    pub fragments: Vec<FragmentCapture>,
    /// The warp of the captured vertex.
    pub vertex: Option<WarpStart>,
}

/// What a [`WarpRunner`] runs a fragment warp with.
pub struct WarpRun<'a> {
    pub program: &'a Program,
    pub memories: &'a [Memory<'a>],
    pub textures: &'a dyn TextureUnit,
    pub exec: &'a ExecOptions,
    /// The pixel of each lane that shades a fragment (`None`: helper,
    /// inactive or empty).
    pub pixels: &'a [Option<[u32; 2]>],
}

/// Runs fragment warps in place of the pipeline (e.g. one instruction at
/// a time, watching a source line).
pub trait WarpRunner: Sync {
    /// Run `warp` (started, inputs set) to its end.
    fn run(&self, warp: &mut Warp, run: &WarpRun) -> Result<(), Trap>;
}

/// The debugger's hooks on one draw.
#[derive(Default)]
pub struct DrawHooks<'a> {
    /// Record every fragment at this pixel.
    pub pixel: Option<[u32; 2]>,
    /// With `pixel`: also keep the starting state of their warps.
    pub capture_fragments: bool,
    /// Keep the starting state of the warp shading vertex `(index, instance)`.
    pub vertex: Option<(u32, u32)>,
    /// Run every fragment warp with this runner.
    pub fragment_runner: Option<&'a dyn WarpRunner>,
    /// The pass's checkers (`--check`): every vertex and fragment warp
    /// runs observed by them (tiles are then shaded on one thread).
    pub checks: Option<&'a Mutex<crate::check::PassChecks>>,
    pub(crate) captured: Mutex<Captured>,
}

impl<'a> DrawHooks<'a> {
    /// No hooks: the normal path.
    pub fn none() -> DrawHooks<'a> {
        DrawHooks::default()
    }

    /// Only a fragment warp runner.
    pub fn with_fragment_runner(runner: &'a dyn WarpRunner) -> DrawHooks<'a> {
        DrawHooks {
            fragment_runner: Some(runner),
            ..DrawHooks::default()
        }
    }

    /// The same hooks, with the pass's checkers watching every warp.
    pub fn checked(self, checks: Option<&'a Mutex<crate::check::PassChecks>>) -> DrawHooks<'a> {
        DrawHooks { checks, ..self }
    }

    /// What was recorded so far (leaving nothing behind).
    pub fn take(&self) -> Captured {
        std::mem::take(&mut *self.lock())
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Captured> {
        // A poisoned lock only means another tile panicked; its data is
        // still whole.
        self.captured.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub(crate) fn push_fragment(&self, capture: FragmentCapture) {
        self.lock().fragments.push(capture);
    }

    pub(crate) fn set_vertex(&self, start: WarpStart) {
        self.lock().vertex = Some(start);
    }
}

/// Textures and samplers owned by a debugging session (copies of those a
/// draw ran with), bound like the draw bound them.
#[derive(Debug, Default)]
pub struct OwnedTextures {
    /// One per `Program::textures` slot.
    pub textures: Vec<Texture>,
    /// The view each is bound through.
    pub views: Vec<crate::texture::TextureView>,
    /// One per `Program::samplers` slot.
    pub samplers: Vec<Sampler>,
}

impl OwnedTextures {
    /// Copies of `textures` (each texel of each level) and `samplers`.
    pub fn copy(textures: &[BoundTexture], samplers: &[&Sampler]) -> Result<Self, TextureError> {
        let mut owned = Vec::with_capacity(textures.len());
        for t in textures {
            owned.push(copy_texture(t.texture)?);
        }
        Ok(OwnedTextures {
            textures: owned,
            views: textures.iter().map(|t| t.view).collect(),
            samplers: samplers.iter().map(|s| **s).collect(),
        })
    }

    /// Copies of these textures' texels, and the same samplers.
    pub fn duplicate(&self) -> OwnedTextures {
        OwnedTextures {
            textures: self.textures.iter().map(Texture::duplicate).collect(),
            views: self.views.clone(),
            samplers: self.samplers.clone(),
        }
    }

    /// Put back the texels of `from`, a [`OwnedTextures::duplicate`] of
    /// these made earlier.
    pub fn restore(&self, from: &OwnedTextures) {
        for (t, f) in self.textures.iter().zip(&from.textures) {
            t.copy_texels_from(f);
        }
    }

    /// The texture unit binding them to `program`'s slots.
    pub fn bindings(&self, program: &Program) -> Result<TextureBindings<'_>, TextureError> {
        let bound: Vec<BoundTexture> = self
            .textures
            .iter()
            .enumerate()
            .map(|(k, texture)| BoundTexture {
                texture,
                view: self.views.get(k).copied().unwrap_or_default(),
            })
            .collect();
        let samplers: Vec<&Sampler> = self.samplers.iter().collect();
        TextureBindings::new(&program.textures, &program.samplers, &bound, &samplers)
    }
}

/// A texture with the same descriptor and texels.
fn copy_texture(t: &Texture) -> Result<Texture, TextureError> {
    let copy = Texture::new(crate::texture::TextureDescriptor {
        format: t.format(),
        size: t.size(),
        dimension: t.dimension(),
        mip_level_count: t.mip_level_count(),
        sample_count: t.sample_count(),
    })?;
    for level in 0..t.mip_level_count() {
        copy.set_level_bytes(level, &t.level_bytes(level))?;
    }
    Ok(copy)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(covered: u16, tests: &[(u32, DsOutcome)], discarded: bool) -> FragmentRecord {
        FragmentRecord {
            pass: 0,
            draw: 0,
            primitive: 0,
            sample: None,
            covered,
            early_tests: false,
            tests: tests
                .iter()
                .map(|&(sample, outcome)| SampleTest {
                    sample,
                    depth: 0.5,
                    outcome,
                })
                .collect(),
            shaded: true,
            discarded,
            color: None,
            written: 0,
        }
    }

    #[test]
    fn a_fragment_passes_the_samples_it_covers_and_that_pass_their_tests() {
        let r = record(
            0b0101,
            &[(0, DsOutcome::Passed), (2, DsOutcome::DepthFailed)],
            false,
        );
        assert!(r.passed(0));
        assert!(!r.passed(1), "not covered");
        assert!(!r.passed(2), "failed its depth test");
        assert!(record(0b1, &[], false).passed(0), "no tests: passes");
        assert!(!record(0b1, &[], true).passed(0), "discarded");
    }

    #[test]
    fn hooks_hand_over_what_they_recorded_once() {
        let hooks = DrawHooks::none();
        hooks.push_fragment(FragmentCapture {
            record: record(1, &[], false),
            warp: None,
        });
        assert_eq!(hooks.take().fragments.len(), 1);
        assert!(hooks.take().fragments.is_empty());
    }
}
