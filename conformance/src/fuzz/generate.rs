//! Random, valid, terminating WGSL compute programs, deterministic from
//! `(seed, index)`.
//!
//! A program is a tree ([`Program`], [`Stmt`], [`Expr`]) printed to WGSL by
//! [`Program::wgsl`], so that the reducer can cut statements and replace
//! expression subtrees. Every expression is typed (i32, u32, f32, bool,
//! `vecN` of those, `matNxN<f32>`); what would be undefined or
//! implementation-defined is kept out by construction:
//!
//! - integer `/` and `%` go through helpers (`div_*`, `rem_*`) that divide
//!   by 1 where the divisor is 0 or the operands are `i32::MIN / -1`;
//! - shift amounts are masked (`& 31u`), array indices masked to the
//!   (power-of-two) length, `extractBits`/`insertBits` take constant
//!   offsets and counts that fit, `clamp` takes sorted constant bounds;
//! - no operator or builtin has only constant operands, so naga never
//!   evaluates one at shader creation (where overflow is an error);
//! - **floats stay exact**: every float-valued operation is wrapped in
//!   `fq_*`, which rounds to a multiple of 1/4 and clamps to [-256, 256].
//!   Leaves are such multiples (literals k/4, `fin(inp[C])`, int
//!   conversions of values below 1024), so every `+ - *`, `dot`, `cross`,
//!   matrix product, `mix`, `fma`, `fract`, `%` and division by a power of
//!   two is exact in f32: no rounding happens, and neither fusion nor
//!   reassociation (which WGSL allows) nor division's 2.5 ULP can change a
//!   result. Floats therefore compare exactly (±0 equal). No NaN,
//!   infinity or subnormal can arise; float-to-int conversions see values
//!   in range (`u32` ones are clamped at 0 first).
//! - transcendental builtins (the families' [`float_builtins`] table)
//!   appear only in *sinks*: `x`, `y`, `z` (exact values scaled by 2^-6)
//!   are stored beside the result, which is checked on each side against
//!   WGSL's bound around the exact (f64) value at the stored inputs.
//!
//! Control flow: `if`/`else`, `switch` (cases and default), `for` loops and
//! `loop { .. continuing { break if } }` over constant counts, calls of
//! generated helpers (each calls only earlier ones), local arrays and
//! structs, private ones, workgroup memory between two
//! `workgroupBarrier()`s at the top level of the entry point (uniform
//! control flow), and `atomicAdd`/`atomicMax`/`atomicMin`/`atomicXor` on a
//! workgroup and a storage `atomic<u32>` array (one operation per
//! element, so the final value does not depend on the order).
//!
//! [`float_builtins`]: crate::families::compute::float_builtins

use std::fmt::Write as _;

/// SplitMix64: small, fast, the same everywhere.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// The generator of program `index` of `seed`.
    pub fn new(seed: u64, index: u64) -> Rng {
        let mut r = Rng(seed ^ 0x5851_f42d_4c95_7f2d);
        let a = r.next_u64();
        Rng(a ^ index.wrapping_mul(0x9e37_79b9_7f4a_7c15))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n` > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    /// True with probability `num / den`.
    pub fn chance(&mut self, num: usize, den: usize) -> bool {
        self.below(den) < num
    }

    /// One element of `items`.
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// A scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scalar {
    I32,
    U32,
    F32,
    Bool,
}

impl Scalar {
    fn wgsl(self) -> &'static str {
        match self {
            Scalar::I32 => "i32",
            Scalar::U32 => "u32",
            Scalar::F32 => "f32",
            Scalar::Bool => "bool",
        }
    }
}

const SCALARS: [Scalar; 4] = [Scalar::I32, Scalar::U32, Scalar::F32, Scalar::Bool];

/// A value type: a scalar, a vector (2 to 4) of a scalar, or a square
/// `f32` matrix (2 to 4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ty {
    S(Scalar),
    V(u8, Scalar),
    M(u8),
}

impl Ty {
    /// The WGSL spelling.
    pub fn wgsl(self) -> String {
        match self {
            Ty::S(s) => s.wgsl().into(),
            Ty::V(n, s) => format!("vec{n}<{}>", s.wgsl()),
            Ty::M(n) => format!("mat{n}x{n}<f32>"),
        }
    }

    /// The component scalar type.
    pub fn scalar(self) -> Scalar {
        match self {
            Ty::S(s) | Ty::V(_, s) => s,
            Ty::M(_) => Scalar::F32,
        }
    }

    /// Components of a scalar or vector (columns of a matrix).
    pub fn dims(self) -> u8 {
        match self {
            Ty::S(_) => 1,
            Ty::V(n, _) | Ty::M(n) => n,
        }
    }

    /// A scalar (`n` = 1) or vector of `s`.
    pub fn of(n: u8, s: Scalar) -> Ty {
        if n == 1 {
            Ty::S(s)
        } else {
            Ty::V(n, s)
        }
    }

    fn is_float(self) -> bool {
        self.scalar() == Scalar::F32
    }

    fn is_int(self) -> bool {
        matches!(self.scalar(), Scalar::I32 | Scalar::U32) && !matches!(self, Ty::M(_))
    }

    /// A short identifier for helper names (`i32`, `v3f32`, `m2`).
    fn ident(self) -> String {
        match self {
            Ty::S(s) => s.wgsl().into(),
            Ty::V(n, s) => format!("v{n}{}", s.wgsl()),
            Ty::M(n) => format!("m{n}"),
        }
    }
}

/// An expression: a leaf (text), or an operation printed as
/// `parts[0] args[0] parts[1] .. args[n-1] parts[n]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub ty: Ty,
    pub node: Node,
}

/// What an [`Expr`] is.
#[derive(Clone, Debug, PartialEq)]
pub enum Node {
    /// A variable, literal or input read; `runtime` unless a constant.
    Leaf { text: String, runtime: bool },
    /// An operation on `args`.
    Op { parts: Vec<String>, args: Vec<Expr> },
}

impl Expr {
    fn leaf(ty: Ty, text: impl Into<String>, runtime: bool) -> Expr {
        Expr {
            ty,
            node: Node::Leaf {
                text: text.into(),
                runtime,
            },
        }
    }

    /// Whether the value is only known at run time.
    pub fn runtime(&self) -> bool {
        match &self.node {
            Node::Leaf { runtime, .. } => *runtime,
            Node::Op { args, .. } => args.iter().any(Expr::runtime),
        }
    }

    /// Nodes in the tree.
    pub fn size(&self) -> usize {
        match &self.node {
            Node::Leaf { .. } => 1,
            Node::Op { args, .. } => 1 + args.iter().map(Expr::size).sum::<usize>(),
        }
    }

    fn print(&self, s: &mut String) {
        match &self.node {
            Node::Leaf { text, .. } => s.push_str(text),
            Node::Op { parts, args } => {
                for (i, p) in parts.iter().enumerate() {
                    s.push_str(p);
                    if let Some(a) = args.get(i) {
                        a.print(s);
                    }
                }
            }
        }
    }

    /// The WGSL text.
    pub fn text(&self) -> String {
        let mut s = String::new();
        self.print(&mut s);
        s
    }
}

