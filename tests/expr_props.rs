//! Property test: random integer, float and boolean WGSL expressions,
//! compiled and run by wgsim, equal a Rust evaluation of the same WGSL
//! semantics (wrapping arithmetic, `x / 0 == x`, `x % 0 == 0`,
//! `i32::MIN / -1`, shifts modulo 32, clamping float-to-int conversion,
//! correctly rounded float operations), in every lane, at warp widths 1 and 32.

use proptest::prelude::*;
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::compute::{dispatch, Buffer, ComputeOptions};

#[derive(Clone, Copy, Debug, PartialEq)]
enum Ty {
    I32,
    U32,
    F32,
    Bool,
}

/// A typed expression; `text` is its WGSL, `eval` computes it from the
/// invocation's inputs (8 words: i0..i2 as i32, u0..u2 as u32, f0, f1 as f32).
#[derive(Clone, Debug)]
enum E {
    Input(Ty, usize),
    Lit(Ty, u32),
    Bin(&'static str, Ty, Box<E>, Box<E>),
    Un(&'static str, Ty, Box<E>),
    Select(Ty, Box<E>, Box<E>, Box<E>),
    Call3(&'static str, Ty, Box<E>, Box<E>, Box<E>),
}

fn ty_name(t: Ty) -> &'static str {
    match t {
        Ty::I32 => "i32",
        Ty::U32 => "u32",
        Ty::F32 => "f32",
        Ty::Bool => "bool",
    }
}

impl E {
    fn ty(&self) -> Ty {
        match self {
            E::Input(t, _) | E::Lit(t, _) | E::Bin(_, t, ..) | E::Un(_, t, _) => *t,
            E::Select(t, ..) | E::Call3(_, t, ..) => *t,
        }
    }

    fn text(&self) -> String {
        match self {
            E::Input(Ty::I32, k) => format!("i{k}"),
            E::Input(Ty::U32, k) => format!("u{k}"),
            E::Input(Ty::F32, k) => format!("f{k}"),
            E::Input(Ty::Bool, k) => format!("(u{k} > 100u)"),
            // Literals are combined with a run-time zero so that naga never
            // evaluates a subexpression at shader-creation time (where, say,
            // `1 / 0` is an error rather than WGSL's run-time `1`).
            E::Lit(Ty::I32, v) => format!("(i32({}) + zi)", *v as i32),
            E::Lit(Ty::U32, v) => format!("({v}u + zu)"),
            E::Lit(Ty::F32, v) => format!("bitcast<f32>({v}u + zu)"),
            E::Lit(Ty::Bool, v) => {
                if *v != 0 {
                    "(zu == 0u)".into()
                } else {
                    "(zu != 0u)".into()
                }
            }
            E::Bin(op, _, a, b) if op.chars().all(|c| c.is_alphabetic()) => {
                format!("{op}({}, {})", a.text(), b.text())
            }
            E::Bin(op, _, a, b) => format!("({} {op} {})", a.text(), b.text()),
            E::Un(op, t, a) if *op == "conv" => format!("{}({})", ty_name(*t), a.text()),
            E::Un(op, _, a) if op.chars().all(|c| c.is_alphabetic()) => {
                format!("{op}({})", a.text())
            }
            E::Un(op, _, a) => format!("({op}{})", a.text()),
            E::Select(_, c, t, f) => format!("select({}, {}, {})", f.text(), t.text(), c.text()),
            E::Call3(f, _, a, b, c) => format!("{f}({}, {}, {})", a.text(), b.text(), c.text()),
        }
    }
}

/// Values as raw bits.
fn eval(e: &E, input: &[u32; 8]) -> u32 {
    let fl = f32::from_bits;
    match e {
        E::Input(Ty::I32, k) => input[*k],
        E::Input(Ty::U32, k) => input[3 + k],
        E::Input(Ty::F32, k) => input[6 + k],
        E::Input(Ty::Bool, k) => (input[3 + k] > 100) as u32,
        E::Lit(_, v) => *v,
        E::Bin(op, _, a, b) => {
            let (x, y, at) = (eval(a, input), eval(b, input), a.ty());
            let (xi, yi) = (x as i32, y as i32);
            match (*op, at) {
                ("+", Ty::F32) => (fl(x) + fl(y)).to_bits(),
                ("-", Ty::F32) => (fl(x) - fl(y)).to_bits(),
                ("*", Ty::F32) => (fl(x) * fl(y)).to_bits(),
                ("/", Ty::F32) => (fl(x) / fl(y)).to_bits(),
                ("min", Ty::F32) => fl(x).min(fl(y)).to_bits(),
                ("max", Ty::F32) => fl(x).max(fl(y)).to_bits(),
                ("<", Ty::F32) => (fl(x) < fl(y)) as u32,
                ("<=", Ty::F32) => (fl(x) <= fl(y)) as u32,
                (">", Ty::F32) => (fl(x) > fl(y)) as u32,
                ("==", Ty::F32) => (fl(x) == fl(y)) as u32,
                ("!=", Ty::F32) => (fl(x) != fl(y)) as u32,
                ("+", _) => x.wrapping_add(y),
                ("-", _) => x.wrapping_sub(y),
                ("*", _) => x.wrapping_mul(y),
                ("/", Ty::I32) => {
                    if yi == 0 || (xi == i32::MIN && yi == -1) {
                        x
                    } else {
                        (xi / yi) as u32
                    }
                }
                ("%", Ty::I32) => {
                    if yi == 0 || (xi == i32::MIN && yi == -1) {
                        0
                    } else {
                        (xi % yi) as u32
                    }
                }
                ("/", _) => x.checked_div(y).unwrap_or(x), // x / 0 == x
                ("%", _) => {
                    if y == 0 {
                        0
                    } else {
                        x % y
                    }
                }
                ("&", _) => x & y,
                ("|", _) => x | y,
                ("^", _) => x ^ y,
                ("<<", _) => x << (y % 32),
                (">>", Ty::I32) => (xi >> (y % 32)) as u32,
                (">>", _) => x >> (y % 32),
                ("min", Ty::I32) => xi.min(yi) as u32,
                ("max", Ty::I32) => xi.max(yi) as u32,
                ("min", _) => x.min(y),
                ("max", _) => x.max(y),
                ("<", Ty::I32) => (xi < yi) as u32,
                ("<=", Ty::I32) => (xi <= yi) as u32,
                (">", Ty::I32) => (xi > yi) as u32,
                ("<", _) => (x < y) as u32,
                ("<=", _) => (x <= y) as u32,
                (">", _) => (x > y) as u32,
                ("==", _) => (x == y) as u32,
                ("!=", _) => (x != y) as u32,
                ("&&", _) => x & y,
                ("||", _) => x | y,
                _ => unreachable!("{op}"),
            }
        }
        E::Un(op, t, a) => {
            let (x, at) = (eval(a, input), a.ty());
            match (*op, at, *t) {
                ("-", Ty::F32, _) => (-fl(x)).to_bits(),
                ("-", _, _) => x.wrapping_neg(),
                ("~", _, _) => !x,
                ("!", _, _) => x ^ 1,
                ("abs", Ty::F32, _) => fl(x).abs().to_bits(),
                ("abs", Ty::I32, _) => (x as i32).wrapping_abs() as u32,
                ("abs", _, _) => x,
                ("floor", ..) => fl(x).floor().to_bits(),
                ("ceil", ..) => fl(x).ceil().to_bits(),
                ("trunc", ..) => fl(x).trunc().to_bits(),
                ("round", ..) => fl(x).round_ties_even().to_bits(),
                ("sqrt", ..) => fl(x).sqrt().to_bits(),
                ("countOneBits", ..) => x.count_ones(),
                ("reverseBits", ..) => x.reverse_bits(),
                ("countLeadingZeros", ..) => x.leading_zeros(),
                ("countTrailingZeros", ..) => x.trailing_zeros(),
                ("firstTrailingBit", ..) => {
                    if x == 0 {
                        !0
                    } else {
                        x.trailing_zeros()
                    }
                }
                ("firstLeadingBit", Ty::U32, _) => {
                    if x == 0 {
                        !0
                    } else {
                        31 - x.leading_zeros()
                    }
                }
                ("firstLeadingBit", Ty::I32, _) => {
                    let y = if (x as i32) < 0 { !x } else { x };
                    if y == 0 {
                        !0
                    } else {
                        31 - y.leading_zeros()
                    }
                }
                ("conv", Ty::F32, Ty::I32) => {
                    let v = fl(x);
                    if v.is_nan() {
                        0
                    } else {
                        v.clamp(-2147483648.0, 2147483520.0) as i32 as u32
                    }
                }
                ("conv", Ty::F32, Ty::U32) => {
                    let v = fl(x);
                    if v.is_nan() {
                        0
                    } else {
                        v.clamp(0.0, 4294967040.0) as u32
                    }
                }
                ("conv", Ty::I32, Ty::F32) => (x as i32 as f32).to_bits(),
                ("conv", Ty::U32, Ty::F32) => (x as f32).to_bits(),
                ("conv", Ty::Bool, Ty::F32) => {
                    if x != 0 {
                        1.0f32.to_bits()
                    } else {
                        0
                    }
                }
                ("conv", Ty::Bool, _) => x,
                ("conv", _, Ty::Bool) if at == Ty::F32 => (fl(x) != 0.0) as u32,
                ("conv", _, Ty::Bool) => (x != 0) as u32,
                ("conv", _, _) => x, // i32 <-> u32 keeps the bits
                _ => unreachable!("{op} {at:?} -> {t:?}"),
            }
        }
        E::Select(_, c, t, f) => {
            if eval(c, input) != 0 {
                eval(t, input)
            } else {
                eval(f, input)
            }
        }
        E::Call3(f, t, a, b, c) => {
            let (x, y, z) = (eval(a, input), eval(b, input), eval(c, input));
            match (*f, *t) {
                ("clamp", Ty::F32) => fl(x).max(fl(y)).min(fl(z)).to_bits(),
                ("clamp", Ty::I32) => (x as i32).max(y as i32).min(z as i32) as u32,
                ("clamp", _) => x.max(y).min(z),
                ("extractBits", ty) => {
                    let o = y.min(32);
                    let c = z.min(32 - o);
                    if c == 0 {
                        0
                    } else {
                        let field = ((x as u64 >> o) & ((1u64 << c) - 1)) as u32;
                        if ty == Ty::I32 && c < 32 && field >> (c - 1) & 1 != 0 {
                            field | !(((1u64 << c) - 1) as u32)
                        } else {
                            field
                        }
                    }
                }
                _ => unreachable!("{f}"),
            }
        }
    }
}

fn leaf(t: Ty) -> BoxedStrategy<E> {
    let lit = match t {
        Ty::F32 => prop_oneof![
            (-1000.0f32..1000.0).prop_map(f32::to_bits),
            prop::sample::select(vec![0.0f32, -0.0, 0.5, 1.0, 1e30, -1e-30, 3e9, -3e9, 1e-40])
                .prop_map(f32::to_bits),
        ]
        .boxed(),
        Ty::Bool => (0u32..2).boxed(),
        Ty::I32 => (-100i32..100).prop_map(|v| v as u32).boxed(),
        Ty::U32 => prop_oneof![0u32..100, Just(31u32), Just(32u32), Just(u32::MAX)].boxed(),
    };
    let input = match t {
        Ty::F32 => (0usize..2).boxed(),
        _ => (0usize..3).boxed(),
    };
    prop_oneof![
        3 => input.prop_map(move |k| E::Input(t, k)),
        1 => lit.prop_map(move |v| E::Lit(t, v)),
    ]
    .boxed()
}

fn expr(t: Ty, depth: u32) -> BoxedStrategy<E> {
    if depth == 0 {
        return leaf(t);
    }
    let sub = move |t2: Ty| expr(t2, depth - 1);
    let bin = |ops: Vec<&'static str>, arg: Ty, result: Ty| {
        (prop::sample::select(ops), sub(arg), sub(arg))
            .prop_map(move |(op, a, b)| E::Bin(op, result, a.into(), b.into()))
            .boxed()
    };
    let un = |ops: Vec<&'static str>, arg: Ty, result: Ty| {
        (prop::sample::select(ops), sub(arg))
            .prop_map(move |(op, a)| E::Un(op, result, a.into()))
            .boxed()
    };
    let select = (sub(Ty::Bool), sub(t), sub(t))
        .prop_map(move |(c, a, b)| E::Select(t, c.into(), a.into(), b.into()))
        .boxed();
    let mut choices: Vec<BoxedStrategy<E>> = vec![leaf(t), select];
    match t {
        Ty::I32 | Ty::U32 => {
            let other = if t == Ty::I32 { Ty::U32 } else { Ty::I32 };
            choices.push(bin(
                vec!["+", "-", "*", "/", "%", "&", "|", "^", "min", "max"],
                t,
                t,
            ));
            choices.push(
                (prop::sample::select(vec!["<<", ">>"]), sub(t), sub(Ty::U32))
                    .prop_map(move |(op, a, b)| E::Bin(op, t, a.into(), b.into()))
                    .boxed(),
            );
            let mut unary = vec![
                "~",
                "abs",
                "countOneBits",
                "reverseBits",
                "firstLeadingBit",
                "firstTrailingBit",
                "countLeadingZeros",
                "countTrailingZeros",
            ];
            if t == Ty::I32 {
                unary.push("-"); // WGSL has no unary minus for u32
            }
            choices.push(un(unary, t, t));
            choices.push(un(vec!["conv"], other, t));
            choices.push(un(vec!["conv"], Ty::F32, t));
            choices.push(un(vec!["conv"], Ty::Bool, t));
            choices.push(
                (sub(t), sub(t), sub(t))
                    .prop_map(move |(a, b, c)| E::Call3("clamp", t, a.into(), b.into(), c.into()))
                    .boxed(),
            );
            choices.push(
                (sub(t), sub(Ty::U32), sub(Ty::U32))
                    .prop_map(move |(a, b, c)| {
                        E::Call3("extractBits", t, a.into(), b.into(), c.into())
                    })
                    .boxed(),
            );
        }
        Ty::F32 => {
            choices.push(bin(vec!["+", "-", "*", "/", "min", "max"], t, t));
            choices.push(un(
                vec!["-", "abs", "floor", "ceil", "trunc", "round", "sqrt"],
                t,
                t,
            ));
            choices.push(un(vec!["conv"], Ty::I32, t));
            choices.push(un(vec!["conv"], Ty::U32, t));
            choices.push(un(vec!["conv"], Ty::Bool, t));
            choices.push(
                (sub(t), sub(t), sub(t))
                    .prop_map(move |(a, b, c)| E::Call3("clamp", t, a.into(), b.into(), c.into()))
                    .boxed(),
            );
        }
        Ty::Bool => {
            choices.push(bin(vec!["&&", "||", "==", "!="], Ty::Bool, Ty::Bool));
            for arg in [Ty::I32, Ty::U32, Ty::F32] {
                choices.push(bin(vec!["<", "<=", ">", "==", "!="], arg, Ty::Bool));
            }
            choices.push(un(vec!["!"], Ty::Bool, Ty::Bool));
            choices.push(un(vec!["conv"], Ty::U32, Ty::Bool));
            choices.push(un(vec!["conv"], Ty::F32, Ty::Bool));
        }
    }
    proptest::strategy::Union::new(choices).boxed()
}

