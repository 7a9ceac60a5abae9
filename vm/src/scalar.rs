//! The scalar arithmetic of the instruction set: one function per
//! lane-wise operation, on register bits (`u32`; floats are `f32::to_bits`,
//! booleans `0`/`1`).
//!
//! The interpreter's lane loops call these (`lanes` and `fold` handlers in
//! the instruction table, `bytecode/op.rs`) and the compiler's constant
//! folding calls the same functions through `Op::fold_scalar`, so a folded
//! result is the bits the VM would have computed. Every function is
//! `#[inline(always)]` and branch-light so that the lane loops around it
//! still vectorise; none depends on the math mode (the float built-ins that
//! do live in `math.rs` and `precision.rs`). A leaf: it names nothing but
//! [`crate::math`].

use crate::math;

#[inline(always)]
fn f(bits: u32) -> f32 {
    f32::from_bits(bits)
}

// ---- moves and select -------------------------------------------------------

/// `Mov`: the value itself.
#[inline(always)]
pub fn mov(x: u32) -> u32 {
    x
}

/// `Select`: `t` where `cond != 0`, else `f`.
#[inline(always)]
pub fn select(cond: u32, t: u32, f: u32) -> u32 {
    if cond != 0 {
        t
    } else {
        f
    }
}

// ---- integer arithmetic -----------------------------------------------------

/// `IAdd`: wrapping addition.
#[inline(always)]
pub fn iadd(x: u32, y: u32) -> u32 {
    x.wrapping_add(y)
}

/// `ISub`: wrapping subtraction.
#[inline(always)]
pub fn isub(x: u32, y: u32) -> u32 {
    x.wrapping_sub(y)
}

/// `IMul`: wrapping multiplication (signed and unsigned alike).
#[inline(always)]
pub fn imul(x: u32, y: u32) -> u32 {
    x.wrapping_mul(y)
}

/// `SDiv`: `x` for division by zero, `i32::MIN / -1 = i32::MIN`.
#[inline(always)]
pub fn sdiv(x: u32, y: u32) -> u32 {
    let (x, y) = (x as i32, y as i32);
    if y == 0 {
        x as u32
    } else {
        x.wrapping_div(y) as u32
    }
}

/// `UDiv`: `x` for division by zero.
#[inline(always)]
pub fn udiv(x: u32, y: u32) -> u32 {
    x.checked_div(y).unwrap_or(x)
}

/// `SRem`: `0` for division by zero and for `i32::MIN % -1`.
#[inline(always)]
pub fn srem(x: u32, y: u32) -> u32 {
    let (x, y) = (x as i32, y as i32);
    if y == 0 {
        0
    } else {
        x.wrapping_rem(y) as u32
    }
}

/// `URem`: `0` for division by zero.
#[inline(always)]
pub fn urem(x: u32, y: u32) -> u32 {
    if y == 0 {
        0
    } else {
        x % y
    }
}

/// `INeg`: wrapping negation.
#[inline(always)]
pub fn ineg(x: u32) -> u32 {
    x.wrapping_neg()
}

/// `SAbs`: `|x|` with `|i32::MIN| = i32::MIN`.
#[inline(always)]
pub fn sabs(x: u32) -> u32 {
    (x as i32).wrapping_abs() as u32
}

/// `SMin`.
#[inline(always)]
pub fn smin(x: u32, y: u32) -> u32 {
    (x as i32).min(y as i32) as u32
}

/// `SMax`.
#[inline(always)]
pub fn smax(x: u32, y: u32) -> u32 {
    (x as i32).max(y as i32) as u32
}

/// `UMin`.
#[inline(always)]
pub fn umin(x: u32, y: u32) -> u32 {
    x.min(y)
}

/// `UMax`.
#[inline(always)]
pub fn umax(x: u32, y: u32) -> u32 {
    x.max(y)
}

// ---- bitwise -------------------------------------------------------------------

/// `And`.
#[inline(always)]
pub fn and(x: u32, y: u32) -> u32 {
    x & y
}