/// An atomic array's operation on one element.
pub const ATOMIC_OPS: [&str; 4] = ["atomicAdd", "atomicMax", "atomicMin", "atomicXor"];

/// A statement.
#[derive(Clone, Debug, PartialEq)]
pub enum Stmt {
    /// `let name: T = init;`
    Let { name: String, init: Expr },
    /// `var name: T = init;`
    Var { name: String, init: Expr },
    /// `var name: array<T, len>;` (zero-filled)
    Array { name: String, elem: Ty, len: u32 },
    /// `var name: S;` (the prelude's struct, zero-filled)
    Struct { name: String },
    /// `lhs = rhs;`
    Assign { lhs: Expr, rhs: Expr },
    /// `if cond { then } else { els }`
    If {
        cond: Expr,
        then: Vec<Stmt>,
        els: Vec<Stmt>,
    },
    /// `switch sel { case ..: {..} default: {..} }`; case values are
    /// literals of `sel`'s type.
    Switch {
        sel: Expr,
        cases: Vec<(Vec<u32>, Vec<Stmt>)>,
        default: Vec<Stmt>,
    },
    /// `for (var name = 0u; name < count; name++) { body }`
    For {
        name: String,
        count: u32,
        body: Vec<Stmt>,
    },
    /// `var name = 0u; loop { body continuing { name += 1u; break if name >= count; } }`
    Loop {
        name: String,
        count: u32,
        body: Vec<Stmt>,
    },
    /// Top level of the entry point only: `wmem[lid.x] = value;
    /// workgroupBarrier(); let name = wmem[(lid.x + offset) % WG];
    /// workgroupBarrier();`
    Shared {
        name: String,
        value: Expr,
        offset: u32,
    },
    /// `OP(&wat[index], value);` (workgroup) or `OP(&acc[index], value);`
    /// (storage), OP = `ATOMIC_OPS[index]`.
    Atomic {
        workgroup: bool,
        index: u32,
        value: Expr,
    },
    /// `out[ob + slot] = bits(expr);`
    Output { slot: u32, expr: Expr },
    /// A transcendental sink: `x`, `y`, `z` into slots `slot..slot+3`,
    /// `float_builtins()[builtin].expr` into `slot + 3`.
    Sink {
        slot: u32,
        builtin: usize,
        args: [Expr; 3],
    },
}

impl Stmt {
    /// The expressions directly in this statement and the statement
    /// lists inside it (for the reducer).
    pub fn parts_mut(&mut self) -> (Vec<&mut Expr>, Vec<&mut Vec<Stmt>>) {
        match self {
            Stmt::Let { init, .. } | Stmt::Var { init, .. } => (vec![init], Vec::new()),
            Stmt::Assign { lhs, rhs } => (vec![lhs, rhs], Vec::new()),
            Stmt::If { cond, then, els } => (vec![cond], vec![then, els]),
            Stmt::Switch {
                sel,
                cases,
                default,
            } => {
                let mut v: Vec<&mut Vec<Stmt>> = cases.iter_mut().map(|(_, b)| b).collect();
                v.push(default);
                (vec![sel], v)
            }
            Stmt::For { body, .. } | Stmt::Loop { body, .. } => (Vec::new(), vec![body]),
            Stmt::Shared { value, .. } | Stmt::Atomic { value, .. } => (vec![value], Vec::new()),
            Stmt::Output { expr, .. } => (vec![expr], Vec::new()),
            Stmt::Sink { args, .. } => (args.iter_mut().collect(), Vec::new()),
            Stmt::Array { .. } | Stmt::Struct { .. } => (Vec::new(), Vec::new()),
        }
    }
}

/// A generated helper function.
#[derive(Clone, Debug, PartialEq)]
pub struct Helper {
    pub name: String,
    pub params: Vec<(String, Ty)>,
    pub ret: Ty,
    pub body: Vec<Stmt>,
    pub ret_expr: Expr,
}

/// How an output slot compares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlotKind {
    /// Bit-exact integer (or bool as 0/1).
    Int,
    /// Exact float, ±0 equal.
    Float,
    /// The result of `float_builtins()[i]` at the three float slots before
    /// it: within WGSL's bound on each side.
    Builtin(usize),
}

/// A generated program and the dispatch it runs with.
#[derive(Clone, Debug, PartialEq)]
pub struct Program {
    /// Invocations per workgroup (x).
    pub workgroup: u32,
    /// Workgroups dispatched (x).
    pub groups: u32,
    /// The words of `inp` (64).
    pub input: Vec<u32>,
    /// How each per-invocation output slot compares.
    pub slots: Vec<SlotKind>,
    pub helpers: Vec<Helper>,
    pub body: Vec<Stmt>,
}

/// Words of the input buffer.
pub const INPUT_WORDS: usize = 64;
/// Elements of each atomic array.
pub const ATOMICS: u32 = 4;
/// The most output slots per invocation.
const MAX_SLOTS: u32 = 40;

impl Program {
    /// Words of `out`: the slots of every invocation, then the workgroup
    /// atomics of every workgroup.
    pub fn out_words(&self) -> usize {
        let inv = (self.workgroup * self.groups) as usize;
        inv * self.slots.len().max(1) + (self.groups * ATOMICS) as usize
    }

    /// The WGSL text.
    pub fn wgsl(&self) -> String {
        let mut s = String::new();
        let wg = self.workgroup;
        let slots = self.slots.len().max(1);
        s.push_str(&PRELUDE);
        let _ = writeln!(s, "var<workgroup> wmem: array<u32, {wg}>;");
        s.push('\n');
        for h in &self.helpers {
            let params: Vec<String> = h
                .params
                .iter()
                .map(|(n, t)| format!("{n}: {}", t.wgsl()))
                .collect();
            let _ = writeln!(
                s,
                "fn {}({}) -> {} {{",
                h.name,
                params.join(", "),
                h.ret.wgsl()
            );
            print_body(&h.body, 1, wg, &mut s);
            let _ = writeln!(s, "    return {};", h.ret_expr.text());
            s.push_str("}\n\n");
        }
        let _ = writeln!(
            s,
            "@compute @workgroup_size({wg})\nfn main(@builtin(local_invocation_id) lid: vec3<u32>, \
             @builtin(global_invocation_id) gid: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {{"
        );
        let _ = writeln!(s, "    let ob = gid.x * {slots}u;");
        print_body(&self.body, 1, wg, &mut s);
        let base = self.workgroup * self.groups * slots as u32;
        let _ = writeln!(
            s,
            "    workgroupBarrier();\n    if lid.x == 0u {{\n        for (var k = 0u; k < {ATOMICS}u; k++) {{\n            \
             out[{base}u + wid.x * {ATOMICS}u + k] = atomicLoad(&wat[k]);\n        }}\n    }}\n}}"
        );
        s
    }
}

/// Declarations every program starts with: the bindings, the struct, the
/// private and workgroup variables, and the helpers that keep floats exact
/// and integer division defined.
const PRELUDE_HEAD: &str = "\
struct S {
    a: i32,
    b: vec3<f32>,
    c: u32,
}

