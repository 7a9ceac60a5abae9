//! Text form of the bytecode: one instruction per line, each source line of
//! WGSL printed above the instructions it produced.

use crate::bytecode::op::for_each_op;
use crate::bytecode::{
    DerivAxis, ImageClass, ImageOp, ImageQuery, MemoryKind, Op, Program, SampleLod,
};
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

/// The generator of `impl Display for Op` from the instruction table: a
/// mnemonic string prints the mnemonic and the register operands; a
/// parenthesised format is the whole text.
macro_rules! define_display {
    (scalar { $(
        $(#[$doc:meta])*
        $name:ident $({ $($field:ident : $kind:ident $([$w:expr])?),* $(,)? })?
            = $cat:ident $asm:tt $ek:ident($eh:ident) $(single($sd:ident))?;
    )* }
    vector { $(
        $vn:ident $vs:ident $vcat:ident { $($vf:ident : $vk:ident),* } $vek:ident($veh:ident);
    )* }) => {
        impl fmt::Display for Op {
            #[allow(unused_variables, unused_assignments, unused_mut)]
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                match *self {
                    $( Op::$name { $($($field),*)? } => {
                        asm_text!(f $asm; $($($field $kind $([$w])?),*)?)
                    } )*
                    $( Op::$vn(_) => fmt_vector(self, f), )*
                }
            }
        }
    };
}

/// One instruction's text: `"mnemonic"` followed by its register operands
/// (`r3`, or `r3..+n` for a range), or a format string and its arguments.
macro_rules! asm_text {
    ($f:ident $mnemonic:literal; $($field:ident $kind:ident $([$w:expr])?),*) => {{
        $f.write_str($mnemonic)?;
        let mut sep = " ";
        $( asm_operand!($f sep $field $kind ($($w)?)); )*
        Ok(())
    }};
    ($f:ident ($($format:tt)*); $($field:ident $kind:ident $([$w:expr])?),*) => {
        write!($f, $($format)*)
    };
}

/// One register operand of [`asm_text!`]'s mnemonic form.
macro_rules! asm_operand {
    ($f:ident $sep:ident $field:ident Def $w:tt) => { asm_operand!(@ $f $sep $field $w) };
    ($f:ident $sep:ident $field:ident Use $w:tt) => { asm_operand!(@ $f $sep $field $w) };
    ($f:ident $sep:ident $field:ident UseDef $w:tt) => { asm_operand!(@ $f $sep $field $w) };
    ($f:ident $sep:ident $field:ident $ty:ident $w:tt) => {};
    (@ $f:ident $sep:ident $field:ident ()) => {
        write!($f, "{}{}", $sep, $field)?;
        $sep = ", ";
    };
    (@ $f:ident $sep:ident $field:ident ($w:expr)) => {
        write!($f, "{}{}..+{}", $sep, $field, $w)?;
        $sep = ", ";
    };
}

