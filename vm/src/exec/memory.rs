//! Memories as the VM sees them ([`Memory`]) and the handlers of the
//! memory instructions: loads, stores, `arrayLength`, atomics (in lane
//! order, skipping helper lanes) and barriers.

use super::lanes::{Flow, Lanes, Run};
use super::observe::{Access, AccessKind};
use super::report::Status;
#[cfg(doc)]
use crate::bytecode::Op;
use crate::bytecode::{AtomicOp, Barrier, Mem, Reg};
use std::sync::atomic::{AtomicU32, Ordering};

/// One memory as the VM sees it: 32-bit words, little-endian byte
/// addresses (`word = addr / 4`). Words are atomics so that workgroups may
/// run on several threads over the same buffers without undefined
/// behaviour; plain loads and stores are `Relaxed` (ordinary moves on
/// x86-64 and AArch64).
pub type Memory<'a> = &'a [AtomicU32];

/// Bytes as words for a [`Memory`] (a trailing partial word is zero-padded).
pub fn words_from_bytes(bytes: &[u8]) -> Vec<AtomicU32> {
    let chunks = bytes.chunks_exact(4);
    let tail = chunks.remainder();
    let mut words = Vec::with_capacity(bytes.len().div_ceil(4));
    words.extend(chunks.map(|c| AtomicU32::new(u32::from_le_bytes([c[0], c[1], c[2], c[3]]))));
    if !tail.is_empty() {
        let mut w = [0u8; 4];
        w[..tail.len()].copy_from_slice(tail);
        words.push(AtomicU32::new(u32::from_le_bytes(w)));
    }
    words
}

/// A copy of bytes `range` of `words` (little-endian; the range must lie
/// inside them).
pub fn read_word_bytes(words: &[AtomicU32], range: std::ops::Range<usize>) -> Vec<u8> {
    let mut out = vec![0u8; range.len()];
    if range.start.is_multiple_of(4) {
        bytes_from_words(&words[range.start / 4..], &mut out);
    } else {
        for (i, b) in out.iter_mut().enumerate() {
            let at = range.start + i;
            *b = (words[at / 4].load(Ordering::Relaxed) >> (8 * (at % 4))) as u8;
        }
    }
    out
}

/// Write `bytes` into `words` at byte `offset` (inside them): whole words
/// where aligned, single bytes at the ends.
pub fn write_word_bytes(words: &[AtomicU32], offset: usize, bytes: &[u8]) {
    let (mut at, mut rest) = (offset, bytes);
    while !rest.is_empty() {
        let word = &words[at / 4];
        if at.is_multiple_of(4) && rest.len() >= 4 {
            word.store(
                u32::from_le_bytes([rest[0], rest[1], rest[2], rest[3]]),
                Ordering::Relaxed,
            );
            (at, rest) = (at + 4, &rest[4..]);
        } else {
            let shift = 8 * (at % 4);
            let old = word.load(Ordering::Relaxed);
            word.store(
                (old & !(0xff << shift)) | (u32::from(rest[0]) << shift),
                Ordering::Relaxed,
            );
            (at, rest) = (at + 1, &rest[1..]);
        }
    }
}

/// Copy words back into `bytes` (as many as fit).
pub fn bytes_from_words(words: &[AtomicU32], bytes: &mut [u8]) {
    let full = bytes.len() / 4;
    let mut chunks = bytes.chunks_exact_mut(4);
    for (c, w) in (&mut chunks).zip(words) {
        c.copy_from_slice(&w.load(Ordering::Relaxed).to_le_bytes());
    }
    let tail = chunks.into_remainder();
    if let Some(w) = words.get(full) {
        let n = tail.len();
        tail.copy_from_slice(&w.load(Ordering::Relaxed).to_le_bytes()[..n]);
    }
}

/// The word at byte address `addr`, if it is aligned and inside `mem`.
#[inline(always)]
fn word(mem: &[AtomicU32], addr: u64) -> Option<&AtomicU32> {
    if !addr.is_multiple_of(4) {
        return None;
    }
    mem.get(usize::try_from(addr / 4).ok()?)
}