@group(0) @binding(0) var<storage, read_write> out: array<u32>;
@group(0) @binding(1) var<storage, read> inp: array<u32, 64>;
@group(0) @binding(2) var<storage, read_write> acc: array<atomic<u32>, 4>;
var<workgroup> wat: array<atomic<u32>, 4>;
var<private> pa: array<u32, 8>;
var<private> ps: S;

// An input word as an exact float: a multiple of 1/4 in [-256, 256).
fn fin(x: u32) -> f32 {
    return f32(i32(x & 2047u) - 1024) * 0.25;
}
";

/// [`PRELUDE_HEAD`] with the generated helper functions.
static PRELUDE: std::sync::LazyLock<String> = std::sync::LazyLock::new(prelude);

fn prelude() -> String {
    let mut s = String::from(PRELUDE_HEAD);
    s.push_str("\n// Round to a multiple of 1/4 in [-256, 256]: keeps every float exact.\n");
    for n in 1..=4u8 {
        let t = Ty::of(n, Scalar::F32);
        let (lo, hi) = if n == 1 {
            ("-256.0".to_string(), "256.0".to_string())
        } else {
            (
                format!("{}(-256.0)", t.wgsl()),
                format!("{}(256.0)", t.wgsl()),
            )
        };
        let _ = writeln!(
            s,
            "fn fq_{}(x: {}) -> {} {{ return clamp(round(x * 4.0) * 0.25, {lo}, {hi}); }}",
            t.ident(),
            t.wgsl(),
            t.wgsl()
        );
    }
    for n in 2..=4u8 {
        let cols: Vec<String> = (0..n).map(|c| format!("fq_v{n}f32(m[{c}])")).collect();
        let _ = writeln!(
            s,
            "fn fq_m{n}(m: mat{n}x{n}<f32>) -> mat{n}x{n}<f32> {{ return mat{n}x{n}<f32>({}); }}",
            cols.join(", ")
        );
    }
    s.push_str("\n// Integer division and remainder by 1 where WGSL's result is special.\n");
    for n in 1..=4u8 {
        for sc in [Scalar::I32, Scalar::U32] {
            let t = Ty::of(n, sc);
            let w = t.wgsl();
            let c = |v: &str| {
                if n == 1 {
                    v.to_string()
                } else {
                    format!("{w}({v})")
                }
            };
            let bad = if sc == Scalar::I32 {
                format!(
                    "(b == {}) | ((a == {}) & (b == {}))",
                    c("0i"),
                    c("i32(-2147483647 - 1)"),
                    c("-1i")
                )
            } else {
                format!("b == {}", c("0u"))
            };
            let one = c(if sc == Scalar::I32 { "1i" } else { "1u" });
            for (op, name) in [("/", "div"), ("%", "rem")] {
                let _ = writeln!(
                    s,
                    "fn {name}_{}(a: {w}, b: {w}) -> {w} {{ return a {op} select(b, {one}, {bad}); }}",
                    t.ident()
                );
            }
        }
    }
    s
}

fn print_body(body: &[Stmt], depth: usize, wg: u32, s: &mut String) {
    for st in body {
        print_stmt(st, depth, wg, s);
    }
}

fn bits(e: &Expr) -> String {
    let t = e.text();
    match e.ty.scalar() {
        Scalar::U32 => t,
        Scalar::I32 | Scalar::F32 => format!("bitcast<u32>({t})"),
        Scalar::Bool => format!("select(0u, 1u, {t})"),
    }
}

fn print_stmt(st: &Stmt, depth: usize, wg: u32, s: &mut String) {
    let ind = "    ".repeat(depth);
    match st {
        Stmt::Let { name, init } => {
            let _ = writeln!(s, "{ind}let {name}: {} = {};", init.ty.wgsl(), init.text());
        }
        Stmt::Var { name, init } => {
            let _ = writeln!(s, "{ind}var {name}: {} = {};", init.ty.wgsl(), init.text());
        }
        Stmt::Array { name, elem, len } => {
            let _ = writeln!(s, "{ind}var {name}: array<{}, {len}>;", elem.wgsl());
        }
        Stmt::Struct { name } => {
            let _ = writeln!(s, "{ind}var {name}: S;");
        }
        Stmt::Assign { lhs, rhs } => {
            let _ = writeln!(s, "{ind}{} = {};", lhs.text(), rhs.text());
        }
        Stmt::If { cond, then, els } => {
            let _ = writeln!(s, "{ind}if {} {{", cond.text());
            print_body(then, depth + 1, wg, s);
            if els.is_empty() {
                let _ = writeln!(s, "{ind}}}");
            } else {
                let _ = writeln!(s, "{ind}}} else {{");
                print_body(els, depth + 1, wg, s);
                let _ = writeln!(s, "{ind}}}");
            }
        }
        Stmt::Switch {
            sel,
            cases,
            default,
        } => {
            let suffix = if sel.ty.scalar() == Scalar::I32 {
                "i"
            } else {
                "u"
            };
            let _ = writeln!(s, "{ind}switch {} {{", sel.text());
            for (values, body) in cases {
                let v: Vec<String> = values.iter().map(|v| format!("{v}{suffix}")).collect();
                let _ = writeln!(s, "{ind}    case {}: {{", v.join(", "));
                print_body(body, depth + 2, wg, s);
                let _ = writeln!(s, "{ind}    }}");
            }
            let _ = writeln!(s, "{ind}    default: {{");
            print_body(default, depth + 2, wg, s);
            let _ = writeln!(s, "{ind}    }}\n{ind}}}");
        }
        Stmt::For { name, count, body } => {
            let _ = writeln!(
                s,
                "{ind}for (var {name} = 0u; {name} < {count}u; {name}++) {{"
            );
            print_body(body, depth + 1, wg, s);
            let _ = writeln!(s, "{ind}}}");
        }
        Stmt::Loop { name, count, body } => {
            let _ = writeln!(s, "{ind}var {name} = 0u;\n{ind}loop {{");
            print_body(body, depth + 1, wg, s);
            let _ = writeln!(
                s,
                "{ind}    continuing {{\n{ind}        {name} = {name} + 1u;\n{ind}        \
                 break if {name} >= {count}u;\n{ind}    }}\n{ind}}}"
            );
        }
        Stmt::Shared {
            name,
            value,
            offset,
        } => {
            let _ = writeln!(
                s,
                "{ind}wmem[lid.x] = {};\n{ind}workgroupBarrier();\n{ind}let {name}: u32 = \
                 wmem[(lid.x + {offset}u) % {wg}u];\n{ind}workgroupBarrier();",
                value.text()
            );
        }
        Stmt::Atomic {
            workgroup,
            index,
            value,
        } => {
            let _ = writeln!(
                s,
                "{ind}{}(&{}[{index}], {});",
                ATOMIC_OPS[*index as usize % ATOMIC_OPS.len()],
                if *workgroup { "wat" } else { "acc" },
                value.text()
            );
        }
        Stmt::Output { slot, expr } => {
            let _ = writeln!(s, "{ind}out[ob + {slot}u] = {};", bits(expr));
        }
        Stmt::Sink {
            slot,
            builtin,
            args,
        } => {
            let b = &crate::families::compute::float_builtins()[*builtin];
            let _ = writeln!(
                s,
                "{ind}{{\n{ind}    let x = {} * 0.015625;\n{ind}    let y = {} * 0.015625;\n{ind}    \
                 let z = {} * 0.015625;",
                args[0].text(),
                args[1].text(),
                args[2].text()
            );
            for (i, v) in ["x", "y", "z"].iter().enumerate() {
                let _ = writeln!(
                    s,
                    "{ind}    out[ob + {}u] = bitcast<u32>({v});",
                    slot + i as u32
                );
            }
            let _ = writeln!(
                s,
                "{ind}    out[ob + {}u] = bitcast<u32>({});\n{ind}}}",
                slot + 3,
                b.expr
            );
        }
    }
}

