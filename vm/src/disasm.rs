//! Text form of the bytecode: one instruction per line, each source line of
//! WGSL printed above the instructions it produced.

use crate::bytecode::op::for_each_op;
use crate::bytecode::{
    DerivAxis, ImageClass, ImageOp, ImageQuery, MemoryKind, Op, Program, SampleLod, ScalarKind,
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
