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

use crate::texture::{SamplerSlot, TextureSlot};
use std::fmt;

/// A scalar virtual register (one 32-bit value per lane).
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Debug, Default)]
pub struct Reg(pub u32);

impl Reg {
    /// The register `n` places after this one (the `n`-th component).
    pub fn offset(self, n: u32) -> Reg {
        Reg(self.0 + n)
    }
    /// Index into the register file.
    #[inline(always)]
    pub fn idx(self) -> usize {
        self.0 as usize
    }
}

impl fmt::Display for Reg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "r{}", self.0)
    }
}

/// An index into [`Program::code`].
pub type Pc = u32;

/// An index into [`Program::memories`].
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub struct Mem(pub u16);

impl fmt::Display for Mem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "m{}", self.0)
    }
}

/// Unary float functions, applied per lane: `dst[l] = f(a[l])`.
///
/// Accuracy is documented in [`crate::math`]; every function meets WGSL's
/// accuracy table for f32.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Math1 {
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sinh,
    Cosh,
    Tanh,
    Asinh,
    Acosh,
    Atanh,
    Exp,
    Exp2,
    Log,
    Log2,
    Sqrt,
    InverseSqrt,
    Floor,
    Ceil,
    /// Round half to even.
    Round,
    Trunc,
    /// `x - floor(x)`.
    Fract,
    /// `1.0`, `-1.0` or `0.0` (the sign of zero is kept); NaN gives `0.0`.
    Sign,
    /// `clamp(x, 0.0, 1.0)`; NaN gives `0.0`.
    Saturate,
    /// `x * 57.295779513082322865`.
    Degrees,
    /// `x * 0.017453292519943295474`.
    Radians,
    /// Round to the nearest f16 value and back (`quantizeToF16`).
    QuantizeToF16,
    /// Mantissa part of `frexp(x)`: in `[0.5, 1)` with the sign of `x`; `0`, Inf and NaN map to themselves.
    FrexpFract,
    /// Exponent part of `frexp(x)`, as an `i32` (0 for zero, Inf and NaN).
    FrexpExp,
}

/// The operands of a vector instruction (`Op::V<op>`, see [`Op::vector`]):
/// `n` copies of the scalar instruction, one per component `k = 0 .. n`,
/// executed in that order. Component `k` is the scalar instruction with
/// `dst + k`, `a + k`, `b + k`, `c + k`, except that an operand whose bit
/// is set in `splat` (bit 0: `a`, 1: `b`, 2: `c`) stays the same register
/// for every component (a scalar applied to a vector). Exactly the `n`
/// scalar instructions in sequence, each treating inactive lanes as it
/// does; the compiler forms these from runs of such instructions on one
/// source line, see its `vectorize` pass.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub struct VecArgs {
    pub n: u8,
    pub splat: u8,
    pub dst: Reg,
    pub a: Reg,
    pub b: Reg,
    pub c: Reg,
}

impl VecArgs {
    /// The registers of component `k`: `(dst, [a, b, c])`.
    pub fn component(&self, k: u32) -> (Reg, [Reg; 3]) {
        let reg = |bit: u8, r: Reg| {
            if self.splat >> bit & 1 == 1 {
                r
            } else {
                r.offset(k)
            }
        };
        (
            self.dst.offset(k),
            [reg(0, self.a), reg(1, self.b), reg(2, self.c)],
        )
    }
}

/// The scalar instruction a vector instruction repeats over its components.
/// Operands: `a` (and `b`, `c` for the two- and three-operand ones), in
/// the order of the scalar instruction's fields (`Select`: `a` is the
/// condition, `b` the true and `c` the false value).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum VecOp {
    Mov,
    MovMasked,
    FAdd,
    FSub,
    FMul,
    FDiv,
    FMin,
    FMax,
    FMulAdd,
    FNeg,
    FAbs,
    IAdd,
    ISub,
    IMul,
    U2F,
    S2F,
    F2U,
    F2S,
    Select,
}

impl VecOp {
    /// How many operands (`a`, `b`, `c`) the scalar instruction reads.
    pub fn arity(self) -> usize {
        use VecOp::*;
        match self {
            Mov | MovMasked | FNeg | FAbs | U2F | S2F | F2U | F2S => 1,
            FAdd | FSub | FMul | FDiv | FMin | FMax | IAdd | ISub | IMul => 2,
            FMulAdd | Select => 3,
        }
    }

    /// The scalar instruction with these registers (`b`, `c` ignored
    /// beyond [`VecOp::arity`]).
    pub fn scalar(self, dst: Reg, a: Reg, b: Reg, c: Reg) -> Op {
        use VecOp::*;
        match self {
            Mov => Op::Mov { dst, src: a },
            MovMasked => Op::MovMasked { dst, src: a },
            FAdd => Op::FAdd { dst, a, b },
            FSub => Op::FSub { dst, a, b },
            FMul => Op::FMul { dst, a, b },
            FDiv => Op::FDiv { dst, a, b },
            FMin => Op::FMin { dst, a, b },
            FMax => Op::FMax { dst, a, b },
            FMulAdd => Op::FMulAdd { dst, a, b, c },
            FNeg => Op::FNeg { dst, a },
            FAbs => Op::FAbs { dst, a },
            IAdd => Op::IAdd { dst, a, b },
            ISub => Op::ISub { dst, a, b },
            IMul => Op::IMul { dst, a, b },
            U2F => Op::U2F { dst, a },
            S2F => Op::S2F { dst, a },
            F2U => Op::F2U { dst, a },
            F2S => Op::F2S { dst, a },
            Select => Op::Select {
                dst,
                cond: a,
                t: b,
                f: c,
            },
        }
    }