/// The builtins of the families' table that sinks use (all of them that
/// are scalar f32 expressions of x, y, z).
pub fn sink_builtins() -> Vec<usize> {
    crate::families::compute::float_builtins()
        .iter()
        .enumerate()
        // clamp's two allowed results differ where low > high; the f16
        // quantum is not an f32 bound.
        .filter(|(_, b)| b.name != "quantizeToF16" && b.name != "clamp")
        .map(|(i, _)| i)
        .collect()
}

/// A variable the generator may read (and maybe write).
#[derive(Clone, Debug)]
struct Var {
    name: String,
    kind: VarKind,
    mutable: bool,
}

#[derive(Clone, Debug)]
enum VarKind {
    Value(Ty),
    Array(Ty, u32),
    Struct,
}

/// The generator's state for one program.
struct Gen {
    rng: Rng,
    scopes: Vec<Vec<Var>>,
    next_name: u32,
    slots: Vec<SlotKind>,
    helpers: Vec<Helper>,
    /// Generating the entry point (`lid`, `gid`, workgroup memory and
    /// atomics available) rather than a helper.
    in_main: bool,
    /// Helpers the current body may call (those before it).
    callable: usize,
    /// Statements generated so far (a size budget).
    stmts: usize,
    sinks: Vec<usize>,
}

const STMT_BUDGET: usize = 60;

/// Generate program `index` of `seed`.
pub fn generate(seed: u64, index: u64) -> Program {
    let mut rng = Rng::new(seed, index);
    let workgroup = *rng.pick(&[1u32, 2, 4, 8, 16, 32, 64]);
    let groups = *rng.pick(&[1u32, 2, 3]);
    let special = [
        0u32,
        1,
        2,
        0xffff_ffff,
        0x8000_0000,
        0x7fff_ffff,
        31,
        32,
        0xffff,
    ];
    let input = (0..INPUT_WORDS)
        .map(|_| {
            if rng.chance(1, 4) {
                *rng.pick(&special)
            } else if rng.chance(1, 2) {
                rng.below(64) as u32
            } else {
                rng.next_u64() as u32
            }
        })
        .collect();
    let mut g = Gen {
        rng,
        scopes: vec![Vec::new()],
        next_name: 0,
        slots: Vec::new(),
        helpers: Vec::new(),
        in_main: false,
        callable: 0,
        stmts: 0,
        sinks: sink_builtins(),
    };
    let helpers = g.rng.below(4);
    for h in 0..helpers {
        g.callable = h;
        let params: Vec<(String, Ty)> = (0..1 + g.rng.below(3))
            .map(|i| (format!("p{i}"), g.ty()))
            .collect();
        let ret = g.ty();
        g.scopes = vec![params
            .iter()
            .map(|(n, t)| Var {
                name: n.clone(),
                kind: VarKind::Value(*t),
                mutable: false,
            })
            .collect()];
        g.stmts = 0;
        let body = g.top_level(2, 5);
        let ret_expr = g.expr(ret, 3);
        g.helpers.push(Helper {
            name: format!("h{h}"),
            params,
            ret,
            body,
            ret_expr,
        });
    }
    g.in_main = true;
    g.callable = g.helpers.len();
    g.scopes = vec![Vec::new()];
    g.stmts = 0;
    let mut body = g.top_level(3, 14);
    // Every value of the top-level scope that is left goes out.
    let vars: Vec<Var> = g.scopes[0].clone();
    for v in vars {
        g.output_var(&v, &mut body);
    }
    Program {
        workgroup,
        groups,
        input,
        slots: g.slots,
        helpers: g.helpers,
        body,
    }
}

fn lit_f32(v: f32) -> String {
    let t = format!("{v:?}");
    if v < 0.0 {
        format!("({t})")
    } else {
        t
    }
}

impl Gen {
    fn name(&mut self, prefix: &str) -> String {
        self.next_name += 1;
        format!("{prefix}{}", self.next_name)
    }

    fn scalar(&mut self) -> Scalar {
        *self.rng.pick(&SCALARS)
    }

    /// A random value type.
    fn ty(&mut self) -> Ty {
        match self.rng.below(10) {
            0..=4 => Ty::S(self.scalar()),
            5..=8 => Ty::V(2 + self.rng.below(3) as u8, self.scalar()),
            _ => Ty::M(2 + self.rng.below(3) as u8),
        }
    }

    fn vars(&self) -> impl Iterator<Item = &Var> {
        self.scopes.iter().flatten()
    }

    fn declare(&mut self, name: String, kind: VarKind, mutable: bool) {
        self.scopes.last_mut().unwrap().push(Var {
            name,
            kind,
            mutable,
        });
    }

    fn op(ty: Ty, parts: &[&str], args: Vec<Expr>) -> Expr {
        debug_assert_eq!(parts.len(), args.len() + 1);
        let mut parts: Vec<String> = parts.iter().map(|p| p.to_string()).collect();
        if ty.is_float() {
            parts[0] = format!("fq_{}({}", ty.ident(), parts[0]);
            let last = parts.len() - 1;
            parts[last].push(')');
        }
        Expr {
            ty,
            node: Node::Op { parts, args },
        }
    }

    /// A constant of scalar type `s`.
    fn literal(&mut self, s: Scalar) -> String {
        match s {
            Scalar::I32 => {
                let v = *self.rng.pick(&[
                    0i64, 1, 2, 3, 5, 7, -1, -2, -8, 100, -100, 65535, 2147483647,
                ]);
                if v < 0 {
                    format!("({v}i)")
                } else {
                    format!("{v}i")
                }
            }
            Scalar::U32 => format!(
                "{}u",
                self.rng
                    .pick(&[0u64, 1, 2, 3, 4, 7, 9, 31, 32, 255, 65536, 4294967295])
            ),
            Scalar::F32 => lit_f32((self.rng.below(81) as i32 - 40) as f32 * 0.25),
            Scalar::Bool => if self.rng.chance(1, 2) {
                "true"
            } else {
                "false"
            }
            .into(),
        }
    }

