//! Errors the compiler reports about WGSL: each names the file, line and
//! column, shows the source excerpt, and never panics.

use wgsim_compiler::{compile, CompileOptions, Diagnostic, ShaderModule};

fn parse_error(source: &str) -> Diagnostic {
    match ShaderModule::parse("bad.wgsl", source) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e,
    }
}

fn compile_error(source: &str, entry: Option<&str>, options: &CompileOptions) -> Diagnostic {
    let module = ShaderModule::parse("bad.wgsl", source).unwrap_or_else(|e| panic!("{e}"));
    match compile(&module, entry, options) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e,
    }
}

fn unsupported(source: &str) -> Diagnostic {
    compile_error(source, None, &CompileOptions::default())
}

#[test]
fn parse_error_shows_file_line_column_and_excerpt() {
    let d = parse_error("@compute @workgroup_size(1)\nfn main() {\n    let x = 1 +;\n}\n");
    assert_eq!((d.file.as_str(), d.line, d.column), ("bad.wgsl", 3, 16));
    let text = d.to_string();
    assert!(
        text.starts_with("bad.wgsl:3:16: error: expected expression, found \";\""),
        "{text}"
    );
    assert!(text.contains("┌─ bad.wgsl:3:16"), "{text}");
    assert!(text.contains("let x = 1 +;"), "{text}");
    assert!(text.contains('^'), "{text}");
}

#[test]
fn validation_error_points_at_the_offending_expression() {
    // Parses, but naga's validator rejects the constant shift amount.
    let source = "@compute @workgroup_size(1)
fn main() {
    let x: i32 = 1;
    let y = x << 40u;
}
";
    let d = parse_error(source);
    assert_eq!((d.line, d.column), (4, 13), "{d}");
    assert_eq!(
        d.message,
        "Entry point main at Compute is invalid: Expression [2] is invalid: \
         Shift amount exceeds the bit width of Scalar(Scalar { kind: Sint, width: 4 })"
    );
    let text = d.to_string();
    assert!(
        text.starts_with("bad.wgsl:4:13: error: Entry point main"),
        "{text}"
    );
    assert!(text.contains("let y = x << 40u;"), "{text}");
}

#[test]
fn type_error_is_a_diagnostic() {
    let d = parse_error("fn f() -> u32 {\n    return 1.5;\n}\n");
    assert_eq!(d.line, 2, "{d}");
    assert!(d.to_string().contains("return 1.5;"), "{d}");
}

#[test]
fn unsupported_features_are_named_with_their_line() {
    let double = "@group(0) @binding(0) var<storage, read_write> o: array<f32>;
@compute @workgroup_size(1)
fn main() {
    let x = 2.0;
    o[0] = f32(f64(x) * 1.5lf);
}
";
    let d = unsupported(double);
    assert_eq!(d.message, "unsupported: f64");
    assert_eq!(d.line, 5, "{d}");

    let external = "@group(0) @binding(0) var t: texture_external;
@fragment
fn main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return textureLoad(t, vec2<u32>(p.xy));
}
";
    let d = unsupported(external);
    assert_eq!(d.message, "unsupported: external textures");
    assert_eq!(d.line, 4, "{d}");

    let arrays = "enable wgpu_binding_array;
@group(0) @binding(0) var ts: binding_array<texture_2d<f32>, 4>;
@group(0) @binding(1) var s: sampler;
@fragment
fn main(@location(0) uv: vec2<f32>) -> @location(0) vec4<f32> {
    return textureSampleLevel(ts[1], s, uv, 0.0);
}
";
    let d = unsupported(arrays);
    assert_eq!(d.message, "unsupported: binding arrays");
    assert_eq!(d.line, 6, "{d}");

    let builtin = "@fragment
fn main(@builtin(view_index) v: u32) -> @location(0) vec4<f32> {
    return vec4<f32>(f32(v));
}
";
    let d = unsupported(builtin);
    assert_eq!(d.message, "unsupported: builtin `view_index`");
    assert_eq!(d.line, 2, "{d}");
}