    /// The inverse of [`VecOp::scalar`]: `(f, dst, [a, b, c])` of a scalar
    /// instruction a vector instruction can repeat (unused operands `Reg(0)`).
    pub fn of(op: &Op) -> Option<(VecOp, Reg, [Reg; 3])> {
        let z = Reg(0);
        Some(match *op {
            Op::Mov { dst, src } => (VecOp::Mov, dst, [src, z, z]),
            Op::MovMasked { dst, src } => (VecOp::MovMasked, dst, [src, z, z]),
            Op::FAdd { dst, a, b } => (VecOp::FAdd, dst, [a, b, z]),
            Op::FSub { dst, a, b } => (VecOp::FSub, dst, [a, b, z]),
            Op::FMul { dst, a, b } => (VecOp::FMul, dst, [a, b, z]),
            Op::FDiv { dst, a, b } => (VecOp::FDiv, dst, [a, b, z]),
            Op::FMin { dst, a, b } => (VecOp::FMin, dst, [a, b, z]),
            Op::FMax { dst, a, b } => (VecOp::FMax, dst, [a, b, z]),
            Op::FMulAdd { dst, a, b, c } => (VecOp::FMulAdd, dst, [a, b, c]),
            Op::FNeg { dst, a } => (VecOp::FNeg, dst, [a, z, z]),
            Op::FAbs { dst, a } => (VecOp::FAbs, dst, [a, z, z]),
            Op::IAdd { dst, a, b } => (VecOp::IAdd, dst, [a, b, z]),
            Op::ISub { dst, a, b } => (VecOp::ISub, dst, [a, b, z]),
            Op::IMul { dst, a, b } => (VecOp::IMul, dst, [a, b, z]),
            Op::U2F { dst, a } => (VecOp::U2F, dst, [a, z, z]),
            Op::S2F { dst, a } => (VecOp::S2F, dst, [a, z, z]),
            Op::F2U { dst, a } => (VecOp::F2U, dst, [a, z, z]),
            Op::F2S { dst, a } => (VecOp::F2S, dst, [a, z, z]),
            Op::Select { dst, cond, t, f } => (VecOp::Select, dst, [cond, t, f]),
            _ => return None,
        })
    }
}

/// Binary float functions, applied per lane: `dst[l] = f(a[l], b[l])`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Math2 {
    /// `atan2(y = a, x = b)`.
    Atan2,
    /// `pow(a, b)`, inherited from `exp2(b * log2(a))`.
    Pow,
    /// `step(edge = a, x = b)`: `1.0` if `b >= a`, else `0.0`.
    Step,
    /// `ldexp(a, b)`: `a * 2^b` with `b` an `i32`, correctly rounded.
    Ldexp,
}

/// Bit-manipulation functions on one 32-bit operand: `dst[l] = f(a[l])`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Bits1 {
    /// `countOneBits`.
    CountOneBits,
    /// `countLeadingZeros`.
    CountLeadingZeros,
    /// `countTrailingZeros`.
    CountTrailingZeros,
    /// `reverseBits`.
    ReverseBits,
    /// `firstLeadingBit` for `u32`: index of the most significant 1 bit, `0xffffffff` for 0.
    FirstLeadingBitU,
    /// `firstLeadingBit` for `i32`: index of the most significant bit that
    /// differs from the sign bit, `-1` for `0` and `-1`.
    FirstLeadingBitS,
    /// `firstTrailingBit`: index of the least significant 1 bit, `0xffffffff` for 0.
    FirstTrailingBit,
}

/// Packing functions: read `n` consecutive registers from `src`, write one `u32`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Pack {
    /// `pack4x8snorm(vec4<f32>)`.
    Snorm4x8,
    /// `pack4x8unorm(vec4<f32>)`.
    Unorm4x8,
    /// `pack2x16snorm(vec2<f32>)`.
    Snorm2x16,
    /// `pack2x16unorm(vec2<f32>)`.
    Unorm2x16,
    /// `pack2x16float(vec2<f32>)`.
    Float2x16,
    /// `pack4xI8(vec4<i32>)`: low 8 bits of each.
    I4x8,
    /// `pack4xU8(vec4<u32>)`: low 8 bits of each.
    U4x8,
    /// `pack4xI8Clamp(vec4<i32>)`: each clamped to `[-128, 127]`.
    I4x8Clamp,
    /// `pack4xU8Clamp(vec4<u32>)`: each clamped to `[0, 255]`.
    U4x8Clamp,
}

impl Pack {
    /// How many components the packed vector has.
    pub fn components(self) -> u32 {
        match self {
            Pack::Snorm2x16 | Pack::Unorm2x16 | Pack::Float2x16 => 2,
            _ => 4,
        }
    }
}

/// Atomic read-modify-write operations ([`Op::Atomic`]).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum AtomicOp {
    /// Plain atomic load (`value` ignored).
    Load,
    /// Atomic store (`dst` not written).
    Store,
    Add,
    Sub,
    And,
    Or,
    Xor,
    /// Signed minimum.
    SMin,
    /// Unsigned minimum.
    UMin,
    /// Signed maximum.
    SMax,
    /// Unsigned maximum.
    UMax,
    Exchange,
}

/// The window axis of an [`Op::Deriv`].
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum DerivAxis {
    /// Along window x (`dpdx`).
    X,
    /// Along window y (`dpdy`).
    Y,
}

/// How a [`ImageOp::Sample`] chooses its level of detail.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum SampleLod {
    /// `textureSample`, `textureSampleBias`, `textureSampleCompare`: the VM
    /// computes the coordinate gradients from the quad (coarse differences,
    /// as [`Op::Deriv`]) and the texture unit adds `bias` (f32) to the level.
    Implicit { bias: Option<Reg> },
    /// `textureSampleLevel`, `textureSampleCompareLevel` (level 0) and
    /// `textureSampleBaseClampToEdge` (level 0): an explicit f32 level
    /// (the compiler converts integer levels of depth textures).
    Level(Reg),
    /// `textureSampleGrad`: the shader's gradients, `coords` registers each
    /// from `ddx` and `ddy`.
    Gradient { ddx: Reg, ddy: Reg },
}

/// A texture query ([`ImageOp::Query`]).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum ImageQuery {
    /// `textureDimensions(t)` (`level` `None`: level 0) or
    /// `textureDimensions(t, level)` (a `u32`/`i32` per lane).
    Size { level: Option<Reg> },
    /// `textureNumLevels`.
    NumLevels,
    /// `textureNumLayers`.
    NumLayers,
    /// `textureNumSamples`.
    NumSamples,
}