    /// A scalar read at run time.
    fn runtime_scalar(&mut self, s: Scalar) -> Expr {
        let c = self.rng.below(INPUT_WORDS);
        let word = if self.in_main && self.rng.chance(1, 2) {
            format!("inp[(lid.x + {c}u) & 63u]")
        } else {
            format!("inp[{c}]")
        };
        let ty = Ty::S(s);
        if self.in_main && s == Scalar::U32 && self.rng.chance(1, 3) {
            let b = *self.rng.pick(&["lid.x", "gid.x", "wid.x"]);
            return Expr::leaf(ty, b, true);
        }
        let text = match s {
            Scalar::U32 => word,
            Scalar::I32 => format!("bitcast<i32>({word})"),
            Scalar::F32 => format!("fin({word})"),
            Scalar::Bool => format!("(({word} & {}u) == 0u)", 1 << self.rng.below(4)),
        };
        Expr::leaf(ty, text, true)
    }

    /// A value of `ty` read at run time (never a constant).
    fn runtime(&mut self, ty: Ty) -> Expr {
        match ty {
            Ty::S(s) => self.runtime_scalar(s),
            Ty::V(n, s) => {
                if self.rng.chance(1, 2) {
                    let a = self.runtime_scalar(s);
                    Self::op(ty, &[&format!("{}(", ty.wgsl()), ")"], vec![a])
                } else {
                    let args = (0..n).map(|_| self.runtime_scalar(s)).collect();
                    let mut parts = vec![format!("{}(", ty.wgsl())];
                    parts.extend((1..n).map(|_| ", ".to_string()));
                    parts.push(")".into());
                    let parts: Vec<&str> = parts.iter().map(String::as_str).collect();
                    Self::op(ty, &parts, args)
                }
            }
            Ty::M(n) => {
                let col = Ty::V(n, Scalar::F32);
                let args = (0..n).map(|_| self.runtime(col)).collect();
                self.compose(ty, args)
            }
        }
    }

    fn compose(&mut self, ty: Ty, args: Vec<Expr>) -> Expr {
        let mut parts = vec![format!("{}(", ty.wgsl())];
        parts.extend((1..args.len()).map(|_| ", ".to_string()));
        parts.push(")".into());
        let parts: Vec<&str> = parts.iter().map(String::as_str).collect();
        Self::op(ty, &parts, args)
    }

    /// A leaf of `ty`: a variable, an element or field, a constant or an
    /// input read.
    fn leaf(&mut self, ty: Ty) -> Expr {
        let mut reads: Vec<(String, bool)> = Vec::new();
        for v in self.vars() {
            match &v.kind {
                VarKind::Value(t) if *t == ty => reads.push((v.name.clone(), false)),
                VarKind::Array(t, _) if *t == ty => reads.push((v.name.clone(), true)),
                VarKind::Struct => {
                    for (f, ft) in [
                        ("a", Ty::S(Scalar::I32)),
                        ("b", Ty::V(3, Scalar::F32)),
                        ("c", Ty::S(Scalar::U32)),
                    ] {
                        if ft == ty {
                            reads.push((format!("{}.{f}", v.name), false));
                        }
                    }
                }
                _ => {}
            }
        }
        if ty == Ty::S(Scalar::U32) {
            reads.push(("pa".into(), true));
        }
        if ty == Ty::S(Scalar::I32) {
            reads.push(("ps.a".into(), false));
        }
        if !reads.is_empty() && self.rng.chance(3, 5) {
            let (name, array) = self.rng.pick(&reads).clone();
            if array {
                let len = if name == "pa" {
                    8
                } else {
                    self.array_len(&name)
                };
                if self.rng.chance(1, 2) {
                    let i = self.rng.below(len as usize);
                    return Expr::leaf(ty, format!("{name}[{i}]"), true);
                }
                let index = self.expr(Ty::S(Scalar::U32), 1);
                return Expr {
                    ty,
                    node: Node::Op {
                        parts: vec![format!("{name}[("), format!(") & {}u]", len - 1)],
                        args: vec![index],
                    },
                };
            }
            return Expr::leaf(ty, name, true);
        }
        match ty {
            Ty::S(s) if self.rng.chance(1, 3) => {
                let l = self.literal(s);
                Expr::leaf(ty, l, false)
            }
            _ => self.runtime(ty),
        }
    }

    fn array_len(&self, name: &str) -> u32 {
        self.vars()
            .find_map(|v| match v.kind {
                VarKind::Array(_, len) if v.name == name => Some(len),
                _ => None,
            })
            .unwrap_or(1)
    }

    /// An expression of `ty`, at most `depth` operations deep.
    fn expr(&mut self, ty: Ty, depth: usize) -> Expr {
        if depth == 0 || self.rng.chance(1, 4) {
            return self.leaf(ty);
        }
        for _ in 0..20 {
            if let Some(mut e) = self.try_op(ty, depth - 1) {
                if !e.runtime() {
                    if let Node::Op { args, .. } = &mut e.node {
                        let t = args[0].ty;
                        args[0] = self.runtime(t);
                    }
                }
                return e;
            }
        }
        self.leaf(ty)
    }

