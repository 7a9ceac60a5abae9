//! The instruction table: every bytecode instruction, declared once.
//!
//! `for_each_op!` holds one line per instruction: its doc comment (the
//! per-lane formula), its name and operand fields, its [`Category`], its
//! disassembly, its handler in the interpreter, and two optional flags.
//! Everything that lists instructions is generated from it: the [`Op`]
//! enum, the vector forms and [`VecOp`], the operand accessors
//! ([`Op::operands_mut`], [`Op::defs`], [`Op::uses`], [`Op::target_mut`],
//! [`Op::mem`], [`Op::single_dst_mut`]), constant folding
//! ([`Op::fold_scalar`]), the disassembly text (`impl Display for Op` in
//! `disasm.rs`) and the interpreter's dispatch (`exec/dispatch.rs`).
//!
//! # Syntax of an entry
//!
//! ```text
//! /// `dst = a + b` (mod 2^32).
//! IAdd { dst: Def, a: Use, b: Use } = Integer "iadd" fold(iadd) single(dst) vector(VIAdd);
//! ```
//!
//! - Fields: `Def` (a register the instruction writes), `Use` (one it
//!   reads), `UseDef` (both); a register field may name a range of
//!   consecutive registers, `Use[n as u32]`, the width being an expression
//!   of the instruction's other (immediate) fields. Any other type is an
//!   immediate; `Mem` fields are memory operands and `Pc` fields jump
//!   targets.
//! - Disassembly: a string is the mnemonic, followed by the register
//!   operands in field order (`r3`, or `r3..+4` for a range); a
//!   parenthesised format string with arguments (fields by name) spells out
//!   the whole text.
//! - Handler: `lanes(f)` runs `scalar::f` (`vm/src/scalar.rs`) over all
//!   lanes (one register operand per argument, the result into the
//!   `Def`); `fold(f)`
//!   does too and lets the compiler fold the instruction on constant
//!   operands with that same function; `exec(m)` calls the hand-written
//!   method `m(fields...)` of the interpreter's warp, `mem(m)` calls
//!   `m(run, fields...)` (the run holds the memories and the observer), and
//!   `flow(m)` calls `m(run, fields...)`, which may move the pc or stop the
//!   run (control flow, barriers, texture errors).
//! - `single(dst)`: the instruction writes exactly the one register `dst`,
//!   in every lane, and nothing else (no memory); the compiler may retarget
//!   it ([`Op::single_dst_mut`]).
//! - `vector(VName)`: the instruction has a vector form `Op::VName(VecArgs)`
//!   (see [`VecArgs`]); only for instructions whose fields are one `Def`
//!   followed by one to three `Use`s.
//!
//! # How to add an instruction
//!
//! 1. Add its line to the table below, in its category's section, with a
//!    doc comment giving the per-lane formula and which lanes it writes.
//!    Give it new operand enums in [`super::operand`] if it needs them.
//! 2. Write its handler: a function in `vm/src/scalar.rs` for a lane-wise
//!    `lanes`/`fold` instruction (one `#[inline(always)] fn` on register
//!    bits; it also serves constant folding), otherwise a method in the
//!    category's file of `vm/src/exec/` (`moves.rs`, `arith.rs`,
//!    `convert.rs`, `geometric.rs`, `quad.rs`, `image.rs`, `memory.rs`,
//!    `control.rs`; a new category gets a [`Category`] variant and a file),
//!    `#[inline(always)]` unless it is rare and long. Keep the lane loop
//!    over all `W` lanes inside the handler.
//! 3. If the verifier has rules for it (operand ranges are checked from the
//!    table already), add them to `Program::verify` in `program.rs`.
//! 4. Tests: a test that runs it on warps, in the category's file of
//!    `vm/src/exec/tests/` (`arith.rs`, `control.rs`...); if its text is
//!    more than a mnemonic and registers, a case in `disasm.rs`'s
//!    `instruction_text` test; if it is `fold`, the folding property test
//!    (`exec/tests/fold.rs`) covers it by itself (update its count of
//!    foldable instructions); if the compiler emits it, a compiler test
//!    and, when the disassembly of a golden program changes, a reviewed
//!    golden update.
//!
//! The enum, accessors, disassembly and dispatch follow from the table.
//! What remains are matches on particular instructions for their meaning:
//! the verifier's nesting rules, the compiler's passes (which instructions
//! write `var`s, which open regions) and the debugger's `float_results`;
//! check those when the new instruction belongs to such a group.

use super::operand::{
    AtomicOp, Barrier, Bits1, DerivAxis, Math1, Math2, Mem, Pack, Pc, Reg, Scan, Shuffle,
    SubgroupOp, VecArgs,
};

