//! Property test of the SIMT machinery: random structured programs (nested
//! `if`/`else`, loops with `break`, `continue` and `break if`, switches,
//! early returns from inlined calls) give, in every lane, exactly what a
//! plain scalar evaluation of the same program gives, at every warp width.

use proptest::prelude::*;
use wgsim_vm::bytecode::*;
use wgsim_vm::exec::{ExecOptions, Status, Warp, WIDTHS};

const VARS: usize = 4;

#[derive(Clone, Debug)]
enum Expr {
    Var(usize),
    Const(u32),
    Add(Box<Expr>, Box<Expr>),
    Xor(Box<Expr>, Box<Expr>),
    Mul(Box<Expr>, Box<Expr>),
    Shr(Box<Expr>, u32),
}

#[derive(Clone, Debug)]
enum Cond {
    /// `(e & mask) != 0`
    Bits(Expr, u32),
    /// `e < k`
    Less(Expr, u32),
}

#[derive(Clone, Debug)]
enum Stmt {
    Assign(usize, Expr),
    If(Cond, Vec<Stmt>, Vec<Stmt>),
    /// A loop that runs at most `limit` iterations (counter in continuing).
    Loop(Vec<Stmt>, u32, Option<Cond>),
    Break,
    Continue,
    /// `switch e % 4 { case 0 {..} case 1, 2 {..} default {..} }`
    Switch(Expr, Vec<Stmt>, Vec<Stmt>, Vec<Stmt>),
    /// An inlined call whose body may `return` early.
    Call(Vec<Stmt>),
    Return,
}

fn expr() -> impl Strategy<Value = Expr> {
    let leaf = prop_oneof![
        (0..VARS).prop_map(Expr::Var),
        any::<u32>().prop_map(Expr::Const)
    ];
    leaf.prop_recursive(3, 8, 2, |inner| {
        prop_oneof![
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Expr::Add(a.into(), b.into())),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Expr::Xor(a.into(), b.into())),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Expr::Mul(a.into(), b.into())),
            (inner, 0u32..40).prop_map(|(a, s)| Expr::Shr(a.into(), s)),
        ]
    })
}

fn cond() -> impl Strategy<Value = Cond> {
    prop_oneof![
        (expr(), any::<u32>()).prop_map(|(e, m)| Cond::Bits(e, m)),
        (expr(), any::<u32>()).prop_map(|(e, k)| Cond::Less(e, k)),
    ]
}

/// Statements; `in_loop` allows break/continue, `in_call` allows return.
fn stmts(depth: u32, in_loop: bool, in_call: bool) -> BoxedStrategy<Vec<Stmt>> {
    let assign = || {
        (0..VARS, expr())
            .prop_map(|(v, e)| Stmt::Assign(v, e))
            .boxed()
    };
    let mut simple: Vec<BoxedStrategy<Stmt>> = vec![assign(), assign()];
    if in_loop {
        simple.push(Just(Stmt::Break).boxed());
        simple.push(Just(Stmt::Continue).boxed());
    }
    if in_call {
        simple.push(Just(Stmt::Return).boxed());
    }
    let simple = proptest::strategy::Union::new(simple);
    if depth == 0 {
        return proptest::collection::vec(simple, 0..4).boxed();
    }
    let d = depth - 1;
    let nested = prop_oneof![
        3 => simple,
        2 => (cond(), stmts(d, in_loop, in_call), stmts(d, in_loop, in_call))
            .prop_map(|(c, a, b)| Stmt::If(c, a, b)),
        1 => (stmts(d, true, in_call), 1u32..6, proptest::option::of(cond()))
            .prop_map(|(b, n, c)| Stmt::Loop(b, n, c)),
        1 => (expr(), stmts(d, in_loop, in_call), stmts(d, in_loop, in_call), stmts(d, in_loop, in_call))
            .prop_map(|(e, a, b, c)| Stmt::Switch(e, a, b, c)),
        1 => stmts(d, false, true).prop_map(Stmt::Call),
    ];
    proptest::collection::vec(nested, 0..4).boxed()
}

// ---- scalar reference ------------------------------------------------------

