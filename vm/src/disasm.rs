//! Text form of the bytecode: one instruction per line, each source line of
//! WGSL printed above the instructions it produced.

use crate::bytecode::{
    DerivAxis, ImageOp, ImageQuery, MemoryKind, Op, Program, SampleLod, ScalarKind,
};
use crate::texture::ImageClass;
use std::fmt::{self, Write};

/// A vector instruction: the scalar mnemonic with `.vN`, each vector
/// operand as a range.
fn fmt_vector(op: &Op, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    let Some((kind, v)) = op.as_vector() else {
        return Ok(());
    };
    let scalar = kind.scalar(v.dst, v.a, v.b, v.c).to_string();
    let name = scalar.split(' ').next().unwrap_or("");
    let n = v.n;
    write!(f, "{name}.v{n} {}..+{n}", v.dst)?;
    for (bit, r) in [v.a, v.b, v.c].into_iter().enumerate().take(kind.arity()) {
        if v.splat >> bit & 1 == 1 {
            write!(f, ", {r}")?;
        } else {
            write!(f, ", {r}..+{n}")?;
        }
    }
    Ok(())
}

impl fmt::Display for Op {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use Op::*;
        match *self {
            Mov { dst, src } => write!(f, "mov {dst}, {src}"),
            MovMasked { dst, src } => write!(f, "mov.masked {dst}, {src}"),
            Select { dst, cond, t, f: e } => write!(f, "select {dst}, {cond} ? {t} : {e}"),
            LoadIdx {
                dst,
                base,
                index,
                stride,
                len,
            } => {
                write!(f, "load.idx {dst}, {base}[{index} * {stride}; len {len}]")
            }
            StoreIdx {
                base,
                index,
                stride,
                len,
                src,
            } => {
                write!(f, "store.idx {base}[{index} * {stride}; len {len}], {src}")
            }
            IAdd { dst, a, b } => write!(f, "iadd {dst}, {a}, {b}"),
            ISub { dst, a, b } => write!(f, "isub {dst}, {a}, {b}"),
            IMul { dst, a, b } => write!(f, "imul {dst}, {a}, {b}"),
            SDiv { dst, a, b } => write!(f, "sdiv {dst}, {a}, {b}"),
            UDiv { dst, a, b } => write!(f, "udiv {dst}, {a}, {b}"),
            SRem { dst, a, b } => write!(f, "srem {dst}, {a}, {b}"),
            URem { dst, a, b } => write!(f, "urem {dst}, {a}, {b}"),
            INeg { dst, a } => write!(f, "ineg {dst}, {a}"),
            SAbs { dst, a } => write!(f, "sabs {dst}, {a}"),
            SMin { dst, a, b } => write!(f, "smin {dst}, {a}, {b}"),
            SMax { dst, a, b } => write!(f, "smax {dst}, {a}, {b}"),
            UMin { dst, a, b } => write!(f, "umin {dst}, {a}, {b}"),
            UMax { dst, a, b } => write!(f, "umax {dst}, {a}, {b}"),
            And { dst, a, b } => write!(f, "and {dst}, {a}, {b}"),
            Or { dst, a, b } => write!(f, "or {dst}, {a}, {b}"),
            Xor { dst, a, b } => write!(f, "xor {dst}, {a}, {b}"),
            Not { dst, a } => write!(f, "not {dst}, {a}"),
            BoolNot { dst, a } => write!(f, "bnot {dst}, {a}"),
            Shl { dst, a, b } => write!(f, "shl {dst}, {a}, {b}"),
            ShrU { dst, a, b } => write!(f, "shr.u {dst}, {a}, {b}"),
            ShrS { dst, a, b } => write!(f, "shr.s {dst}, {a}, {b}"),
            Bits { f: func, dst, a } => write!(f, "bits.{} {dst}, {a}", lower(&func)),
            ExtractBits {
                dst,
                e,
                offset,
                count,
                signed,
            } => {
                let s = if signed { "s" } else { "u" };
                write!(f, "extract_bits.{s} {dst}, {e}, {offset}, {count}")
            }
            InsertBits {
                dst,
                e,
                newbits,
                offset,
                count,
            } => {
                write!(f, "insert_bits {dst}, {e}, {newbits}, {offset}, {count}")
            }
            IEq { dst, a, b } => write!(f, "ieq {dst}, {a}, {b}"),
            INe { dst, a, b } => write!(f, "ine {dst}, {a}, {b}"),
            SLt { dst, a, b } => write!(f, "slt {dst}, {a}, {b}"),
            SLe { dst, a, b } => write!(f, "sle {dst}, {a}, {b}"),
            ULt { dst, a, b } => write!(f, "ult {dst}, {a}, {b}"),
            ULe { dst, a, b } => write!(f, "ule {dst}, {a}, {b}"),
            FAdd { dst, a, b } => write!(f, "fadd {dst}, {a}, {b}"),
            FSub { dst, a, b } => write!(f, "fsub {dst}, {a}, {b}"),
            FMul { dst, a, b } => write!(f, "fmul {dst}, {a}, {b}"),
            FDiv { dst, a, b } => write!(f, "fdiv {dst}, {a}, {b}"),
            FRem { dst, a, b } => write!(f, "frem {dst}, {a}, {b}"),
            Fma { dst, a, b, c } => write!(f, "fma {dst}, {a}, {b}, {c}"),
            FMulAdd { dst, a, b, c } => write!(f, "fmul_add {dst}, {a}, {b}, {c}"),
            FNeg { dst, a } => write!(f, "fneg {dst}, {a}"),
            FAbs { dst, a } => write!(f, "fabs {dst}, {a}"),
            FMin { dst, a, b } => write!(f, "fmin {dst}, {a}, {b}"),
            FMax { dst, a, b } => write!(f, "fmax {dst}, {a}, {b}"),
            Math1 { f: func, dst, a } => write!(f, "{} {dst}, {a}", lower(&func)),
            Math2 { f: func, dst, a, b } => write!(f, "{} {dst}, {a}, {b}", lower(&func)),
            FEq { dst, a, b } => write!(f, "feq {dst}, {a}, {b}"),
            FNe { dst, a, b } => write!(f, "fne {dst}, {a}, {b}"),
            FLt { dst, a, b } => write!(f, "flt {dst}, {a}, {b}"),
            FLe { dst, a, b } => write!(f, "fle {dst}, {a}, {b}"),
            F2S { dst, a } => write!(f, "f2s {dst}, {a}"),
            F2U { dst, a } => write!(f, "f2u {dst}, {a}"),
            S2F { dst, a } => write!(f, "s2f {dst}, {a}"),
            U2F { dst, a } => write!(f, "u2f {dst}, {a}"),
            Pack { f: func, dst, src } => {
                let n = func.components();
                write!(f, "pack.{} {dst}, {src}..+{n}", lower(&func))
            }
            LengthScale { dst, src, n } => write!(f, "lenscale {dst}, {src}..+{n}"),
            VMov(_) | VMovMasked(_) | VFAdd(_) | VFSub(_) | VFMul(_) | VFDiv(_) | VFMin(_)
            | VFMax(_) | VFMulAdd(_) | VFNeg(_) | VFAbs(_) | VIAdd(_) | VISub(_) | VIMul(_)
            | VU2F(_) | VS2F(_) | VF2U(_) | VF2S(_) | VSelect(_) => fmt_vector(self, f),
            FDot { dst, a, b, n } => write!(f, "fdot {dst}, {a}..+{n}, {b}..+{n}"),
            FLength { dst, src, n } => write!(f, "flength {dst}, {src}..+{n}"),
            FNormalize { dst, src, n } => write!(f, "fnormalize {dst}..+{n}, {src}..+{n}"),
            Unpack { f: func, dst, src } => {
                let n = func.components();
                write!(f, "unpack.{} {dst}..+{n}, {src}", lower(&func))
            }
            Load {
                dst,
                mem,
                addr,
                offset,
            } => write!(f, "load {dst}, {mem}[{addr} + {offset}]"),
            Store {
                mem,
                addr,
                offset,
                src,
            } => write!(f, "store {mem}[{addr} + {offset}], {src}"),
            ArrayLength {
                dst,
                mem,
                offset,
                stride,
            } => {
                write!(
                    f,
                    "array_length {dst}, {mem}, offset {offset}, stride {stride}"
                )
            }
            Atomic {
                op,
                dst,
                mem,
                addr,
                offset,
                value,
            } => {
                write!(
                    f,
                    "atomic.{} {dst}, {mem}[{addr} + {offset}], {value}",
                    lower(&op)
                )
            }
            AtomicCmpXchg {
                dst,
                mem,
                addr,
                offset,
                cmp,
                value,
            } => write!(
                f,
                "atomic.cmpxchg {dst}..+2, {mem}[{addr} + {offset}], {cmp}, {value}"
            ),
            Barrier { kind } => write!(f, "barrier.{}", lower(&kind)),
            Deriv { axis, fine, dst, a } => {
                let axis = match axis {
                    DerivAxis::X => "x",
                    DerivAxis::Y => "y",
                };
                let variant = if fine { "fine" } else { "coarse" };
                write!(f, "deriv.{axis}.{variant} {dst}, {a}")
            }
            Image { index, regs, nregs } => write!(f, "image #{index} ({regs}..+{nregs})"),
            If { cond, else_pc } => write!(f, "if {cond} else @{else_pc}"),
            Else { end_pc } => write!(f, "else end @{end_pc}"),
            EndIf => write!(f, "end_if"),
            LoopBegin { exit_pc } => write!(f, "loop exit @{exit_pc}"),
            LoopContinuing { end_pc } => write!(f, "continuing end @{end_pc}"),
            BreakIf { cond } => write!(f, "break_if {cond}"),
            LoopEnd { body_pc } => write!(f, "end_loop body @{body_pc}"),
            SwitchBegin => write!(f, "switch"),
            Case {
                cond,
                fallthrough,
                next_pc,
            } => {
                let ft = if fallthrough { ".fallthrough" } else { "" };
                write!(f, "case{ft} {cond} next @{next_pc}")
            }
            SwitchEnd => write!(f, "end_switch"),
            Break { skip } => write!(f, "break skip @{skip}"),
            Continue { skip } => write!(f, "continue skip @{skip}"),
            Return { skip } => write!(f, "return skip @{skip}"),
            Kill { skip } => write!(f, "kill skip @{skip}"),
            CallBegin { func } => write!(f, "call_begin fn{func}"),
            CallEnd => write!(f, "call_end"),
            End => write!(f, "end"),
        }
    }
}

