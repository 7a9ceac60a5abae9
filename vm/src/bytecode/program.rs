//! A program: one entry point's code with everything the VM and the
//! runtime need to run it (registers, constants, stage interface, memories,
//! texture bindings, debug information), and the verifier of the
//! invariants listed in [`crate::bytecode`].

use super::binding::{ImageClass, SamplerSlot, TextureSlot};
use super::image::ImageOp;
use super::layout::MemVar;
use super::op::{Category, Op};
use super::operand::{Pc, Reg, ScalarKind};
use std::fmt;

/// A saved mask state of one structured construct (the VM's SIMT stack).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Frame {
    /// An `if`: `parent` is restored at `EndIf`, `else_mask` at `Else`.
    If { parent: u64, else_mask: u64 },
    /// A loop: `parent` is restored when it exits; `running` are the lanes
    /// still iterating (not broken out).
    Loop { parent: u64, running: u64 },
    /// A switch: `parent` is restored at `SwitchEnd`.
    Switch { parent: u64 },
    /// An inlined call of `func`: `parent` is restored at `CallEnd`.
    Call { parent: u64, func: u32 },
}

/// The shader stage of a program.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Stage {
    Vertex,
    Fragment,
    Compute,
}

/// Builtin values (names follow naga's `BuiltIn`).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum BuiltIn {
    Position,
    VertexIndex,
    InstanceIndex,
    FrontFacing,
    FragDepth,
    SampleIndex,
    SampleMask,
    GlobalInvocationId,
    LocalInvocationId,
    LocalInvocationIndex,
    WorkgroupId,
    NumWorkgroups,
    /// The primitive's index in its instance (fragment).
    PrimitiveIndex,
    /// The warp's width (compute and fragment).
    SubgroupSize,
    /// The lane in the warp (compute and fragment).
    SubgroupInvocationId,
    /// The warp's index in its workgroup (compute).
    SubgroupId,
    /// The number of warps of a workgroup (compute).
    NumSubgroups,
    /// `@builtin(clip_distances)`: a vertex output `array<f32, N>`
    /// (`N <= 8`), one user clip plane per element.
    ClipDistances,
}

/// Where a stage input or output lives.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum IoBinding {
    BuiltIn(BuiltIn),
    /// A user `@location(n)` (for a fragment output, `@blend_src(0)` too).
    Location(u32),
    /// The fragment output `@location(0) @blend_src(1)`: the second source
    /// colour of dual-source blending.
    SecondBlendSource,
}

/// Interpolation of a user varying (naga's `Interpolation` and `Sampling`).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, Default)]
pub enum Interpolation {
    #[default]
    Perspective,
    Linear,
    Flat,
}

/// Where within a pixel a varying is interpolated.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, Default)]
pub enum Sampling {
    #[default]
    Center,
    Centroid,
    Sample,
    First,
    Either,
}

/// One stage input or output: `components` consecutive registers from `first`.
#[derive(Clone, PartialEq, Debug)]
pub struct IoSlot {
    pub binding: IoBinding,
    pub first: Reg,
    pub components: u32,
    pub kind: ScalarKind,
    pub interpolation: Interpolation,
    pub sampling: Sampling,
    /// The WGSL name (argument or struct member), for messages.
    pub name: String,
}

/// What kind of memory a [`MemorySlot`] is.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum MemoryKind {
    /// `var<uniform>`.
    Uniform,
    /// `var<storage, read>` (`read_only`) or `var<storage, read_write>`.
    Storage { read_only: bool },
    /// The workgroup's shared memory (all `var<workgroup>` variables).
    Workgroup,
    /// `var<immediate>`: the pipeline's immediate data (WebGPU
    /// `setImmediates`, push constants), the variable at byte 0; read-only.
    /// Bound under [`IMMEDIATE_DATA`].
    Immediate,
}

/// The `(group, binding)` key under which a dispatch or draw finds its
/// immediate data, as if it were a buffer binding (no real group reaches
/// it: WebGPU has at most 4).
pub const IMMEDIATE_DATA: (u32, u32) = (u32::MAX, 0);

/// A memory the program addresses ([`Mem`](crate::bytecode::Mem) indexes these).
#[derive(Clone, PartialEq, Debug)]
pub struct MemorySlot {
    pub kind: MemoryKind,
    /// `@group` and `@binding` (`None` for workgroup memory).
    pub binding: Option<(u32, u32)>,
    /// The size of the declared type in bytes (for a runtime-sized array,
    /// the size with zero elements); workgroup memory is exactly this big.
    pub min_size: u32,
    /// For a runtime-sized array at the end: its element stride.
    pub runtime_stride: Option<u32>,
    /// The WGSL variable name and type, for messages (`buf: array<u32>`).
    pub name: String,
    pub type_name: String,
    /// The variables it holds with their layouts (one for a binding, every
    /// `var<workgroup>` for workgroup memory), to name an address.
    pub vars: Vec<MemVar>,
}