/// The operands of one [`Op::Image`]. Register operands with more than one
/// component (`coords`, `value`, results) are consecutive registers.
///
/// Every form runs over the exec mask (active and helper lanes), except
/// `Store`, which skips helper lanes; results of lanes outside the mask
/// are left as they were.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum ImageOp {
    /// `textureSample*`: `dst..dst + results` (4, or 1 for depth textures)
    /// = the texture unit's filtered texel of `textures[texture]` with
    /// `samplers[sampler]` at `coords..coords + ncoords` (f32).
    Sample {
        texture: u32,
        sampler: u32,
        dst: Reg,
        results: u32,
        coords: Reg,
        ncoords: u32,
        /// The layer of an arrayed texture (`i32` or `u32` per `array_index_signed`).
        array_index: Option<Reg>,
        array_index_signed: bool,
        /// The reference of `textureSampleCompare*` (f32).
        depth_ref: Option<Reg>,
        lod: SampleLod,
        /// The constant texel offset (zeros if none).
        offset: [i32; 3],
    },
    /// `textureLoad`: `dst..dst + results` = the texel at integer
    /// `coords..coords + ncoords`.
    Load {
        texture: u32,
        dst: Reg,
        results: u32,
        coords: Reg,
        ncoords: u32,
        coords_signed: bool,
        array_index: Option<Reg>,
        /// Mip level (sampled and depth textures that are not multisampled).
        level: Option<Reg>,
        /// Sample index (multisampled textures).
        sample: Option<Reg>,
    },
    /// `textureStore`: write `value..value + 4` at `coords` for active lanes
    /// that are not helpers, in lane order.
    Store {
        texture: u32,
        coords: Reg,
        ncoords: u32,
        coords_signed: bool,
        array_index: Option<Reg>,
        value: Reg,
    },
    /// `textureDimensions`, `textureNum*`: `dst..dst + results` (`u32`).
    Query {
        texture: u32,
        dst: Reg,
        results: u32,
        query: ImageQuery,
    },
}

impl ImageOp {
    /// Registers this image op reads and writes, as `(first, count)` ranges.
    pub fn reg_ranges(&self) -> Vec<(Reg, u32)> {
        let mut image = *self;
        image
            .operands_mut()
            .into_iter()
            .map(|(r, count)| (*r, count))
            .collect()
    }

    /// The register operands, each with the number of consecutive
    /// registers it names (see [`Op::operands_mut`]).
    pub fn operands_mut(&mut self) -> Vec<(&mut Reg, u32)> {
        fn one(r: &mut Option<Reg>) -> Option<(&mut Reg, u32)> {
            r.as_mut().map(|r| (r, 1))
        }
        match self {
            ImageOp::Sample {
                dst,
                results,
                coords,
                ncoords,
                array_index,
                depth_ref,
                lod,
                ..
            } => {
                let n = *ncoords;
                let mut v = vec![(dst, *results), (coords, n)];
                v.extend(one(array_index));
                v.extend(one(depth_ref));
                match lod {
                    SampleLod::Implicit { bias } => v.extend(one(bias)),
                    SampleLod::Level(r) => v.push((r, 1)),
                    SampleLod::Gradient { ddx, ddy } => {
                        v.push((ddx, n));
                        v.push((ddy, n));
                    }
                }
                v
            }
            ImageOp::Load {
                dst,
                results,
                coords,
                ncoords,
                array_index,
                level,
                sample,
                ..
            } => {
                let mut v = vec![(dst, *results), (coords, *ncoords)];
                v.extend(one(array_index));
                v.extend(one(level));
                v.extend(one(sample));
                v
            }
            ImageOp::Store {
                coords,
                ncoords,
                array_index,
                value,
                ..
            } => {
                let mut v = vec![(coords, *ncoords), (value, 4)];
                v.extend(one(array_index));
                v
            }
            ImageOp::Query {
                dst,
                results,
                query,
                ..
            } => {
                let mut v = vec![(dst, *results)];
                if let ImageQuery::Size { level: Some(l) } = query {
                    v.push((l, 1));
                }
                v
            }
        }
    }

    /// The smallest register window `(first, count)` covering
    /// [`ImageOp::reg_ranges`] (the `regs`/`nregs` of its [`Op::Image`]).
    pub fn reg_window(&self) -> (Reg, u32) {
        let ranges: Vec<_> = self
            .reg_ranges()
            .into_iter()
            .filter(|&(_, n)| n > 0)
            .collect();
        let lo = ranges.iter().map(|&(r, _)| r.0).min().unwrap_or(0);
        let hi = ranges
            .iter()
            .map(|&(r, n)| r.0.saturating_add(n))
            .max()
            .unwrap_or(0);
        (Reg(lo), hi.saturating_sub(lo))
    }

    /// The texture this image op uses (an index into [`Program::textures`]).
    pub fn texture(&self) -> u32 {
        match *self {
            ImageOp::Sample { texture, .. }
            | ImageOp::Load { texture, .. }
            | ImageOp::Store { texture, .. }
            | ImageOp::Query { texture, .. } => texture,
        }
    }

    /// Whether it samples with an implicit level of detail (needs quads).
    pub fn implicit_lod(&self) -> bool {
        matches!(
            self,
            ImageOp::Sample {
                lod: SampleLod::Implicit { .. },
                ..
            }
        )
    }
}

/// What a [`Op::Barrier`] orders. Every kind also synchronises all warps of
/// the workgroup, which is what the VM's sequential warp scheduling needs
/// for all of them.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Barrier {
    Workgroup,
    Storage,
    Texture,
}

