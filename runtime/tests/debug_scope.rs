//! The variables in scope, end to end: a shader compiled by wgsim's
//! compiler, debugged with `print`, `info locals` and the DAP-facing
//! `scope_variables` / `evaluate_in_lane`, which all follow WGSL's rules
//! (`wgsim_runtime::debug::scope`):
//!
//! - an inner declaration shadows an outer one of the same name while the
//!   inner block is in scope, also when both are constants: then no
//!   instruction separates the two declarations and the compiler records
//!   both scopes from the same instruction (a rule ordering by the start
//!   of the scope alone shows the outer one);
//! - a variable is visible from its declaration to the end of its block;
//! - an inlined callee sees its own parameters and variables, not its
//!   caller's; the caller's frame keeps its own; module-scope
//!   `var<private>` variables are visible in every frame.

use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::compute::Buffer;
use wgsim_runtime::debug::inspect::Evaluated;
use wgsim_runtime::debug::session::Session;
use wgsim_runtime::debug::value::Value;
use wgsim_runtime::debug::Debugger;
use wgsim_vm::bytecode::ScalarKind;

const SHADER: &str = r#"@group(0) @binding(0) var<storage, read_write> out: array<f32>;
var<private> bias: f32 = 0.5;
fn twice(v: f32) -> f32 {
    let d = v * 2.0;
    out[4] = d + bias; // in the callee
    return d;
}
@compute @workgroup_size(1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let x = 1.0;
    {
        let x = 2.0;
        out[0] = x; // inner constant
    }
    out[1] = x; // outer constant
    let y = f32(gid.x) + 3.0;
    {
        let y = y * 10.0;
        out[2] = y; // inner computed
    }
    out[3] = twice(y); // the call
}
"#;

/// The 1-based line of the first source line containing `text`.
fn line_of(text: &str) -> u32 {
    SHADER.lines().position(|l| l.contains(text)).unwrap() as u32 + 1
}

fn debugger() -> Debugger {
    let module = ShaderModule::parse("scope.wgsl", SHADER).unwrap();
    let program = compile(&module, None, &CompileOptions::default()).unwrap();
    let buffers = [Buffer::zeroed(0, 0, 20)];
    let session = Session::new(program, &buffers, [1, 1, 1], 1, [0, 0, 0]).unwrap();
    Debugger::new(session, "scope.wgsl", SHADER)
}

/// Stop at the first instruction of the line containing `text`.
fn stop_at(d: &mut Debugger, text: &str) {
    let line = line_of(text);
    let reply = d.execute(&format!("break {line}")).text;
    assert!(reply.contains(&format!("at line {line}")), "{reply}");
    let reply = d.execute("continue").text;
    assert!(reply.contains(&format!("line {line}:")), "{reply}");
}

fn f32_value(x: f32) -> Value {
    Value::scalar(ScalarKind::Float, x.to_bits())
}

/// The lines of `info locals` that show a variable named `name`.
fn locals_named(d: &mut Debugger, name: &str) -> Vec<String> {
    d.execute("info locals")
        .text
        .lines()
        .filter(|l| l.starts_with(&format!("{name}: ")))
        .map(str::to_string)
        .collect()
}

/// `(name, value)` of the entry point's frame, as the DAP server lists it.
fn dap_locals(d: &Debugger, function: u32) -> Vec<(String, String)> {
    d.scope_variables(function, 0)
        .into_iter()
        .map(|v| (v.name, v.value.to_string()))
        .collect()
}

fn count(vars: &[(String, String)], name: &str) -> usize {
    vars.iter().filter(|v| v.0 == name).count()
}

fn value_of<'a>(vars: &'a [(String, String)], name: &str) -> &'a str {
    &vars.iter().find(|v| v.0 == name).unwrap().1
}