fn eval(e: &Expr, vars: &[u32; VARS]) -> u32 {
    match e {
        Expr::Var(v) => vars[*v],
        Expr::Const(c) => *c,
        Expr::Add(a, b) => eval(a, vars).wrapping_add(eval(b, vars)),
        Expr::Xor(a, b) => eval(a, vars) ^ eval(b, vars),
        Expr::Mul(a, b) => eval(a, vars).wrapping_mul(eval(b, vars)),
        Expr::Shr(a, s) => eval(a, vars) >> (s % 32),
    }
}

fn test(c: &Cond, vars: &[u32; VARS]) -> bool {
    match c {
        Cond::Bits(e, m) => eval(e, vars) & m != 0,
        Cond::Less(e, k) => eval(e, vars) < *k,
    }
}

enum Flow {
    Normal,
    Break,
    Continue,
    Return,
}

fn run_ref(body: &[Stmt], vars: &mut [u32; VARS]) -> Flow {
    for s in body {
        let flow = match s {
            Stmt::Assign(v, e) => {
                vars[*v] = eval(e, vars);
                Flow::Normal
            }
            Stmt::If(c, a, b) => run_ref(if test(c, vars) { a } else { b }, vars),
            Stmt::Loop(b, limit, brk) => {
                let mut n = 0;
                loop {
                    match run_ref(b, vars) {
                        Flow::Break => break,
                        Flow::Return => return Flow::Return,
                        Flow::Normal | Flow::Continue => {}
                    }
                    n += 1;
                    if n >= *limit || brk.as_ref().is_some_and(|c| test(c, vars)) {
                        break;
                    }
                }
                Flow::Normal
            }
            Stmt::Break => Flow::Break,
            Stmt::Continue => Flow::Continue,
            Stmt::Return => Flow::Return,
            Stmt::Switch(e, a, b, c) => {
                let arm = match eval(e, vars) % 4 {
                    0 => a,
                    1 | 2 => b,
                    _ => c,
                };
                match run_ref(arm, vars) {
                    Flow::Break => Flow::Normal,
                    other => other,
                }
            }
            Stmt::Call(b) => {
                run_ref(b, vars);
                Flow::Normal
            }
        };
        if !matches!(flow, Flow::Normal) {
            return flow;
        }
    }
    Flow::Normal
}

// ---- lowering to bytecode ---------------------------------------------------

struct Asm {
    code: Vec<Op>,
    next_reg: u32,
    constants: Vec<(Reg, u32)>,
    /// Per open construct: pcs of Break/Continue/Return ops whose skip target
    /// is the construct's next mask-restoring instruction.
    pending_skips: Vec<Vec<usize>>,
}

impl Asm {
    fn reg(&mut self) -> Reg {
        self.next_reg += 1;
        Reg(self.next_reg - 1)
    }
    fn konst(&mut self, v: u32) -> Reg {
        let r = self.reg();
        self.constants.push((r, v));
        r
    }
    fn emit(&mut self, op: Op) -> usize {
        self.code.push(op);
        self.code.len() - 1
    }
    fn pc(&self) -> Pc {
        self.code.len() as Pc
    }
    /// Patch the pending skips of the current region to `target`.
    fn close_region(&mut self, target: Pc) {
        for at in self.pending_skips.pop().unwrap() {
            match &mut self.code[at] {
                Op::Break { skip } | Op::Continue { skip } | Op::Return { skip } => *skip = target,
                _ => unreachable!(),
            }
        }
    }

    fn expr(&mut self, e: &Expr) -> Reg {
        match e {
            Expr::Var(v) => Reg(*v as u32),
            Expr::Const(c) => self.konst(*c),
            Expr::Add(a, b) | Expr::Xor(a, b) | Expr::Mul(a, b) => {
                let (a, b2) = (self.expr(a), self.expr(b));
                let dst = self.reg();
                self.emit(match e {
                    Expr::Add(..) => Op::IAdd { dst, a, b: b2 },
                    Expr::Xor(..) => Op::Xor { dst, a, b: b2 },
                    _ => Op::IMul { dst, a, b: b2 },
                });
                dst
            }
            Expr::Shr(a, s) => {
                let (a, s) = (self.expr(a), self.konst(*s));
                let dst = self.reg();
                self.emit(Op::ShrU { dst, a, b: s });
                dst
            }
        }
    }