/// One bytecode instruction.
///
/// Each variant documents its per-lane formula. `l` ranges over all lanes
/// of the warp; "active" means set in the exec mask. Integer ops treat the
/// register bits as `u32` unless the name says signed (`S`); float ops treat
/// them as `f32`; booleans are `0`/`1`.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Op {
    // ---- moves -------------------------------------------------------------
    /// `dst[l] = src[l]` for every lane.
    Mov { dst: Reg, src: Reg },
    /// `dst[l] = src[l]` for active lanes only; inactive lanes keep `dst`.
    /// Used for every store to a `var` and for return values.
    MovMasked { dst: Reg, src: Reg },
    /// `dst[l] = cond[l] != 0 ? t[l] : f[l]` (WGSL `select(f, t, cond)`).
    Select { dst: Reg, cond: Reg, t: Reg, f: Reg },
    /// Dynamic register indexing (arrays, vectors and matrices in registers):
    /// `dst[l] = reg(base + min(index[l], len - 1) * stride)[l]`.
    LoadIdx {
        dst: Reg,
        base: Reg,
        index: Reg,
        stride: u32,
        len: u32,
    },
    /// Dynamic register store, active lanes only:
    /// `reg(base + min(index[l], len - 1) * stride)[l] = src[l]`.
    StoreIdx {
        base: Reg,
        index: Reg,
        stride: u32,
        len: u32,
        src: Reg,
    },

    // ---- integer arithmetic (wrapping) -------------------------------------
    /// `dst = a + b` (mod 2^32).
    IAdd { dst: Reg, a: Reg, b: Reg },
    /// `dst = a - b` (mod 2^32).
    ISub { dst: Reg, a: Reg, b: Reg },
    /// `dst = a * b` (mod 2^32; the same bits for signed and unsigned).
    IMul { dst: Reg, a: Reg, b: Reg },
    /// Signed division: `b == 0 ? a : (a == i32::MIN && b == -1 ? a : a / b)` (truncating).
    SDiv { dst: Reg, a: Reg, b: Reg },
    /// Unsigned division: `b == 0 ? a : a / b`.
    UDiv { dst: Reg, a: Reg, b: Reg },
    /// Signed remainder (sign of `a`): `b == 0 ? 0 : (a == i32::MIN && b == -1 ? 0 : a % b)`.
    SRem { dst: Reg, a: Reg, b: Reg },
    /// Unsigned remainder: `b == 0 ? 0 : a % b`.
    URem { dst: Reg, a: Reg, b: Reg },
    /// `dst = -a` (mod 2^32).
    INeg { dst: Reg, a: Reg },
    /// `dst = |a|` as `i32`, with `|i32::MIN| = i32::MIN`.
    SAbs { dst: Reg, a: Reg },
    /// Signed minimum.
    SMin { dst: Reg, a: Reg, b: Reg },
    /// Signed maximum.
    SMax { dst: Reg, a: Reg, b: Reg },
    /// Unsigned minimum.
    UMin { dst: Reg, a: Reg, b: Reg },
    /// Unsigned maximum.
    UMax { dst: Reg, a: Reg, b: Reg },

    // ---- bitwise -----------------------------------------------------------
    /// `dst = a & b` (also logical and of bools).
    And { dst: Reg, a: Reg, b: Reg },
    /// `dst = a | b` (also logical or of bools).
    Or { dst: Reg, a: Reg, b: Reg },
    /// `dst = a ^ b`.
    Xor { dst: Reg, a: Reg, b: Reg },
    /// `dst = !a` (bitwise complement).
    Not { dst: Reg, a: Reg },
    /// Logical not of a bool: `dst = a ^ 1`.
    BoolNot { dst: Reg, a: Reg },
    /// `dst = a << (b % 32)`.
    Shl { dst: Reg, a: Reg, b: Reg },
    /// Logical shift right: `dst = a >> (b % 32)`.
    ShrU { dst: Reg, a: Reg, b: Reg },
    /// Arithmetic shift right: `dst = (a as i32) >> (b % 32)`.
    ShrS { dst: Reg, a: Reg, b: Reg },
    /// One-operand bit functions: `dst = f(a)`.
    Bits { f: Bits1, dst: Reg, a: Reg },
    /// `extractBits(e, offset, count)` for `u32` (`signed == false`) or `i32`
    /// (sign-extending), with WGSL's clamping: `o = min(offset, 32)`,
    /// `c = min(count, 32 - o)`; `c == 0` gives `0`.
    ExtractBits {
        dst: Reg,
        e: Reg,
        offset: Reg,
        count: Reg,
        signed: bool,
    },
    /// `insertBits(e, newbits, offset, count)` with the same clamping.
    InsertBits {
        dst: Reg,
        e: Reg,
        newbits: Reg,
        offset: Reg,
        count: Reg,
    },

    // ---- integer comparisons (bool results) --------------------------------
    /// `dst = a == b`.
    IEq { dst: Reg, a: Reg, b: Reg },
    /// `dst = a != b`.
    INe { dst: Reg, a: Reg, b: Reg },
    /// Signed `dst = a < b`.
    SLt { dst: Reg, a: Reg, b: Reg },
    /// Signed `dst = a <= b`.
    SLe { dst: Reg, a: Reg, b: Reg },
    /// Unsigned `dst = a < b`.
    ULt { dst: Reg, a: Reg, b: Reg },
    /// Unsigned `dst = a <= b`.
    ULe { dst: Reg, a: Reg, b: Reg },

    // ---- float arithmetic (IEEE 754 binary32, round to nearest even) -------
    /// `dst = a + b`.
    FAdd { dst: Reg, a: Reg, b: Reg },
    /// `dst = a - b`.
    FSub { dst: Reg, a: Reg, b: Reg },
    /// `dst = a * b`.
    FMul { dst: Reg, a: Reg, b: Reg },
    /// `dst = a / b` (correctly rounded, within WGSL's 2.5 ULP).
    FDiv { dst: Reg, a: Reg, b: Reg },
    /// `dst = a - b * trunc(a / b)` (WGSL's `%` for floats).
    FRem { dst: Reg, a: Reg, b: Reg },
    /// `dst = a * b + c`, rounded once (`fma`).
    Fma { dst: Reg, a: Reg, b: Reg, c: Reg },
    /// `dst = (a * b) + c`, rounded after the multiply and again after the
    /// add: exactly an `FMul` followed by an `FAdd`, in one dispatch. The
    /// compiler fuses such pairs when the product has no other use.
    FMulAdd { dst: Reg, a: Reg, b: Reg, c: Reg },
    /// `dst = -a` (flips the sign bit).
    FNeg { dst: Reg, a: Reg },
    /// `dst = |a|` (clears the sign bit).
    FAbs { dst: Reg, a: Reg },
    /// `dst = min(a, b)`; if one operand is NaN the other is returned.
    FMin { dst: Reg, a: Reg, b: Reg },
    /// `dst = max(a, b)`; if one operand is NaN the other is returned.
    FMax { dst: Reg, a: Reg, b: Reg },
    /// One-operand float builtins: `dst = f(a)`.
    Math1 { f: Math1, dst: Reg, a: Reg },
    /// Two-operand float builtins: `dst = f(a, b)`.
    Math2 { f: Math2, dst: Reg, a: Reg, b: Reg },

    // ---- float comparisons (bool results; ordered except FNe) --------------
    /// `dst = a == b` (false if either is NaN).
    FEq { dst: Reg, a: Reg, b: Reg },
    /// `dst = a != b` (true if either is NaN).
    FNe { dst: Reg, a: Reg, b: Reg },
    /// `dst = a < b` (false if either is NaN).
    FLt { dst: Reg, a: Reg, b: Reg },
    /// `dst = a <= b` (false if either is NaN).
    FLe { dst: Reg, a: Reg, b: Reg },

    // ---- conversions -------------------------------------------------------
    /// `f32 -> i32`: clamp to `[-2^31, 2^31 - 128]` (the f32 range of i32),
    /// then truncate toward zero; NaN gives `0`.
    F2S { dst: Reg, a: Reg },
    /// `f32 -> u32`: clamp to `[0, 2^32 - 256]`, then truncate; NaN gives `0`.
    F2U { dst: Reg, a: Reg },
    /// `i32 -> f32`, round to nearest even.
    S2F { dst: Reg, a: Reg },
    /// `u32 -> f32`, round to nearest even.
    U2F { dst: Reg, a: Reg },
    /// Packing builtins: `dst = f(src, src + 1, ...)` over `f.components()` registers.
    Pack { f: Pack, dst: Reg, src: Reg },
    /// The scale that keeps `length` and `normalize` of the vector in
    /// `src .. src + n` (2 to 4 registers) from overflowing or
    /// underflowing: `dst = 2^(127 - e)`, `e` being the biased exponent of
    /// the largest `|src[k]|`, clamped to at most 253 (NaN and infinities
    /// give `2^-126`; zero and subnormals `2^127`). The scaled vector's
    /// largest component lies in `[1, 2)` (or is subnormal times 2^127),
    /// and scaling by a power of two is exact. One instruction instead of
    /// the abs, max and exponent arithmetic it stands for.
    LengthScale { dst: Reg, src: Reg, n: u8 },
    /// `dot(a, b)` of the float vectors `a .. a + n` and `b .. b + n`
    /// (`n` from 2 to 4): `dst = ((a0*b0 + a1*b1) + a2*b2) + a3*b3`, every
    /// product and every sum rounded in that order, which is exactly what
    /// the `FMul` / `FMulAdd` chain it stands for computes, in one dispatch
    /// that keeps the partial sums out of the register file.
    FDot { dst: Reg, a: Reg, b: Reg, n: u8 },
    /// `length(src .. src + n)` (`n` from 2 to 4), overflow-free:
    /// `s = LengthScale(src)`, `y = src * s`, `dst = sqrt(FDot(y, y)) / s`,
    /// each step rounded as the instructions it stands for (with
    /// denormal flushing the square root flushes its input and result, as
    /// `Math1 Sqrt` does).
    FLength { dst: Reg, src: Reg, n: u8 },
    /// `normalize(src .. src + n)` into `dst .. dst + n` (`n` from 2 to 4),
    /// overflow-free: with `s`, `y` as in [`Op::FLength`],
    /// `r = 1 / sqrt(FDot(y, y))`, `dst[k] = y[k] * r` (one division, not
    /// `n`: as GPUs and lavapipe compute it, `v * inverseSqrt(dot(v, v))`
    /// but with a correctly rounded square root and division; WGSL
    /// inherits a looser bound from `v / length(v)`). Every lane reads all
    /// of its inputs before writing, so the ranges may overlap.
    FNormalize { dst: Reg, src: Reg, n: u8 },
    /// Unpacking builtins: `dst, dst + 1, ... = f(src)` (the inverse of [`Op::Pack`]
    /// with the same `f`; the `*Clamp` variants unpack like their plain forms).
    Unpack { f: Pack, dst: Reg, src: Reg },

    // ---- vector forms --------------------------------------------------------
    // `V<op>(args)` is `args.n` copies of the scalar instruction `<op>`, one
    // per component, exactly as [`VecArgs`] describes: `vec3` arithmetic in
    // one dispatch. Each scalar instruction with a vector form has its own
    // variant, so the interpreter decodes it with one jump, not two.
    /// The vector form of [`Op::Mov`] (see [`VecArgs`]).
    VMov(VecArgs),
    /// The vector form of [`Op::MovMasked`] (see [`VecArgs`]).
    VMovMasked(VecArgs),
    /// The vector form of [`Op::FAdd`] (see [`VecArgs`]).
    VFAdd(VecArgs),
    /// The vector form of [`Op::FSub`] (see [`VecArgs`]).
    VFSub(VecArgs),
    /// The vector form of [`Op::FMul`] (see [`VecArgs`]).
    VFMul(VecArgs),
    /// The vector form of [`Op::FDiv`] (see [`VecArgs`]).
    VFDiv(VecArgs),
    /// The vector form of [`Op::FMin`] (see [`VecArgs`]).
    VFMin(VecArgs),
    /// The vector form of [`Op::FMax`] (see [`VecArgs`]).
    VFMax(VecArgs),
    /// The vector form of [`Op::FMulAdd`] (see [`VecArgs`]).
    VFMulAdd(VecArgs),
    /// The vector form of [`Op::FNeg`] (see [`VecArgs`]).
    VFNeg(VecArgs),
    /// The vector form of [`Op::FAbs`] (see [`VecArgs`]).
    VFAbs(VecArgs),
    /// The vector form of [`Op::IAdd`] (see [`VecArgs`]).
    VIAdd(VecArgs),
    /// The vector form of [`Op::ISub`] (see [`VecArgs`]).
    VISub(VecArgs),
    /// The vector form of [`Op::IMul`] (see [`VecArgs`]).
    VIMul(VecArgs),
    /// The vector form of [`Op::U2F`] (see [`VecArgs`]).
    VU2F(VecArgs),
    /// The vector form of [`Op::S2F`] (see [`VecArgs`]).
    VS2F(VecArgs),
    /// The vector form of [`Op::F2U`] (see [`VecArgs`]).
    VF2U(VecArgs),
    /// The vector form of [`Op::F2S`] (see [`VecArgs`]).
    VF2S(VecArgs),
    /// The vector form of [`Op::Select`] (see [`VecArgs`]).
    VSelect(VecArgs),

    // ---- quad operations (fragment warps) -----------------------------------
    /// Screen-space derivative of `a` (WGSL's derivative built-ins).
    ///
    /// A fragment warp holds 2x2 quads: lanes `4q, 4q+1, 4q+2, 4q+3` are quad
    /// `q`'s top-left (TL), top-right (TR), bottom-left (BL) and
    /// bottom-right (BR) pixels. With `v = a` over the four lanes of the quad
    /// of lane `l`:
    ///
    /// - `X`, fine: `dst[l] = v[TR] - v[TL]` for the top row,
    ///   `v[BR] - v[BL]` for the bottom row;
    /// - `Y`, fine: `dst[l] = v[BL] - v[TL]` for the left column,
    ///   `v[BR] - v[TR]` for the right column;
    /// - `X`, coarse: `dst[l] = v[TR] - v[TL]` for all four lanes;
    /// - `Y`, coarse: `dst[l] = v[BL] - v[TL]` for all four lanes.
    ///
    /// Plain `dpdx`/`dpdy` are coarse in wgsim (WGSL leaves the choice to
    /// the implementation; lavapipe also computes one difference per quad).
    /// `fwidth*` is lowered to `|dpdx*| + |dpdy*|` of the same variant. The
    /// op reads all four lanes of every quad, whatever the exec mask, so
    /// helper lanes must hold real values; it needs a warp width of at
    /// least 4 (only in programs with [`Program::uses_derivatives`]).
    Deriv {
        axis: DerivAxis,
        fine: bool,
        dst: Reg,
        a: Reg,
    },

    // ---- textures -----------------------------------------------------------
    /// A texture instruction, [`Program::image_ops`]`[index]` (sample, load,
    /// store or query; its operands are there to keep `Op` small).
    /// `regs..regs + nregs` covers every register the image op reads or
    /// writes, so analyses that only look at `Op`s ([`Op::reg_ranges`]) stay
    /// conservative; [`ImageOp::reg_ranges`] gives the exact operands.
    Image { index: u32, regs: Reg, nregs: u32 },

    // ---- memory ------------------------------------------------------------
    /// `dst[l] = load32(mem, addr[l] + offset)`; `0` when out of bounds.
    Load {
        dst: Reg,
        mem: Mem,
        addr: Reg,
        offset: u32,
    },
    /// `store32(mem, addr[l] + offset, src[l])` for active lanes in lane
    /// order; skipped when out of bounds.
    Store {
        mem: Mem,
        addr: Reg,
        offset: u32,
        src: Reg,
    },
    /// `arrayLength`: `dst = (size(mem) - offset) / stride`, `0` if the memory
    /// is smaller than `offset`.
    ArrayLength {
        dst: Reg,
        mem: Mem,
        offset: u32,
        stride: u32,
    },
    /// Atomic read-modify-write on the 32-bit word at `addr[l] + offset`,
    /// for active lanes in lane order: `dst[l] = old; word = op(old, value[l])`.
    /// Out of bounds: no effect, `dst[l] = 0`.
    Atomic {
        op: AtomicOp,
        dst: Reg,
        mem: Mem,
        addr: Reg,
        offset: u32,
        value: Reg,
    },
    /// `atomicCompareExchangeWeak`, active lanes in lane order:
    /// `dst[l] = old; dst+1[l] = (old == cmp[l]); if equal { word = value[l] }`.
    /// Never fails spuriously.
    AtomicCmpXchg {
        dst: Reg,
        mem: Mem,
        addr: Reg,
        offset: u32,
        cmp: Reg,
        value: Reg,
    },
    /// Wait until every warp of the workgroup reaches a barrier (the warp
    /// yields to the scheduler). WGSL requires barriers in uniform control
    /// flow, but naga 30 does not reject one in a non-uniform branch: there
    /// the warp still yields once, whatever lanes are active, so the
    /// program cannot deadlock.
    Barrier { kind: Barrier },

    // ---- structured control flow -------------------------------------------
    /// Push `If { parent: exec, else: exec & !cond }`; `exec &= cond`;
    /// if `exec` is empty jump to `else_pc` (an [`Op::Else`] or the `EndIf`).
    If { cond: Reg, else_pc: Pc },
    /// `exec = frame.else`; if empty jump to `end_pc` (the `EndIf`).
    Else { end_pc: Pc },
    /// `exec = frame.parent`; pop the `If` frame. Lanes that left the
    /// construct early were removed from `parent` when they left.
    EndIf,
    /// Push `Loop { parent: exec, running: exec }`. If `exec` is empty, jump
    /// to `exit_pc` (just past the `LoopEnd`) without pushing.
    LoopBegin { exit_pc: Pc },
    /// Start of the `continuing` block: `exec = frame.running` (lanes that
    /// `continue`d rejoin). If that is empty jump to `end_pc` (the `LoopEnd`).
    LoopContinuing { end_pc: Pc },
    /// `break if cond`: `running &= !(exec & cond)`, `exec &= !cond`.
    BreakIf { cond: Reg },
    /// Back edge: if `frame.running` is not empty, `exec = running` and jump to
    /// `body_pc`; otherwise `exec = frame.parent` and pop. Checks the
    /// instruction budget.
    LoopEnd { body_pc: Pc },
    /// Push `Switch { parent: exec }` (case conditions are computed before it).
    SwitchBegin,
    /// One case clause: `exec = (frame.parent & cond) | (fallthrough ? exec : 0)`;
    /// if empty jump to `next_pc` (the next `Case` or `SwitchEnd`).
    Case {
        cond: Reg,
        fallthrough: bool,
        next_pc: Pc,
    },
    /// `exec = frame.parent`; pop the `Switch` frame.
    SwitchEnd,
    /// `break`: the active lanes leave the innermost `Loop` or `Switch`.
    /// They are removed from `exec` and from every frame above it (and from
    /// the loop's `running`). If `exec` becomes empty jump to `skip`.
    Break { skip: Pc },
    /// `continue`: the active lanes leave this iteration of the innermost
    /// `Loop`: removed from `exec` and every frame above the loop (they stay
    /// in `running`). If `exec` becomes empty jump to `skip`.
    Continue { skip: Pc },
    /// `return` from the innermost inlined call (or the entry point): active
    /// lanes are removed from `exec` and every frame above the `Call` frame.
    /// Return values are moved (masked) into the result registers first.
    Return { skip: Pc },
    /// `discard`: the active lanes are marked discarded. In a program
    /// without derivatives ([`Program::uses_derivatives`] false) they are
    /// removed from `exec` and every frame, and if `exec` becomes empty jump
    /// to `skip`. In a program with derivatives WGSL demotes them to helper
    /// invocations instead: they stay in `exec` (so the derivatives of their
    /// quad neighbours stay defined) but never write memory again.
    Kill { skip: Pc },
    /// Start of an inlined call of [`Program::functions`]`[func]`:
    /// push `Call { parent: exec, func }`.
    CallBegin { func: u32 },
    /// End of an inlined call: `exec = frame.parent`; pop.
    CallEnd,
    /// End of the program.
    End,
}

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
}