/// A source location: 1-based line and column.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, Default)]
pub struct SourceLoc {
    pub line: u32,
    pub column: u32,
}

/// A named WGSL variable the debugger can show.
#[derive(Clone, PartialEq, Debug)]
pub struct VarInfo {
    pub name: String,
    /// The WGSL type, e.g. `vec3<f32>`.
    pub type_name: String,
    /// The scalar kind of each component register, in order.
    pub components: Vec<ScalarKind>,
    pub first: Reg,
    /// The instructions during which the variable is in scope.
    pub scope: std::ops::Range<Pc>,
    /// The inlined call (index into [`Program::functions`]) it belongs to.
    pub function: u32,
    /// A module-scope variable (`var<private>`): recorded with the entry
    /// point (`function` 0) but visible in every function's frame.
    pub module_scope: bool,
}

/// A WGSL function, as it was inlined (index 0 is the entry point).
#[derive(Clone, PartialEq, Debug)]
pub struct FunctionInfo {
    pub name: String,
}

/// Debug information: maps instructions back to WGSL.
#[derive(Clone, PartialEq, Debug, Default)]
pub struct DebugInfo {
    /// The source file name, for messages.
    pub file: String,
    /// `locs[pc]` is where `code[pc]` came from.
    pub locs: Vec<SourceLoc>,
    pub vars: Vec<VarInfo>,
    /// The indexed accesses that [`Op::CheckBounds`] checks (empty unless
    /// the program was compiled with bounds checks).
    pub bounds: Vec<BoundsSite>,
}

/// An indexed access checked by [`Op::CheckBounds`].
#[derive(Clone, PartialEq, Debug)]
pub struct BoundsSite {
    /// The access as written in the source (`data.values[i + 1u]`).
    pub text: String,
    /// What robust access does past the end: `true` for a fixed-size array,
    /// vector or matrix (the index is clamped to the last element), `false`
    /// for a runtime-sized array (reads give zero, writes are dropped).
    pub clamped: bool,
    /// For a texture instruction's operand (checked by the runtime, which
    /// knows the texture's size, rather than by
    /// [`Op::CheckBounds`](crate::bytecode::Op::CheckBounds)): which.
    pub operand: Option<TexelOperand>,
}

/// An integer operand of a `textureLoad` or `textureStore` that must be in
/// range (a load clamps it into range; a store out of range is dropped).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct TexelOperand {
    /// The instruction: [`Program::image_ops`]`[image]`.
    pub image: u32,
    pub axis: TexelAxis,
}

/// Which operand of a texture instruction: a coordinate, the array
/// layer, the mip level, the sample.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Debug)]
pub enum TexelAxis {
    X,
    Y,
    Z,
    ArrayIndex,
    Level,
    Sample,
}

impl TexelAxis {
    /// The coordinate axes, in order.
    pub const COORDS: [TexelAxis; 3] = [TexelAxis::X, TexelAxis::Y, TexelAxis::Z];

    /// How a report names it.
    pub fn name(self) -> &'static str {
        match self {
            TexelAxis::X => "x coordinate",
            TexelAxis::Y => "y coordinate",
            TexelAxis::Z => "z coordinate",
            TexelAxis::ArrayIndex => "array index",
            TexelAxis::Level => "mip level",
            TexelAxis::Sample => "sample index",
        }
    }
}

/// One compiled entry point.
#[derive(Clone, PartialEq, Debug)]
pub struct Program {
    pub entry: String,
    pub stage: Stage,
    /// `@workgroup_size` (compute) or `[1, 1, 1]`.
    pub workgroup_size: [u32; 3],
    pub code: Vec<Op>,
    pub num_regs: u32,
    /// Registers preloaded in every lane when a warp is created:
    /// `(register, bits)`. The compiler never writes them, so they survive
    /// from one run of the warp to the next; `var` initial values are
    /// ordinary `Mov`s at the start of the program.
    pub constants: Vec<(Reg, u32)>,
    pub inputs: Vec<IoSlot>,
    pub outputs: Vec<IoSlot>,
    pub memories: Vec<MemorySlot>,
    /// Texture bindings the program uses (sorted by group and binding).
    pub textures: Vec<TextureSlot>,
    /// Sampler bindings the program uses (sorted by group and binding).
    pub samplers: Vec<SamplerSlot>,
    /// Operands of the [`Op::Image`] instructions.
    pub image_ops: Vec<ImageOp>,
    /// The program computes derivatives ([`Op::Deriv`], or implicit-LOD
    /// sampling), or is a fragment program with subgroup operations (whose
    /// subgroups are made of quads, as on GPUs): it must run on 2x2 quads,
    /// with helper lanes, in warps of at least 4 lanes, and `discard`
    /// demotes lanes to helpers.
    pub uses_derivatives: bool,
    /// Functions by call id ([`Op::CallBegin`]); `functions[0]` is the entry point.
    pub functions: Vec<FunctionInfo>,
    pub debug: DebugInfo,
}

