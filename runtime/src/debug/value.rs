//! Variables as WGSL values: their types (parsed from the type names the
//! compiler records, with struct members read from the shader's source),
//! the register bits of one lane, and WGSL-syntax formatting.
//!
//! Registers hold a value flattened in declaration order (vectors by
//! component, matrices column by column, arrays element by element, structs
//! member by member), one 32-bit register per scalar: the layout of
//! `VarInfo::components`. A value is printed as the WGSL constructor that
//! would rebuild it (`vec2<f32>(1.0, -0.0)`, `array<i32, 2>(1i, 2i)`,
//! `Light(vec3<f32>(...), 2.0)`), except that WGSL has no literal for
//! non-finite floats, which print as `nan`, `inf` and `-inf`.

use std::collections::HashMap;
use std::fmt;
use wgsim_vm::bytecode::ScalarKind;

use super::path::PathStep;

/// The type of a debugger value.
#[derive(Clone, Debug, PartialEq)]
pub enum Ty {
    Scalar(ScalarKind),
    /// `vecN<T>`.
    Vector(u32, ScalarKind),
    /// `matCxR<f32>`: `columns` vectors of `rows` components.
    Matrix {
        columns: u32,
        rows: u32,
    },
    /// `array<T, N>`.
    Array(Box<Ty>, u32),
    /// A struct and its members in order.
    Struct(String, Vec<(String, Ty)>),
    /// A type the debugger could not reconstruct, by its name and the kind
    /// of each register.
    Flat(String, Vec<ScalarKind>),
}

impl fmt::Display for Ty {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Ty::Scalar(k) => f.write_str(k.wgsl_name()),
            Ty::Vector(n, k) => write!(f, "vec{n}<{}>", k.wgsl_name()),
            Ty::Matrix { columns, rows } => write!(f, "mat{columns}x{rows}<f32>"),
            Ty::Array(e, n) => write!(f, "array<{e}, {n}>"),
            Ty::Struct(name, _) | Ty::Flat(name, _) => f.write_str(name),
        }
    }
}

impl Ty {
    /// How many registers a value of this type occupies.
    pub fn registers(&self) -> usize {
        match self {
            Ty::Scalar(_) => 1,
            Ty::Vector(n, _) => *n as usize,
            Ty::Matrix { columns, rows } => (columns * rows) as usize,
            Ty::Array(e, n) => e.registers() * *n as usize,
            Ty::Struct(_, members) => members.iter().map(|(_, t)| t.registers()).sum(),
            Ty::Flat(_, kinds) => kinds.len(),
        }
    }

    /// The scalar kind of each register, in order.
    pub fn kinds(&self, out: &mut Vec<ScalarKind>) {
        match self {
            Ty::Scalar(k) => out.push(*k),
            Ty::Vector(n, k) => out.extend(std::iter::repeat_n(*k, *n as usize)),
            Ty::Matrix { columns, rows } => out.extend(std::iter::repeat_n(
                ScalarKind::Float,
                (columns * rows) as usize,
            )),
            Ty::Array(e, n) => {
                for _ in 0..*n {
                    e.kinds(out);
                }
            }
            Ty::Struct(_, members) => members.iter().for_each(|(_, t)| t.kinds(out)),
            Ty::Flat(_, kinds) => out.extend_from_slice(kinds),
        }
    }
}

/// The struct declarations and type aliases of a shader, read from its
/// source, to give struct values their member names and types.
#[derive(Clone, Debug, Default)]
pub struct TypeTable {
    /// Struct name to `(member, member type name)`.
    structs: HashMap<String, Vec<(String, String)>>,
    /// Alias name to the type name it stands for.
    aliases: HashMap<String, String>,
}