/// `Or`.
#[inline(always)]
pub fn or(x: u32, y: u32) -> u32 {
    x | y
}

/// `Xor`.
#[inline(always)]
pub fn xor(x: u32, y: u32) -> u32 {
    x ^ y
}

/// `Not`: bitwise complement.
#[inline(always)]
pub fn not(x: u32) -> u32 {
    !x
}

/// `BoolNot`: logical not of a bool.
#[inline(always)]
pub fn bool_not(x: u32) -> u32 {
    x ^ 1
}

/// `Shl`: the shift amount is taken mod 32.
#[inline(always)]
pub fn shl(x: u32, y: u32) -> u32 {
    x << (y & 31)
}

/// `ShrU`: logical shift right, amount mod 32.
#[inline(always)]
pub fn shr_u(x: u32, y: u32) -> u32 {
    x >> (y & 31)
}

/// `ShrS`: arithmetic shift right, amount mod 32.
#[inline(always)]
pub fn shr_s(x: u32, y: u32) -> u32 {
    ((x as i32) >> (y & 31)) as u32
}

/// `firstLeadingBit` for `u32`: index of the most significant 1 bit,
/// `0xffffffff` for 0.
#[inline(always)]
pub fn first_leading_bit_u(x: u32) -> u32 {
    if x == 0 {
        !0
    } else {
        31 - x.leading_zeros()
    }
}

/// `firstLeadingBit` for `i32`: index of the most significant bit that
/// differs from the sign bit, `-1` for `0` and `-1`.
#[inline(always)]
pub fn first_leading_bit_s(x: u32) -> u32 {
    // Bits equal to the sign bit are skipped.
    let y = if (x as i32) < 0 { !x } else { x };
    if y == 0 {
        !0
    } else {
        31 - y.leading_zeros()
    }
}

/// `firstTrailingBit`: index of the least significant 1 bit, `0xffffffff`
/// for 0.
#[inline(always)]
pub fn first_trailing_bit(x: u32) -> u32 {
    if x == 0 {
        !0
    } else {
        x.trailing_zeros()
    }
}

/// WGSL `extractBits` with its clamping of `offset` and `count`.
pub fn extract_bits(e: u32, offset: u32, count: u32, signed: bool) -> u32 {
    let o = offset.min(32);
    let c = count.min(32 - o);
    if c == 0 {
        return 0;
    }
    let shifted = (e as u64) >> o;
    let field = (shifted as u32) & (((1u64 << c) - 1) as u32);
    if signed && c < 32 && (field >> (c - 1)) & 1 != 0 {
        field | !(((1u64 << c) - 1) as u32)
    } else {
        field
    }
}

/// WGSL `insertBits` with its clamping of `offset` and `count`.
pub fn insert_bits(e: u32, newbits: u32, offset: u32, count: u32) -> u32 {
    let o = offset.min(32);
    let c = count.min(32 - o);
    if c == 0 {
        return e;
    }
    let mask = ((((1u64 << c) - 1) << o) & 0xffff_ffff) as u32;
    (e & !mask) | (((newbits as u64) << o) as u32 & mask)
}

// ---- comparisons ------------------------------------------------------------------

/// `IEq`.
#[inline(always)]
pub fn ieq(x: u32, y: u32) -> u32 {
    (x == y) as u32
}

/// `INe`.
#[inline(always)]
pub fn ine(x: u32, y: u32) -> u32 {
    (x != y) as u32
}

/// `SLt`.
#[inline(always)]
pub fn slt(x: u32, y: u32) -> u32 {
    ((x as i32) < (y as i32)) as u32
}

/// `SLe`.
#[inline(always)]
pub fn sle(x: u32, y: u32) -> u32 {
    ((x as i32) <= (y as i32)) as u32
}

/// `ULt`.
#[inline(always)]
pub fn ult(x: u32, y: u32) -> u32 {
    (x < y) as u32
}

/// `ULe`.
#[inline(always)]
pub fn ule(x: u32, y: u32) -> u32 {
    (x <= y) as u32
}