for_each_op!(define_display);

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
                gather,
            } => {
                let op = match gather {
                    Some(c) => format!("gather.{}", ['x', 'y', 'z', 'w'][usize::from(c & 3)]),
                    None => "sample".to_string(),
                };
                write!(
                    f,
                    "{op} {dst}..+{results}, t{texture}, s{sampler}, {coords}..+{ncoords}"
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
            MemoryKind::Immediate => "immediate".to_string(),
        };
        let binding = match m.binding {
            Some(_) if m.kind == MemoryKind::Immediate => String::new(),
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
                format!("sampled {}{ms}", kind.wgsl_name())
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
            "; runs in 2x2 quads with helper lanes (derivatives{})",
            if program.uses_subgroups() {
                " or subgroup operations"
            } else {
                ""
            }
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
                s.kind.wgsl_name(),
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

#[cfg(test)]
mod tests {
    use crate::bytecode::*;

    /// The text of instructions whose disassembly is more than a mnemonic
    /// and register operands, as the goldens rely on.
    #[test]
    fn instruction_text() {
        let r = Reg;
        let cases: Vec<(Op, &str)> = vec![
            (
                Op::Mov {
                    dst: r(1),
                    src: r(2),
                },
                "mov r1, r2",
            ),
            (
                Op::CheckBounds {
                    index: r(3),
                    len: r(4),
                    site: 2,
                },
                "check.bounds r3, len r4, site 2",
            ),
            (
                Op::SubgroupReduce {
                    op: SubgroupOp::FAdd,
                    scan: Scan::Exclusive,
                    dst: r(1),
                    a: r(2),
                },
                "subgroup.fadd.exclusive r1, r2",
            ),
            (
                Op::Ballot {
                    dst: r(4),
                    pred: r(2),
                },
                "ballot r4..+4, r2",
            ),
            (
                Op::Shuffle {
                    mode: Shuffle::Xor,
                    dst: r(1),
                    a: r(2),
                    i: r(3),
                },
                "shuffle.xor r1, r2, r3",
            ),
            (
                Op::BroadcastFirst { dst: r(1), a: r(2) },
                "broadcast_first r1, r2",
            ),
            (
                Op::MovMasked {
                    dst: r(1),
                    src: r(2),
                },
                "mov.masked r1, r2",
            ),
            (
                Op::Select {
                    dst: r(0),
                    cond: r(1),
                    t: r(2),
                    f: r(3),
                },
                "select r0, r1 ? r2 : r3",
            ),
            (
                Op::LoadIdx {
                    dst: r(0),
                    base: r(4),
                    index: r(1),
                    stride: 2,
                    len: 3,
                },
                "load.idx r0, r4[r1 * 2; len 3]",
            ),
            (
                Op::StoreIdx {
                    base: r(4),
                    index: r(1),
                    stride: 2,
                    len: 3,
                    src: r(9),
                },
                "store.idx r4[r1 * 2; len 3], r9",
            ),
            (
                Op::ShrU {
                    dst: r(0),
                    a: r(1),
                    b: r(2),
                },
                "shr.u r0, r1, r2",
            ),
            (Op::BoolNot { dst: r(0), a: r(1) }, "bnot r0, r1"),
            (
                Op::Bits {
                    f: Bits1::FirstLeadingBitU,
                    dst: r(0),
                    a: r(1),
                },
                "bits.first_leading_bit_u r0, r1",
            ),
            (
                Op::ExtractBits {
                    dst: r(0),
                    e: r(1),
                    offset: r(2),
                    count: r(3),
                    signed: true,
                },
                "extract_bits.s r0, r1, r2, r3",
            ),
            (
                Op::InsertBits {
                    dst: r(0),
                    e: r(1),
                    newbits: r(2),
                    offset: r(3),
                    count: r(4),
                },
                "insert_bits r0, r1, r2, r3, r4",
            ),
            (
                Op::FMulAdd {
                    dst: r(0),
                    a: r(1),
                    b: r(2),
                    c: r(3),
                },
                "fmul_add r0, r1, r2, r3",
            ),
            (
                Op::Math1 {
                    f: Math1::InverseSqrt,
                    dst: r(0),
                    a: r(1),
                },
                "inverse_sqrt r0, r1",
            ),
            (
                Op::Math2 {
                    f: Math2::Atan2,
                    dst: r(0),
                    a: r(1),
                    b: r(2),
                },
                "atan2 r0, r1, r2",
            ),
            (
                Op::Pack {
                    f: Pack::Unorm2x16,
                    dst: r(0),
                    src: r(1),
                },
                "pack.unorm2x16 r0, r1..+2",
            ),
            (
                Op::Unpack {
                    f: Pack::Snorm4x8,
                    dst: r(0),
                    src: r(5),
                },
                "unpack.snorm4x8 r0..+4, r5",
            ),
            (
                Op::LengthScale {
                    dst: r(0),
                    src: r(1),
                    n: 3,
                },
                "lenscale r0, r1..+3",
            ),
            (
                Op::FDot {
                    dst: r(0),
                    a: r(1),
                    b: r(4),
                    n: 3,
                },
                "fdot r0, r1..+3, r4..+3",
            ),
            (
                Op::FNormalize {
                    dst: r(0),
                    src: r(4),
                    n: 4,
                },
                "fnormalize r0..+4, r4..+4",
            ),
            (
                Op::Deriv {
                    axis: DerivAxis::Y,
                    fine: true,
                    dst: r(0),
                    a: r(1),
                },
                "deriv.y.fine r0, r1",
            ),
            (
                Op::Image {
                    index: 2,
                    regs: r(3),
                    nregs: 7,
                },
                "image #2 (r3..+7)",
            ),
            (
                Op::Load {
                    dst: r(0),
                    mem: Mem(1),
                    addr: r(2),
                    offset: 8,
                },
                "load r0, m1[r2 + 8]",
            ),
            (
                Op::Store {
                    mem: Mem(1),
                    addr: r(2),
                    offset: 8,
                    src: r(3),
                },
                "store m1[r2 + 8], r3",
            ),
            (
                Op::ArrayLength {
                    dst: r(0),
                    mem: Mem(0),
                    offset: 16,
                    stride: 4,
                },
                "array_length r0, m0, offset 16, stride 4",
            ),
            (
                Op::Atomic {
                    op: AtomicOp::SMin,
                    dst: r(0),
                    mem: Mem(0),
                    addr: r(1),
                    offset: 0,
                    value: r(2),
                },
                "atomic.s_min r0, m0[r1 + 0], r2",
            ),
            (
                Op::AtomicCmpXchg {
                    dst: r(0),
                    mem: Mem(0),
                    addr: r(2),
                    offset: 4,
                    cmp: r(3),
                    value: r(4),
                },
                "atomic.cmpxchg r0..+2, m0[r2 + 4], r3, r4",
            ),
            (
                Op::Barrier {
                    kind: Barrier::Workgroup,
                },
                "barrier.workgroup",
            ),
            (
                Op::If {
                    cond: r(1),
                    else_pc: 9,
                },
                "if r1 else @9",
            ),
            (Op::Else { end_pc: 9 }, "else end @9"),
            (Op::EndIf, "end_if"),
            (Op::LoopBegin { exit_pc: 3 }, "loop exit @3"),
            (Op::LoopContinuing { end_pc: 3 }, "continuing end @3"),
            (Op::BreakIf { cond: r(2) }, "break_if r2"),
            (Op::LoopEnd { body_pc: 3 }, "end_loop body @3"),
            (Op::SwitchBegin, "switch"),
            (
                Op::Case {
                    cond: r(1),
                    fallthrough: true,
                    next_pc: 5,
                },
                "case.fallthrough r1 next @5",
            ),
            (
                Op::Case {
                    cond: r(1),
                    fallthrough: false,
                    next_pc: 5,
                },
                "case r1 next @5",
            ),
            (Op::SwitchEnd, "end_switch"),
            (Op::Break { skip: 4 }, "break skip @4"),
            (Op::Continue { skip: 4 }, "continue skip @4"),
            (Op::Return { skip: 4 }, "return skip @4"),
            (Op::Kill { skip: 4 }, "kill skip @4"),
            (Op::CallBegin { func: 2 }, "call_begin fn2"),
            (Op::CallEnd, "call_end"),
            (Op::End, "end"),
            (
                Op::VFMulAdd(VecArgs {
                    n: 3,
                    splat: 0b100,
                    dst: r(0),
                    a: r(3),
                    b: r(6),
                    c: r(9),
                }),
                "fmul_add.v3 r0..+3, r3..+3, r6..+3, r9",
            ),
            (
                Op::VSelect(VecArgs {
                    n: 4,
                    splat: 0b001,
                    dst: r(0),
                    a: r(3),
                    b: r(6),
                    c: r(10),
                }),
                "select.v4 r0..+4, r3, r6..+4, r10..+4",
            ),
        ];
        for (op, text) in cases {
            assert_eq!(op.to_string(), text, "{op:?}");
        }
    }
}