impl TypeTable {
    /// Scan `source` for `struct` and `alias` declarations. The module has
    /// been validated by the compiler already, so the scan only needs to
    /// skip comments and attributes; anything it cannot follow is left out
    /// (those values print register by register).
    pub fn from_source(source: &str) -> TypeTable {
        let tokens = type_tokens(&strip_comments(source));
        let mut table = TypeTable::default();
        let mut i = 0;
        while i < tokens.len() {
            match tokens[i].as_str() {
                "struct" if i + 2 < tokens.len() && tokens[i + 2] == "{" => {
                    let name = tokens[i + 1].clone();
                    let (members, next) = struct_members(&tokens, i + 3);
                    table.structs.insert(name, members);
                    i = next;
                }
                "alias" if i + 2 < tokens.len() && tokens[i + 2] == "=" => {
                    let name = tokens[i + 1].clone();
                    let (ty, next) = type_text(&tokens, i + 3, &[";"]);
                    table.aliases.insert(name, ty);
                    i = next;
                }
                _ => i += 1,
            }
        }
        table
    }

    /// The type named `name` (as WGSL or naga writes it), if it can be
    /// reconstructed.
    pub fn parse(&self, name: &str) -> Option<Ty> {
        let tokens = type_tokens(name);
        let (ty, used) = self.parse_tokens(&tokens, 0, 0)?;
        (used == tokens.len()).then_some(ty)
    }

    /// The type of a variable: its name parsed, or register kinds when the
    /// name cannot be followed or does not match the registers.
    pub fn var_type(&self, name: &str, components: &[ScalarKind]) -> Ty {
        if let Some(ty) = self.parse(name) {
            let mut kinds = Vec::new();
            ty.kinds(&mut kinds);
            if kinds == components {
                return ty;
            }
        }
        Ty::Flat(name.to_string(), components.to_vec())
    }

    fn parse_tokens(&self, t: &[String], i: usize, depth: u32) -> Option<(Ty, usize)> {
        if depth > 32 {
            return None;
        }
        let word = t.get(i)?.as_str();
        let scalar = |s: &str| match s {
            "f32" | "f" => Some(ScalarKind::Float),
            "f16" | "h" => Some(ScalarKind::Half),
            "i32" | "i" => Some(ScalarKind::Sint),
            "u32" | "u" => Some(ScalarKind::Uint),
            "bool" => Some(ScalarKind::Bool),
            _ => None,
        };
        // `<T>` after a generic name.
        let generic = |i: usize| -> Option<(ScalarKind, usize)> {
            if t.get(i)? != "<" || t.get(i + 2)? != ">" {
                return None;
            }
            Some((scalar(t.get(i + 1)?)?, i + 3))
        };
        if let Some(k) = scalar(word).filter(|_| word.len() > 1) {
            return Some((Ty::Scalar(k), i + 1));
        }
        if let Some(rest) = word.strip_prefix("vec") {
            let n: u32 = rest
                .get(..1)?
                .parse()
                .ok()
                .filter(|n| (2..=4).contains(n))?;
            return match &rest[1..] {
                "" => generic(i + 1).map(|(k, next)| (Ty::Vector(n, k), next)),
                suffix => Some((Ty::Vector(n, scalar(suffix)?), i + 1)),
            };
        }
        if let Some(rest) = word.strip_prefix("mat") {
            let b = rest.as_bytes();
            if b.len() < 3 || b[1] != b'x' {
                return None;
            }
            let columns = (b[0] as char)
                .to_digit(10)
                .filter(|n| (2..=4).contains(n))?;
            let rows = (b[2] as char)
                .to_digit(10)
                .filter(|n| (2..=4).contains(n))?;
            let ty = Ty::Matrix { columns, rows };
            return match &rest[3..] {
                "" => match generic(i + 1)? {
                    (ScalarKind::Float, next) => Some((ty, next)),
                    _ => None,
                },
                "f" => Some((ty, i + 1)),
                _ => None,
            };
        }
        match word {
            "atomic" => generic(i + 1).map(|(k, next)| (Ty::Scalar(k), next)),
            "array" => {
                if t.get(i + 1)? != "<" {
                    return None;
                }
                let (element, next) = self.parse_tokens(t, i + 2, depth + 1)?;
                if t.get(next)? != "," {
                    return None; // runtime-sized: never in registers
                }
                let n: u32 = t.get(next + 1)?.trim_end_matches(['u', 'i']).parse().ok()?;
                if t.get(next + 2)? != ">" {
                    return None;
                }
                Some((Ty::Array(Box::new(element), n), next + 3))
            }
            name => {
                if let Some(alias) = self.aliases.get(name) {
                    let tokens = type_tokens(alias);
                    let (ty, used) = self.parse_tokens(&tokens, 0, depth + 1)?;
                    return (used == tokens.len()).then_some((ty, i + 1));
                }
                let members = self.structs.get(name)?;
                let mut out = Vec::with_capacity(members.len());
                for (member, type_name) in members {
                    let tokens = type_tokens(type_name);
                    let (ty, used) = self.parse_tokens(&tokens, 0, depth + 1)?;
                    if used != tokens.len() {
                        return None;
                    }
                    out.push((member.clone(), ty));
                }
                Some((Ty::Struct(name.to_string(), out), i + 1))
            }
        }
    }
}