fn shader(exprs: &[E]) -> String {
    let mut s = String::from(
        "@group(0) @binding(0) var<storage, read> inputs: array<u32>;\n\
         @group(0) @binding(1) var<storage, read_write> out: array<u32>;\n\
         @compute @workgroup_size(16)\n\
         fn main(@builtin(global_invocation_id) id: vec3<u32>) {\n\
         let base = id.x * 8u;\n\
         let zu = inputs[0] * 0u; let zi = bitcast<i32>(zu);\n\
         let i0 = bitcast<i32>(inputs[base]); let i1 = bitcast<i32>(inputs[base + 1u]); let i2 = bitcast<i32>(inputs[base + 2u]);\n\
         let u0 = inputs[base + 3u]; let u1 = inputs[base + 4u]; let u2 = inputs[base + 5u];\n\
         let f0 = bitcast<f32>(inputs[base + 6u]); let f1 = bitcast<f32>(inputs[base + 7u]);\n",
    );
    for (k, e) in exprs.iter().enumerate() {
        let value = match e.ty() {
            Ty::Bool => format!("select(0u, 1u, {})", e.text()),
            _ => format!("bitcast<u32>({})", e.text()),
        };
        s += &format!("out[id.x * {n}u + {k}u] = {value};\n", n = exprs.len());
    }
    s += "}\n";
    s
}