/// Where a stage input or output lives.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum IoBinding {
    BuiltIn(BuiltIn),
    /// A user `@location(n)`.
    Location(u32),
}

/// Scalar interpretation of register bits.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum ScalarKind {
    Bool,
    Sint,
    Uint,
    Float,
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
}

/// A memory the program addresses ([`Mem`] indexes these).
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
    /// sampling): it must run on 2x2 quads, with helper lanes, in warps of
    /// at least 4 lanes, and `discard` demotes lanes to helpers.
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

impl Op {
    /// The vector form of `f` with `args`.
    pub fn vector(f: VecOp, args: VecArgs) -> Op {
        match f {
            VecOp::Mov => Op::VMov(args),
            VecOp::MovMasked => Op::VMovMasked(args),
            VecOp::FAdd => Op::VFAdd(args),
            VecOp::FSub => Op::VFSub(args),
            VecOp::FMul => Op::VFMul(args),
            VecOp::FDiv => Op::VFDiv(args),
            VecOp::FMin => Op::VFMin(args),
            VecOp::FMax => Op::VFMax(args),
            VecOp::FMulAdd => Op::VFMulAdd(args),
            VecOp::FNeg => Op::VFNeg(args),
            VecOp::FAbs => Op::VFAbs(args),
            VecOp::IAdd => Op::VIAdd(args),
            VecOp::ISub => Op::VISub(args),
            VecOp::IMul => Op::VIMul(args),
            VecOp::U2F => Op::VU2F(args),
            VecOp::S2F => Op::VS2F(args),
            VecOp::F2U => Op::VF2U(args),
            VecOp::F2S => Op::VF2S(args),
            VecOp::Select => Op::VSelect(args),
        }
    }