/// `source` with `//` and (nested) `/* */` comments replaced by spaces.
fn strip_comments(source: &str) -> String {
    let b = source.as_bytes();
    let mut out = String::with_capacity(source.len());
    let (mut i, mut depth) = (0, 0u32);
    let mut start = 0;
    while i < b.len() {
        if depth == 0 && b[i..].starts_with(b"//") {
            out.push_str(&source[start..i]);
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
            start = i;
        } else if b[i..].starts_with(b"/*") {
            if depth == 0 {
                out.push_str(&source[start..i]);
            }
            depth += 1;
            i += 2;
            start = i;
        } else if depth > 0 && b[i..].starts_with(b"*/") {
            depth -= 1;
            i += 2;
            start = i;
            out.push(' ');
        } else {
            i += 1;
        }
    }
    if depth == 0 {
        out.push_str(&source[start..]);
    }
    out
}

/// Identifiers, numbers and single punctuation characters.
fn type_tokens(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut chars = text.char_indices().peekable();
    while let Some((start, c)) = chars.next() {
        if c.is_alphanumeric() || c == '_' {
            let mut end = start + c.len_utf8();
            while let Some(&(j, d)) = chars.peek() {
                if d.is_alphanumeric() || d == '_' {
                    end = j + d.len_utf8();
                    chars.next();
                } else {
                    break;
                }
            }
            out.push(text[start..end].to_string());
        } else if !c.is_whitespace() {
            out.push(c.to_string());
        }
    }
    out
}

/// The members of a struct whose body starts at token `i` (just past `{`),
/// and the index just past its `}`.
fn struct_members(t: &[String], mut i: usize) -> (Vec<(String, String)>, usize) {
    let mut members = Vec::new();
    while i < t.len() && t[i] != "}" {
        // Attributes: `@name` or `@name(...)`.
        while i < t.len() && t[i] == "@" {
            i += 2;
            if t.get(i).map(String::as_str) == Some("(") {
                let mut depth = 0;
                while i < t.len() {
                    match t[i].as_str() {
                        "(" => depth += 1,
                        ")" => depth -= 1,
                        _ => {}
                    }
                    i += 1;
                    if depth == 0 {
                        break;
                    }
                }
            }
        }
        if i + 1 >= t.len() || t[i + 1] != ":" {
            break;
        }
        let name = t[i].clone();
        let (ty, next) = type_text(t, i + 2, &[",", "}"]);
        members.push((name, ty));
        i = next;
        if t.get(i).map(String::as_str) == Some(",") {
            i += 1;
        }
    }
    (members, i + 1)
}

/// The text of a type starting at token `i`, up to one of `ends` outside
/// angle brackets, and the index of that end token.
fn type_text(t: &[String], mut i: usize, ends: &[&str]) -> (String, usize) {
    let mut depth = 0i32;
    let mut text = String::new();
    while i < t.len() {
        let tok = t[i].as_str();
        if depth == 0 && ends.contains(&tok) {
            break;
        }
        match tok {
            "<" => depth += 1,
            ">" => depth -= 1,
            _ => {}
        }
        if !text.is_empty() && tok != "<" && tok != ">" && tok != "," && !text.ends_with('<') {
            text.push(' ');
        }
        text.push_str(tok);
        i += 1;
    }
    (text, i)
}