#[test]
fn an_inner_constant_shadows_the_outer_one_inside_its_block_only() {
    let mut d = debugger();
    stop_at(&mut d, "// inner constant");
    assert_eq!(d.execute("print x").text, "x = 2.0\n");
    assert_eq!(locals_named(&mut d, "x"), ["x: f32 = 2.0  (in `main`)"]);
    let vars = dap_locals(&d, 0);
    assert_eq!(count(&vars, "x"), 1, "{vars:?}");
    assert_eq!(value_of(&vars, "x"), "2.0");
    assert_eq!(
        d.evaluate_in_lane("x", 0),
        Ok(Evaluated::Value(f32_value(2.0)))
    );
    assert_eq!(d.evaluate_in_lane("x == 2.0", 0), Ok(Evaluated::Bool(true)));
    // `y` is declared further down: not visible yet.
    assert!(d
        .execute("print y")
        .text
        .contains("no variable `y` in scope"));
    assert_eq!(count(&vars, "y"), 0, "{vars:?}");

    stop_at(&mut d, "// outer constant");
    assert_eq!(d.execute("print x").text, "x = 1.0\n");
    assert_eq!(locals_named(&mut d, "x"), ["x: f32 = 1.0  (in `main`)"]);
    let vars = dap_locals(&d, 0);
    assert_eq!(count(&vars, "x"), 1, "{vars:?}");
    assert_eq!(value_of(&vars, "x"), "1.0");
}

#[test]
fn an_inner_computed_value_shadows_the_outer_one() {
    let mut d = debugger();
    stop_at(&mut d, "// inner computed");
    assert_eq!(d.execute("print y").text, "y = 30.0\n");
    assert_eq!(locals_named(&mut d, "y"), ["y: f32 = 30.0  (in `main`)"]);
    let vars = dap_locals(&d, 0);
    assert_eq!(count(&vars, "y"), 1, "{vars:?}");
    assert_eq!(value_of(&vars, "y"), "30.0");
    // A condition reads the inner one too.
    let reply = d.execute(&format!(
        "break {} if y == 30.0",
        line_of("// inner computed")
    ));
    assert!(reply.text.contains("if y == 30"), "{}", reply.text);

    stop_at(&mut d, "// the call");
    assert_eq!(d.execute("print y").text, "y = 3.0\n");
    assert_eq!(locals_named(&mut d, "y"), ["y: f32 = 3.0  (in `main`)"]);
}

#[test]
fn an_inlined_callee_sees_its_own_variables_only() {
    let mut d = debugger();
    stop_at(&mut d, "// in the callee");
    let frames = d.stack_frames();
    assert_eq!(frames[0].function, "twice");
    assert_eq!(frames[1].function, "main");
    assert_eq!(d.execute("print d").text, "d = 6.0\n");
    assert_eq!(d.execute("print v").text, "v = 3.0\n");
    // The caller's variables are not the callee's.
    let reply = d.execute("print y").text;
    assert!(
        reply.starts_with("error: no variable `y` in scope"),
        "{reply}"
    );
    // A module-scope variable is visible in the callee too.
    assert_eq!(d.execute("print bias").text, "bias = 0.5\n");
    let locals = d.execute("info locals").text;
    assert!(
        locals.contains("bias: f32 = 0.5  (module scope)"),
        "{locals}"
    );
    assert!(!locals.contains("y: f32"), "{locals}");
    assert!(locals.contains("d: f32 = 6.0  (in `twice`)"), "{locals}");
    assert!(locals.contains("v: f32 = 3.0  (in `twice`)"), "{locals}");
    let inner = dap_locals(&d, frames[0].function_id);
    assert_eq!(inner.len(), 3, "{inner:?}");
    assert_eq!(value_of(&inner, "bias"), "0.5");
    // The caller's frame shows its own, the outer `x` and `y`.
    let outer = dap_locals(&d, frames[1].function_id);
    assert_eq!(count(&outer, "x"), 1, "{outer:?}");
    assert_eq!(value_of(&outer, "x"), "1.0");
    assert_eq!(value_of(&outer, "y"), "3.0");
    assert_eq!(count(&outer, "d"), 0, "{outer:?}");
}