    fn try_op(&mut self, ty: Ty, d: usize) -> Option<Expr> {
        let n = ty.dims();
        let s = ty.scalar();
        let w = ty.wgsl();
        let splat = |v: &str| {
            if n == 1 || matches!(ty, Ty::M(_)) {
                v.to_string()
            } else {
                format!("{w}({v})")
            }
        };
        match (ty, self.rng.below(19)) {
            // Matrices.
            (Ty::M(m), c) => {
                let col = Ty::V(m, Scalar::F32);
                Some(match c % 6 {
                    0 => {
                        let op = *self.rng.pick(&[" + ", " - ", " * "]);
                        let (a, b) = (self.expr(ty, d), self.expr(ty, d));
                        Self::op(ty, &["(", op, ")"], vec![a, b])
                    }
                    1 => {
                        let (a, b) = (self.expr(ty, d), self.expr(Ty::S(Scalar::F32), d));
                        Self::op(ty, &["(", " * ", ")"], vec![a, b])
                    }
                    2 => {
                        let a = self.expr(ty, d);
                        Self::op(ty, &["transpose(", ")"], vec![a])
                    }
                    3 => self.call(ty, d)?,
                    _ => {
                        let args = (0..m).map(|_| self.expr(col, d)).collect();
                        self.compose(ty, args)
                    }
                })
            }
            (_, 0..=2) if s != Scalar::Bool => {
                let op = *self.rng.pick(&[" + ", " - ", " * "]);
                let (a, b) = (self.expr(ty, d), self.expr(ty, d));
                Some(Self::op(ty, &["(", op, ")"], vec![a, b]))
            }
            (_, 3) if ty.is_int() => {
                let f = format!("{}_{}(", self.rng.pick(&["div", "rem"]), ty.ident());
                let (a, b) = (self.expr(ty, d), self.expr(ty, d));
                Some(Self::op(ty, &[&f, ", ", ")"], vec![a, b]))
            }
            (_, 3) if s == Scalar::F32 => {
                let op = format!(
                    " {} {})",
                    self.rng.pick(&["/", "%"]),
                    self.rng.pick(&["2.0", "4.0", "0.5", "0.25", "8.0"])
                );
                let a = self.expr(ty, d);
                Some(Self::op(ty, &["(", &op], vec![a]))
            }
            (_, 4) if ty.is_int() => {
                if self.rng.chance(1, 4) {
                    let a = self.expr(ty, d);
                    return Some(Self::op(ty, &["(~", ")"], vec![a]));
                }
                let op = *self.rng.pick(&[" & ", " | ", " ^ "]);
                let (a, b) = (self.expr(ty, d), self.expr(ty, d));
                Some(Self::op(ty, &["(", op, ")"], vec![a, b]))
            }
            (_, 5) if ty.is_int() => {
                let op = *self.rng.pick(&[" << (", " >> ("]);
                let sh = Ty::of(n, Scalar::U32);
                let mask = if n == 1 {
                    " & 31u))".to_string()
                } else {
                    format!(" & {}(31u)))", sh.wgsl())
                };
                let (a, b) = (self.expr(ty, d), self.expr(sh, d));
                Some(Self::op(ty, &["(", op, &mask], vec![a, b]))
            }
            (_, 6) if matches!(s, Scalar::I32 | Scalar::F32) => {
                let f = *self.rng.pick(&["(-", "abs("]);
                let a = self.expr(ty, d);
                Some(Self::op(ty, &[f, ")"], vec![a]))
            }
            (_, 7) if s != Scalar::Bool => {
                let f = *self.rng.pick(&["min(", "max("]);
                let (a, b) = (self.expr(ty, d), self.expr(ty, d));
                Some(Self::op(ty, &[f, ", ", ")"], vec![a, b]))
            }
            (_, 8) if s != Scalar::Bool => {
                let mut lo = self.literal(s);
                let mut hi = self.literal(s);
                let val = |t: &str| -> f64 {
                    t.trim_matches(|c| c == '(' || c == ')' || c == 'i' || c == 'u')
                        .parse()
                        .unwrap_or(0.0)
                };
                if val(&lo) > val(&hi) {
                    std::mem::swap(&mut lo, &mut hi);
                }
                let a = self.expr(ty, d);
                let tail = format!(", {}, {})", splat(&lo), splat(&hi));
                Some(Self::op(ty, &["clamp(", &tail], vec![a]))
            }
            (_, 9) if s == Scalar::F32 => {
                let f = *self.rng.pick(&[
                    "floor(",
                    "ceil(",
                    "round(",
                    "trunc(",
                    "fract(",
                    "sign(",
                    "saturate(",
                ]);
                let a = self.expr(ty, d);
                Some(Self::op(ty, &[f, ")"], vec![a]))
            }
            (_, 9) if ty.is_int() => {
                let mut fs = vec![
                    "countOneBits(",
                    "countLeadingZeros(",
                    "countTrailingZeros(",
                    "reverseBits(",
                    "firstLeadingBit(",
                    "firstTrailingBit(",
                ];
                if s == Scalar::I32 {
                    fs.push("sign(");
                }
                let f = *self.rng.pick(&fs);
                let a = self.expr(ty, d);
                Some(Self::op(ty, &[f, ")"], vec![a]))
            }
            (_, 10) if s == Scalar::F32 => Some(match self.rng.below(3) {
                0 => {
                    let (a, b, c) = (self.expr(ty, d), self.expr(ty, d), self.expr(ty, d));
                    Self::op(ty, &["mix(", ", ", ", ", ")"], vec![a, b, c])
                }
                1 => {
                    let (a, b, c) = (self.expr(ty, d), self.expr(ty, d), self.expr(ty, d));
                    Self::op(ty, &["fma(", ", ", ", ", ")"], vec![a, b, c])
                }
                _ => {
                    let (a, b) = (self.expr(ty, d), self.expr(ty, d));
                    Self::op(ty, &["step(", ", ", ")"], vec![a, b])
                }
            }),
            (_, 10) if ty.is_int() => {
                let o = self.rng.below(33) as u32;
                let c = self.rng.below(33 - o as usize) as u32;
                if self.rng.chance(1, 2) {
                    let a = self.expr(ty, d);
                    let tail = format!(", {o}u, {c}u)");
                    Some(Self::op(ty, &["extractBits(", &tail], vec![a]))
                } else {
                    let (a, b) = (self.expr(ty, d), self.expr(ty, d));
                    let tail = format!(", {o}u, {c}u)");
                    Some(Self::op(ty, &["insertBits(", ", ", &tail], vec![a, b]))
                }
            }
            (_, 11) => {
                let cond = if n > 1 && self.rng.chance(1, 2) {
                    Ty::V(n, Scalar::Bool)
                } else {
                    Ty::S(Scalar::Bool)
                };
                let (a, b, c) = (self.expr(ty, d), self.expr(ty, d), self.expr(cond, d));
                Some(Self::op(ty, &["select(", ", ", ", ", ")"], vec![a, b, c]))
            }
            (_, 12) => {
                let from = loop {
                    let f = self.scalar();
                    if f != s {
                        break f;
                    }
                };
                let ft = Ty::of(n, from);
                let a = self.expr(ft, d);
                let open = format!("{w}(");
                let parts: [String; 2] = match (s, from) {
                    (Scalar::F32, Scalar::I32) => [format!("{w}(("), ") % 1024i)".into()],
                    (Scalar::F32, Scalar::U32) => [format!("{w}(("), ") % 1024u)".into()],
                    (Scalar::U32, Scalar::F32) => {
                        let zero = if n == 1 {
                            "0.0".to_string()
                        } else {
                            format!("{}(0.0)", ft.wgsl())
                        };
                        [format!("{w}(max("), format!(", {zero}))")]
                    }
                    _ => [open, ")".into()],
                };
                Some(Self::op(ty, &[&parts[0], &parts[1]], vec![a]))
            }
            (_, 13) => {
                let m = 2 + self.rng.below(3) as u8;
                let letters = ["x", "y", "z", "w"];
                let sw: String = (0..n)
                    .map(|_| letters[self.rng.below(m as usize)])
                    .collect();
                let a = self.expr(Ty::V(m, s), d);
                Some(Self::op(ty, &["(", &format!(").{sw}")], vec![a]))
            }
            (Ty::V(..), 14) => {
                // Split n components into parts of 1 to n - 1.
                let mut parts = Vec::new();
                let mut left = n;
                while left > 0 {
                    let k = 1 + self.rng.below(left.min(n - 1).max(1) as usize) as u8;
                    parts.push(k);
                    left -= k;
                }
                let args = parts.iter().map(|&k| self.expr(Ty::of(k, s), d)).collect();
                Some(self.compose(ty, args))
            }
            // naga's WGSL front end takes `dot` of float vectors only.
            (Ty::S(Scalar::F32), 15) => {
                let m = 2 + self.rng.below(3) as u8;
                let vt = Ty::V(m, s);
                let (a, b) = (self.expr(vt, d), self.expr(vt, d));
                Some(Self::op(ty, &["dot(", ", ", ")"], vec![a, b]))
            }
            (Ty::V(3, Scalar::F32), 15) => {
                let (a, b) = (self.expr(ty, d), self.expr(ty, d));
                Some(Self::op(ty, &["cross(", ", ", ")"], vec![a, b]))
            }
            (Ty::S(Scalar::F32), 16) => {
                let m = 2 + self.rng.below(3) as u8;
                let a = self.expr(Ty::M(m), d);
                let tail = format!(
                    ")[{}][{}]",
                    self.rng.below(m as usize),
                    self.rng.below(m as usize)
                );
                Some(Self::op(ty, &["(", &tail], vec![a]))
            }
            (Ty::V(m, Scalar::F32), 16) => Some(match self.rng.below(3) {
                0 => {
                    let (a, b) = (self.expr(Ty::M(m), d), self.expr(ty, d));
                    Self::op(ty, &["(", " * ", ")"], vec![a, b])
                }
                1 => {
                    let (a, b) = (self.expr(ty, d), self.expr(Ty::M(m), d));
                    Self::op(ty, &["(", " * ", ")"], vec![a, b])
                }
                _ => {
                    let a = self.expr(Ty::M(m), d);
                    let tail = format!(")[{}]", self.rng.below(m as usize));
                    Self::op(ty, &["(", &tail], vec![a])
                }
            }),
            (_, 17) => self.call(ty, d),
            (Ty::S(Scalar::Bool), c) => Some(match c % 5 {
                0 | 1 => {
                    let t = Ty::S(*self.rng.pick(&[Scalar::I32, Scalar::U32, Scalar::F32]));
                    let op = *self
                        .rng
                        .pick(&[" < ", " <= ", " > ", " >= ", " == ", " != "]);
                    let (a, b) = (self.expr(t, d), self.expr(t, d));
                    Self::op(ty, &["(", op, ")"], vec![a, b])
                }
                2 => {
                    let op = *self.rng.pick(&[" && ", " || ", " == ", " != "]);
                    let (a, b) = (self.expr(ty, d), self.expr(ty, d));
                    Self::op(ty, &["(", op, ")"], vec![a, b])
                }
                3 => {
                    let a = self.expr(ty, d);
                    Self::op(ty, &["(!", ")"], vec![a])
                }
                _ => {
                    let f = *self.rng.pick(&["all(", "any("]);
                    let vt = Ty::V(2 + self.rng.below(3) as u8, Scalar::Bool);
                    let a = self.expr(vt, d);
                    Self::op(ty, &[f, ")"], vec![a])
                }
            }),
            (Ty::V(m, Scalar::Bool), c) => Some(match c % 3 {
                0 => {
                    let t = Ty::V(m, *self.rng.pick(&[Scalar::I32, Scalar::U32, Scalar::F32]));
                    let op = *self
                        .rng
                        .pick(&[" < ", " <= ", " > ", " >= ", " == ", " != "]);
                    let (a, b) = (self.expr(t, d), self.expr(t, d));
                    Self::op(ty, &["(", op, ")"], vec![a, b])
                }
                1 => {
                    let op = *self.rng.pick(&[" & ", " | ", " == ", " != "]);
                    let (a, b) = (self.expr(ty, d), self.expr(ty, d));
                    Self::op(ty, &["(", op, ")"], vec![a, b])
                }
                _ => {
                    let a = self.expr(ty, d);
                    Self::op(ty, &["(!", ")"], vec![a])
                }
            }),
            _ => None,
        }
    }