fn input_word() -> impl Strategy<Value = u32> {
    prop_oneof![
        1 => any::<u32>(),
        2 => prop::sample::select(vec![0u32, 1, 2, 31, 32, 33, u32::MAX, 0x8000_0000, 0x7fff_ffff]),
        1 => (-1e6f32..1e6).prop_map(f32::to_bits),
    ]
}

fn same(a: u32, b: u32) -> bool {
    a == b || (f32::from_bits(a).is_nan() && f32::from_bits(b).is_nan())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn expressions_match_wgsl_semantics(
        exprs in prop::collection::vec(
            prop_oneof![expr(Ty::I32, 3), expr(Ty::U32, 3), expr(Ty::F32, 3), expr(Ty::Bool, 3)],
            1..6,
        ),
        inputs in prop::collection::vec(input_word(), 16 * 8),
    ) {
        let source = shader(&exprs);
        let module = ShaderModule::parse("random.wgsl", &source)
            .unwrap_or_else(|e| panic!("{e}\n{source}"));
        let program = compile(&module, None, &CompileOptions::default())
            .unwrap_or_else(|e| panic!("{e}\n{source}"));
        for warp_size in [1, 32] {
            let mut buffers = vec![
                Buffer::from_u32(0, 0, &inputs),
                Buffer::zeroed(0, 1, 16 * exprs.len() * 4),
            ];
            let options = ComputeOptions { warp_size, ..ComputeOptions::default() };
            dispatch(&program, &mut buffers, [1, 1, 1], &options).unwrap();
            let got = buffers[1].words();
            for lane in 0..16 {
                let input: [u32; 8] = inputs[lane * 8..lane * 8 + 8].try_into().unwrap();
                for (k, e) in exprs.iter().enumerate() {
                    let want = eval(e, &input);
                    let g = got[lane * exprs.len() + k];
                    prop_assert!(
                        same(g, want),
                        "warp {warp_size}, lane {lane}: `{}` gave {g:#x}, expected {want:#x}\ninputs {input:x?}\n{source}",
                        e.text()
                    );
                }
            }
        }
    }
}