/// A failure to read a value: no such variable, member or element.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ValueError(pub String);

impl fmt::Display for ValueError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// A value of one lane: its type and register bits.
#[derive(Clone, Debug, PartialEq)]
pub struct Value {
    pub ty: Ty,
    pub bits: Vec<u32>,
}

impl Value {
    /// A scalar.
    pub fn scalar(kind: ScalarKind, bits: u32) -> Value {
        Value {
            ty: Ty::Scalar(kind),
            bits: vec![bits],
        }
    }

    /// The kind and bits of a scalar value.
    pub fn as_scalar(&self) -> Option<(ScalarKind, u32)> {
        match (&self.ty, self.bits.as_slice()) {
            (Ty::Scalar(k), [b]) => Some((*k, *b)),
            (Ty::Flat(_, kinds), [b]) if kinds.len() == 1 => Some((kinds[0], *b)),
            _ => None,
        }
    }

    /// The part of this value that `steps` name.
    pub fn project(self, steps: &[PathStep]) -> Result<Value, ValueError> {
        let mut v = self;
        for step in steps {
            v = v.step(step)?;
        }
        Ok(v)
    }

    fn step(self, step: &PathStep) -> Result<Value, ValueError> {
        let out_of_range = |i: u32, n: u32, ty: &Ty| {
            ValueError(format!(
                "index {i} is out of range for {ty} (0 to {})",
                n - 1
            ))
        };
        match (&self.ty, step) {
            (Ty::Vector(n, k), PathStep::Index(i)) => {
                if i >= n {
                    return Err(out_of_range(*i, *n, &self.ty));
                }
                Ok(Value::scalar(*k, self.bits[*i as usize]))
            }
            (Ty::Vector(n, k), PathStep::Member(m)) => {
                let indices = swizzle(m, *n)
                    .ok_or_else(|| ValueError(format!("`{m}` is not a swizzle of {}", self.ty)))?;
                let bits: Vec<u32> = indices.iter().map(|&i| self.bits[i]).collect();
                Ok(match bits.len() {
                    1 => Value::scalar(*k, bits[0]),
                    n => Value {
                        ty: Ty::Vector(n as u32, *k),
                        bits,
                    },
                })
            }
            (Ty::Matrix { columns, rows }, PathStep::Index(i)) => {
                if i >= columns {
                    return Err(out_of_range(*i, *columns, &self.ty));
                }
                let r = *rows as usize;
                let start = *i as usize * r;
                Ok(Value {
                    ty: Ty::Vector(*rows, ScalarKind::Float),
                    bits: self.bits[start..start + r].to_vec(),
                })
            }
            (Ty::Array(element, n), PathStep::Index(i)) => {
                if i >= n {
                    return Err(out_of_range(*i, *n, &self.ty));
                }
                let size = element.registers();
                let start = *i as usize * size;
                Ok(Value {
                    ty: (**element).clone(),
                    bits: self.bits[start..start + size].to_vec(),
                })
            }
            (Ty::Struct(name, members), PathStep::Member(m)) => {
                let mut start = 0;
                for (member, ty) in members {
                    let size = ty.registers();
                    if member == m {
                        return Ok(Value {
                            ty: ty.clone(),
                            bits: self.bits[start..start + size].to_vec(),
                        });
                    }
                    start += size;
                }
                Err(ValueError(format!("struct {name} has no member `{m}`")))
            }
            (ty, PathStep::Member(m)) => Err(ValueError(format!("{ty} has no member `{m}`"))),
            (ty, PathStep::Index(_)) => Err(ValueError(format!("{ty} cannot be indexed"))),
        }
    }
}