/// A structural error in a [`Program`] (a compiler bug, never user error).
#[derive(Clone, PartialEq, Debug)]
pub struct VerifyError {
    pub pc: Pc,
    pub message: String,
}

impl fmt::Display for VerifyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "invalid bytecode at {}: {}", self.pc, self.message)
    }
}

impl std::error::Error for VerifyError {}

impl Program {
    /// The program has subgroup operations ([`Category::Subgroup`]
    /// instructions): its warps are its subgroups, of at least 4 lanes.
    pub fn uses_subgroups(&self) -> bool {
        self.code
            .iter()
            .any(|op| op.category() == Category::Subgroup)
    }

    /// This program without its debug information: every instruction's
    /// source location reset and no variable map (the file name stays, for
    /// error messages). Execution never reads the debug information, so the
    /// stripped program runs exactly as the original; the debug-info
    /// benchmark compares the two.
    pub fn strip_debug_info(&mut self) {
        self.debug.locs = vec![SourceLoc::default(); self.code.len()];
        self.debug.vars = Vec::new();
        self.debug.locs.shrink_to_fit();
    }

    /// The registers instruction `op` of this program reads and writes,
    /// exactly: like [`Op::reg_ranges`], with the operands of an
    /// [`Op::Image`] taken from its [`ImageOp`] instead of its window.
    pub fn op_reg_ranges(&self, op: &Op) -> Vec<(Reg, u32)> {
        match *op {
            Op::Image { index, .. } => match self.image_ops.get(index as usize) {
                Some(image) => image.reg_ranges(),
                None => op.reg_ranges(),
            },
            _ => op.reg_ranges(),
        }
    }

    /// The texture, sampler and result-count rules of one image op.
    fn verify_image_op(&self, image: &ImageOp) -> Result<(), String> {
        let texture = image.texture();
        let slot = self
            .textures
            .get(texture as usize)
            .ok_or_else(|| format!("texture {texture} not declared"))?;
        let coords = |n: u32| {
            if n == slot.dim.coords() {
                Ok(())
            } else {
                Err(format!(
                    "{n} coordinates for a {:?} texture (`{}`)",
                    slot.dim, slot.name
                ))
            }
        };
        match *image {
            ImageOp::Sample {
                sampler,
                results,
                ncoords,
                array_index,
                gather,
                ..
            } => {
                if sampler as usize >= self.samplers.len() {
                    return Err(format!("sampler {sampler} not declared"));
                }
                if gather.is_some_and(|c| c > 3) {
                    return Err(format!("gather of component {gather:?}"));
                }
                let want = if matches!(slot.class, ImageClass::Depth { .. }) && gather.is_none() {
                    1
                } else {
                    4
                };
                if results != want {
                    return Err(format!("sample with {results} results, expected {want}"));
                }
                coords(ncoords)?;
                if array_index.is_some() != slot.arrayed {
                    return Err(format!("array index mismatch for `{}`", slot.name));
                }
            }
            ImageOp::Load {
                results,
                ncoords,
                array_index,
                ..
            } => {
                if !(results == 1 || results == 4) {
                    return Err(format!("load with {results} results"));
                }
                coords(ncoords)?;
                if array_index.is_some() != slot.arrayed {
                    return Err(format!("array index mismatch for `{}`", slot.name));
                }
            }
            ImageOp::Store {
                ncoords,
                array_index,
                ..
            } => {
                coords(ncoords)?;
                if array_index.is_some() != slot.arrayed {
                    return Err(format!("array index mismatch for `{}`", slot.name));
                }
            }
            ImageOp::Query { results, .. } => {
                if !(1..=3).contains(&results) {
                    return Err(format!("query with {results} results"));
                }
            }
        }
        Ok(())
    }