/// The instruction table (see the module documentation). `for_each_op!(m)`
/// calls the macro `m` with the table normalised into two lists:
/// `scalar { entries }` (every instruction but the vector forms, as
/// written, without their `vector` flag) and `vector { VName Scalar
/// Category { fields } handler; ... }` (one per vector form).
macro_rules! for_each_op {
    ($m:ident) => {
        $crate::bytecode::op::normalize_ops! { $m [] []
            // ---- moves ---------------------------------------------------------
            /// `dst[l] = src[l]` for every lane.
            Mov { dst: Def, src: Use } = Move "mov" lanes(mov) single(dst) vector(VMov);
            /// `dst[l] = src[l]` for active lanes only; inactive lanes keep `dst`.
            /// Used for every store to a `var` and for return values.
            MovMasked { dst: Def, src: Use } = Move "mov.masked" exec(mov_masked) vector(VMovMasked);
            /// `dst[l] = cond[l] != 0 ? t[l] : f[l]` (WGSL `select(f, t, cond)`).
            Select { dst: Def, cond: Use, t: Use, f: Use } = Compare
                ("select {dst}, {cond} ? {t} : {f}") lanes(select) single(dst) vector(VSelect);
            /// Dynamic register indexing (arrays, vectors and matrices in registers):
            /// `dst[l] = reg(base + min(index[l], len - 1) * stride)[l]`.
            LoadIdx {
                dst: Def,
                base: Use[(len.max(1) - 1) * stride + 1],
                index: Use,
                stride: u32,
                len: u32,
            } = Move ("load.idx {dst}, {base}[{index} * {stride}; len {len}]") exec(load_idx)
                single(dst);
            /// Dynamic register store, active lanes only:
            /// `reg(base + min(index[l], len - 1) * stride)[l] = src[l]`.
            StoreIdx {
                base: UseDef[(len.max(1) - 1) * stride + 1],
                index: Use,
                stride: u32,
                len: u32,
                src: Use,
            } = Move ("store.idx {base}[{index} * {stride}; len {len}], {src}") exec(store_idx);

            // ---- integer arithmetic (wrapping) -------------------------------------
            /// `dst = a + b` (mod 2^32).
            IAdd { dst: Def, a: Use, b: Use } = Integer "iadd" fold(iadd) single(dst) vector(VIAdd);
            /// `dst = a - b` (mod 2^32).
            ISub { dst: Def, a: Use, b: Use } = Integer "isub" fold(isub) single(dst) vector(VISub);
            /// `dst = a * b` (mod 2^32; the same bits for signed and unsigned).
            IMul { dst: Def, a: Use, b: Use } = Integer "imul" fold(imul) single(dst) vector(VIMul);
            /// Signed division: `b == 0 ? a : (a == i32::MIN && b == -1 ? a : a / b)` (truncating).
            SDiv { dst: Def, a: Use, b: Use } = Integer "sdiv" lanes(sdiv) single(dst);
            /// Unsigned division: `b == 0 ? a : a / b`.
            UDiv { dst: Def, a: Use, b: Use } = Integer "udiv" lanes(udiv) single(dst);
            /// Signed remainder (sign of `a`): `b == 0 ? 0 : (a == i32::MIN && b == -1 ? 0 : a % b)`.
            SRem { dst: Def, a: Use, b: Use } = Integer "srem" lanes(srem) single(dst);
            /// Unsigned remainder: `b == 0 ? 0 : a % b`.
            URem { dst: Def, a: Use, b: Use } = Integer "urem" lanes(urem) single(dst);
            /// `dst = -a` (mod 2^32).
            INeg { dst: Def, a: Use } = Integer "ineg" fold(ineg) single(dst);
            /// `dst = |a|` as `i32`, with `|i32::MIN| = i32::MIN`.
            SAbs { dst: Def, a: Use } = Integer "sabs" lanes(sabs) single(dst);
            /// Signed minimum.
            SMin { dst: Def, a: Use, b: Use } = Integer "smin" fold(smin) single(dst);
            /// Signed maximum.
            SMax { dst: Def, a: Use, b: Use } = Integer "smax" fold(smax) single(dst);
            /// Unsigned minimum.
            UMin { dst: Def, a: Use, b: Use } = Integer "umin" fold(umin) single(dst);
            /// Unsigned maximum.
            UMax { dst: Def, a: Use, b: Use } = Integer "umax" fold(umax) single(dst);

            // ---- bitwise -----------------------------------------------------------
            /// `dst = a & b` (also logical and of bools).
            And { dst: Def, a: Use, b: Use } = Bitwise "and" fold(and) single(dst);
            /// `dst = a | b` (also logical or of bools).
            Or { dst: Def, a: Use, b: Use } = Bitwise "or" fold(or) single(dst);
            /// `dst = a ^ b`.
            Xor { dst: Def, a: Use, b: Use } = Bitwise "xor" fold(xor) single(dst);
            /// `dst = !a` (bitwise complement).
            Not { dst: Def, a: Use } = Bitwise "not" fold(not) single(dst);
            /// Logical not of a bool: `dst = a ^ 1`.
            BoolNot { dst: Def, a: Use } = Bitwise "bnot" fold(bool_not) single(dst);
            /// `dst = a << (b % 32)`.
            Shl { dst: Def, a: Use, b: Use } = Bitwise "shl" lanes(shl) single(dst);
            /// Logical shift right: `dst = a >> (b % 32)`.
            ShrU { dst: Def, a: Use, b: Use } = Bitwise "shr.u" lanes(shr_u) single(dst);
            /// Arithmetic shift right: `dst = (a as i32) >> (b % 32)`.
            ShrS { dst: Def, a: Use, b: Use } = Bitwise "shr.s" lanes(shr_s) single(dst);
            /// One-operand bit functions: `dst = f(a)`.
            Bits { f: Bits1, dst: Def, a: Use } = Bitwise ("bits.{} {dst}, {a}", lower(&f))
                exec(bits) single(dst);
            /// `extractBits(e, offset, count)` for `u32` (`signed == false`) or `i32`
            /// (sign-extending), with WGSL's clamping: `o = min(offset, 32)`,
            /// `c = min(count, 32 - o)`; `c == 0` gives `0`.
            ExtractBits {
                dst: Def,
                e: Use,
                offset: Use,
                count: Use,
                signed: bool,
            } = Bitwise (
                "extract_bits.{} {dst}, {e}, {offset}, {count}",
                if signed { "s" } else { "u" }
            ) exec(extract_bits) single(dst);
            /// `insertBits(e, newbits, offset, count)` with the same clamping.
            InsertBits {
                dst: Def,
                e: Use,
                newbits: Use,
                offset: Use,
                count: Use,
            } = Bitwise "insert_bits" exec(insert_bits) single(dst);

            // ---- integer comparisons (bool results) --------------------------------
            /// `dst = a == b`.
            IEq { dst: Def, a: Use, b: Use } = Compare "ieq" fold(ieq) single(dst);
            /// `dst = a != b`.
            INe { dst: Def, a: Use, b: Use } = Compare "ine" fold(ine) single(dst);
            /// Signed `dst = a < b`.
            SLt { dst: Def, a: Use, b: Use } = Compare "slt" fold(slt) single(dst);
            /// Signed `dst = a <= b`.
            SLe { dst: Def, a: Use, b: Use } = Compare "sle" fold(sle) single(dst);
            /// Unsigned `dst = a < b`.
            ULt { dst: Def, a: Use, b: Use } = Compare "ult" fold(ult) single(dst);
            /// Unsigned `dst = a <= b`.
            ULe { dst: Def, a: Use, b: Use } = Compare "ule" fold(ule) single(dst);

            // ---- float arithmetic (IEEE 754 binary32, round to nearest even) -------
            /// `dst = a + b`.
            FAdd { dst: Def, a: Use, b: Use } = Float "fadd" fold(fadd) single(dst) vector(VFAdd);
            /// `dst = a - b`.
            FSub { dst: Def, a: Use, b: Use } = Float "fsub" fold(fsub) single(dst) vector(VFSub);
            /// `dst = a * b`.
            FMul { dst: Def, a: Use, b: Use } = Float "fmul" fold(fmul) single(dst) vector(VFMul);
            /// `dst = a / b` (correctly rounded, within WGSL's 2.5 ULP).
            FDiv { dst: Def, a: Use, b: Use } = Float "fdiv" fold(fdiv) single(dst) vector(VFDiv);
            /// `dst = a - b * trunc(a / b)` (WGSL's `%` for floats).
            FRem { dst: Def, a: Use, b: Use } = Float "frem" lanes(frem) single(dst);
            /// `dst = a * b + c`, rounded once (`fma`).
            Fma { dst: Def, a: Use, b: Use, c: Use } = Float "fma" lanes(fma) single(dst);
            /// `dst = (a * b) + c`, rounded after the multiply and again after the
            /// add: exactly an `FMul` followed by an `FAdd`, in one dispatch. The
            /// compiler fuses such pairs when the product has no other use.
            FMulAdd { dst: Def, a: Use, b: Use, c: Use } = Float "fmul_add" lanes(fmul_add)
                vector(VFMulAdd);
            /// `dst = -a` (flips the sign bit).
            FNeg { dst: Def, a: Use } = Float "fneg" fold(fneg) single(dst) vector(VFNeg);
            /// `dst = |a|` (clears the sign bit).
            FAbs { dst: Def, a: Use } = Float "fabs" fold(fabs) single(dst) vector(VFAbs);
            /// `dst = min(a, b)`; if one operand is NaN the other is returned.
            FMin { dst: Def, a: Use, b: Use } = Float "fmin" fold(fmin) single(dst) vector(VFMin);
            /// `dst = max(a, b)`; if one operand is NaN the other is returned.
            FMax { dst: Def, a: Use, b: Use } = Float "fmax" fold(fmax) single(dst) vector(VFMax);
            /// One-operand float builtins: `dst = f(a)`.
            Math1 { f: Math1, dst: Def, a: Use } = Float ("{} {dst}, {a}", lower(&f))
                exec(math1) single(dst);
            /// Two-operand float builtins: `dst = f(a, b)`.
            Math2 { f: Math2, dst: Def, a: Use, b: Use } = Float ("{} {dst}, {a}, {b}", lower(&f))
                exec(math2) single(dst);

            // ---- float comparisons (bool results; ordered except FNe) --------------
            /// `dst = a == b` (false if either is NaN).
            FEq { dst: Def, a: Use, b: Use } = Compare "feq" fold(feq) single(dst);
            /// `dst = a != b` (true if either is NaN).
            FNe { dst: Def, a: Use, b: Use } = Compare "fne" fold(fne) single(dst);
            /// `dst = a < b` (false if either is NaN).
            FLt { dst: Def, a: Use, b: Use } = Compare "flt" fold(flt) single(dst);
            /// `dst = a <= b` (false if either is NaN).
            FLe { dst: Def, a: Use, b: Use } = Compare "fle" fold(fle) single(dst);

            // ---- conversions -------------------------------------------------------
            /// `f32 -> i32`: clamp to `[-2^31, 2^31 - 128]` (the f32 range of i32),
            /// then truncate toward zero; NaN gives `0`.
            F2S { dst: Def, a: Use } = Convert "f2s" lanes(f2s) single(dst) vector(VF2S);
            /// `f32 -> u32`: clamp to `[0, 2^32 - 256]`, then truncate; NaN gives `0`.
            F2U { dst: Def, a: Use } = Convert "f2u" lanes(f2u) single(dst) vector(VF2U);
            /// `i32 -> f32`, round to nearest even.
            S2F { dst: Def, a: Use } = Convert "s2f" fold(s2f) single(dst) vector(VS2F);
            /// `u32 -> f32`, round to nearest even.
            U2F { dst: Def, a: Use } = Convert "u2f" fold(u2f) single(dst) vector(VU2F);
            /// Packing builtins: `dst = f(src, src + 1, ...)` over `f.components()` registers.
            Pack { f: Pack, dst: Def, src: Use[f.components()] } = Convert
                ("pack.{} {dst}, {src}..+{}", lower(&f), f.components()) exec(pack) single(dst);
            /// The scale that keeps `length` and `normalize` of the vector in
            /// `src .. src + n` (2 to 4 registers) from overflowing or
            /// underflowing: `dst = 2^(127 - e)`, `e` being the biased exponent of
            /// the largest `|src[k]|`, clamped to at most 253 (NaN and infinities
            /// give `2^-126`; zero and subnormals `2^127`). The scaled vector's
            /// largest component lies in `[1, 2)` (or is subnormal times 2^127),
            /// and scaling by a power of two is exact. One instruction instead of
            /// the abs, max and exponent arithmetic it stands for.
            LengthScale { dst: Def, src: Use[n as u32], n: u8 } = Geometric "lenscale"
                exec(length_scale) single(dst);
            /// `dot(a, b)` of the float vectors `a .. a + n` and `b .. b + n`
            /// (`n` from 2 to 4): `dst = ((a0*b0 + a1*b1) + a2*b2) + a3*b3`, every
            /// product and every sum rounded in that order, which is exactly what
            /// the `FMul` / `FMulAdd` chain it stands for computes, in one dispatch
            /// that keeps the partial sums out of the register file.
            FDot { dst: Def, a: Use[n as u32], b: Use[n as u32], n: u8 } = Geometric "fdot"
                exec(fdot) single(dst);
            /// `length(src .. src + n)` (`n` from 2 to 4), overflow-free:
            /// `s = LengthScale(src)`, `y = src * s`, `dst = sqrt(FDot(y, y)) / s`,
            /// each step rounded as the instructions it stands for (with
            /// denormal flushing the square root flushes its input and result, as
            /// `Math1 Sqrt` does).
            FLength { dst: Def, src: Use[n as u32], n: u8 } = Geometric "flength"
                exec(flength) single(dst);
            /// `normalize(src .. src + n)` into `dst .. dst + n` (`n` from 2 to 4),
            /// overflow-free: with `s`, `y` as in [`Op::FLength`],
            /// `r = 1 / sqrt(FDot(y, y))`, `dst[k] = y[k] * r` (one division, not
            /// `n`: as GPUs and lavapipe compute it, `v * inverseSqrt(dot(v, v))`
            /// but with a correctly rounded square root and division; WGSL
            /// inherits a looser bound from `v / length(v)`). Every lane reads all
            /// of its inputs before writing, so the ranges may overlap.
            FNormalize { dst: Def[n as u32], src: Use[n as u32], n: u8 } = Geometric "fnormalize"
                exec(fnormalize);
            /// Unpacking builtins: `dst, dst + 1, ... = f(src)` (the inverse of [`Op::Pack`]
            /// with the same `f`; the `*Clamp` variants unpack like their plain forms).
            Unpack { f: Pack, dst: Def[f.components()], src: Use } = Convert
                ("unpack.{} {dst}..+{}, {src}", lower(&f), f.components()) exec(unpack);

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
            /// least 4 (only in programs with [`Program::uses_derivatives`](crate::bytecode::Program::uses_derivatives)).
            Deriv {
                axis: DerivAxis,
                fine: bool,
                dst: Def,
                a: Use,
            } = Quad (
                "deriv.{}.{} {dst}, {a}",
                match axis { DerivAxis::X => "x", DerivAxis::Y => "y" },
                if fine { "fine" } else { "coarse" }
            ) exec(deriv);

            // ---- subgroup operations ----------------------------------------------------
            // A subgroup is the warp: `subgroup_size` is its width and
            // `subgroup_invocation_id` the lane. "Active" lanes are those of
            // the exec mask (helper lanes included: they are in it); an
            // inactive lane contributes nothing and is never read. These
            // instructions write every lane of their result (what inactive
            // lanes get is unspecified and never read), and need a warp of at
            // least 4 lanes (WGSL's smallest subgroup; `Warp::new` checks).

            /// Reduction or scan over the active lanes: a fold in lane order
            /// from `op`'s [`SubgroupOp::identity`], `acc = op(a[k], acc)` for
            /// every active lane `k`. `Reduce`: every lane gets the whole fold;
            /// `Inclusive`: lane `l` gets the fold over active lanes `k <= l`;
            /// `Exclusive`: over `k < l` (the identity when there is none).
            SubgroupReduce { op: SubgroupOp, scan: Scan, dst: Def, a: Use } = Subgroup
                ("subgroup.{}.{} {dst}, {a}", op.name(), lower(&scan)) exec(subgroup_reduce)
                single(dst);
            /// `subgroupBallot(pred)`: `dst .. dst + 4` = the bit set of the active
            /// lanes with `pred != 0`, lanes 0..32 in `dst`, 32..64 in `dst + 1`;
            /// `dst + 2` and `dst + 3` are 0. The same in every lane.
            Ballot { dst: Def[4], pred: Use } = Subgroup "ballot" exec(ballot);
            /// `dst[l] = a[s]` with `s` the lane of `mode` for lane `l` and `i[l]`;
            /// `0` when `s` is past the warp or not active (WGSL leaves that
            /// value indeterminate).
            Shuffle { mode: Shuffle, dst: Def, a: Use, i: Use } = Subgroup
                ("shuffle.{} {dst}, {a}, {i}", lower(&mode)) exec(shuffle) single(dst);
            /// `subgroupBroadcastFirst(a)`: every lane gets `a` of the lowest
            /// active lane.
            BroadcastFirst { dst: Def, a: Use } = Subgroup "broadcast_first"
                exec(broadcast_first) single(dst);

            // ---- textures -----------------------------------------------------------
            /// A texture instruction, [`Program::image_ops`](crate::bytecode::Program::image_ops)`[index]` (sample, load,
            /// store or query; its operands are there to keep `Op` small).
            /// `regs..regs + nregs` covers every register the image op reads or
            /// writes, so analyses that only look at `Op`s ([`Op::reg_ranges`]) stay
            /// conservative; [`ImageOp::reg_ranges`](crate::bytecode::ImageOp::reg_ranges) gives the exact operands.
            Image { index: u32, regs: UseDef[nregs], nregs: u32 } = Texture
                ("image #{index} ({regs}..+{nregs})") flow(image);

            // ---- memory ------------------------------------------------------------
            /// `dst[l] = load32(mem, addr[l] + offset)`; `0` when out of bounds.
            Load {
                dst: Def,
                mem: Mem,
                addr: Use,
                offset: u32,
            } = Memory ("load {dst}, {mem}[{addr} + {offset}]") mem(load);
            /// `store32(mem, addr[l] + offset, src[l])` for active lanes in lane
            /// order; skipped when out of bounds.
            Store {
                mem: Mem,
                addr: Use,
                offset: u32,
                src: Use,
            } = Memory ("store {mem}[{addr} + {offset}], {src}") mem(store);
            /// `dst[l] = f32(load16(mem, addr[l] + offset) as f16)`: an `f16` in
            /// memory (2 bytes, 2-aligned) widened exactly to the `f32` that
            /// registers hold for it (a NaN keeps its payload, so loading and
            /// storing copies the bits); `0` when out of bounds or misaligned.
            LoadF16 {
                dst: Def,
                mem: Mem,
                addr: Use,
                offset: u32,
            } = Memory ("load.f16 {dst}, {mem}[{addr} + {offset}]") mem(load_f16);
            /// `store16(mem, addr[l] + offset, f16(src[l]))` for active lanes in
            /// lane order (round to nearest even; exact for the `f16` values
            /// registers hold; a NaN keeps its payload's top 10 bits); the
            /// other half of the word is kept. Skipped when out of bounds or
            /// misaligned.
            StoreF16 {
                mem: Mem,
                addr: Use,
                offset: u32,
                src: Use,
            } = Memory ("store.f16 {mem}[{addr} + {offset}], {src}") mem(store_f16);
            /// `--check bounds`: for every active lane with `index[l] >= len[l]`,
            /// tell the run's observer that the access of
            /// [`DebugInfo::bounds`](crate::bytecode::DebugInfo::bounds)`[site]` was out of
            /// bounds (robust access then clamps or discards it). Writes
            /// nothing; the compiler emits it only when asked to check.
            CheckBounds { index: Use, len: Use, site: u32 } = Memory
                ("check.bounds {index}, len {len}, site {site}") mem(check_bounds);
            /// `arrayLength`: `dst = (size(mem) - offset) / stride`, `0` if the memory
            /// is smaller than `offset`.
            ArrayLength {
                dst: Def,
                mem: Mem,
                offset: u32,
                stride: u32,
            } = Memory ("array_length {dst}, {mem}, offset {offset}, stride {stride}")
                mem(array_length);
            /// Atomic read-modify-write on the 32-bit word at `addr[l] + offset`,
            /// for active lanes in lane order: `dst[l] = old; word = op(old, value[l])`.
            /// Out of bounds: no effect, `dst[l] = 0`.
            Atomic {
                op: AtomicOp,
                dst: Def,
                mem: Mem,
                addr: Use,
                offset: u32,
                value: Use,
            } = Memory ("atomic.{} {dst}, {mem}[{addr} + {offset}], {value}", lower(&op))
                mem(atomic);
            /// `atomicCompareExchangeWeak`, active lanes in lane order:
            /// `dst[l] = old; dst+1[l] = (old == cmp[l]); if equal { word = value[l] }`.
            /// Never fails spuriously.
            AtomicCmpXchg {
                dst: Def[2],
                mem: Mem,
                addr: Use,
                offset: u32,
                cmp: Use,
                value: Use,
            } = Memory ("atomic.cmpxchg {dst}..+2, {mem}[{addr} + {offset}], {cmp}, {value}")
                mem(atomic_cmpxchg);
            /// Wait until every warp of the workgroup reaches a barrier (the warp
            /// yields to the scheduler). WGSL requires barriers in uniform control
            /// flow, but naga 30 does not reject one in a non-uniform branch: there
            /// the warp still yields once, whatever lanes are active, so the
            /// program cannot deadlock.
            Barrier { kind: Barrier } = Sync ("barrier.{}", lower(&kind)) flow(barrier);

            // ---- structured control flow -------------------------------------------
            /// Push `If { parent: exec, else: exec & !cond }`; `exec &= cond`;
            /// if `exec` is empty jump to `else_pc` (an [`Op::Else`] or the `EndIf`).
            If { cond: Use, else_pc: Pc } = Control ("if {cond} else @{else_pc}") flow(if_);
            /// `exec = frame.else`; if empty jump to `end_pc` (the `EndIf`).
            Else { end_pc: Pc } = Control ("else end @{end_pc}") flow(else_);
            /// `exec = frame.parent`; pop the `If` frame. Lanes that left the
            /// construct early were removed from `parent` when they left.
            EndIf = Control "end_if" flow(end_if);
            /// Push `Loop { parent: exec, running: exec }`. If `exec` is empty, jump
            /// to `exit_pc` (just past the `LoopEnd`) without pushing.
            LoopBegin { exit_pc: Pc } = Control ("loop exit @{exit_pc}") flow(loop_begin);
            /// Start of the `continuing` block: `exec = frame.running` (lanes that
            /// `continue`d rejoin). If that is empty jump to `end_pc` (the `LoopEnd`).
            LoopContinuing { end_pc: Pc } = Control ("continuing end @{end_pc}")
                flow(loop_continuing);
            /// `break if cond`: `running &= !(exec & cond)`, `exec &= !cond`.
            BreakIf { cond: Use } = Control "break_if" flow(break_if);
            /// Back edge: if `frame.running` is not empty, `exec = running` and jump to
            /// `body_pc`; otherwise `exec = frame.parent` and pop. Checks the
            /// instruction budget.
            LoopEnd { body_pc: Pc } = Control ("end_loop body @{body_pc}") flow(loop_end);
            /// Push `Switch { parent: exec }` (case conditions are computed before it).
            SwitchBegin = Control "switch" flow(switch_begin);
            /// One case clause: `exec = (frame.parent & cond) | (fallthrough ? exec : 0)`;
            /// if empty jump to `next_pc` (the next `Case` or `SwitchEnd`).
            Case {
                cond: Use,
                fallthrough: bool,
                next_pc: Pc,
            } = Control (
                "case{} {cond} next @{next_pc}",
                if fallthrough { ".fallthrough" } else { "" }
            ) flow(case);
            /// `exec = frame.parent`; pop the `Switch` frame.
            SwitchEnd = Control "end_switch" flow(switch_end);
            /// `break`: the active lanes leave the innermost `Loop` or `Switch`.
            /// They are removed from `exec` and from every frame above it (and from
            /// the loop's `running`). If `exec` becomes empty jump to `skip`.
            Break { skip: Pc } = Control ("break skip @{skip}") flow(break_);
            /// `continue`: the active lanes leave this iteration of the innermost
            /// `Loop`: removed from `exec` and every frame above the loop (they stay
            /// in `running`). If `exec` becomes empty jump to `skip`.
            Continue { skip: Pc } = Control ("continue skip @{skip}") flow(continue_);
            /// `return` from the innermost inlined call (or the entry point): active
            /// lanes are removed from `exec` and every frame above the `Call` frame.
            /// Return values are moved (masked) into the result registers first.
            Return { skip: Pc } = Control ("return skip @{skip}") flow(return_);
            /// `discard`: the active lanes are marked discarded. In a program
            /// without derivatives ([`Program::uses_derivatives`](crate::bytecode::Program::uses_derivatives) false) they are
            /// removed from `exec` and every frame, and if `exec` becomes empty jump
            /// to `skip`. In a program with derivatives WGSL demotes them to helper
            /// invocations instead: they stay in `exec` (so the derivatives of their
            /// quad neighbours stay defined) but never write memory again.
            Kill { skip: Pc } = Control ("kill skip @{skip}") flow(kill);
            /// Start of an inlined call of [`Program::functions`](crate::bytecode::Program::functions)`[func]`:
            /// push `Call { parent: exec, func }`.
            CallBegin { func: u32 } = Control ("call_begin fn{func}") flow(call_begin);
            /// End of an inlined call: `exec = frame.parent`; pop.
            CallEnd = Control "call_end" flow(call_end);
            /// End of the program.
            End = Control "end" flow(end);
        }
    };
}
pub(crate) use for_each_op;