/// `FEq` (false if either is NaN).
#[inline(always)]
pub fn feq(x: u32, y: u32) -> u32 {
    (f(x) == f(y)) as u32
}

/// `FNe` (true if either is NaN).
#[inline(always)]
pub fn fne(x: u32, y: u32) -> u32 {
    (f(x) != f(y)) as u32
}

/// `FLt` (false if either is NaN).
#[inline(always)]
pub fn flt(x: u32, y: u32) -> u32 {
    (f(x) < f(y)) as u32
}

/// `FLe` (false if either is NaN).
#[inline(always)]
pub fn fle(x: u32, y: u32) -> u32 {
    (f(x) <= f(y)) as u32
}

// ---- float arithmetic -------------------------------------------------------------

/// `FAdd`.
#[inline(always)]
pub fn fadd(x: u32, y: u32) -> u32 {
    (f(x) + f(y)).to_bits()
}

/// `FSub`.
#[inline(always)]
pub fn fsub(x: u32, y: u32) -> u32 {
    (f(x) - f(y)).to_bits()
}

/// `FMul`.
#[inline(always)]
pub fn fmul(x: u32, y: u32) -> u32 {
    (f(x) * f(y)).to_bits()
}

/// `FDiv`.
#[inline(always)]
pub fn fdiv(x: u32, y: u32) -> u32 {
    (f(x) / f(y)).to_bits()
}

/// `FRem`: `x - y * trunc(x / y)`.
#[inline(always)]
pub fn frem(x: u32, y: u32) -> u32 {
    let (x, y) = (f(x), f(y));
    (x - y * math::trunc(x / y)).to_bits()
}

/// `Fma`: `x * y + z` rounded once.
#[inline(always)]
pub fn fma(x: u32, y: u32, z: u32) -> u32 {
    f(x).mul_add(f(y), f(z)).to_bits()
}

/// `FMulAdd`: `(x * y) + z` rounded twice.
#[inline(always)]
pub fn fmul_add(x: u32, y: u32, z: u32) -> u32 {
    (f(x) * f(y) + f(z)).to_bits()
}

/// `FNeg`: flips the sign bit.
#[inline(always)]
pub fn fneg(x: u32) -> u32 {
    x ^ 0x8000_0000
}

/// `FAbs`: clears the sign bit.
#[inline(always)]
pub fn fabs(x: u32) -> u32 {
    x & 0x7fff_ffff
}

/// `FMin`: if one operand is NaN the other is returned.
#[inline(always)]
pub fn fmin(x: u32, y: u32) -> u32 {
    f(x).min(f(y)).to_bits()
}

/// `FMax`: if one operand is NaN the other is returned.
#[inline(always)]
pub fn fmax(x: u32, y: u32) -> u32 {
    f(x).max(f(y)).to_bits()
}

// ---- conversions ------------------------------------------------------------------

/// WGSL `f32 -> i32`: clamp to the f32-representable range of i32, truncate.
#[inline(always)]
pub fn f32_to_i32(x: f32) -> i32 {
    if x.is_nan() {
        0
    } else {
        x.clamp(-2147483648.0, 2147483520.0) as i32
    }
}

/// WGSL `f32 -> u32`: clamp to the f32-representable range of u32, truncate.
#[inline(always)]
pub fn f32_to_u32(x: f32) -> u32 {
    if x.is_nan() {
        0
    } else {
        x.clamp(0.0, 4294967040.0) as u32
    }
}

/// `F2S`.
#[inline(always)]
pub fn f2s(x: u32) -> u32 {
    f32_to_i32(f(x)) as u32
}

/// `F2U`.
#[inline(always)]
pub fn f2u(x: u32) -> u32 {
    f32_to_u32(f(x))
}

/// `S2F`: round to nearest even.
#[inline(always)]
pub fn s2f(x: u32) -> u32 {
    (x as i32 as f32).to_bits()
}

/// `U2F`: round to nearest even.
#[inline(always)]
pub fn u2f(x: u32) -> u32 {
    (x as f32).to_bits()
}