    fn cond(&mut self, c: &Cond) -> Reg {
        let dst = self.reg();
        match c {
            Cond::Bits(e, m) => {
                let (e, m, zero) = (self.expr(e), self.konst(*m), self.konst(0));
                let t = self.reg();
                self.emit(Op::And { dst: t, a: e, b: m });
                self.emit(Op::INe { dst, a: t, b: zero });
            }
            Cond::Less(e, k) => {
                let (e, k) = (self.expr(e), self.konst(*k));
                self.emit(Op::ULt { dst, a: e, b: k });
            }
        }
        dst
    }

    fn block(&mut self, body: &[Stmt]) {
        for s in body {
            self.stmt(s);
        }
    }

    /// A nested region whose early exits skip to the instruction emitted
    /// right after it.
    fn region(&mut self, body: &[Stmt]) {
        self.pending_skips.push(vec![]);
        self.block(body);
        let pc = self.pc();
        self.close_region(pc);
    }

    fn stmt(&mut self, s: &Stmt) {
        match s {
            Stmt::Assign(v, e) => {
                let r = self.expr(e);
                self.emit(Op::MovMasked {
                    dst: Reg(*v as u32),
                    src: r,
                });
            }
            Stmt::If(c, a, b) => {
                let c = self.cond(c);
                let at_if = self.emit(Op::If {
                    cond: c,
                    else_pc: 0,
                });
                self.region(a);
                let at_else = self.emit(Op::Else { end_pc: 0 });
                self.region(b);
                let end = self.emit(Op::EndIf) as Pc;
                self.code[at_if] = Op::If {
                    cond: c,
                    else_pc: at_else as Pc,
                };
                self.code[at_else] = Op::Else { end_pc: end };
            }
            Stmt::Loop(body, limit, brk) => {
                let counter = self.reg();
                let zero = self.konst(0);
                self.emit(Op::Mov {
                    dst: counter,
                    src: zero,
                });
                let at_begin = self.emit(Op::LoopBegin { exit_pc: 0 });
                let body_pc = self.pc();
                self.region(body);
                let at_cont = self.emit(Op::LoopContinuing { end_pc: 0 });
                let (one, lim) = (self.konst(1), self.konst(*limit));
                let next = self.reg();
                self.emit(Op::IAdd {
                    dst: next,
                    a: counter,
                    b: one,
                });
                self.emit(Op::MovMasked {
                    dst: counter,
                    src: next,
                });
                let done = self.reg();
                self.emit(Op::ULe {
                    dst: done,
                    a: lim,
                    b: counter,
                });
                if let Some(c) = brk {
                    let c = self.cond(c);
                    self.emit(Op::Or {
                        dst: done,
                        a: done,
                        b: c,
                    });
                }
                self.emit(Op::BreakIf { cond: done });
                let end = self.emit(Op::LoopEnd { body_pc });
                self.code[at_begin] = Op::LoopBegin {
                    exit_pc: end as Pc + 1,
                };
                self.code[at_cont] = Op::LoopContinuing { end_pc: end as Pc };
            }
            Stmt::Break | Stmt::Continue | Stmt::Return => {
                let op = match s {
                    Stmt::Break => Op::Break { skip: 0 },
                    Stmt::Continue => Op::Continue { skip: 0 },
                    _ => Op::Return { skip: 0 },
                };
                let at = self.emit(op);
                self.pending_skips.last_mut().unwrap().push(at);
            }
            Stmt::Switch(e, a, b, c) => {
                let e = self.expr(e);
                let four = self.konst(4);
                let sel = self.reg();
                self.emit(Op::URem {
                    dst: sel,
                    a: e,
                    b: four,
                });
                let (k0, k1, k2) = (self.konst(0), self.konst(1), self.konst(2));
                let (c0, c1, c2, cd) = (self.reg(), self.reg(), self.reg(), self.reg());
                self.emit(Op::IEq {
                    dst: c0,
                    a: sel,
                    b: k0,
                });
                self.emit(Op::IEq {
                    dst: c1,
                    a: sel,
                    b: k1,
                });
                self.emit(Op::IEq {
                    dst: c2,
                    a: sel,
                    b: k2,
                });
                // `case 1, 2` as two cases, the first falling through (naga's form).
                let t = self.reg();
                self.emit(Op::Or {
                    dst: t,
                    a: c0,
                    b: c1,
                });
                self.emit(Op::Or {
                    dst: t,
                    a: t,
                    b: c2,
                });
                self.emit(Op::BoolNot { dst: cd, a: t });
                self.emit(Op::SwitchBegin);
                let mut cases = vec![];
                for (cond, body, ft) in [
                    (c0, a, false),
                    (c1, &vec![], false),
                    (c2, b, true),
                    (cd, c, false),
                ] {
                    let at = self.emit(Op::Case {
                        cond,
                        fallthrough: ft,
                        next_pc: 0,
                    });
                    cases.push((at, cond, ft));
                    self.region(body);
                }
                let end = self.emit(Op::SwitchEnd) as Pc;
                for (i, &(at, cond, fallthrough)) in cases.iter().enumerate() {
                    let next_pc = cases.get(i + 1).map_or(end, |c| c.0 as Pc);
                    self.code[at] = Op::Case {
                        cond,
                        fallthrough,
                        next_pc,
                    };
                }
            }
            Stmt::Call(body) => {
                self.emit(Op::CallBegin { func: 0 });
                self.region(body);
                self.emit(Op::CallEnd);
            }
        }
    }
}