/// Splits the table into its `scalar` and `vector` lists for
/// [`for_each_op!`]'s callback (one entry per step).
macro_rules! normalize_ops {
    ($m:ident [$($s:tt)*] [$($v:tt)*]) => {
        $m! { scalar { $($s)* } vector { $($v)* } }
    };
    ($m:ident [$($s:tt)*] [$($v:tt)*]
        $(#[$doc:meta])* $name:ident { $($f:tt)* } = $cat:ident $asm:tt $ek:ident($eh:ident)
        $(single($sd:ident))? vector($vn:ident); $($rest:tt)*
    ) => {
        $crate::bytecode::op::normalize_ops! { $m
            [$($s)* $(#[$doc])* $name { $($f)* } = $cat $asm $ek($eh) $(single($sd))?;]
            [$($v)* $vn $name $cat { $($f)* } $ek($eh);]
            $($rest)*
        }
    };
    ($m:ident [$($s:tt)*] [$($v:tt)*]
        $(#[$doc:meta])* $name:ident $({ $($f:tt)* })? = $cat:ident $asm:tt $ek:ident($eh:ident)
        $(single($sd:ident))?; $($rest:tt)*
    ) => {
        $crate::bytecode::op::normalize_ops! { $m
            [$($s)* $(#[$doc])* $name $({ $($f)* })? = $cat $asm $ek($eh) $(single($sd))?;]
            [$($v)*]
            $($rest)*
        }
    };
}
pub(crate) use normalize_ops;

/// The Rust type of a field of kind `$kind`.
macro_rules! field_type {
    (Def) => {
        Reg
    };
    (Use) => {
        Reg
    };
    (UseDef) => {
        Reg
    };
    ($ty:ident) => {
        $ty
    };
}

/// `let $field = *$field;` for immediate fields (matched by reference),
/// so that range widths read their values.
macro_rules! immediate_value {
    ($field:ident Def) => {};
    ($field:ident Use) => {};
    ($field:ident UseDef) => {};
    ($field:ident $ty:ident) => {
        let $field = *$field;
    };
}

/// The register range of field `$field` if it has kind `$kind` among
/// `[$($want)*]`, pushed onto `$out` (widths default to 1).
macro_rules! push_range {
    ($out:ident [$($want:ident)*] $field:ident $kind:ident $([$w:expr])?) => {
        push_range!(@ $out [$($want)*] $field $kind ($($w)?))
    };
    (@ $out:ident [$($want:ident)*] $field:ident Def $w:tt) => {
        push_range!(@@ $out [$($want)*] Def $field $w)
    };
    (@ $out:ident [$($want:ident)*] $field:ident Use $w:tt) => {
        push_range!(@@ $out [$($want)*] Use $field $w)
    };
    (@ $out:ident [$($want:ident)*] $field:ident UseDef $w:tt) => {
        push_range!(@@ $out [$($want)*] UseDef $field $w)
    };
    (@ $out:ident [$($want:ident)*] $field:ident $ty:ident $w:tt) => {};
    (@@ $out:ident [$($want:ident)*] $kind:ident $field:ident ()) => {
        push_range!(@@ $out [$($want)*] $kind $field (1))
    };
    (@@ $out:ident [$($want:ident)*] $kind:ident $field:ident ($w:expr)) => {
        if [$(stringify!($want)),*].contains(&stringify!($kind)) {
            let width: u32 = $w;
            $out.push(($field, width));
        }
    };
}

/// `Some($field)` for the field of type `$want` (`Pc` or `Mem`), if any.
macro_rules! field_of_type {
    ($out:ident $want:ident $field:ident $ty:ident) => {
        field_of_type!(@ $out ($want $ty) $field)
    };
    (@ $out:ident (Pc Pc) $field:ident) => {
        $out = Some($field);
    };
    (@ $out:ident (Mem Mem) $field:ident) => {
        $out = Some($field);
    };
    (@ $out:ident ($want:ident $ty:ident) $field:ident) => {};
}

/// Constant folding of one instruction: the table's `fold(f)` handler is
/// `crate::scalar::f` of the operand values.
macro_rules! fold_scalar {
    ($value:ident fold $f:ident; $dst:ident $(, $u:ident)*) => {
        Some(crate::scalar::$f($($value($u)?),*))
    };
    ($value:ident $ek:ident $f:ident; $($field:ident),*) => {
        None
    };
}

/// `Some($sd)` if the table names a single result.
macro_rules! single_dst {
    () => {
        None
    };
    ($sd:ident) => {
        Some($sd)
    };
}

/// The number of identifiers given.
macro_rules! count {
    () => { 0 };
    ($x:ident $($rest:ident)*) => { 1 + count!($($rest)*) };
}

/// The generator behind [`Op`], [`VecOp`], [`Category`] and the accessors.
macro_rules! define_ops {
    (scalar { $(
        $(#[$doc:meta])*
        $name:ident $({ $($field:ident : $kind:ident $([$w:expr])?),* $(,)? })?
            = $cat:ident $asm:tt $ek:ident($eh:ident) $(single($sd:ident))?;
    )* }
    vector { $(
        $vn:ident $vs:ident $vcat:ident { $vd:ident : Def $(, $vu:ident : Use)* } $vek:ident($veh:ident);
    )* }) => {
        /// One bytecode instruction.
        ///
        /// Each variant documents its per-lane formula. `l` ranges over all lanes
        /// of the warp; "active" means set in the exec mask. Integer ops treat the
        /// register bits as `u32` unless the name says signed (`S`); float ops treat
        /// them as `f32`; booleans are `0`/`1`.
        ///
        /// `V<op>(args)` is `args.n` copies of the scalar instruction `<op>`, one
        /// per component, exactly as [`VecArgs`] describes: `vec3` arithmetic in
        /// one dispatch. Each scalar instruction with a vector form has its own
        /// variant, so the interpreter decodes it with one jump, not two.
        ///
        /// Declared in the instruction table (`bytecode/op.rs`).
        #[derive(Clone, Copy, PartialEq, Debug)]
        pub enum Op {
            $(
                $(#[$doc])*
                $name $({ $($field: field_type!($kind)),* })?,
            )*
            $(
                #[doc = concat!("The vector form of [`Op::", stringify!($vs), "`] (see [`VecArgs`]).")]
                $vn(VecArgs),
            )*
        }

        /// The scalar instruction a vector instruction repeats over its components.
        /// Operands: `a` (and `b`, `c` for the two- and three-operand ones), in
        /// the order of the scalar instruction's fields (`Select`: `a` is the
        /// condition, `b` the true and `c` the false value).
        #[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
        pub enum VecOp {
            $(
                #[doc = concat!("[`Op::", stringify!($vs), "`], vector form [`Op::", stringify!($vn), "`].")]
                $vs,
            )*
        }

        impl VecOp {
            /// How many operands (`a`, `b`, `c`) the scalar instruction reads.
            pub fn arity(self) -> usize {
                match self {
                    $( VecOp::$vs => count!($($vu)*), )*
                }
            }

            /// The scalar instruction with these registers (`b`, `c` ignored
            /// beyond [`VecOp::arity`]).
            pub fn scalar(self, dst: Reg, a: Reg, b: Reg, c: Reg) -> Op {
                match self {
                    $( VecOp::$vs => {
                        let [$($vu,)* ..] = [a, b, c];
                        Op::$vs { $vd: dst, $($vu),* }
                    } )*
                }
            }

            /// The inverse of [`VecOp::scalar`]: `(f, dst, [a, b, c])` of a scalar
            /// instruction a vector instruction can repeat (unused operands `Reg(0)`).
            pub fn of(op: &Op) -> Option<(VecOp, Reg, [Reg; 3])> {
                match *op {
                    $( Op::$vs { $vd, $($vu),* } => {
                        let mut ops = [Reg(0); 3];
                        for (slot, r) in ops.iter_mut().zip([$($vu),*]) {
                            *slot = r;
                        }
                        Some((VecOp::$vs, $vd, ops))
                    } )*
                    _ => None,
                }
            }
        }

        /// What kind of work an instruction does (the table's sections; the
        /// interpreter's handlers for each live in a file of `vm/src/exec/`).
        #[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
        pub enum Category {
            /// Register moves and dynamic register indexing.
            Move,
            /// Integer arithmetic.
            Integer,
            /// Bitwise operations and bit functions.
            Bitwise,
            /// Comparisons and `select`.
            Compare,
            /// Float arithmetic and float built-ins.
            Float,
            /// Conversions, packing and unpacking.
            Convert,
            /// `dot`, `length`, `normalize`.
            Geometric,
            /// Derivatives over 2x2 quads.
            Quad,
            /// Subgroup operations across the lanes of the warp.
            Subgroup,
            /// Texture instructions.
            Texture,
            /// Memory loads, stores and atomics.
            Memory,
            /// Barriers.
            Sync,
            /// Structured control flow.
            Control,
        }

        impl Op {
            /// The instruction's [`Category`] (a vector form has its scalar's).
            pub fn category(&self) -> Category {
                match self {
                    $( Op::$name { .. } => Category::$cat, )*
                    $( Op::$vn(_) => Category::$vcat, )*
                }
            }

            /// The vector form of `f` with `args`.
            pub fn vector(f: VecOp, args: VecArgs) -> Op {
                match f {
                    $( VecOp::$vs => Op::$vn(args), )*
                }
            }

            /// `(f, args)` of a vector instruction.
            pub fn as_vector(&self) -> Option<(VecOp, VecArgs)> {
                match *self {
                    $( Op::$vn(v) => Some((VecOp::$vs, v)), )*
                    _ => None,
                }
            }

            /// The operands of a vector instruction, to rewrite in place.
            pub fn vec_args_mut(&mut self) -> Option<&mut VecArgs> {
                match self {
                    $( Op::$vn(v) => Some(v), )*
                    _ => None,
                }
            }

            /// The register operands of this instruction, each with the number of
            /// consecutive registers it names, in the order of the instruction's
            /// fields (so the result comes first for instructions with one, except
            /// [`Op::StoreIdx`], whose written range follows no result).
            /// [`Op::reg_ranges`] reads them; a register allocator rewrites them.
            #[allow(unused_variables, unused_mut)]
            pub fn operands_mut(&mut self) -> Vec<(&mut Reg, u32)> {
                let mut out = Vec::new();
                match self {
                    $( Op::$name { $($($field),*)? } => {
                        $($( immediate_value!($field $kind); )*)?
                        $($( push_range!(out [Def Use UseDef] $field $kind $([$w])?); )*)?
                    } )*
                    $( Op::$vn(v) => return v.operands_mut(count!($($vu)*)), )*
                }
                out
            }

            /// Registers this instruction reads and writes, as `(first, count)` ranges.
            pub fn reg_ranges(&self) -> Vec<(Reg, u32)> {
                let mut op = *self;
                op.operands_mut()
                    .into_iter()
                    .map(|(r, count)| (*r, count))
                    .collect()
            }

            /// The register ranges this instruction writes (`Def` and `UseDef`
            /// operands; for an [`Op::Image`] its whole window).
            #[allow(unused_variables, unused_mut)]
            pub fn defs(&self) -> Vec<(Reg, u32)> {
                let mut out = Vec::new();
                match self {
                    $( Op::$name { $($($field),*)? } => {
                        $($( immediate_value!($field $kind); )*)?
                        $($( push_range!(out [Def UseDef] $field $kind $([$w])?); )*)?
                    } )*
                    $( Op::$vn(v) => return vec![(v.dst, v.n as u32)], )*
                }
                out.into_iter().map(|(r, n)| (*r, n)).collect()
            }

            /// The register ranges this instruction reads (`Use` and `UseDef`
            /// operands; for an [`Op::Image`] its whole window).
            #[allow(unused_variables, unused_mut)]
            pub fn uses(&self) -> Vec<(Reg, u32)> {
                let mut out = Vec::new();
                match self {
                    $( Op::$name { $($($field),*)? } => {
                        $($( immediate_value!($field $kind); )*)?
                        $($( push_range!(out [Use UseDef] $field $kind $([$w])?); )*)?
                    } )*
                    $( Op::$vn(mut v) => {
                        return v.operands_mut(count!($($vu)*))
                            .into_iter()
                            .skip(1)
                            .map(|(r, n)| (*r, n))
                            .collect();
                    } )*
                }
                out.into_iter().map(|(r, n)| (*r, n)).collect()
            }

            /// The jump target ([`Op::targets`]) to rewrite when code moves.
            #[allow(unused_variables, unused_mut)]
            pub fn target_mut(&mut self) -> Option<&mut Pc> {
                let mut out = None;
                match self {
                    $( Op::$name { $($($field),*)? } => {
                        $($( field_of_type!(out Pc $field $kind); )*)?
                    } )*
                    $( Op::$vn(_) => {} )*
                }
                out
            }

            /// Jump targets of this instruction.
            pub fn targets(&self) -> Option<Pc> {
                let mut op = *self;
                op.target_mut().map(|t| *t)
            }

            /// The memory operand, if any.
            #[allow(unused_variables, unused_mut)]
            pub fn mem(&self) -> Option<Mem> {
                let mut out = None;
                match *self {
                    $( Op::$name { $($($field),*)? } => {
                        $($( field_of_type!(out Mem $field $kind); )*)?
                    } )*
                    $( Op::$vn(_) => {} )*
                }
                out
            }

            /// The destination of an instruction writing exactly one register,
            /// in every lane, and nothing else (the table's `single`
            /// instructions): the compiler may make it write another register.
            #[allow(unused_variables)]
            pub fn single_dst_mut(&mut self) -> Option<&mut Reg> {
                match self {
                    $( Op::$name { $($($field),*)? } => single_dst!($($sd)?), )*
                    $( Op::$vn(_) => None, )*
                }
            }

            /// The result of this instruction when its operands are constants
            /// (`value` gives the bits of constant registers), for the table's
            /// `fold` instructions: those whose result the compiler computes with
            /// the interpreter's own scalar function (`vm/src/scalar.rs`) and which
            /// no math mode changes (IEEE `f32` arithmetic,
            /// wrapping integers, comparisons). Transcendental functions and
            /// integer division are left to the VM.
            #[allow(unused_variables)]
            pub fn fold_scalar(&self, value: impl Fn(Reg) -> Option<u32>) -> Option<u32> {
                match *self {
                    $( Op::$name { $($($field),*)? } => fold_scalar!(value $ek $eh; $($($field),*)?), )*
                    $( Op::$vn(_) => None, )*
                }
            }
        }

        /// The instructions that have a `fold` handler, each with result
        /// `dst` and operands from `uses` (in order), for tests.
        #[cfg(test)]
        pub(crate) fn foldable(dst: Reg, uses: [Reg; 3]) -> Vec<Op> {
            #[allow(unused_mut)]
            let mut out = Vec::new();
            $( foldable_entry!(out dst uses $name $ek $($($field)*)?); )*
            out
        }
    };
}

/// One entry of [`foldable`]: pushes `$name` built from `dst` and `uses`
/// if it has a `fold` handler.
#[cfg(test)]
macro_rules! foldable_entry {
    ($out:ident $dst:ident $uses:ident $name:ident fold $d:ident $($u:ident)*) => {
        let [$($u,)* ..] = $uses;
        $out.push(Op::$name { $d: $dst, $($u),* });
    };
    ($out:ident $dst:ident $uses:ident $name:ident $ek:ident $($field:ident)*) => {};
}

for_each_op!(define_ops);

// `Op` is copied on every dispatch: the texture instructions keep their
// operands in `Program::image_ops` so that it stays this small.
const _: () = assert!(std::mem::size_of::<Op>() <= 24);