/// An `f16`'s bits widened to the `f32` equal to it; a NaN keeps its sign
/// and payload (quiet or signalling), so a copy through registers keeps
/// the bits.
#[inline(always)]
fn widen_half(h: u16) -> u32 {
    if h & 0x7c00 == 0x7c00 && h & 0x03ff != 0 {
        u32::from(h & 0x8000) << 16 | 0x7f80_0000 | u32::from(h & 0x03ff) << 13
    } else {
        half::f16::from_bits(h).to_f32().to_bits()
    }
}

/// An `f32` (for registers of `f16`s: one equal to an `f16`) rounded to
/// `f16` bits; a NaN keeps its sign and the payload's top 10 bits (the
/// inverse of [`widen_half`]), staying a NaN.
#[inline(always)]
fn narrow_half(bits: u32) -> u16 {
    let x = f32::from_bits(bits);
    if x.is_nan() {
        let payload = (bits >> 13 & 0x03ff) as u16;
        ((bits >> 16) as u16 & 0x8000) | 0x7c00 | if payload == 0 { 0x0200 } else { payload }
    } else {
        half::f16::from_f32(x).to_bits()
    }
}

/// The word holding the 16-bit half at byte address `addr` and the half's
/// bit shift in it, if `addr` is 2-aligned and inside `mem`.
#[inline(always)]
fn half_word(mem: &[AtomicU32], addr: u64) -> Option<(&AtomicU32, u32)> {
    if !addr.is_multiple_of(2) {
        return None;
    }
    let w = mem.get(usize::try_from(addr / 4).ok()?)?;
    Some((w, (addr % 4) as u32 * 8))
}

impl<const W: usize> Lanes<W> {
    /// [`Op::LoadF16`].
    pub(super) fn load_f16(
        &mut self,
        run: &mut Run<'_>,
        dst: Reg,
        mem: Mem,
        addr: Reg,
        offset: u32,
    ) {
        self.observe_sized(run, AccessKind::Read, mem, addr, offset, 2);
        let m = run.memories[mem.0 as usize];
        let av = self.regs[addr.idx()];
        let mut d = [0u32; W];
        for l in 0..W {
            if let Some((w, shift)) = half_word(m, av[l] as u64 + offset as u64) {
                d[l] = widen_half((w.load(Ordering::Relaxed) >> shift) as u16);
            }
        }
        self.regs[dst.idx()] = d;
    }

    /// [`Op::StoreF16`].
    pub(super) fn store_f16(
        &mut self,
        run: &mut Run<'_>,
        mem: Mem,
        addr: Reg,
        offset: u32,
        src: Reg,
    ) {
        self.observe_sized(run, AccessKind::Write, mem, addr, offset, 2);
        let m = run.memories[mem.0 as usize];
        let (av, sv) = (self.regs[addr.idx()], self.regs[src.idx()]);
        let exec = self.state.exec & !self.state.helpers;
        for l in 0..W {
            if exec >> l & 1 != 0 {
                if let Some((w, shift)) = half_word(m, av[l] as u64 + offset as u64) {
                    let bits = u32::from(narrow_half(sv[l]));
                    // Only this half changes, also when another thread
                    // writes the other half of the word at the same time.
                    let _ = w.fetch_update(Ordering::Relaxed, Ordering::Relaxed, |old| {
                        Some(old & !(0xffff << shift) | bits << shift)
                    });
                }
            }
        }
    }

    /// [`Op::Load`].
    #[inline(always)]
    pub(super) fn load(&mut self, run: &mut Run<'_>, dst: Reg, mem: Mem, addr: Reg, offset: u32) {
        self.observe(run, AccessKind::Read, mem, addr, offset);
        let m = run.memories[mem.0 as usize];
        let av = self.regs[addr.idx()];
        let mut d = [0u32; W];
        for l in 0..W {
            let w = word(m, av[l] as u64 + offset as u64);
            d[l] = w.map_or(0, |w| w.load(Ordering::Relaxed));
        }
        self.regs[dst.idx()] = d;
    }