    /// `(f, args)` of a vector instruction.
    pub fn as_vector(&self) -> Option<(VecOp, VecArgs)> {
        Some(match *self {
            Op::VMov(v) => (VecOp::Mov, v),
            Op::VMovMasked(v) => (VecOp::MovMasked, v),
            Op::VFAdd(v) => (VecOp::FAdd, v),
            Op::VFSub(v) => (VecOp::FSub, v),
            Op::VFMul(v) => (VecOp::FMul, v),
            Op::VFDiv(v) => (VecOp::FDiv, v),
            Op::VFMin(v) => (VecOp::FMin, v),
            Op::VFMax(v) => (VecOp::FMax, v),
            Op::VFMulAdd(v) => (VecOp::FMulAdd, v),
            Op::VFNeg(v) => (VecOp::FNeg, v),
            Op::VFAbs(v) => (VecOp::FAbs, v),
            Op::VIAdd(v) => (VecOp::IAdd, v),
            Op::VISub(v) => (VecOp::ISub, v),
            Op::VIMul(v) => (VecOp::IMul, v),
            Op::VU2F(v) => (VecOp::U2F, v),
            Op::VS2F(v) => (VecOp::S2F, v),
            Op::VF2U(v) => (VecOp::F2U, v),
            Op::VF2S(v) => (VecOp::F2S, v),
            Op::VSelect(v) => (VecOp::Select, v),
            _ => return None,
        })
    }

