//! The wgsim bytecode: the one interface between the compiler and the VM.
//!
//! # Model
//!
//! A [`Program`] is one entry point with every function it calls inlined.
//! It runs on a *warp* of `W` lanes. Its state is:
//!
//! - a register file of [`Program::num_regs`] *scalar* registers. One register
//!   holds one 32-bit value (the bits of an `f32`, `i32`, `u32` or `bool`) for
//!   every lane of the warp, so a `vec4<f32>` occupies four consecutive
//!   registers and a `mat4x4<f32>` sixteen (column-major: column `c`, row `r`
//!   is register `base + c * rows + r`). A `bool` is `0` or `1`.
//! - the *exec mask*: which lanes are active, plus a stack of [`Frame`]s that
//!   save masks for structured control flow (see below).
//! - memories: the buffers bound to the program ([`MemorySlot`]) and the
//!   workgroup's shared memory, addressed in bytes.
//!
//! # Masking
//!
//! *ALU instructions write every lane.* The value an ALU instruction leaves in
//! an inactive lane is unspecified, and the compiler guarantees it is never
//! observed: a temporary is only read under the mask (or a subset of the
//! mask) it was written under. This keeps the lane loops free of masks, so the
//! Rust compiler vectorises them. Everything with an effect that outlives the
//! current mask respects it: [`Op::MovMasked`] (stores to `var`s),
//! [`Op::StoreIdx`], memory stores, atomics, and the mask instructions.
//!
//! Division by zero, out-of-range shifts and conversions, and out-of-bounds
//! addresses are all defined (WGSL's rules, or the robust-access policy
//! below), so computing garbage lanes can never trap.
//!
//! # Quads and helper lanes
//!
//! A program with [`Program::uses_derivatives`] runs on fragment warps of
//! 2x2 quads (lanes `4q..4q + 4` are quad `q`'s top-left, top-right,
//! bottom-left and bottom-right pixels, so the warp has at least 4 lanes).
//! Pixels of a quad that no primitive covers run as *helper lanes*: they are
//! in the exec mask and compute like any lane, so [`Op::Deriv`] and
//! implicit-LOD sampling see real neighbour values, but they never write
//! memory: memory stores, atomics (which return 0 to them) and texture
//! stores skip them. Register writes ([`Op::MovMasked`], [`Op::StoreIdx`])
//! do not: a helper's `var`s must hold what an active lane's would. In such
//! programs `discard` demotes lanes to helpers ([`Op::Kill`]).
//!
//! # Subgroups
//!
//! A subgroup is one warp: the subgroup instructions ([`Op::SubgroupReduce`],
//! [`Op::Ballot`], [`Op::Shuffle`], [`Op::BroadcastFirst`]) read other lanes of
//! their operand, and only lanes of the exec mask take part (helpers
//! included). They are the only instructions besides [`Op::Deriv`] and
//! implicit-LOD sampling whose result in one lane depends on another lane,
//! and they need a warp of at least 4 lanes. A fragment program with them
//! is marked [`Program::uses_derivatives`], so that its subgroups are whole
//! quads.
//!
//! # Structured control flow
//!
//! naga's IR is structured (`If`, `Switch`, `Loop`), so the merge point of
//! every construct is its end, which is also the immediate post-dominator:
//! lanes that diverge inside a construct reconverge when it ends. Each
//! construct pushes a [`Frame`] holding the masks needed to restore the exec
//! mask at its end. Lanes leaving early (`break`, `continue`, `return`,
//! `discard`) are removed from the exec mask *and* from the saved masks of
//! every frame between the current point and the construct they leave, so
//! they stay inactive until that construct's end. Every instruction that may
//! empty the exec mask takes a `skip` target: the next instruction that can
//! re-enable lanes (an `Else`, `EndIf`, `Case`, `SwitchEnd`,
//! `LoopContinuing`, `LoopEnd` or `CallEnd`), so straight-line code after
//! an early exit is skipped. (`EndIf` itself has no skip target: if every
//! lane left inside an `if`, the code after it runs with an empty mask up to
//! the next construct, harmlessly; the compiler rewrites the common
//! `if c { break } rest` into `if c { break } else { rest }` to avoid it.)
//!
//! # Robust access
//!
//! Out-of-bounds accesses never trap (policy named after naga's
//! `BoundsCheckPolicy`):
//! - indices into fixed-size arrays, vectors and matrices are clamped to the
//!   last element by the compiler (`Restrict`);
//! - indices into runtime-sized arrays are clamped to `arrayLength`, one
//!   past the end, so an out-of-range access lands outside the memory;
//! - a memory access whose 4 bytes do not lie inside its memory reads `0`
//!   and skips the write (`ReadZeroSkipWrite`): out-of-range runtime-array
//!   accesses, and buffers smaller than the shader's declared type. This is
//!   what lavapipe does (Vulkan robust buffer access).
//!
//! # Invariants (checked by [`Program::verify`])
//! - every register operand is `< num_regs`; every multi-register operand
//!   range fits;
//! - every jump target is `<= code.len()`;
//! - every memory operand names an entry of [`Program::memories`];
//! - every [`Op::Image`] names an entry of [`Program::image_ops`] whose
//!   texture and sampler are declared, whose coordinates match the
//!   texture's dimension and whose operands lie inside the op's window;
//! - derivatives and implicit-LOD sampling appear only in programs with
//!   [`Program::uses_derivatives`];
//! - the code ends with [`Op::End`] and constructs are well nested.

//!
//! # Files
//!
//! The instruction set is declared once, in [`op`]'s table (each
//! instruction's doc, operands, mnemonic and handler); everything that
//! lists instructions is generated from it. Dependencies go one way:
//! [`operand`] (registers and the small operand enums) <- [`image`] (texture
//! instruction operands), [`op`] (the table) and [`binding`] (texture and
//! sampler declarations) <- [`program`] (a program and its verifier).

pub mod binding;
pub mod image;
pub mod layout;
pub mod op;
pub mod operand;
pub mod program;

pub use binding::*;
pub use image::*;
pub use layout::{describe_offset, MemType, MemVar};
pub use op::{Category, Op, VecOp};
pub use operand::*;
pub use program::*;