    /// [`Op::Store`].
    #[inline(always)]
    pub(super) fn store(&mut self, run: &mut Run<'_>, mem: Mem, addr: Reg, offset: u32, src: Reg) {
        self.observe(run, AccessKind::Write, mem, addr, offset);
        let m = run.memories[mem.0 as usize];
        let (av, sv) = (self.regs[addr.idx()], self.regs[src.idx()]);
        let exec = self.state.exec & !self.state.helpers;
        for l in 0..W {
            if exec >> l & 1 != 0 {
                if let Some(w) = word(m, av[l] as u64 + offset as u64) {
                    w.store(sv[l], Ordering::Relaxed);
                }
            }
        }
    }

    /// [`Op::ArrayLength`].
    #[inline(always)]
    pub(super) fn array_length(
        &mut self,
        run: &mut Run<'_>,
        dst: Reg,
        mem: Mem,
        offset: u32,
        stride: u32,
    ) {
        let size = run.memories[mem.0 as usize].len() as u64 * 4;
        let n = size.saturating_sub(offset as u64) / stride.max(1) as u64;
        self.regs[dst.idx()] = [n.min(u32::MAX as u64) as u32; W];
    }

    /// [`Op::Atomic`].
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // the instruction's fields, as dispatched
    pub(super) fn atomic(
        &mut self,
        run: &mut Run<'_>,
        aop: AtomicOp,
        dst: Reg,
        mem: Mem,
        addr: Reg,
        offset: u32,
        value: Reg,
    ) {
        self.observe(run, AccessKind::Atomic, mem, addr, offset);
        let m = run.memories[mem.0 as usize];
        let (av, vv) = (self.regs[addr.idx()], self.regs[value.idx()]);
        let (exec, helpers) = (self.state.exec, self.state.helpers);
        let mut d = self.regs[dst.idx()];
        for l in 0..W {
            if exec >> l & 1 == 0 {
                continue;
            }
            // Helper lanes never write; their result is 0.
            if helpers >> l & 1 != 0 {
                d[l] = 0;
                continue;
            }
            d[l] = match word(m, av[l] as u64 + offset as u64) {
                Some(w) => atomic_rmw(aop, w, vv[l]),
                None => 0,
            };
        }
        if aop != AtomicOp::Store {
            self.regs[dst.idx()] = d;
        }
    }

    /// [`Op::AtomicCmpXchg`].
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // the instruction's fields, as dispatched
    pub(super) fn atomic_cmpxchg(
        &mut self,
        run: &mut Run<'_>,
        dst: Reg,
        mem: Mem,
        addr: Reg,
        offset: u32,
        cmp: Reg,
        value: Reg,
    ) {
        self.observe(run, AccessKind::Atomic, mem, addr, offset);
        let m = run.memories[mem.0 as usize];
        let (av, cv, vv) = (
            self.regs[addr.idx()],
            self.regs[cmp.idx()],
            self.regs[value.idx()],
        );
        let (exec, helpers) = (self.state.exec, self.state.helpers);
        for l in 0..W {
            if exec >> l & 1 == 0 {
                continue;
            }
            let helper = helpers >> l & 1 != 0;
            let (old, ok) = match word(m, av[l] as u64 + offset as u64) {
                Some(_) if helper => (0, false),
                Some(w) => {
                    match w.compare_exchange(cv[l], vv[l], Ordering::SeqCst, Ordering::SeqCst) {
                        Ok(old) => (old, true),
                        Err(old) => (old, false),
                    }
                }
                None => (0, false),
            };
            self.regs[dst.idx()][l] = old;
            self.regs[dst.idx() + 1][l] = ok as u32;
        }
    }