    /// The operands of a vector instruction, to rewrite in place.
    pub fn vec_args_mut(&mut self) -> Option<&mut VecArgs> {
        use Op::*;
        match self {
            VMov(v) | VMovMasked(v) | VFAdd(v) | VFSub(v) | VFMul(v) | VFDiv(v) | VFMin(v)
            | VFMax(v) | VFMulAdd(v) | VFNeg(v) | VFAbs(v) | VIAdd(v) | VISub(v) | VIMul(v)
            | VU2F(v) | VS2F(v) | VF2U(v) | VF2S(v) | VSelect(v) => Some(v),
            _ => None,
        }
    }

    /// Registers this instruction reads and writes, as `(first, count)` ranges.
    pub fn reg_ranges(&self) -> Vec<(Reg, u32)> {
        let mut op = *self;
        op.operands_mut()
            .into_iter()
            .map(|(r, count)| (*r, count))
            .collect()
    }

    /// The register operands of this instruction, each with the number of
    /// consecutive registers it names, in a fixed order: the result first
    /// for instructions with one. [`Op::reg_ranges`] reads them; a register
    /// allocator rewrites them.
    pub fn operands_mut(&mut self) -> Vec<(&mut Reg, u32)> {
        use Op::*;
        fn one(r: &mut Reg) -> (&mut Reg, u32) {
            (r, 1)
        }
        if let Some((f, _)) = self.as_vector() {
            let v = self.vec_args_mut().expect("a vector form");
            let (n, splat) = (v.n as u32, v.splat);
            let count = |bit: u32| if splat >> bit & 1 == 1 { 1 } else { n };
            let (ca, cb, cc) = (count(0), count(1), count(2));
            let mut ranges = vec![
                (&mut v.dst, n),
                (&mut v.a, ca),
                (&mut v.b, cb),
                (&mut v.c, cc),
            ];
            ranges.truncate(1 + f.arity());
            return ranges;
        }
        match self {
            Mov { dst, src } | MovMasked { dst, src } => vec![one(dst), one(src)],
            Select { dst, cond, t, f } => vec![one(dst), one(cond), one(t), one(f)],
            LoadIdx {
                dst,
                base,
                index,
                stride,
                len,
            } => {
                let span = ((*len).max(1) - 1) * *stride + 1;
                vec![one(dst), one(index), (base, span)]
            }
            StoreIdx {
                base,
                index,
                stride,
                len,
                src,
            } => {
                let span = ((*len).max(1) - 1) * *stride + 1;
                vec![one(src), one(index), (base, span)]
            }
            IAdd { dst, a, b }
            | ISub { dst, a, b }
            | IMul { dst, a, b }
            | SDiv { dst, a, b }
            | UDiv { dst, a, b }
            | SRem { dst, a, b }
            | URem { dst, a, b }
            | SMin { dst, a, b }
            | SMax { dst, a, b }
            | UMin { dst, a, b }
            | UMax { dst, a, b }
            | And { dst, a, b }
            | Or { dst, a, b }
            | Xor { dst, a, b }
            | Shl { dst, a, b }
            | ShrU { dst, a, b }
            | ShrS { dst, a, b }
            | IEq { dst, a, b }
            | INe { dst, a, b }
            | SLt { dst, a, b }
            | SLe { dst, a, b }
            | ULt { dst, a, b }
            | ULe { dst, a, b }
            | FAdd { dst, a, b }
            | FSub { dst, a, b }
            | FMul { dst, a, b }
            | FDiv { dst, a, b }
            | FRem { dst, a, b }
            | FMin { dst, a, b }
            | FMax { dst, a, b }
            | Math2 { dst, a, b, .. }
            | FEq { dst, a, b }
            | FNe { dst, a, b }
            | FLt { dst, a, b }
            | FLe { dst, a, b } => vec![one(dst), one(a), one(b)],
            INeg { dst, a }
            | SAbs { dst, a }
            | Not { dst, a }
            | BoolNot { dst, a }
            | Bits { dst, a, .. }
            | FNeg { dst, a }
            | FAbs { dst, a }
            | Math1 { dst, a, .. }
            | F2S { dst, a }
            | F2U { dst, a }
            | S2F { dst, a }
            | U2F { dst, a } => vec![one(dst), one(a)],
            Fma { dst, a, b, c } | FMulAdd { dst, a, b, c } => {
                vec![one(dst), one(a), one(b), one(c)]
            }
            ExtractBits {
                dst,
                e,
                offset,
                count,
                ..
            } => {
                vec![one(dst), one(e), one(offset), one(count)]
            }
            InsertBits {
                dst,
                e,
                newbits,
                offset,
                count,
            } => {
                vec![one(dst), one(e), one(newbits), one(offset), one(count)]
            }
            Deriv { dst, a, .. } => vec![one(dst), one(a)],
            Image { regs, nregs, .. } => vec![(regs, *nregs)],
            Pack { f, dst, src } => {
                let count = f.components();
                vec![one(dst), (src, count)]
            }
            LengthScale { dst, src, n } | FLength { dst, src, n } => {
                let n = *n as u32;
                vec![one(dst), (src, n)]
            }
            FDot { dst, a, b, n } => {
                let n = *n as u32;
                vec![one(dst), (a, n), (b, n)]
            }
            FNormalize { dst, src, n } => {
                let n = *n as u32;
                vec![(dst, n), (src, n)]
            }
            Unpack { f, dst, src } => {
                let count = f.components();
                vec![(dst, count), one(src)]
            }
            Load { dst, addr, .. } => vec![one(dst), one(addr)],
            Store { addr, src, .. } => vec![one(addr), one(src)],
            ArrayLength { dst, .. } => vec![one(dst)],
            Atomic {
                dst, addr, value, ..
            } => vec![one(dst), one(addr), one(value)],
            AtomicCmpXchg {
                dst,
                addr,
                cmp,
                value,
                ..
            } => {
                vec![(dst, 2), one(addr), one(cmp), one(value)]
            }
            If { cond, .. } | BreakIf { cond } | Case { cond, .. } => vec![one(cond)],
            Barrier { .. }
            | Else { .. }
            | EndIf
            | LoopBegin { .. }
            | LoopContinuing { .. }
            | LoopEnd { .. }
            | SwitchBegin
            | SwitchEnd
            | Break { .. }
            | Continue { .. }
            | Return { .. }
            | Kill { .. }
            | CallBegin { .. }
            | CallEnd
            | End => vec![],
            // Handled above.
            VMov(_) | VMovMasked(_) | VFAdd(_) | VFSub(_) | VFMul(_) | VFDiv(_) | VFMin(_)
            | VFMax(_) | VFMulAdd(_) | VFNeg(_) | VFAbs(_) | VIAdd(_) | VISub(_) | VIMul(_)
            | VU2F(_) | VS2F(_) | VF2U(_) | VF2S(_) | VSelect(_) => vec![],
        }
    }