    /// A call of an earlier helper returning `ty`.
    fn call(&mut self, ty: Ty, d: usize) -> Option<Expr> {
        let options: Vec<usize> = (0..self.callable)
            .filter(|&h| self.helpers[h].ret == ty)
            .collect();
        if options.is_empty() {
            return None;
        }
        let h = *self.rng.pick(&options);
        let params: Vec<Ty> = self.helpers[h].params.iter().map(|p| p.1).collect();
        let args: Vec<Expr> = params.iter().map(|&t| self.expr(t, d)).collect();
        let mut parts = vec![format!("{}(", self.helpers[h].name)];
        parts.extend((1..args.len()).map(|_| ", ".to_string()));
        parts.push(")".into());
        // A call's result is already exact (its return is wrapped): no fq.
        Some(Expr {
            ty,
            node: Node::Op { parts, args },
        })
    }

    fn output(&mut self, expr: Expr, body: &mut Vec<Stmt>) {
        if self.slots.len() as u32 >= MAX_SLOTS || !self.in_main {
            return;
        }
        let slot = self.slots.len() as u32;
        self.slots.push(if expr.ty.is_float() {
            SlotKind::Float
        } else {
            SlotKind::Int
        });
        body.push(Stmt::Output { slot, expr });
    }

    /// Output statements for every component of `v`.
    fn output_var(&mut self, v: &Var, body: &mut Vec<Stmt>) {
        let comps = |ty: Ty| -> Vec<(String, Ty)> {
            let letters = ["x", "y", "z", "w"];
            match ty {
                Ty::S(_) => vec![(String::new(), ty)],
                Ty::V(n, s) => (0..n as usize)
                    .map(|i| (format!(".{}", letters[i]), Ty::S(s)))
                    .collect(),
                Ty::M(n) => (0..n)
                    .flat_map(|c| (0..n).map(move |r| (format!("[{c}][{r}]"), Ty::S(Scalar::F32))))
                    .collect(),
            }
        };
        let mut reads = Vec::new();
        match &v.kind {
            VarKind::Value(t) => {
                for (suffix, st) in comps(*t) {
                    reads.push((format!("{}{suffix}", v.name), st));
                }
            }
            VarKind::Array(t, len) => {
                for i in 0..*len {
                    for (suffix, st) in comps(*t) {
                        reads.push((format!("{}[{i}]{suffix}", v.name), st));
                    }
                }
            }
            VarKind::Struct => {
                reads.push((format!("{}.a", v.name), Ty::S(Scalar::I32)));
                for c in ["x", "y", "z"] {
                    reads.push((format!("{}.b.{c}", v.name), Ty::S(Scalar::F32)));
                }
                reads.push((format!("{}.c", v.name), Ty::S(Scalar::U32)));
            }
        }
        for (text, ty) in reads {
            self.output(Expr::leaf(ty, text, true), body);
        }
    }

    /// The statements of a function body (1 to `len`) in the scope that is
    /// open, so that what they declare stays visible after them.
    fn top_level(&mut self, depth: usize, len: usize) -> Vec<Stmt> {
        let mut body = Vec::new();
        for _ in 0..1 + self.rng.below(len) {
            if self.stmts >= STMT_BUDGET {
                break;
            }
            self.stmts += 1;
            self.stmt(depth, &mut body);
        }
        body
    }

    /// A statement list of up to `len` statements, nested at most `depth`.
    fn block(&mut self, depth: usize, len: usize) -> Vec<Stmt> {
        self.scopes.push(Vec::new());
        let mut body = Vec::new();
        let n = 1 + self.rng.below(len);
        for _ in 0..n {
            if self.stmts >= STMT_BUDGET {
                break;
            }
            self.stmts += 1;
            self.stmt(depth, &mut body);
        }
        self.scopes.pop();
        body
    }

