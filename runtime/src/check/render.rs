//! The checkers of a render pass (`wgsim render --check`): every vertex
//! and fragment invocation of every draw of the pass is unordered with
//! every other (WGSL has no barrier in those stages, and neither draw
//! order nor rasterization order orders storage accesses), so two
//! accesses to a word of one buffer race when different invocations make
//! them, one writes and neither is atomic, through whichever bindings of
//! whichever draws' shaders.
//!
//! The pipeline tells [`PassChecks`] where each draw begins
//! ([`PassChecks::begin_draw`]), how many primitives it rasterizes, and
//! which invocation each lane of a warp about to run is
//! ([`PassChecks::vertex_warp`], [`PassChecks::fragment_warp`]); the
//! reports come from [`PassChecks::finish`] at the end of the pass.

use super::{
    BoundsChecker, BoundsReport, Checkers, Checks, RaceChecker, RaceReport, RenderNumbering,
};
use wgsim_vm::bytecode::Program;
use wgsim_vm::exec::Observer;
use wgsim_vm::texture::TextureUnit;

/// The checkers of one render pass: [`Checkers`] (the observer of its
/// warps) and how the pass's invocations are numbered.
pub struct PassChecks {
    checkers: Checkers,
    numbering: RenderNumbering,
    /// The current draw's programs: their indices in the race and bounds
    /// checkers.
    vertex: (usize, usize),
    fragment: Option<(usize, usize)>,
    lanes: Vec<(u32, u32)>,
}

/// How one program's memories and textures are backed in a draw: per
/// memory, the buffer's identity and size in words (`None`: private
/// memory), and the texture unit serving its texture slots.
pub type Backing<'a> = (&'a [Option<(usize, usize)>], &'a dyn TextureUnit);

impl PassChecks {
    /// The checkers `checks` asks for, or `None` when it asks for none.
    pub fn new(checks: Checks) -> Option<PassChecks> {
        checks.any().then(|| PassChecks {
            checkers: Checkers {
                races: checks.races.then(RaceChecker::render_pass),
                bounds: checks.bounds.then(BoundsChecker::render_pass),
            },
            numbering: RenderNumbering::default(),
            vertex: (0, 0),
            fragment: None,
            lanes: Vec::new(),
        })
    }

    /// A draw of `instances` with these programs starts; or why the pass
    /// is too big to check.
    pub fn begin_draw(
        &mut self,
        instances: std::ops::Range<u32>,
        vertex: (&Program, Backing),
        fragment: Option<(&Program, Backing)>,
    ) -> Result<(), String> {
        self.numbering.begin_draw(instances)?;
        self.vertex = self.add_program(vertex);
        self.fragment = fragment.map(|f| self.add_program(f));
        Ok(())
    }

    /// `program`'s indices in the race and bounds checkers.
    fn add_program(
        &mut self,
        (program, (buffers, textures)): (&Program, Backing),
    ) -> (usize, usize) {
        (
            self.checkers
                .races
                .as_mut()
                .map_or(0, |r| r.add_program(program, buffers, textures)),
            self.checkers
                .bounds
                .as_mut()
                .map_or(0, |b| b.add_program(program)),
        )
    }

    /// The current draw rasterizes `count` primitives.
    pub fn primitives(&mut self, count: usize) -> Result<(), String> {
        self.numbering.primitives(count)
    }

    /// A vertex warp shading `indices` (lane by lane) of `instance` is
    /// about to run: the observer to run it with.
    pub fn vertex_warp(&mut self, indices: &[u32], instance: u32) -> &mut dyn Observer {
        self.lanes.clear();
        for &index in indices {
            self.lanes.push(self.numbering.vertex(index, instance));
        }
        self.start(self.vertex);
        &mut self.checkers
    }

    /// A fragment warp is about to run: lane `i` shades the fragment at
    /// pixel `lanes[i].1` of the draw's rasterized primitive `lanes[i].0`
    /// (`None`: no fragment), at `sample` with per-sample shading.
    pub fn fragment_warp(
        &mut self,
        lanes: impl IntoIterator<Item = Option<(u32, [u32; 2])>>,
        sample: Option<u32>,
    ) -> &mut dyn Observer {
        self.lanes.clear();
        for lane in lanes {
            self.lanes.push(match lane {
                Some((primitive, pixel)) => self.numbering.fragment(primitive, pixel, sample),
                // Never accesses memory: any number will do.
                None => (u32::MAX, u32::MAX),
            });
        }
        if let Some(f) = self.fragment {
            self.start(f);
        }
        &mut self.checkers
    }

    fn start(&mut self, (race_program, bounds_program): (usize, usize)) {
        if let Some(r) = &mut self.checkers.races {
            r.start_render_warp(race_program, &self.lanes);
        }
        if let Some(b) = &mut self.checkers.bounds {
            b.start_render_warp(bounds_program, &self.lanes);
        }
    }

    /// The pass ended: the reports.
    pub fn finish(self) -> (Option<RaceReport>, Option<BoundsReport>) {
        let mut checkers = self.checkers;
        if let Some(r) = &mut checkers.races {
            r.set_numbering(self.numbering.clone());
        }
        if let Some(b) = &mut checkers.bounds {
            b.set_numbering(self.numbering);
        }
        checkers.finish()
    }
}

/// The checkers, locked (a poisoned lock only means another tile
/// panicked; the state is still whole).
pub(crate) fn lock(checks: &std::sync::Mutex<PassChecks>) -> std::sync::MutexGuard<'_, PassChecks> {
    checks.lock().unwrap_or_else(|e| e.into_inner())
}