    /// Jump targets of this instruction.
    pub fn targets(&self) -> Option<Pc> {
        let mut op = *self;
        op.target_mut().map(|t| *t)
    }

    /// The jump target ([`Op::targets`]) to rewrite when code moves.
    pub fn target_mut(&mut self) -> Option<&mut Pc> {
        use Op::*;
        match self {
            If { else_pc: t, .. }
            | Else { end_pc: t }
            | LoopBegin { exit_pc: t }
            | LoopContinuing { end_pc: t }
            | LoopEnd { body_pc: t }
            | Case { next_pc: t, .. }
            | Break { skip: t }
            | Continue { skip: t }
            | Return { skip: t }
            | Kill { skip: t } => Some(t),
            _ => None,
        }
    }

    /// The memory operand, if any.
    pub fn mem(&self) -> Option<Mem> {
        use Op::*;
        match *self {
            Load { mem, .. }
            | Store { mem, .. }
            | ArrayLength { mem, .. }
            | Atomic { mem, .. }
            | AtomicCmpXchg { mem, .. } => Some(mem),
            _ => None,
        }
    }
}

// `Op` is copied on every dispatch: the texture instructions keep their
// operands in `Program::image_ops` so that it stays this small.
const _: () = assert!(std::mem::size_of::<Op>() <= 24);

impl Program {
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
        use crate::texture::ImageClass;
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
                ..
            } => {
                if sampler as usize >= self.samplers.len() {
                    return Err(format!("sampler {sampler} not declared"));
                }
                let want = if matches!(slot.class, ImageClass::Depth { .. }) {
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