#[test]
fn entry_point_selection_errors_list_the_entry_points() {
    let source = "@compute @workgroup_size(1) fn a() {}
@compute @workgroup_size(1) fn b() {}
";
    let d = compile_error(source, None, &CompileOptions::default());
    assert_eq!(
        d.message,
        "the shader has several entry points, choose one of `a` (Compute), `b` (Compute)"
    );
    assert_eq!(d.to_string(), format!("bad.wgsl: error: {}", d.message));
    let d = compile_error(source, Some("c"), &CompileOptions::default());
    assert_eq!(
        d.message,
        "no entry point named `c`; the shader has `a` (Compute), `b` (Compute)"
    );
    let module = ShaderModule::parse("ok.wgsl", source).unwrap();
    assert_eq!(
        compile(&module, Some("b"), &CompileOptions::default())
            .unwrap()
            .entry,
        "b"
    );
}

#[test]
fn missing_override_is_named_at_its_declaration() {
    let source = "@group(0) @binding(0) var<storage, read_write> out: array<f32>;
override gain: f32;
@compute @workgroup_size(1)
fn main() {
    out[0] = gain;
}
";
    let d = compile_error(source, None, &CompileOptions::default());
    assert_eq!(
        d.message,
        "missing value for override `gain`, which has no default"
    );
    assert_eq!(d.line, 2, "{d}");
    let mut options = CompileOptions::default();
    options.overrides.insert("gain".into(), 2.0);
    options.overrides.insert("nope".into(), 1.0);
    let d = compile_error(source, None, &options);
    assert_eq!(d.message, "override `nope` is not declared in the shader");
}

#[test]
fn an_override_value_outside_its_type_names_the_override_and_the_range() {
    let source = "\
override count: u32 = 1u;
override offset: i32 = 0;
override scale: f32 = 1.0;
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(1)
fn main() {
    out[0] = f32(count) + f32(offset) * scale;
}
";
    let cases = [
        ("count", 1e300, 1, "override `count` = 1e300: does not fit in its type u32 (0 to 4294967295)"),
        ("count", -1.0, 1, "override `count` = -1: does not fit in its type u32 (0 to 4294967295)"),
        ("offset", 2147483648.0, 2, "override `offset` = 2147483648: does not fit in its type i32 (-2147483648 to 2147483647)"),
        ("scale", 1e39, 3, "override `scale` = 1e39: does not fit in its type f32 (at most 3.4028235e38 in magnitude)"),
    ];
    for (name, value, line, message) in cases {
        let mut options = CompileOptions::default();
        options.overrides.insert(name.into(), value);
        let d = compile_error(source, None, &options);
        assert_eq!(d.message, message);
        assert_eq!(d.line, line, "{d}");
    }
    // The edges of each range are accepted (one at a time: together the
    // constant expression would overflow).
    let module = ShaderModule::parse("edges.wgsl", source).unwrap();
    for (name, value) in [
        ("count", u32::MAX as f64),
        ("offset", i32::MIN as f64),
        ("scale", f32::MAX as f64),
    ] {
        let mut options = CompileOptions::default();
        options.overrides.insert(name.into(), value);
        compile(&module, None, &options).unwrap_or_else(|e| panic!("{name} = {value}: {e}"));
    }
}

#[test]
fn every_shipped_shader_compiles() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let mut count = 0;
    for dir in ["shaders/compute", "tests/wgsl", "compiler/tests/wgsl"] {
        let Ok(entries) = std::fs::read_dir(format!("{root}/{dir}")) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.extension().and_then(|e| e.to_str()) != Some("wgsl") {
                continue;
            }
            let source = std::fs::read_to_string(&path).unwrap();
            let file = path.display().to_string();
            // File tests that expect an error say so in a directive.
            if source.contains("//! error") {
                continue;
            }
            let module = ShaderModule::parse(&file, &source).unwrap_or_else(|e| panic!("{e}"));
            let mut options = CompileOptions::default();
            for line in source.lines() {
                if let Some((name, value)) = line
                    .strip_prefix("//! override ")
                    .and_then(|r| r.split_once('='))
                {
                    options
                        .overrides
                        .insert(name.trim().into(), value.trim().parse().unwrap());
                }
            }
            for (name, _) in module.entry_points() {
                let program =
                    compile(&module, Some(&name), &options).unwrap_or_else(|e| panic!("{e}"));
                program.verify().unwrap();
                count += 1;
            }
        }
    }
    assert!(count >= 10, "only {count} entry points found");
}