    /// Check the structural invariants listed in the module documentation.
    pub fn verify(&self) -> Result<(), VerifyError> {
        let err = |pc: usize, message: String| VerifyError {
            pc: pc as Pc,
            message,
        };
        if self.code.last() != Some(&Op::End) {
            return Err(err(self.code.len(), "code does not end with End".into()));
        }
        if self.debug.locs.len() != self.code.len() {
            return Err(err(0, "debug.locs does not cover the code".into()));
        }
        let n = self.num_regs;
        let check_reg = |pc: usize, (r, count): (Reg, u32)| {
            if r.0.checked_add(count).is_none_or(|end| end > n) {
                Err(err(
                    pc,
                    format!("register {r} (+{count}) out of range ({n} registers)"),
                ))
            } else {
                Ok(())
            }
        };
        for &(r, _) in &self.constants {
            check_reg(0, (r, 1))?;
        }
        for slot in self.inputs.iter().chain(&self.outputs) {
            check_reg(0, (slot.first, slot.components))?;
        }
        for var in &self.debug.vars {
            check_reg(0, (var.first, var.components.len() as u32))?;
        }
        // Nesting: every construct opener is matched by its closer.
        let mut nest: Vec<&'static str> = Vec::new();
        for (pc, op) in self.code.iter().enumerate() {
            for range in op.reg_ranges() {
                check_reg(pc, range)?;
            }
            match *op {
                Op::Image { index, regs, nregs } => {
                    let image = self
                        .image_ops
                        .get(index as usize)
                        .ok_or_else(|| err(pc, format!("image op {index} not declared")))?;
                    self.verify_image_op(image)
                        .map_err(|message| err(pc, message))?;
                    for (r, count) in image.reg_ranges() {
                        check_reg(pc, (r, count))?;
                        if count > 0 && (r.0 < regs.0 || r.0 + count > regs.0 + nregs) {
                            return Err(err(
                                pc,
                                format!("image op operand {r} (+{count}) outside its window"),
                            ));
                        }
                    }
                    if image.implicit_lod() && !self.uses_derivatives {
                        return Err(err(
                            pc,
                            "implicit-LOD sampling in a program without uses_derivatives".into(),
                        ));
                    }
                }
                _ if op
                    .as_vector()
                    .is_some_and(|(f, v)| v.n == 0 || v.splat >> f.arity() != 0) =>
                {
                    return Err(err(pc, format!("malformed vector instruction {op:?}")));
                }
                Op::FDot { n, .. } | Op::FLength { n, .. } | Op::FNormalize { n, .. }
                    if !(2..=4).contains(&n) =>
                {
                    return Err(err(pc, format!("vector of {n} components (2 to 4)")));
                }
                Op::Deriv { .. } if !self.uses_derivatives => {
                    return Err(err(
                        pc,
                        "derivative in a program without uses_derivatives".into(),
                    ));
                }
                _ => {}
            }
            if let Some(t) = op.targets() {
                if t as usize > self.code.len() {
                    return Err(err(pc, format!("jump target {t} out of range")));
                }
            }
            if let Some(m) = op.mem() {
                if m.0 as usize >= self.memories.len() {
                    return Err(err(pc, format!("memory {m} not declared")));
                }
            }
            match op {
                Op::If { .. } => nest.push("if"),
                Op::LoopBegin { .. } => nest.push("loop"),
                Op::SwitchBegin => nest.push("switch"),
                Op::CallBegin { func } => {
                    if *func as usize >= self.functions.len() {
                        return Err(err(pc, format!("function {func} not declared")));
                    }
                    nest.push("call")
                }
                Op::Else { .. } if nest.last() != Some(&"if") => {
                    return Err(err(pc, "Else outside if".into()))
                }
                Op::Case { .. } if nest.last() != Some(&"switch") => {
                    return Err(err(pc, "Case outside switch".into()))
                }
                Op::LoopContinuing { .. } | Op::BreakIf { .. } if nest.last() != Some(&"loop") => {
                    return Err(err(pc, format!("{op:?} outside loop")))
                }
                Op::EndIf | Op::LoopEnd { .. } | Op::SwitchEnd | Op::CallEnd => {
                    let want = match op {
                        Op::EndIf => "if",
                        Op::LoopEnd { .. } => "loop",
                        Op::SwitchEnd => "switch",
                        _ => "call",
                    };
                    if nest.pop() != Some(want) {
                        return Err(err(pc, format!("{op:?} does not close a {want}")));
                    }
                }
                _ => {}
            }
        }
        if !nest.is_empty() {
            return Err(err(
                self.code.len(),
                format!("unclosed constructs: {nest:?}"),
            ));
        }
        Ok(())
    }
}