/// `Debug` name of a field-less enum value, in snake case (`InverseSqrt` ->
/// `inverse_sqrt`).
fn lower(value: &impl fmt::Debug) -> String {
    let name = format!("{value:?}");
    let mut out = String::with_capacity(name.len() + 4);
    for (i, c) in name.chars().enumerate() {
        if c.is_ascii_uppercase() {
            if i > 0 {
                out.push('_');
            }
            out.push(c.to_ascii_lowercase());
        } else {
            out.push(c);
        }
    }
    out
}

fn kind_name(kind: ScalarKind) -> &'static str {
    match kind {
        ScalarKind::Bool => "bool",
        ScalarKind::Sint => "i32",
        ScalarKind::Uint => "u32",
        ScalarKind::Float => "f32",
    }
}

impl fmt::Display for ImageOp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let opt = |name: &str, r: Option<crate::bytecode::Reg>| match r {
            Some(r) => format!(", {name} {r}"),
            None => String::new(),
        };
        match *self {
            ImageOp::Sample {
                texture,
                sampler,
                dst,
                results,
                coords,
                ncoords,
                array_index,
                array_index_signed,
                depth_ref,
                lod,
                offset,
            } => {
                write!(
                    f,
                    "sample {dst}..+{results}, t{texture}, s{sampler}, {coords}..+{ncoords}"
                )?;
                let sign = if array_index_signed { "i32" } else { "u32" };
                if let Some(r) = array_index {
                    write!(f, ", layer {r} ({sign})")?;
                }
                write!(f, "{}", opt("ref", depth_ref))?;
                match lod {
                    SampleLod::Implicit { bias } => write!(f, ", implicit{}", opt("bias", bias))?,
                    SampleLod::Level(r) => write!(f, ", level {r}")?,
                    SampleLod::Gradient { ddx, ddy } => {
                        write!(f, ", grad {ddx}..+{ncoords} {ddy}..+{ncoords}")?
                    }
                }
                if offset != [0; 3] {
                    write!(f, ", offset {offset:?}")?;
                }
                Ok(())
            }
            ImageOp::Load {
                texture,
                dst,
                results,
                coords,
                ncoords,
                coords_signed,
                array_index,
                level,
                sample,
            } => {
                let sign = if coords_signed { "i32" } else { "u32" };
                write!(
                    f,
                    "load {dst}..+{results}, t{texture}, {coords}..+{ncoords} ({sign}){}{}{}",
                    opt("layer", array_index),
                    opt("level", level),
                    opt("sample", sample)
                )
            }
            ImageOp::Store {
                texture,
                coords,
                ncoords,
                coords_signed,
                array_index,
                value,
            } => {
                let sign = if coords_signed { "i32" } else { "u32" };
                write!(
                    f,
                    "store t{texture}, {coords}..+{ncoords} ({sign}){}, {value}..+4",
                    opt("layer", array_index)
                )
            }
            ImageOp::Query {
                texture,
                dst,
                results,
                query,
            } => {
                let q = match query {
                    ImageQuery::Size { level } => format!("size{}", opt("level", level)),
                    ImageQuery::NumLevels => "num_levels".into(),
                    ImageQuery::NumLayers => "num_layers".into(),
                    ImageQuery::NumSamples => "num_samples".into(),
                };
                write!(f, "query.{q} {dst}..+{results}, t{texture}")
            }
        }
    }
}