#[test]
fn a_call_tree_that_doubles_at_every_level_is_refused_naming_the_chain() {
    // 2^24 copies of f0 once inlined: refused quickly, at a call, with the
    // chain of calls being inlined, instead of exhausting memory.
    let mut src = String::from(
        "@group(0) @binding(0) var<storage, read_write> out: array<f32>;\n\
         fn f0(x: f32) -> f32 { return x * 2.0 + 1.0; }\n",
    );
    for k in 1..=24 {
        src += &format!(
            "fn f{k}(x: f32) -> f32 {{ return f{}(x) + f{}(x + 1.0); }}\n",
            k - 1,
            k - 1
        );
    }
    src += "@compute @workgroup_size(1) fn main() { out[0] = f24(out[1]); }\n";
    let d = unsupported(&src);
    let text = d.to_string();
    assert!(text.contains("once its calls are inlined"), "{text}");
    assert!(
        text.contains("while inlining main -> f24 -> f23 -> "),
        "{text}"
    );
    assert!(d.line > 2, "{text}");
}

#[test]
fn a_call_tree_within_the_budget_compiles() {
    let mut src = String::from(
        "@group(0) @binding(0) var<storage, read_write> out: array<f32>;\n\
         fn f0(x: f32) -> f32 { return x * 2.0 + 1.0; }\n",
    );
    for k in 1..=8 {
        src += &format!(
            "fn f{k}(x: f32) -> f32 {{ return f{}(x) + f{}(x + 1.0); }}\n",
            k - 1,
            k - 1
        );
    }
    src += "@compute @workgroup_size(1) fn main() { out[0] = f8(out[1]); }\n";
    let module = ShaderModule::parse("tree.wgsl", &src).unwrap();
    let program = compile(&module, None, &CompileOptions::default()).unwrap();
    assert!(program.code.len() <= wgsim_compiler::MAX_INSTRUCTIONS);
}

/// The module around a compute entry point whose body is `body`, with a
/// read_write buffer `out`, a read-only one `ro`, a uniform `u` and
/// workgroup memory `tile`.
fn barrier_module(body: &str) -> String {
    format!(
        "@group(0) @binding(0) var<storage, read_write> out: array<u32>;
@group(0) @binding(1) var<storage, read> ro: array<u32>;
@group(0) @binding(2) var<uniform> u: vec4<u32>;
var<workgroup> tile: array<u32, 64>;
var<workgroup> flag: u32;
fn sync() {{ workgroupBarrier(); }}
fn helper(x: u32) -> u32 {{ return x + 1u; }}
struct In {{ @builtin(local_invocation_id) lid: vec3<u32>, @builtin(workgroup_id) wg: vec3<u32> }}
@compute @workgroup_size(64)
fn main(@builtin(local_invocation_index) li: u32, @builtin(global_invocation_id) gid: vec3<u32>,
        @builtin(num_workgroups) groups: vec3<u32>, input: In) {{
{body}
}}
"
    )
}

