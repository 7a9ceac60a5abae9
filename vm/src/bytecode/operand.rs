//! The operand types of the instruction set: registers, memory slots,
//! jump targets and the small enums that select a variant of an
//! instruction (which float function, which atomic operation...), plus the
//! operands of the vector forms ([`VecArgs`]). A leaf: the instruction
//! table ([`super::op`]) and the program ([`super::program`]) build on it.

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

/// An index into [`Program::code`](crate::bytecode::Program::code).
pub type Pc = u32;

/// An index into [`Program::memories`](crate::bytecode::Program::memories).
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

/// The operands of a vector instruction (`Op::V<op>`, see [`Op::vector`](crate::bytecode::Op::vector)):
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

    /// The register operands of the vector form of an instruction reading
    /// `arity` operands, as [`super::Op::operands_mut`] lists them: the
    /// results `dst..+n`, then each operand (`n` registers, or one if it is
    /// a splat).
    pub fn operands_mut(&mut self, arity: usize) -> Vec<(&mut Reg, u32)> {
        let (n, splat) = (self.n as u32, self.splat);
        let count = |bit: u32| if splat >> bit & 1 == 1 { 1 } else { n };
        let (ca, cb, cc) = (count(0), count(1), count(2));
        let mut ranges = vec![
            (&mut self.dst, n),
            (&mut self.a, ca),
            (&mut self.b, cb),
            (&mut self.c, cc),
        ];
        ranges.truncate(1 + arity);
        ranges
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

/// How a subgroup reduction or scan ([`Op::SubgroupReduce`](crate::bytecode::Op::SubgroupReduce))
/// combines the values of two lanes. The integer operations wrap; the float
/// ones round every step as [`Op::FAdd`](crate::bytecode::Op::FAdd), [`Op::FMul`](crate::bytecode::Op::FMul), [`Op::FMin`](crate::bytecode::Op::FMin) and
/// [`Op::FMax`](crate::bytecode::Op::FMax) do (so a NaN is ignored by `FMin`/`FMax` and spreads
/// through `FAdd`/`FMul`). `subgroupAll`/`subgroupAny` are `And`/`Or` of
/// bools.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum SubgroupOp {
    IAdd,
    FAdd,
    IMul,
    FMul,
    SMin,
    UMin,
    FMin,
    SMax,
    UMax,
    FMax,
    And,
    Or,
    Xor,
}

impl SubgroupOp {
    /// The name in the disassembly (that of the instruction it repeats).
    pub fn name(self) -> &'static str {
        match self {
            SubgroupOp::IAdd => "iadd",
            SubgroupOp::FAdd => "fadd",
            SubgroupOp::IMul => "imul",
            SubgroupOp::FMul => "fmul",
            SubgroupOp::SMin => "smin",
            SubgroupOp::UMin => "umin",
            SubgroupOp::FMin => "fmin",
            SubgroupOp::SMax => "smax",
            SubgroupOp::UMax => "umax",
            SubgroupOp::FMax => "fmax",
            SubgroupOp::And => "and",
            SubgroupOp::Or => "or",
            SubgroupOp::Xor => "xor",
        }
    }

    /// The value that leaves the other operand unchanged, where a fold
    /// over the lanes starts: `0` for the sums, or and xor (`+0.0` for
    /// `FAdd`, as lavapipe starts), `1` for the products, the type's
    /// largest value for the minima (`+inf` for `FMin`), its smallest for
    /// the maxima, all ones for `And`.
    pub fn identity(self) -> u32 {
        match self {
            SubgroupOp::IAdd | SubgroupOp::FAdd | SubgroupOp::Or | SubgroupOp::Xor => 0,
            SubgroupOp::UMax => 0,
            SubgroupOp::IMul => 1,
            SubgroupOp::FMul => 1.0f32.to_bits(),
            SubgroupOp::SMin => i32::MAX as u32,
            SubgroupOp::UMin | SubgroupOp::And => u32::MAX,
            SubgroupOp::FMin => f32::INFINITY.to_bits(),
            SubgroupOp::SMax => i32::MIN as u32,
            SubgroupOp::FMax => f32::NEG_INFINITY.to_bits(),
        }
    }
}

/// Which lanes' values a subgroup reduction gives each lane
/// ([`Op::SubgroupReduce`](crate::bytecode::Op::SubgroupReduce)).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Scan {
    /// Every active lane's (`subgroupAdd`).
    Reduce,
    /// Those of the active lanes up to and including this one
    /// (`subgroupInclusiveAdd`).
    Inclusive,
    /// Those of the active lanes before this one (`subgroupExclusiveAdd`).
    Exclusive,
}

/// Which lane a subgroup shuffle ([`Op::Shuffle`](crate::bytecode::Op::Shuffle)) reads, for lane `l`
/// with operand `i`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Shuffle {
    /// Lane `i` (`subgroupShuffle`, `subgroupBroadcast`).
    Index,
    /// Lane `l - i` (`subgroupShuffleUp`).
    Up,
    /// Lane `l + i` (`subgroupShuffleDown`).
    Down,
    /// Lane `l ^ i` (`subgroupShuffleXor`; the quad swaps with `i` = 1, 2, 3).
    Xor,
    /// Lane `i` of `l`'s quad, `(l & !3) + i`, for `i < 4` (`quadBroadcast`).
    Quad,
}

/// Atomic read-modify-write operations ([`Op::Atomic`](crate::bytecode::Op::Atomic)).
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

/// The window axis of an [`Op::Deriv`](crate::bytecode::Op::Deriv).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum DerivAxis {
    /// Along window x (`dpdx`).
    X,
    /// Along window y (`dpdy`).
    Y,
}

/// What a [`Op::Barrier`](crate::bytecode::Op::Barrier) orders. Every kind also synchronises all warps of
/// the workgroup, which is what the VM's sequential warp scheduling needs
/// for all of them.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Barrier {
    Workgroup,
    Storage,
    Texture,
}

/// Scalar interpretation of register bits.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum ScalarKind {
    Bool,
    Sint,
    Uint,
    Float,
    /// `f16`: a register holds the `f32` equal to the `f16` value (every
    /// `f16` is exactly an `f32`; the compiler rounds each result to `f16`
    /// with `Math1::QuantizeToF16`), memory holds its 2 bytes
    /// ([`Op::LoadF16`](crate::bytecode::Op::LoadF16) /
    /// [`Op::StoreF16`](crate::bytecode::Op::StoreF16)).
    Half,
}

impl ScalarKind {
    /// `f32` or `f16`: registers of both hold `f32` bits.
    pub fn is_float(self) -> bool {
        matches!(self, ScalarKind::Float | ScalarKind::Half)
    }

    /// The WGSL name of the scalar type.
    pub fn wgsl_name(self) -> &'static str {
        match self {
            ScalarKind::Bool => "bool",
            ScalarKind::Sint => "i32",
            ScalarKind::Uint => "u32",
            ScalarKind::Float => "f32",
            ScalarKind::Half => "f16",
        }
    }

    /// The size of the scalar in host-shareable memory.
    pub fn mem_bytes(self) -> u32 {
        if self == ScalarKind::Half {
            2
        } else {
            4
        }
    }
}