/// Print `program` as text. With `source`, each WGSL line is printed (as a
/// `;` comment) above the first instruction it produced.
pub fn disassemble(program: &Program, source: Option<&str>) -> String {
    let mut out = String::new();
    let lines: Vec<&str> = source.map(|s| s.lines().collect()).unwrap_or_default();
    let [x, y, z] = program.workgroup_size;
    let _ = writeln!(
        out,
        "; entry point `{}` ({:?}, workgroup_size {x},{y},{z}): {} instructions, {} registers",
        program.entry,
        program.stage,
        program.code.len(),
        program.num_regs
    );
    for (i, m) in program.memories.iter().enumerate() {
        let kind = match m.kind {
            MemoryKind::Uniform => "uniform".to_string(),
            MemoryKind::Storage { read_only: true } => "storage, read".to_string(),
            MemoryKind::Storage { read_only: false } => "storage, read_write".to_string(),
            MemoryKind::Workgroup => "workgroup".to_string(),
        };
        let binding = match m.binding {
            Some((g, b)) => format!("@group({g}) @binding({b}) "),
            None => String::new(),
        };
        let stride = match m.runtime_stride {
            Some(s) => format!(", then {s} per element"),
            None => String::new(),
        };
        let _ = writeln!(
            out,
            "; m{i}: {binding}var<{kind}> {}: {} ({} bytes{stride})",
            m.name, m.type_name, m.min_size
        );
    }
    for (i, t) in program.textures.iter().enumerate() {
        let (g, b) = t.binding;
        let class = match t.class {
            ImageClass::Sampled { kind, multisampled } => {
                let ms = if multisampled { ", multisampled" } else { "" };
                format!("sampled {}{ms}", kind_name(kind))
            }
            ImageClass::Depth { multisampled } => {
                let ms = if multisampled { ", multisampled" } else { "" };
                format!("depth{ms}")
            }
            ImageClass::Storage {
                format,
                read,
                write,
            } => {
                let access = match (read, write) {
                    (true, true) => "read_write",
                    (true, false) => "read",
                    _ => "write",
                };
                format!("storage {format:?}, {access}")
            }
        };
        let arrayed = if t.arrayed { " array" } else { "" };
        let _ = writeln!(
            out,
            "; t{i}: @group({g}) @binding({b}) {}: {} ({:?}{arrayed}, {class})",
            t.name, t.type_name, t.dim
        );
    }
    for (i, s) in program.samplers.iter().enumerate() {
        let (g, b) = s.binding;
        let kind = if s.comparison {
            "sampler_comparison"
        } else {
            "sampler"
        };
        let _ = writeln!(out, "; s{i}: @group({g}) @binding({b}) {}: {kind}", s.name);
    }
    if program.uses_derivatives {
        let _ = writeln!(
            out,
            "; uses derivatives: runs in 2x2 quads with helper lanes"
        );
    }
    for (dir, slots) in [("in", &program.inputs), ("out", &program.outputs)] {
        for s in slots {
            let _ = writeln!(
                out,
                "; {dir} {:?} `{}`: {}x{} at {}",
                s.binding,
                s.name,
                s.components,
                kind_name(s.kind),
                s.first
            );
        }
    }
    for &(r, bits) in &program.constants {
        let _ = writeln!(
            out,
            "; const {r} = 0x{bits:08x} ({} | {:?})",
            bits as i32,
            f32::from_bits(bits)
        );
    }
    let mut last_line = 0;
    for (pc, op) in program.code.iter().enumerate() {
        let loc = program.debug.locs.get(pc).copied().unwrap_or_default();
        if loc.line != 0 && loc.line != last_line {
            last_line = loc.line;
            match lines.get(loc.line as usize - 1) {
                Some(text) => {
                    let _ = writeln!(out, "; {:>4} | {}", loc.line, text.trim_end());
                }
                None => {
                    let _ = writeln!(out, "; line {}", loc.line);
                }
            }
        }
        match *op {
            Op::Image { index, .. } => match program.image_ops.get(index as usize) {
                Some(image) => {
                    let _ = writeln!(out, "{pc:>5}  image.{image}");
                }
                None => {
                    let _ = writeln!(out, "{pc:>5}  {op}");
                }
            },
            _ => {
                let _ = writeln!(out, "{pc:>5}  {op}");
            }
        }
    }
    out
}
