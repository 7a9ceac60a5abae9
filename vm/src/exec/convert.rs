//! Handlers of the packing built-ins ([`Op::Pack`], [`Op::Unpack`]) and
//! their per-value formulas ([`pack`], [`unpack`]). (The scalar conversions
//! `F2S`, `S2F`... are [`crate::scalar`] functions in a lane loop.)

use super::lanes::{f, Lanes};
#[cfg(doc)]
use crate::bytecode::Op;
use crate::bytecode::{Pack, Reg};
use crate::math;

impl<const W: usize> Lanes<W> {
    /// [`Op::Pack`].
    #[inline(always)]
    pub(super) fn pack(&mut self, func: Pack, dst: Reg, src: Reg) {
        if let Pack::Unorm4x8 | Pack::Snorm4x8 = func {
            // The common colour packing, vectorised across lanes.
            let (lo, scale) = match func {
                Pack::Snorm4x8 => (-1.0, 127.0),
                _ => (0.0, 255.0),
            };
            let mut d = [0u32; W];
            for k in 0..4 {
                let c = &self.regs[src.idx() + k];
                for l in 0..W {
                    d[l] |= (quantize(f(c[l]), lo, scale) as u32 & 0xff) << (8 * k);
                }
            }
            self.regs[dst.idx()] = d;
            return;
        }
        let n = func.components() as usize;
        let mut d = [0u32; W];
        for (l, out) in d.iter_mut().enumerate() {
            let mut v = [0u32; 4];
            for (k, c) in v.iter_mut().enumerate().take(n) {
                *c = self.regs[src.idx() + k][l];
            }
            *out = pack(func, v);
        }
        self.regs[dst.idx()] = d;
    }

    /// [`Op::Unpack`].
    #[inline(always)]
    pub(super) fn unpack(&mut self, func: Pack, dst: Reg, src: Reg) {
        let n = func.components() as usize;
        let s = self.regs[src.idx()];
        for (l, &bits) in s.iter().enumerate() {
            let v = unpack(func, bits);
            for (k, &c) in v.iter().enumerate().take(n) {
                self.regs[dst.idx() + k][l] = c;
            }
        }
    }
}

/// WGSL's `floor(0.5 + scale * clamp(x, lo, 1))`, as the packing builtins
/// define their rounding.
#[inline(always)]
fn quantize(x: f32, lo: f32, scale: f32) -> i32 {
    // max/min rather than clamp: NaN becomes `lo` first, then 0 below.
    let c = if x.is_nan() { 0.0 } else { x.max(lo).min(1.0) };
    let v = math::floor(0.5 + scale * c);
    // SAFETY: `v` is finite and within [-32767, 65535] (`c` is in [-1, 1]
    // and `scale` at most 65535), so the conversion is exact and in range;
    // the plain `as` cast's saturation checks kept the lane loop scalar.
    unsafe { v.to_int_unchecked::<i32>() }
}

/// The packing builtins over `func.components()` values of `v`.
#[inline]
pub fn pack(func: Pack, v: [u32; 4]) -> u32 {
    let fl = |i: usize| f32::from_bits(v[i]);
    let mut out = 0u32;
    match func {
        Pack::Snorm4x8 | Pack::Unorm4x8 => {
            let (lo, scale) = if func == Pack::Snorm4x8 {
                (-1.0, 127.0)
            } else {
                (0.0, 255.0)
            };
            for i in 0..4 {
                out |= (quantize(fl(i), lo, scale) as u32 & 0xff) << (8 * i);
            }
        }
        Pack::Snorm2x16 | Pack::Unorm2x16 => {
            let (lo, scale) = if func == Pack::Snorm2x16 {
                (-1.0, 32767.0)
            } else {
                (0.0, 65535.0)
            };
            for i in 0..2 {
                out |= (quantize(fl(i), lo, scale) as u32 & 0xffff) << (16 * i);
            }
        }
        Pack::Float2x16 => {
            for i in 0..2 {
                out |= (half::f16::from_f32(fl(i)).to_bits() as u32) << (16 * i);
            }
        }
        Pack::I4x8 | Pack::U4x8 | Pack::I4x8Clamp | Pack::U4x8Clamp => {
            for (i, &x) in v.iter().enumerate() {
                let byte = match func {
                    Pack::I4x8Clamp => (x as i32).clamp(-128, 127) as u32,
                    Pack::U4x8Clamp => x.min(255),
                    _ => x,
                };
                out |= (byte & 0xff) << (8 * i);
            }
        }
    }
    out
}

/// The unpacking builtins: the inverse of [`pack`].
pub fn unpack(func: Pack, bits: u32) -> [u32; 4] {
    let byte = |i: usize| (bits >> (8 * i)) & 0xff;
    let half16 = |i: usize| (bits >> (16 * i)) & 0xffff;
    let mut out = [0u32; 4];
    for (i, o) in out.iter_mut().enumerate().take(func.components() as usize) {
        *o = match func {
            Pack::Snorm4x8 => ((byte(i) as u8 as i8 as f32) / 127.0).max(-1.0).to_bits(),
            Pack::Unorm4x8 => (byte(i) as f32 / 255.0).to_bits(),
            Pack::Snorm2x16 => ((half16(i) as u16 as i16 as f32) / 32767.0)
                .max(-1.0)
                .to_bits(),
            Pack::Unorm2x16 => (half16(i) as f32 / 65535.0).to_bits(),
            Pack::Float2x16 => half::f16::from_bits(half16(i) as u16).to_f32().to_bits(),
            Pack::I4x8 | Pack::I4x8Clamp => byte(i) as u8 as i8 as i32 as u32,
            Pack::U4x8 | Pack::U4x8Clamp => byte(i),
        };
    }
    out
}