#[test]
fn a_barrier_in_non_uniform_control_flow_is_refused_at_the_barrier() {
    // (body, line of the offence within it, what the condition depends on)
    let cases = [
        (
            "    if li == 0u {\n        workgroupBarrier();\n    }",
            2,
            "`local_invocation_index`",
        ),
        (
            "    if gid.x % 2u == 1u { } else { storageBarrier(); }",
            1,
            "`global_invocation_id`",
        ),
        (
            "    if input.lid.y > 3u { if u.x > 0u { workgroupBarrier(); } }",
            1,
            "`local_invocation_id`",
        ),
        (
            "    switch min(li, 3u) {\n        case 1u: { workgroupBarrier(); }\n        default: {}\n    }",
            2,
            "`local_invocation_index`",
        ),
        (
            "    if out[0] == 7u {\n        textureBarrier();\n    }",
            2,
            "a load from a read_write storage buffer",
        ),
        (
            "    if tile[3] != 0u { loop { workgroupBarrier(); break; } }",
            1,
            "a load from workgroup memory",
        ),
        (
            "    if atomicAdd(&flag_a, 1u) == 0u {\n        let v = workgroupUniformLoad(&flag);\n    }",
            2,
            "the result of an atomic",
        ),
        (
            "    if select(0u, 1u, li < 8u) == 1u {\n        sync();\n    }",
            2,
            "`local_invocation_index`",
        ),
    ];
    for (body, line, cause) in cases {
        let source = barrier_module(body).replace(
            "var<workgroup> flag: u32;",
            "var<workgroup> flag: u32;\nvar<workgroup> flag_a: atomic<u32>;",
        );
        let first = source
            .lines()
            .position(|l| l.starts_with("        @builtin(num_workgroups)"))
            .unwrap() as u32
            + 2;
        let d = match ShaderModule::parse("bad.wgsl", &source) {
            Ok(_) => panic!("{body}: accepted"),
            Err(e) => e,
        };
        let text = d.to_string();
        assert_eq!(d.line, first + line - 1, "{body}: {text}");
        assert!(
            text.contains("must be reached in uniform control flow"),
            "{body}: {text}"
        );
        assert!(text.contains(cause), "{body}: {text}");
    }
}

#[test]
fn barriers_in_uniform_control_flow_are_accepted() {
    for body in [
        // Counted loops: the loop variable is a `var`, uniform in WGSL.
        "    for (var i = 0u; i < 4u; i++) { tile[li] = i; workgroupBarrier(); }",
        "    var n = u.x;\n    loop { if n == 0u { break; } n -= 1u; workgroupBarrier(); }",
        // Conditions on uniform values: uniforms, read-only storage,
        // workgroup ids, the number of workgroups, a uniform load, helpers.
        "    if u.y > 2u { workgroupBarrier(); }",
        "    if ro[0] == 1u { storageBarrier(); }",
        "    if input.wg.x == 0u && groups.y > 1u { workgroupBarrier(); }",
        "    if workgroupUniformLoad(&flag) == 1u { workgroupBarrier(); }",
        "    if helper(u.x) > 3u { sync(); }",
        // Non-uniform branches that hold no barrier.
        "    if li == 0u { tile[0] = 1u; }\n    workgroupBarrier();\n    out[li] = tile[0];",
    ] {
        let source = barrier_module(body);
        if let Err(e) = ShaderModule::parse("ok.wgsl", &source) {
            panic!("{body}: {e}");
        }
    }
}

#[test]
fn errors_naga_gives_no_span_are_placed_at_their_statement() {
    let d = parse_error(
        "@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(1)
fn main() {
    let x = 1.0;
    if x > 0.5 {
        out[0] = x[1];
    }
}
",
    );
    assert_eq!((d.line, d.column), (6, 9), "{d}");
    assert!(d.message.contains("Invalid access"), "{d}");
    assert!(d.to_string().contains("out[0] = x[1];"), "{d}");
}

#[test]
fn subgroup_operations_in_a_vertex_shader_are_an_error_at_the_entry_point() {
    let src = "fn helper(x: f32) -> f32 { return subgroupAdd(x); }
@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    return vec4<f32>(helper(f32(i)), 0.0, 0.0, 1.0);
}
";
    let d = compile_error(src, Some("vs"), &CompileOptions::default());
    assert_eq!(d.line, 2, "{d}");
    assert!(d.message.contains("not allowed in vertex shaders"), "{d}");
}