fn lower(body: &[Stmt]) -> Program {
    let mut asm = Asm {
        code: vec![],
        next_reg: VARS as u32,
        constants: vec![],
        pending_skips: vec![vec![]],
    };
    asm.block(body);
    let end = asm.pc();
    asm.close_region(end);
    asm.emit(Op::End);
    let n = asm.code.len();
    Program {
        entry: "random".into(),
        stage: Stage::Compute,
        workgroup_size: [1, 1, 1],
        code: asm.code,
        num_regs: asm.next_reg,
        constants: asm.constants,
        inputs: vec![],
        outputs: vec![],
        memories: vec![],
        textures: vec![],
        samplers: vec![],
        image_ops: vec![],
        uses_derivatives: false,
        functions: vec![FunctionInfo {
            name: "random".into(),
        }],
        debug: DebugInfo {
            file: "random".into(),
            locs: vec![SourceLoc::default(); n],
            vars: vec![],
            bounds: vec![],
        },
    }
}

fn run_vm(p: &Program, inputs: &[[u32; VARS]], width: usize) -> Vec<[u32; VARS]> {
    let mut out = vec![];
    for chunk in inputs.chunks(width) {
        let mut warp = Warp::new(p, width).unwrap();
        warp.start(if chunk.len() == 64 {
            !0
        } else {
            (1u64 << chunk.len()) - 1
        });
        for (l, vals) in chunk.iter().enumerate() {
            for (v, &x) in vals.iter().enumerate() {
                warp.reg_mut(Reg(v as u32))[l] = x;
            }
        }
        let status = warp.run(p, &[], &ExecOptions::default()).unwrap();
        assert_eq!(status, Status::Done);
        for l in 0..chunk.len() {
            out.push(std::array::from_fn(|v| warp.reg(Reg(v as u32))[l]));
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn every_width_matches_scalar_reference(
        body in stmts(3, false, false),
        seeds in proptest::collection::vec(any::<[u32; VARS]>(), 1..70),
    ) {
        let program = lower(&body);
        program.verify().unwrap();
        let want: Vec<[u32; VARS]> = seeds
            .iter()
            .map(|s| {
                let mut v = *s;
                run_ref(&body, &mut v);
                v
            })
            .collect();
        for &w in &WIDTHS {
            let got = run_vm(&program, &seeds, w);
            prop_assert_eq!(&got, &want, "width {}", w);
        }
    }
}