    fn stmt(&mut self, depth: usize, body: &mut Vec<Stmt>) {
        let top = self.in_main && self.scopes.len() == 1;
        let ed = 1 + self.rng.below(3);
        match self.rng.below(16) {
            0..=2 => {
                let ty = self.ty();
                let init = self.expr(ty, ed);
                let name = self.name("v");
                let mutable = self.rng.chance(1, 2);
                self.declare(name.clone(), VarKind::Value(ty), mutable);
                body.push(if mutable {
                    Stmt::Var { name, init }
                } else {
                    Stmt::Let { name, init }
                });
            }
            3..=4 => {
                // An assignment to a mutable variable, element or field.
                let targets: Vec<Var> = self.vars().filter(|v| v.mutable).cloned().collect();
                if targets.is_empty() {
                    return self.stmt(depth, body);
                }
                let v = self.rng.pick(&targets).clone();
                let (lhs, ty) = match v.kind {
                    VarKind::Value(t @ Ty::V(n, s)) if self.rng.chance(1, 3) => {
                        let c = ["x", "y", "z", "w"][self.rng.below(n as usize)];
                        let _ = t;
                        (
                            Expr::leaf(Ty::S(s), format!("{}.{c}", v.name), true),
                            Ty::S(s),
                        )
                    }
                    VarKind::Value(t) => (Expr::leaf(t, v.name.clone(), true), t),
                    VarKind::Array(t, len) => {
                        let index = self.expr(Ty::S(Scalar::U32), 1);
                        (
                            Expr {
                                ty: t,
                                node: Node::Op {
                                    parts: vec![
                                        format!("{}[(", v.name),
                                        format!(") & {}u]", len - 1),
                                    ],
                                    args: vec![index],
                                },
                            },
                            t,
                        )
                    }
                    VarKind::Struct => {
                        let (f, t) = *self.rng.pick(&[
                            ("a", Ty::S(Scalar::I32)),
                            ("b", Ty::V(3, Scalar::F32)),
                            ("c", Ty::S(Scalar::U32)),
                        ]);
                        (Expr::leaf(t, format!("{}.{f}", v.name), true), t)
                    }
                };
                let rhs = self.expr(ty, ed);
                body.push(Stmt::Assign { lhs, rhs });
            }
            5 if depth > 0 => {
                let cond = self.expr(Ty::S(Scalar::Bool), ed);
                let then = self.block(depth - 1, 4);
                let els = if self.rng.chance(1, 2) {
                    self.block(depth - 1, 3)
                } else {
                    Vec::new()
                };
                body.push(Stmt::If { cond, then, els });
            }
            6 if depth > 0 => {
                let s = *self.rng.pick(&[Scalar::I32, Scalar::U32]);
                let sel = self.expr(Ty::S(s), ed);
                let mut used = Vec::new();
                let mut cases = Vec::new();
                for _ in 0..1 + self.rng.below(3) {
                    let mut values = Vec::new();
                    for _ in 0..1 + self.rng.below(2) {
                        let v = self.rng.below(8) as u32;
                        if !used.contains(&v) {
                            used.push(v);
                            values.push(v);
                        }
                    }
                    if !values.is_empty() {
                        let b = self.block(depth - 1, 3);
                        cases.push((values, b));
                    }
                }
                let default = self.block(depth - 1, 2);
                body.push(Stmt::Switch {
                    sel,
                    cases,
                    default,
                });
            }
            7 | 8 if depth > 0 => {
                let name = self.name("c");
                let count = 1 + self.rng.below(4) as u32;
                self.scopes.push(vec![Var {
                    name: name.clone(),
                    kind: VarKind::Value(Ty::S(Scalar::U32)),
                    mutable: false,
                }]);
                let b = self.block(depth - 1, 4);
                self.scopes.pop();
                body.push(if self.rng.chance(1, 2) {
                    Stmt::For {
                        name,
                        count,
                        body: b,
                    }
                } else {
                    Stmt::Loop {
                        name,
                        count,
                        body: b,
                    }
                });
            }
            9 => {
                let elem = self.ty();
                let len = *self.rng.pick(&[2u32, 4, 8]);
                let name = self.name("a");
                self.declare(name.clone(), VarKind::Array(elem, len), true);
                body.push(Stmt::Array { name, elem, len });
            }
            10 => {
                let name = self.name("s");
                self.declare(name.clone(), VarKind::Struct, true);
                body.push(Stmt::Struct { name });
            }
            11 if top => {
                let value = self.expr(Ty::S(Scalar::U32), ed);
                let name = self.name("w");
                let offset = self.rng.below(64) as u32;
                self.declare(name.clone(), VarKind::Value(Ty::S(Scalar::U32)), false);
                body.push(Stmt::Shared {
                    name,
                    value,
                    offset,
                });
            }
            12 if self.in_main => {
                let value = self.expr(Ty::S(Scalar::U32), ed);
                body.push(Stmt::Atomic {
                    workgroup: self.rng.chance(1, 2),
                    index: self.rng.below(ATOMICS as usize) as u32,
                    value,
                });
            }
            13 if self.in_main && self.slots.len() as u32 + 4 <= MAX_SLOTS => {
                let builtin = *self.rng.pick(&self.sinks.clone());
                let f = Ty::S(Scalar::F32);
                let args = [self.expr(f, ed), self.expr(f, ed), self.expr(f, ed)];
                let slot = self.slots.len() as u32;
                self.slots.extend([SlotKind::Float; 3]);
                self.slots.push(SlotKind::Builtin(builtin));
                body.push(Stmt::Sink {
                    slot,
                    builtin,
                    args,
                });
            }
            14 if !self.in_main => {
                // Private writes only from the entry point (helpers stay pure).
                self.stmt(depth, body)
            }
            14 => {
                let (lhs, ty) = if self.rng.chance(1, 2) {
                    let index = self.expr(Ty::S(Scalar::U32), 1);
                    (
                        Expr {
                            ty: Ty::S(Scalar::U32),
                            node: Node::Op {
                                parts: vec!["pa[(".into(), ") & 7u]".into()],
                                args: vec![index],
                            },
                        },
                        Ty::S(Scalar::U32),
                    )
                } else {
                    (
                        Expr::leaf(Ty::S(Scalar::I32), "ps.a", true),
                        Ty::S(Scalar::I32),
                    )
                };
                let rhs = self.expr(ty, ed);
                body.push(Stmt::Assign { lhs, rhs });
            }
            _ => {
                if self.in_main {
                    let ty = self.ty();
                    let e = self.expr(ty, ed);
                    let e = match ty {
                        Ty::S(_) => e,
                        Ty::V(n, s) => {
                            let c = ["x", "y", "z", "w"][self.rng.below(n as usize)];
                            Expr {
                                ty: Ty::S(s),
                                node: Node::Op {
                                    parts: vec!["(".into(), format!(").{c}")],
                                    args: vec![e],
                                },
                            }
                        }
                        Ty::M(n) => Expr {
                            ty: Ty::S(Scalar::F32),
                            node: Node::Op {
                                parts: vec![
                                    "(".into(),
                                    format!(
                                        ")[{}][{}]",
                                        self.rng.below(n as usize),
                                        self.rng.below(n as usize)
                                    ),
                                ],
                                args: vec![e],
                            },
                        },
                    };
                    self.output(e, body);
                } else {
                    self.stmt(depth, body)
                }
            }
        }
    }
}