    /// [`Op::CheckBounds`]: only a run with an observer looks.
    #[inline(always)]
    pub(super) fn check_bounds(&mut self, run: &mut Run<'_>, index: Reg, len: Reg, site: u32) {
        if let Some(observer) = run.observer.as_deref_mut() {
            let lanes = self.state.exec & !self.state.helpers;
            let (iv, lv) = (&self.regs[index.idx()], &self.regs[len.idx()]);
            for lane in 0..W {
                if lanes >> lane & 1 != 0 && iv[lane] >= lv[lane] {
                    observer.out_of_bounds(super::observe::OutOfBounds {
                        site,
                        lane: lane as u32,
                        pc: run.this,
                        index: iv[lane],
                        len: lv[lane],
                    });
                }
            }
        }
    }

    /// Show the access of every active, non-helper lane to the run's
    /// observer, if it has one (before the access, so an observer that
    /// reads the word sees the value it had).
    #[inline(always)]
    fn observe(&self, run: &mut Run<'_>, kind: AccessKind, mem: Mem, addr: Reg, offset: u32) {
        self.observe_sized(run, kind, mem, addr, offset, 4);
    }

    /// [`Lanes::observe`] for an access of `bytes` bytes.
    #[inline(always)]
    fn observe_sized(
        &self,
        run: &mut Run<'_>,
        kind: AccessKind,
        mem: Mem,
        addr: Reg,
        offset: u32,
        bytes: u8,
    ) {
        if run.observe_accesses {
            if let Some(observer) = run.observer.as_deref_mut() {
                let access = Access {
                    mem,
                    addr: offset as u64,
                    bytes,
                    lane: 0,
                    pc: run.this,
                    kind,
                };
                self.observe_lanes(observer, access, addr);
            }
        }
    }

    /// `access` (its `addr` the instruction's offset) for every active,
    /// non-helper lane, at that lane's address `addr[l] + offset`.
    #[inline(never)]
    #[cold]
    fn observe_lanes(
        &self,
        observer: &mut dyn super::observe::Observer,
        access: Access,
        addr: Reg,
    ) {
        let lanes = self.state.exec & !self.state.helpers;
        let av = &self.regs[addr.idx()];
        for (lane, &a) in av.iter().enumerate() {
            if lanes >> lane & 1 != 0 {
                observer.access(Access {
                    addr: a as u64 + access.addr,
                    lane: lane as u32,
                    ..access
                });
            }
        }
    }

    /// [`Op::Barrier`]: the warp stops here until every warp of the
    /// workgroup has reached a barrier.
    #[inline(always)]
    pub(super) fn barrier(&mut self, _run: &mut Run<'_>, _kind: Barrier) -> Flow {
        Some(Ok(Status::Barrier))
    }
}

/// Apply `op` to the word and return its old value.
fn atomic_rmw(op: AtomicOp, w: &AtomicU32, v: u32) -> u32 {
    use Ordering::SeqCst;
    match op {
        AtomicOp::Load => w.load(SeqCst),
        AtomicOp::Store => {
            w.store(v, SeqCst);
            0
        }
        AtomicOp::Exchange => w.swap(v, SeqCst),
        AtomicOp::Add => w.fetch_add(v, SeqCst),
        AtomicOp::Sub => w.fetch_sub(v, SeqCst),
        AtomicOp::And => w.fetch_and(v, SeqCst),
        AtomicOp::Or => w.fetch_or(v, SeqCst),
        AtomicOp::Xor => w.fetch_xor(v, SeqCst),
        AtomicOp::SMin => w
            .fetch_update(SeqCst, SeqCst, |o| Some((o as i32).min(v as i32) as u32))
            .unwrap_or_default(),
        AtomicOp::UMin => w.fetch_min(v, SeqCst),
        AtomicOp::SMax => w
            .fetch_update(SeqCst, SeqCst, |o| Some((o as i32).max(v as i32) as u32))
            .unwrap_or_default(),
        AtomicOp::UMax => w.fetch_max(v, SeqCst),
    }
}