/// Component indices of swizzle `s` on a vector of `n` components
/// (`xyzw` or `rgba`, not mixed, 1 to 4 letters).
fn swizzle(s: &str, n: u32) -> Option<Vec<usize>> {
    if s.is_empty() || s.len() > 4 {
        return None;
    }
    for set in ["xyzw", "rgba"] {
        let indices: Option<Vec<usize>> = s.chars().map(|c| set.find(c)).collect();
        if let Some(indices) = indices {
            return indices.iter().all(|&i| i < n as usize).then_some(indices);
        }
    }
    None
}

/// A scalar in WGSL syntax: `1.0`, `-0.0`, `1e-8`, `-3i`, `7u`, `true`;
/// non-finite floats as `nan`, `inf`, `-inf`.
pub fn format_scalar(kind: ScalarKind, bits: u32) -> String {
    match kind {
        ScalarKind::Bool => (bits != 0).to_string(),
        ScalarKind::Sint => format!("{}i", bits as i32),
        ScalarKind::Uint => format!("{bits}u"),
        ScalarKind::Float => {
            let x = f32::from_bits(bits);
            if x.is_nan() {
                "nan".into()
            } else if x.is_infinite() {
                if x > 0.0 { "inf" } else { "-inf" }.into()
            } else {
                // `{:?}` is the shortest text that reads back to the same
                // f32, always with a `.` or an exponent: a WGSL literal.
                format!("{x:?}")
            }
        }
        // The `f32` an `f16` register holds, with the `h` suffix (the text
        // reads back to the same `f16`: the value is exact).
        ScalarKind::Half => {
            let x = f32::from_bits(bits);
            let text = format_scalar(ScalarKind::Float, bits);
            if x.is_finite() {
                text + "h"
            } else {
                text
            }
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_value(f, &self.ty, &self.bits)
    }
}

fn write_value(f: &mut fmt::Formatter<'_>, ty: &Ty, bits: &[u32]) -> fmt::Result {
    let list = |f: &mut fmt::Formatter<'_>, kind: ScalarKind, bits: &[u32]| -> fmt::Result {
        for (i, b) in bits.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            f.write_str(&format_scalar(kind, *b))?;
        }
        Ok(())
    };
    match ty {
        Ty::Scalar(k) => f.write_str(&format_scalar(*k, bits[0])),
        Ty::Vector(_, k) => {
            write!(f, "{ty}(")?;
            list(f, *k, bits)?;
            f.write_str(")")
        }
        Ty::Matrix { rows, .. } => {
            write!(f, "{ty}(")?;
            for (c, column) in bits.chunks(*rows as usize).enumerate() {
                if c > 0 {
                    f.write_str(", ")?;
                }
                write!(f, "vec{rows}<f32>(")?;
                list(f, ScalarKind::Float, column)?;
                f.write_str(")")?;
            }
            f.write_str(")")
        }
        Ty::Array(element, _) => {
            write!(f, "{ty}(")?;
            let size = element.registers();
            for (i, chunk) in bits.chunks(size.max(1)).enumerate() {
                if i > 0 {
                    f.write_str(", ")?;
                }
                write_value(f, element, chunk)?;
            }
            f.write_str(")")
        }
        Ty::Struct(name, members) => {
            write!(f, "{name}(")?;
            let mut start = 0;
            for (i, (_, mty)) in members.iter().enumerate() {
                if i > 0 {
                    f.write_str(", ")?;
                }
                let size = mty.registers();
                write_value(f, mty, &bits[start..start + size])?;
                start += size;
            }
            f.write_str(")")
        }
        Ty::Flat(name, kinds) => {
            write!(f, "{name} {{ ")?;
            for (i, (k, b)) in kinds.iter().zip(bits).enumerate() {
                if i > 0 {
                    f.write_str(", ")?;
                }
                f.write_str(&format_scalar(*k, *b))?;
            }
            f.write_str(" }")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ScalarKind::*;

    const SOURCE: &str = r#"
        // struct Commented { a: f32 }
        struct Light {
            @align(16) position: vec3f, /* a comment, with a comma */
            intensity: f32,
            @size(16) on: bool,
        }
        alias Pair = array<Light, 2>;
        struct Scene { lights: Pair, tint: vec4<f32>, m: mat2x2f, ids: array<vec2<i32>, 2> }
    "#;

    fn f(x: f32) -> u32 {
        x.to_bits()
    }

    #[test]
    fn scalars_in_wgsl_syntax() {
        assert_eq!(format_scalar(Float, f(1.0)), "1.0");
        assert_eq!(format_scalar(Float, f(-0.0)), "-0.0");
        assert_eq!(format_scalar(Float, f(0.1)), "0.1");
        assert_eq!(format_scalar(Float, f(1e-8)), "1e-8");
        assert_eq!(format_scalar(Float, f(f32::NAN)), "nan");
        assert_eq!(format_scalar(Float, 0xffc0_0001), "nan");
        assert_eq!(format_scalar(Float, f(f32::INFINITY)), "inf");
        assert_eq!(format_scalar(Float, f(f32::NEG_INFINITY)), "-inf");
        // An f16 register holds the f32 equal to it; shown with `h`.
        let h = |x: f32| half::f16::from_f32(x).to_f32().to_bits();
        assert_eq!(format_scalar(ScalarKind::Half, h(0.1)), "0.099975586h");
        assert_eq!(format_scalar(ScalarKind::Half, h(-2.5)), "-2.5h");
        assert_eq!(format_scalar(ScalarKind::Half, h(65504.0)), "65504.0h");
        assert_eq!(format_scalar(ScalarKind::Half, h(1e9)), "inf");
        let t = TypeTable::from_source("");
        assert_eq!(t.parse("vec3<f16>"), Some(Ty::Vector(3, ScalarKind::Half)));
        assert_eq!(t.parse("vec2h"), Some(Ty::Vector(2, ScalarKind::Half)));
        assert_eq!(format_scalar(Sint, (-7i32) as u32), "-7i");
        assert_eq!(format_scalar(Sint, 0x8000_0000), "-2147483648i");
        assert_eq!(format_scalar(Uint, 0xffff_ffff), "4294967295u");
        assert_eq!(format_scalar(Bool, 1), "true");
        assert_eq!(format_scalar(Bool, 0), "false");
    }

    #[test]
    fn type_names_of_naga_and_wgsl() {
        let t = TypeTable::default();
        assert_eq!(t.parse("f32"), Some(Ty::Scalar(Float)));
        assert_eq!(t.parse("vec3<u32>"), Some(Ty::Vector(3, Uint)));
        assert_eq!(t.parse("vec2i"), Some(Ty::Vector(2, Sint)));
        assert_eq!(t.parse("vec4<bool>"), Some(Ty::Vector(4, Bool)));
        assert_eq!(
            t.parse("mat3x2<f32>"),
            Some(Ty::Matrix {
                columns: 3,
                rows: 2
            })
        );
        assert_eq!(
            t.parse("mat4x4f"),
            Some(Ty::Matrix {
                columns: 4,
                rows: 4
            })
        );
        assert_eq!(
            t.parse("array<vec2<f32>, 3>"),
            Some(Ty::Array(Box::new(Ty::Vector(2, Float)), 3))
        );
        assert_eq!(t.parse("array<f32, 4u>").map(|t| t.registers()), Some(4));
        assert_eq!(t.parse("atomic<i32>"), Some(Ty::Scalar(Sint)));
        // Runtime-sized arrays, f64, unknown names and trailing junk fail.
        for bad in [
            "array<f32>",
            "vec3<f64>",
            "vec5<f32>",
            "Foo",
            "f32 f32",
            "mat2x2<i32>",
        ] {
            assert_eq!(t.parse(bad), None, "{bad}");
        }
    }

    #[test]
    fn structs_and_aliases_from_source() {
        let t = TypeTable::from_source(SOURCE);
        assert_eq!(t.parse("Commented"), None);
        let light = Ty::Struct(
            "Light".into(),
            vec![
                ("position".into(), Ty::Vector(3, Float)),
                ("intensity".into(), Ty::Scalar(Float)),
                ("on".into(), Ty::Scalar(Bool)),
            ],
        );
        assert_eq!(t.parse("Light"), Some(light.clone()));
        let scene = t.parse("Scene").unwrap();
        assert_eq!(scene.registers(), 2 * 5 + 4 + 4 + 4);
        match &scene {
            Ty::Struct(_, members) => {
                assert_eq!(members[0].1, Ty::Array(Box::new(light), 2));
                assert_eq!(members[3].0, "ids");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn values_print_as_constructors() {
        let t = TypeTable::from_source(SOURCE);
        let light = Value {
            ty: t.parse("Light").unwrap(),
            bits: vec![f(1.0), f(-0.0), f(0.5), f(2.0), 1],
        };
        assert_eq!(
            light.to_string(),
            "Light(vec3<f32>(1.0, -0.0, 0.5), 2.0, true)"
        );
        let m = Value {
            ty: t.parse("mat2x3<f32>").unwrap(),
            bits: [1.0, 2.0, 3.0, 4.0, f32::INFINITY, 6.0].map(f).to_vec(),
        };
        assert_eq!(
            m.to_string(),
            "mat2x3<f32>(vec3<f32>(1.0, 2.0, 3.0), vec3<f32>(4.0, inf, 6.0))"
        );
        let a = Value {
            ty: t.parse("array<vec2<i32>, 2>").unwrap(),
            bits: vec![1, (-2i32) as u32, 3, 4],
        };
        assert_eq!(
            a.to_string(),
            "array<vec2<i32>, 2>(vec2<i32>(1i, -2i), vec2<i32>(3i, 4i))"
        );
        let flat = Value {
            ty: t.var_type("Mystery", &[Uint, Float]),
            bits: vec![3, f(f32::NAN)],
        };
        assert_eq!(flat.to_string(), "Mystery { 3u, nan }");
        // A name whose registers do not match is shown flat too.
        assert_eq!(
            t.var_type("vec2<f32>", &[Float]),
            Ty::Flat("vec2<f32>".into(), vec![Float])
        );
    }

    #[test]
    fn paths_project_members_elements_and_swizzles() {
        let t = TypeTable::from_source(SOURCE);
        let ty = t.parse("Scene").unwrap();
        let bits: Vec<u32> = (0..ty.registers() as u32).collect();
        let scene = Value { ty, bits };
        let get = |steps: Vec<PathStep>| scene.clone().project(&steps);
        use PathStep::*;
        let v = get(vec![
            Member("lights".into()),
            Index(1),
            Member("intensity".into()),
        ])
        .unwrap();
        assert_eq!(v, Value::scalar(Float, 8));
        let v = get(vec![Member("tint".into()), Member("bgr".into())]).unwrap();
        assert_eq!(v.bits, vec![12, 11, 10]);
        let v = get(vec![Member("m".into()), Index(1)]).unwrap();
        assert_eq!(v.bits, vec![16, 17]);
        let v = get(vec![Member("ids".into()), Index(1), Index(0)]).unwrap();
        assert_eq!(v, Value::scalar(Sint, 20));
        let e = |steps| get(steps).unwrap_err().0;
        assert_eq!(
            e(vec![Member("nope".into())]),
            "struct Scene has no member `nope`"
        );
        assert_eq!(
            e(vec![Member("lights".into()), Index(2)]),
            "index 2 is out of range for array<Light, 2> (0 to 1)"
        );
        assert_eq!(
            e(vec![Member("tint".into()), Member("xr".into())]),
            "`xr` is not a swizzle of vec4<f32>"
        );
        assert_eq!(
            e(vec![Member("m".into()), Index(0), Member("z".into())]),
            "`z` is not a swizzle of vec2<f32>"
        );
        assert_eq!(
            e(vec![Member("tint".into()), Index(0), Index(0)]),
            "f32 cannot be indexed"
        );
    }
}
