//! The cases of the hostile-input suite, by family: WGSL (`wgsl-`),
//! compute arguments (`arg-`), scenes (`scene-`), debugger commands
//! (`dbg-`), DAP bytes (`dap-`), output paths (`out-`) and conformance and
//! benchmark flags (`cb-`).

use super::{clean, data_dir, fail, ok, session, usage, Case, Expect};
use std::path::Path;

/// Every case of the suite.
pub fn all() -> Vec<Case> {
    let mut v = Vec::new();
    v.extend(wgsl_files());
    v.extend(wgsl_generated());
    v.extend(compute_args());
    v.extend(scene_files());
    v.extend(scenes());
    v.extend(debugger());
    v.extend(dap());
    v.extend(output_paths());
    v.extend(conform_bench());
    v
}

// ---------------------------------------------------------------- WGSL

const OUT: &str = "@group(0) @binding(0) var<storage, read_write> out: array<f32>;\n";

/// The default arguments of a WGSL case file: a compute run.
const COMPUTE: &str = "compute --dispatch 1 --buffer 0:0:16";

/// The value of header `key` (`// key: value`) lines of a case file.
fn headers<'a>(text: &'a str, comment: &str, key: &str) -> Vec<&'a str> {
    let prefix = format!("{comment} {key}:");
    text.lines()
        .take_while(|l| l.starts_with(comment))
        .filter_map(|l| l.strip_prefix(prefix.as_str()))
        .map(str::trim)
        .collect()
}

/// The expectation a case file's `exit` header names (`1` if none).
fn expectation(exit: Option<&str>, needles: &[&str]) -> Expect {
    match exit {
        None | Some("1") => fail(needles),
        Some("0") => ok(needles),
        Some("2") => usage(needles),
        Some("clean") => clean(needles),
        Some(other) => panic!("unknown exit header `{other}`"),
    }
}

/// `args` (a header, words split at spaces) with `file` after the
/// subcommand.
fn with_file(args: &str, file: &str) -> Vec<String> {
    let mut words: Vec<String> = args.split_whitespace().map(String::from).collect();
    words.insert(1, file.to_string());
    words
}

/// The case files of `tests/hostile/wgsl/`.
fn wgsl_files() -> Vec<Case> {
    let mut out = Vec::new();
    let dir = data_dir().join("wgsl");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "wgsl"))
        .collect();
    files.sort();
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        let name = path.file_stem().unwrap().to_str().unwrap().to_string();
        let needles = headers(&text, "//", "expect");
        assert!(!needles.is_empty(), "{}: no `// expect:`", path.display());
        let args = headers(&text, "//", "args");
        let args = args.first().copied().unwrap_or(COMPUTE);
        let exit = headers(&text, "//", "exit").first().copied();
        let mut case = Case::new(format!("wgsl-{name}"), &[], expectation(exit, &needles));
        case.args = with_file(args, path.to_str().unwrap());
        out.push(case);
    }
    out
}

/// A compute case on a generated shader written as `name.wgsl`.
fn gen(id: &str, text: impl Into<Vec<u8>>, expect: Expect) -> Case {
    let file = format!("{id}.wgsl");
    Case::new(
        format!("wgsl-{id}"),
        &[
            "compute",
            &format!("{{d}}/{file}"),
            "--dispatch",
            "1",
            "--buffer",
            "0:0:16",
        ],
        expect,
    )
    .file(&file, text)
}

/// `body` as the compute entry point `main`, after the `out` binding.
fn main_fn(body: &str) -> String {
    format!("{OUT}@compute @workgroup_size(1)\nfn main() {{\n{body}\n}}\n")
}

/// A call tree that doubles at each of `levels` levels: `f_k` calls
/// `f_{k-1}` twice, so inlining `f_levels` makes 2^levels copies.
fn doubling(levels: usize) -> String {
    let mut s = String::from(OUT);
    s.push_str("fn f0(x: f32) -> f32 {\n    return x + 1.0;\n}\n");
    for k in 1..=levels {
        s.push_str(&format!(
            "fn f{k}(x: f32) -> f32 {{\n    return f{p}(x) + f{p}(x * 0.5);\n}}\n",
            p = k - 1
        ));
    }
    s.push_str(&format!(
        "@compute @workgroup_size(1)\nfn main() {{\n    out[0] = f{levels}(out[1]);\n}}\n"
    ));
    s
}

fn wgsl_generated() -> Vec<Case> {
    let n = 5000;
    let parens = main_fn(&format!(
        "    out[0] = {}1.0{};",
        "(".repeat(n),
        ")".repeat(n)
    ));
    let blocks = main_fn(&format!("{}out[0] = 1.0;{}", "{".repeat(n), "}".repeat(n)));
    let ifs = main_fn(&format!(
        "{}out[0] = 1.0;{}",
        "if true {".repeat(3000),
        "}".repeat(3000)
    ));
    let loops = main_fn(&format!(
        "{}out[0] = 1.0;{}",
        "loop { break; ".repeat(2000),
        "}".repeat(2000)
    ));
    let unary = main_fn(&format!("    out[0] = {}1.0;", "-".repeat(100_000)));
    let nots = main_fn(&format!(
        "    out[0] = select(0.0, 1.0, {}true);",
        "!".repeat(100_000)
    ));
    let array_type = main_fn(&format!(
        "    var a: {}f32{};\n    out[0] = 1.0;",
        "array<".repeat(3000),
        ", 1>".repeat(3000)
    ));
    let mut structs = String::from(OUT);
    structs.push_str("struct S0 { a: f32 }\n");
    for k in 1..3000 {
        structs.push_str(&format!("struct S{k} {{ a: S{} }}\n", k - 1));
    }
    structs.push_str(
        "@compute @workgroup_size(1)\nfn main() {\n    var s: S2999;\n    out[0] = 1.0;\n}\n",
    );
    let mut chain = String::from(OUT);
    chain.push_str("fn g0(x: f32) -> f32 { return x; }\n");
    for k in 1..3000 {
        chain.push_str(&format!(
            "fn g{k}(x: f32) -> f32 {{ return g{}(x) + 1.0; }}\n",
            k - 1
        ));
    }
    chain.push_str("@compute @workgroup_size(1)\nfn main() {\n    out[0] = g2999(0.0);\n}\n");
    let long_name = "x".repeat(100_000);
    let params: Vec<String> = (0..1000).map(|i| format!("p{i}: f32")).collect();
    let args: Vec<String> = (0..1000).map(|_| "1.0".to_string()).collect();
    let many_params = format!(
        "{OUT}fn f({}) -> f32 {{ return p999; }}\n@compute @workgroup_size(1)\nfn main() {{\n    out[0] = f({});\n}}\n",
        params.join(", "),
        args.join(", ")
    );
    let valid = main_fn("    out[0] = 1.0;");
    let mut bom = vec![0xEF, 0xBB, 0xBF];
    bom.extend_from_slice(valid.as_bytes());
    let mut bom_bad = vec![0xEF, 0xBB, 0xBF];
    bom_bad.extend_from_slice(main_fn("    out[0] = ;").as_bytes());
    let mut nul = main_fn("    out[0] = 1.0;").into_bytes();
    nul.splice(70..70, [0u8, 0, 0]);
    let mut bad_utf8 = b"// \xff\xfe\xc3\x28 not UTF-8\n".to_vec();
    bad_utf8.extend_from_slice(valid.as_bytes());
    let garbage: Vec<u8> = (0u32..4096)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    let mut many_lets = String::new();
    for i in 0..5_000 {
        many_lets.push_str(&format!("    let a{i} = out[{}];\n", i % 4));
    }
    many_lets.push_str("    out[0] = a4999;");
    let whitespace = format!("{}{}", " ".repeat(1 << 20), valid);
    let deep_call_args = main_fn(&format!(
        "    out[0] = {}1.0{};",
        "abs(".repeat(3000),
        ")".repeat(3000)
    ));
    let index_chain = main_fn(&format!(
        "    var a = array<f32, 4>();\n    out[0] = a{};",
        "[0]".repeat(5000)
    ));
    let swizzles = main_fn(&format!(
        "    let v = vec4<f32>(1.0);\n    out[0] = v{}.x;",
        ".xyzw".repeat(20_000)
    ));
    vec![
        gen(
            "gen_parens_5000",
            parens,
            fail(&["gen_parens_5000.wgsl:4:", "nested too deeply"]),
        ),
        gen(
            "gen_blocks_5000",
            blocks,
            fail(&["gen_blocks_5000.wgsl:4:"]),
        ),
        gen("gen_ifs_3000", ifs, fail(&["gen_ifs_3000.wgsl:4:"])),
        gen("gen_loops_2000", loops, fail(&["gen_loops_2000.wgsl:4:"])),
        gen("gen_unary_100k", unary, fail(&["gen_unary_100k.wgsl:4:"])),
        gen("gen_not_100k", nots, fail(&["gen_not_100k.wgsl:4:"])),
        gen(
            "gen_array_type_3000",
            array_type,
            fail(&["gen_array_type_3000.wgsl:4:"]),
        ),
        gen(
            "gen_struct_chain_3000",
            structs,
            clean(&["gen_struct_chain_3000.wgsl:"]),
        ),
        gen(
            "gen_call_chain_3000",
            chain,
            clean(&["gen_call_chain_3000.wgsl:"]),
        ),
        gen(
            "gen_doubling_30",
            doubling(30),
            fail(&["gen_doubling_30.wgsl:", "registers"]),
        ),
        gen(
            "gen_doubling_22",
            doubling(22),
            fail(&["gen_doubling_22.wgsl:", "registers"]),
        ),
        gen("gen_doubling_12", doubling(12), ok(&["out"])),
        gen(
            "gen_long_identifier",
            main_fn(&format!(
                "    let {long_name} = 1.0;\n    out[0] = {long_name};"
            )),
            clean(&["gen_long_identifier.wgsl:"]),
        ),
        gen(
            "gen_undefined_long_identifier",
            main_fn(&format!("    out[0] = {long_name};")),
            fail(&["gen_undefined_long_identifier.wgsl:4:"]),
        ),
        gen(
            "gen_1000_params",
            many_params,
            clean(&["gen_1000_params.wgsl:"]),
        ),
        gen("gen_bom", bom, clean(&["gen_bom.wgsl:1:"])),
        gen(
            "gen_bom_syntax_error",
            bom_bad,
            fail(&["gen_bom_syntax_error.wgsl:1:1:"]),
        ),
        gen("gen_nul_bytes", nul, fail(&["gen_nul_bytes.wgsl:"])),
        gen(
            "gen_invalid_utf8",
            bad_utf8,
            fail(&["gen_invalid_utf8.wgsl", "UTF-8"]),
        ),
        gen("gen_empty", "", fail(&["gen_empty.wgsl"])),
        gen(
            "gen_only_comments",
            "// nothing\n/* at /* all */ */\n",
            fail(&["gen_only_comments.wgsl"]),
        ),
        gen(
            "gen_unclosed_comment",
            format!("{valid}/* /* never closed */\n"),
            fail(&["gen_unclosed_comment.wgsl:"]),
        ),
        gen(
            "gen_binary_garbage",
            garbage,
            fail(&["gen_binary_garbage.wgsl"]),
        ),
        gen("gen_5000_lets", main_fn(&many_lets), ok(&["out"])),
        gen("gen_1mb_whitespace", whitespace, ok(&["out"])),
        gen(
            "gen_abs_3000",
            deep_call_args,
            fail(&["gen_abs_3000.wgsl:4:"]),
        ),
        gen(
            "gen_index_chain_5000",
            index_chain,
            fail(&["gen_index_chain_5000.wgsl:5:"]),
        ),
        gen("gen_swizzle_chain_20000", swizzles, ok(&["out"])),
        gen(
            "gen_crlf_only",
            "\r\n".repeat(10000),
            fail(&["gen_crlf_only.wgsl"]),
        ),
        Case::new(
            "wgsl-shader_missing",
            &[
                "compute",
                "{d}/nope.wgsl",
                "--dispatch",
                "1",
                "--buffer",
                "0:0:16",
            ],
            fail(&["nope.wgsl"]),
        ),
        Case::new(
            "wgsl-shader_is_directory",
            &["compute", "{d}", "--dispatch", "1", "--buffer", "0:0:16"],
            fail(&["{d}"]),
        ),
        Case::new(
            "wgsl-shader_dev_null",
            &[
                "compute",
                "/dev/null",
                "--dispatch",
                "1",
                "--buffer",
                "0:0:16",
            ],
            fail(&["/dev/null"]),
        ),
        Case::new(
            "wgsl-render_shader_missing",
            &["render", "{d}/nope.wgsl", "-o", "{d}/o.png"],
            fail(&["nope.wgsl"]),
        ),
        Case::new(
            "wgsl-disasm_recursion",
            &["disasm", "{h}/wgsl/recursion_direct.wgsl"],
            fail(&["recursion_direct.wgsl:3:"]),
        ),
        Case::new(
            "wgsl-disasm_doubling",
            &["disasm", "{d}/d.wgsl"],
            fail(&["d.wgsl:", "registers"]),
        )
        .file("d.wgsl", doubling(26)),
    ]
}

// ------------------------------------------------- compute arguments

/// A compute run of the plain shader `tests/hostile/ok.wgsl` (writes
/// `out[gid.x]`, 4 invocations per workgroup) with `args` after it.
fn comp(id: &str, args: &[&str], expect: Expect) -> Case {
    let mut all = vec!["compute", "{h}/ok.wgsl"];
    all.extend_from_slice(args);
    Case::new(format!("arg-{id}"), &all, expect)
}

/// A compute run of `tests/hostile/two.wgsl` (`out` at 0:0 given, 64
/// bytes) with `args`.
fn two(id: &str, args: &[&str], expect: Expect) -> Case {
    let mut all = vec![
        "compute",
        "{h}/two.wgsl",
        "--dispatch",
        "1",
        "--buffer",
        "0:0:64",
    ];
    all.extend_from_slice(args);
    Case::new(format!("arg-{id}"), &all, expect)
}

fn compute_args() -> Vec<Case> {
    let b = ["--buffer", "0:0:64"];
    let d1 = ["--dispatch", "1"];
    let with = |extra: &[&'static str], base: &[&'static str]| -> Vec<&'static str> {
        let mut v = base.to_vec();
        v.extend_from_slice(extra);
        v
    };
    let db = with(&b, &d1);
    vec![
        comp("dispatch_zero", &with(&b, &["--dispatch", "0"]), ok(&[])),
        comp(
            "dispatch_negative",
            &with(&b, &["--dispatch=-1"]),
            fail(&["--dispatch"]),
        ),
        comp(
            "dispatch_2pow32",
            &with(&b, &["--dispatch", "4294967296"]),
            fail(&["--dispatch"]),
        ),
        comp(
            "dispatch_65536",
            &with(&b, &["--dispatch", "65536"]),
            fail(&["65536", "65535"]),
        ),
        comp(
            "dispatch_4_dims",
            &with(&b, &["--dispatch", "1,2,3,4"]),
            fail(&["--dispatch"]),
        ),
        comp(
            "dispatch_empty",
            &with(&b, &["--dispatch", ""]),
            fail(&["--dispatch"]),
        ),
        comp(
            "dispatch_letter",
            &with(&b, &["--dispatch", "a"]),
            fail(&["--dispatch"]),
        ),
        comp(
            "dispatch_empty_dim",
            &with(&b, &["--dispatch", "1,,1"]),
            fail(&["--dispatch"]),
        ),
        comp(
            "dispatch_float",
            &with(&b, &["--dispatch", "1.5"]),
            fail(&["--dispatch"]),
        ),
        comp(
            "dispatch_hex",
            &with(&b, &["--dispatch", "0x10"]),
            fail(&["--dispatch"]),
        ),
        comp(
            "dispatch_exponent",
            &with(&b, &["--dispatch", "1e3"]),
            fail(&["--dispatch"]),
        ),
        comp(
            "dispatch_u64_max",
            &with(&b, &["--dispatch", "18446744073709551615"]),
            fail(&["--dispatch"]),
        ),
        comp(
            "dispatch_trailing_comma",
            &with(&b, &["--dispatch", "1,"]),
            fail(&["--dispatch"]),
        ),
        comp(
            "dispatch_huge_total",
            &with(&b, &["--dispatch", "65535,65535,65535", "--timeout", "2"]),
            fail(&["--timeout"]),
        ),
        comp(
            "dispatch_huge_total_budget",
            &with(
                &b,
                &[
                    "--dispatch",
                    "65535,65535,65535",
                    "--budget",
                    "1000",
                    "--timeout",
                    "1",
                ],
            ),
            fail(&["workgroups", "--timeout"]),
        ),
        comp(
            "buffer_1e12",
            &with(&["--buffer", "0:0:1000000000000"], &d1),
            fail(&["--buffer", "1000000000000"]),
        ),
        comp(
            "buffer_u64_max",
            &with(&["--buffer", "0:0:18446744073709551615"], &d1),
            fail(&["--buffer"]),
        ),
        comp(
            "buffer_2pow64",
            &with(&["--buffer", "0:0:18446744073709551616"], &d1),
            fail(&["--buffer"]),
        ),
        comp(
            "buffer_negative",
            &with(&["--buffer", "0:0:-16"], &d1),
            fail(&["--buffer"]),
        ),
        comp(
            "buffer_float_size",
            &with(&["--buffer", "0:0:1e12"], &d1),
            fail(&["--buffer"]),
        ),
        comp(
            "buffer_zero",
            &with(&["--buffer", "0:0:0"], &d1),
            fail(&["--buffer", "0:0"]),
        ),
        comp(
            "buffer_unaligned",
            &with(&["--buffer", "0:0:3"], &d1),
            fail(&["0:0"]),
        ),
        comp(
            "buffer_3gib",
            &with(&["--buffer", "0:0:3221225472"], &d1),
            fail(&["--buffer"]),
        ),
        comp(
            "buffer_missing_file",
            &with(&["--buffer", "0:0={d}/nope.bin"], &d1),
            fail(&["nope.bin"]),
        ),
        comp(
            "buffer_directory",
            &with(&["--buffer", "0:0={d}"], &d1),
            fail(&["{d}"]),
        ),
        comp(
            "buffer_dev_zero",
            &with(&["--buffer", "0:0=/dev/zero"], &d1),
            fail(&["/dev/zero"]),
        ),
        comp(
            "buffer_empty_file",
            &with(&["--buffer", "0:0={d}/empty.bin"], &d1),
            fail(&["empty.bin"]),
        )
        .file("empty.bin", ""),
        comp(
            "buffer_no_binding",
            &with(&["--buffer", "0:16"], &d1),
            fail(&["--buffer"]),
        ),
        comp(
            "buffer_letters",
            &with(&["--buffer", "x:y:16"], &d1),
            fail(&["--buffer"]),
        ),
        comp(
            "buffer_colons",
            &with(&["--buffer", ":::"], &d1),
            fail(&["--buffer"]),
        ),
        comp(
            "buffer_four_parts",
            &with(&["--buffer", "0:0:16:16"], &d1),
            fail(&["--buffer"]),
        ),
        comp(
            "buffer_empty_size",
            &with(&["--buffer", "0:0:"], &d1),
            fail(&["--buffer"]),
        ),
        comp(
            "buffer_group_2pow32",
            &with(&["--buffer", "4294967296:0:16"], &d1),
            fail(&["--buffer"]),
        ),
        comp(
            "buffer_duplicate",
            &with(&["--buffer", "0:0:16", "--buffer", "0:0:32"], &d1),
            fail(&["@binding(0)"]),
        ),
        comp(
            "buffer_unknown_binding",
            &with(&["--buffer", "0:0:16", "--buffer", "3:7:16"], &d1),
            clean(&["3:7"]),
        ),
        comp("buffer_missing", &d1, fail(&["0:0"])),
        two(
            "buffer_too_small_for_struct",
            &["--buffer", "0:1:4", "--uniform", "0:2={d}/u.bin"],
            fail(&["@binding(1)"]),
        )
        .file("u.bin", vec![0u8; 16]),
        two(
            "uniform_missing_file",
            &["--buffer", "0:1:400", "--uniform", "0:2={d}/nope.bin"],
            fail(&["nope.bin"]),
        ),
        two(
            "uniform_on_storage",
            &["--uniform", "0:1={d}/u.bin", "--uniform", "0:2={d}/u.bin"],
            fail(&["0:1"]),
        )
        .file("u.bin", vec![0u8; 400]),
        two(
            "uniform_too_small",
            &["--buffer", "0:1:400", "--uniform", "0:2={d}/u.bin"],
            fail(&["@binding(2)"]),
        )
        .file("u.bin", vec![0u8; 3]),
        two(
            "uniform_huge_file_sparse",
            &["--buffer", "0:1:400", "--uniform", "0:2={d}/u.bin"],
            fail(&["u.bin"]),
        )
        .setup(|d| {
            let f = std::fs::File::create(d.join("u.bin")).unwrap();
            f.set_len(1 << 40).unwrap();
        }),
        comp(
            "warp_size_3",
            &with(&["--warp-size", "3"], &db),
            fail(&["--warp-size"]),
        ),
        comp(
            "warp_size_0",
            &with(&["--warp-size", "0"], &db),
            fail(&["--warp-size"]),
        ),
        comp(
            "warp_size_1000",
            &with(&["--warp-size", "1000"], &db),
            fail(&["--warp-size"]),
        ),
        comp(
            "warp_size_negative",
            &with(&["--warp-size=-1"], &db),
            usage(&["--warp-size"]),
        ),
        comp(
            "warp_size_letters",
            &with(&["--warp-size", "wide"], &db),
            usage(&["--warp-size"]),
        ),
        comp(
            "threads_0",
            &with(&["--threads", "0"], &db),
            fail(&["--threads"]),
        ),
        comp(
            "threads_100000",
            &with(&["--threads", "100000"], &db),
            fail(&["--threads"]),
        ),
        comp(
            "threads_negative",
            &with(&["--threads=-1"], &db),
            usage(&["--threads"]),
        ),
        comp(
            "threads_2pow64",
            &with(&["--threads", "18446744073709551616"], &db),
            usage(&["--threads"]),
        ),
        comp(
            "budget_zero",
            &with(&["--budget", "0"], &db),
            clean(&["--budget"]),
        ),
        comp(
            "budget_negative",
            &with(&["--budget=-5"], &db),
            usage(&["--max-steps"]),
        ),
        comp(
            "budget_letters",
            &with(&["--budget", "lots"], &db),
            usage(&["--max-steps"]),
        ),
        comp(
            "precision_bogus",
            &with(&["--precision", "bogus"], &db),
            fail(&["--precision", "bogus"]),
        ),
        comp(
            "precision_empty",
            &with(&["--precision", ""], &db),
            fail(&["--precision"]),
        ),
        comp(
            "override_no_equals",
            &with(&["--override", "scale"], &db),
            fail(&["--override"]),
        ),
        comp(
            "override_no_name",
            &with(&["--override", "=1"], &db),
            fail(&["override"]),
        ),
        comp(
            "override_no_value",
            &with(&["--override", "scale="], &db),
            fail(&["scale"]),
        ),
        comp(
            "override_inf",
            &with(&["--override", "scale=1e400"], &db),
            fail(&["scale"]),
        ),
        comp(
            "override_unknown",
            &with(&["--override", "nothing=1"], &db),
            fail(&["nothing"]),
        ),
        comp(
            "override_twice",
            &with(&["--override", "scale=1", "--override", "scale=2"], &db),
            clean(&["scale"]),
        ),
        comp(
            "unknown_flag",
            &with(&["--frobnicate"], &db),
            usage(&["--frobnicate"]),
        ),
        comp(
            "flag_without_value",
            &["--dispatch"],
            usage(&["--dispatch"]),
        ),
        comp("no_dispatch", &b, usage(&["--dispatch"])),
    ]
}

// -------------------------------------------------------------- scenes

/// A fragment of the shader the scene cases draw with: a triangle from
/// the vertex index, or positions from `@location(0)` (`vs_mesh`).
const SCENE_SHADER: &str = "\
@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let p = array(vec2(-1.0, -1.0), vec2(3.0, -1.0), vec2(-1.0, 3.0));
    return vec4<f32>(p[i % 3u], 0.0, 1.0);
}
@vertex
fn vs_mesh(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> {
    return vec4<f32>(p, 1.0);
}
@fragment
fn fs() -> @location(0) vec4<f32> {
    return vec4<f32>(1.0, 0.5, 0.25, 1.0);
}
";

/// The plain scene the cases start from: one target, one pass, one draw.
pub const BASE: &str = "\
size = [8, 8]

[targets.color]
format = \"rgba8unorm\"

[[pass]]
color = [{ target = \"color\", clear = [0.0, 0.0, 0.0, 1.0] }]

[[pass.draw]]
shader = \"shader.wgsl\"
vertex-entry = \"vs\"
fragment-entry = \"fs\"
";

/// `BASE` with a mesh `m` (`mesh`, a TOML table body) drawn by `vs_mesh`.
fn with_mesh(mesh: &str) -> String {
    format!(
        "{}\nmesh = \"m\"\n\n[meshes.m]\n{mesh}\n",
        BASE.replace("\"vs\"", "\"vs_mesh\"")
    )
}

/// `scene.toml:LINE:` for the first line of `text` containing `marker`.
fn at(text: &str, marker: &str) -> String {
    let line = text
        .lines()
        .position(|l| l.contains(marker))
        .unwrap_or_else(|| panic!("no `{marker}` in the scene"));
    format!("scene.toml:{}:", line + 1)
}

/// `wgsim render scene.toml -o out` on `toml` (with `shader.wgsl`).
fn scene(id: &str, toml: impl Into<Vec<u8>>, expect: Expect) -> Case {
    Case::new(
        format!("scene-{id}"),
        &["render", "{d}/scene.toml", "-o", "{d}/out"],
        expect,
    )
    .file("scene.toml", toml)
    .file("shader.wgsl", SCENE_SHADER)
    .may_write("out")
}

/// A scene case failing at the line of `marker`, with `more` needles.
fn scene_at(id: &str, toml: String, marker: &str, more: &[&str]) -> Case {
    let place = at(&toml, marker);
    let mut needles = vec![place.as_str()];
    needles.extend_from_slice(more);
    scene(id, toml.clone(), fail(&needles))
}

/// The case files of `tests/hostile/scenes/` (`# expect:` headers).
fn scene_files() -> Vec<Case> {
    let mut out = Vec::new();
    let dir = data_dir().join("scenes");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        let name = path.file_stem().unwrap().to_str().unwrap().to_string();
        let needles = headers(&text, "#", "expect");
        assert!(!needles.is_empty(), "{}: no `# expect:`", path.display());
        let exit = headers(&text, "#", "exit").first().copied();
        out.push(
            Case::new(
                format!("scene-file_{name}"),
                &["render", path.to_str().unwrap(), "-o", "{d}/out"],
                expectation(exit, &needles),
            )
            .may_write("out"),
        );
    }
    out
}

fn scenes() -> Vec<Case> {
    let b = BASE.to_string();
    let set = |from: &str, to: &str| -> String {
        assert!(BASE.contains(from), "{from}");
        BASE.replacen(from, to, 1)
    };
    let add = |more: &str| format!("{BASE}{more}\n");
    let big_inline: String = {
        let p: Vec<&str> = vec!["[0.0, 0.0, 0.0]"; 3];
        format!(
            "kind = \"inline\"\npositions = [{}]\nindices = [0, 1, 4000000000]",
            p.join(", ")
        )
    };
    let mut v = vec![
        scene_at("unknown_top_key", add("frobnicate = 1"), "frobnicate", &["frobnicate"]),
        scene_at("unknown_draw_key", add("wobble = true"), "wobble", &["wobble"]),
        scene_at("unknown_mesh_key", with_mesh("kind = \"cube\"\nsise = 2.0"), "[meshes.m]", &["sise"]),
        scene_at("size_wrong_type", set("size = [8, 8]", "size = \"big\""), "size =", &[]),
        scene_at("size_negative", set("size = [8, 8]", "size = [-8, 8]"), "size =", &[]),
        scene_at("size_float", set("size = [8, 8]", "size = [8.5, 8]"), "size =", &[]),
        scene_at("size_three", set("size = [8, 8]", "size = [8, 8, 8]"), "size =", &[]),
        scene("size_zero", set("size = [8, 8]", "size = [0, 0]"), fail(&["size 0x0"])),
        scene("size_100000", set("size = [8, 8]", "size = [100000, 100000]"), fail(&["100000x100000"])),
        scene_at("size_2pow32", set("size = [8, 8]", "size = [4294967296, 1]"), "size =", &[]),
        scene("target_size_huge", set("format = \"rgba8unorm\"", "format = \"rgba8unorm\"\nsize = [65536, 65536]"), fail(&["target `color`", "65536x65536"])),
        scene("target_size_zero", set("format = \"rgba8unorm\"", "format = \"rgba8unorm\"\nsize = [0, 8]"), fail(&["target `color`", "0x8"])),
        scene("target_samples_3", set("format = \"rgba8unorm\"", "format = \"rgba8unorm\"\nsamples = 3"), fail(&["target `color`", "samples"])),
        scene("target_samples_huge", set("format = \"rgba8unorm\"", "format = \"rgba8unorm\"\nsamples = 4000000000"), fail(&["target `color`", "samples"])),
        scene("scene_samples_3", format!("samples = 3\n{b}"), fail(&["target `color`", "3 samples"])),
        scene("subpixel_bits_100", format!("subpixel-bits = 100\n{b}"), fail(&["subpixel-bits = 100"])),
        scene("precision_bogus", format!("precision = \"bogus\"\n{b}"), fail(&["precision", "bogus"])),
        scene_at("format_bogus", set("rgba8unorm", "rgba9000"), "rgba9000", &["rgba9000"]),
        scene("texture_65536", add("[textures.t]\nkind = \"checker\"\nsize = [65536, 65536]"), fail(&["texture `t`", "65536"])),
        scene("texture_noise_huge", add("[textures.t]\nkind = \"noise\"\nsize = [100000, 100000]\noctaves = 4000000000"), fail(&["texture `t`", "octaves"])),
        scene("texture_sky_huge", add("[textures.t]\nkind = \"sky\"\nsize = 1000000000"), fail(&["texture `t`"])),
        scene("texture_checker_zero", add("[textures.t]\nkind = \"checker\"\nsize = [0, 0]"), fail(&["texture `t`"])),
        scene("texture_cells_zero", add("[textures.t]\nkind = \"checker\"\nsize = [8, 8]\ncells = 0"), fail(&["texture `t`", "cell"])),
        scene("texture_missing_png", add("[textures.t]\nkind = \"file\"\nfile = \"nope.png\""), fail(&["texture `t`", "nope.png"])),
        scene("texture_array_cycle", add("[textures.a]\nkind = \"array\"\nlayers = [\"b\"]\n\n[textures.b]\nkind = \"array\"\nlayers = [\"a\"]"), fail(&["texture `a`", "`b`"])),
        scene("texture_array_self", add("[textures.a]\nkind = \"array\"\nlayers = [\"a\"]"), fail(&["texture `a`"])),
        scene("texture_volume_dangling", add("[textures.v]\nkind = \"volume\"\nslices = [\"ghost\"]"), fail(&["texture `v`", "ghost"])),
        scene("texture_array_empty", add("[textures.a]\nkind = \"array\"\nlayers = []"), fail(&["texture `a`"])),
        scene_at("buffer_size_1e12", add("[buffers.u]\nfields = [{ f32 = 1.0 }]\nsize = 1000000000000"), "1000000000000", &["size"]),
        scene_at("buffer_size_negative", add("[buffers.u]\nfields = [{ f32 = 1.0 }]\nsize = -1"), "size = -1", &[]),
        scene_at("buffer_field_bogus", add("[buffers.u]\nfields = [{ f33 = 1.0 }]"), "f33", &[]),
        scene("buffer_camera_dangling", add("[buffers.u]\nfields = [{ mat4 = { view-projection = \"nocam\" } }]"), fail(&["buffer `u`", "nocam"])),
        scene_at("instances_4e9", set("fragment-entry = \"fs\"", "fragment-entry = \"fs\"\ninstances = 4000000000"), "instances", &["instances"]),
        scene_at("vertices_4e9", set("fragment-entry = \"fs\"", "fragment-entry = \"fs\"\nvertices = 4000000000"), "vertices", &["vertices"]),
        scene("sphere_segments_1e9", with_mesh("kind = \"sphere\"\nsegments = 1000000000\nrings = 1000000000"), fail(&["mesh `m`", "segments"])),
        scene("torus_sides_1e9", with_mesh("kind = \"torus\"\nsegments = 100000\nsides = 1000000000"), fail(&["mesh `m`", "torus"])),
        scene("plane_subdivisions_huge", with_mesh("kind = \"plane\"\nsubdivisions = 4000000000"), fail(&["mesh `m`", "subdivisions"])),
        scene("sphere_segments_zero", with_mesh("kind = \"sphere\"\nsegments = 0\nrings = 0"), fail(&["mesh `m`", "segments"])),
        scene("inline_index_out_of_range", with_mesh(&big_inline), fail(&["mesh `m`", "4000000000"])),
        scene("inline_empty", with_mesh("kind = \"inline\"\npositions = []"), clean(&["scene.toml"])),
        scene("inline_normals_short", with_mesh("kind = \"inline\"\npositions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]\nnormals = [[0.0, 0.0, 1.0]]"), fail(&["mesh `m`", "normals"])),
        scene("inline_nan_positions", with_mesh("kind = \"inline\"\npositions = [[nan, inf, -inf], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]"), clean(&["scene.toml"])),
        scene("mesh_obj_missing", with_mesh("kind = \"obj\"\nfile = \"nope.obj\""), fail(&["mesh `m`", "nope.obj"])),
        scene_at("mesh_dangling", set("fragment-entry = \"fs\"", "fragment-entry = \"fs\"\nmesh = \"ghost\""), "ghost", &["ghost"]),
        scene_at("target_dangling", set("target = \"color\"", "target = \"ghost\""), "ghost", &["ghost"]),
        scene_at("bind_dangling", set("fragment-entry = \"fs\"", "fragment-entry = \"fs\"\nbind = { \"0:0\" = \"ghost\" }"), "ghost", &["ghost"]),
        scene_at("bind_bad_key", set("fragment-entry = \"fs\"", "fragment-entry = \"fs\"\nbind = { \"zero:zero\" = \"color\" }"), "zero:zero", &["zero:zero"]),
        scene_at("bind_huge_group", set("fragment-entry = \"fs\"", "fragment-entry = \"fs\"\nbind = { \"99999999999:0\" = \"color\" }"), "99999999999", &[]),
        scene_at("shader_missing", set("shader.wgsl", "nope.wgsl"), "nope.wgsl", &["nope.wgsl"]),
        scene_at("shader_is_directory", set("shader.wgsl", "."), "shader = \".\"", &[]),
        scene("shader_entry_missing", set("\"fs\"", "\"nope\""), fail(&["scene.toml:10:", "nope"])),
        scene_at("target_name_dotdot", set("[targets.color]", "[targets.\"..\"]").replace("target = \"color\"", "target = \"..\""), "[targets.", &[".."]),
        scene_at("target_name_slash", set("[targets.color]", "[targets.\"a/b\"]").replace("target = \"color\"", "target = \"a/b\""), "[targets.", &["a/b"]),
        scene_at("target_name_absolute", set("[targets.color]", "[targets.\"/tmp/wgsim-hostile\"]").replace("target = \"color\"", "target = \"/tmp/wgsim-hostile\""), "[targets.", &["/tmp/wgsim-hostile"]),
        scene_at("target_name_empty", set("[targets.color]", "[targets.\"\"]").replace("target = \"color\"", "target = \"\""), "[targets.", &[]),
        scene_at("target_name_dot", set("[targets.color]", "[targets.\".\"]").replace("target = \"color\"", "target = \".\""), "[targets.", &[]),
        scene_at("target_name_nul", set("[targets.color]", "[targets.\"a\\u0000b\"]").replace("target = \"color\"", "target = \"a\\u0000b\""), "[targets.", &[]),
        scene_at("output_dangling", format!("output = [\"ghost\"]\n{b}"), "output", &["ghost"]),
        scene_at("depth_target_is_color", set("fragment-entry = \"fs\"", "fragment-entry = \"fs\"").replace("clear = [0.0, 0.0, 0.0, 1.0] }]", "clear = [0.0, 0.0, 0.0, 1.0] }]\ndepth = { target = \"color\", clear = 1.0 }"), "depth =", &["color"]),
        scene_at("viewport_negative", set("color = [", "viewport = { x = 0.0, y = 0.0, width = -8.0, height = 8.0 }\ncolor = ["), "viewport", &["viewport"]),
        scene_at("scissor_huge", set("color = [", "scissor = [0, 0, 4294967295, 4294967295]\ncolor = ["), "scissor", &["scissor"]),
        scene("write_mask_bogus", set("fragment-entry = \"fs\"", "fragment-entry = \"fs\"\nwrite-mask = \"xyz\""), fail(&["scene.toml:10:", "xyz"])),
        scene_at("blend_bogus", set("fragment-entry = \"fs\"", "fragment-entry = \"fs\"\nblend = \"sparkle\""), "blend", &[]),
        scene("overrides_unknown", set("fragment-entry = \"fs\"", "fragment-entry = \"fs\"\noverrides = { nothing = 1.0 }"), fail(&["scene.toml:10:", "nothing"])),
        scene("camera_fov_zero", add("[cameras.c]\neye = [0.0, 0.0, 1.0]\nfov-y = 0\n\n[buffers.u]\nfields = [{ mat4 = { view-projection = \"c\" } }]"), fail(&["camera `c`", "fov-y"])),
        scene_at("truncated_string", format!("{b}description = \"never ends"), "never ends", &[]),
        scene_at("truncated_table", format!("{b}[meshes."), "[meshes.", &[]),
        scene_at("duplicate_key", format!("size = [4, 4]\n{b}"), "size = [8, 8]", &["duplicate key"]),
    ];
    let mut nested = b.clone();
    nested.push_str(&format!(
        "description = {}1{}\n",
        "[".repeat(100_000),
        "]".repeat(100_000)
    ));
    v.push(scene("deep_arrays_100k", nested, fail(&["scene.toml:"])));
    let mut inline_tables = b.clone();
    inline_tables.push_str(&format!(
        "description = {}1{}\n",
        "{ a = ".repeat(50_000),
        " }".repeat(50_000)
    ));
    v.push(scene(
        "deep_inline_tables_50k",
        inline_tables,
        fail(&["scene.toml:"]),
    ));
    v.push(scene("empty_file", "", fail(&["scene.toml"])));
    v.push(scene("no_passes", "size = [8, 8]\n", fail(&["scene.toml"])));
    v.push(scene(
        "invalid_utf8",
        b"size = [8, 8]\ndescription = \"\xff\xfe\"\n".to_vec(),
        fail(&["scene.toml"]),
    ));
    v.push(scene(
        "binary_garbage",
        (0u32..2048)
            .map(|i| (i.wrapping_mul(40503) >> 7) as u8)
            .collect::<Vec<u8>>(),
        fail(&["scene.toml"]),
    ));
    v.push(
        scene(
            "obj_garbage",
            with_mesh("kind = \"obj\"\nfile = \"m.obj\""),
            fail(&["m.obj"]),
        )
        .file(
            "m.obj",
            (0u32..4096)
                .map(|i| (i.wrapping_mul(2_654_435_761) >> 11) as u8)
                .collect::<Vec<u8>>(),
        ),
    );
    v.push(
        scene(
            "obj_index_out_of_range",
            with_mesh("kind = \"obj\"\nfile = \"m.obj\""),
            fail(&["m.obj"]),
        )
        .file("m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 999999\n"),
    );
    v.push(
        scene(
            "obj_empty",
            with_mesh("kind = \"obj\"\nfile = \"m.obj\""),
            fail(&["m.obj"]),
        )
        .file("m.obj", ""),
    );
    v.push(
        scene(
            "obj_nan",
            with_mesh("kind = \"obj\"\nfile = \"m.obj\""),
            clean(&["m.obj"]),
        )
        .file("m.obj", "v nan inf -inf\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
    );
    v.push(
        scene(
            "obj_directory",
            with_mesh("kind = \"obj\"\nfile = \"objdir\""),
            fail(&["objdir"]),
        )
        .setup(|d| std::fs::create_dir(d.join("objdir")).unwrap()),
    );
    v.push(
        scene(
            "png_garbage",
            add("[textures.t]\nkind = \"file\"\nfile = \"t.png\""),
            fail(&["t.png"]),
        )
        .file(
            "t.png",
            b"\x89PNG\r\n\x1a\ngarbage garbage garbage".to_vec(),
        ),
    );
    v.push(
        scene(
            "png_truncated",
            add("[textures.t]\nkind = \"file\"\nfile = \"t.png\""),
            fail(&["t.png"]),
        )
        .file("t.png", truncated_png()),
    );
    v.push(
        scene(
            "png_huge_header",
            add("[textures.t]\nkind = \"file\"\nfile = \"t.png\""),
            fail(&["t.png"]),
        )
        .file("t.png", huge_png_header()),
    );
    v
}

/// A valid 4x4 PNG cut in the middle of its data.
fn truncated_png() -> Vec<u8> {
    let mut png = huge_png_header_with(4, 4);
    png.extend_from_slice(&[0, 0, 0, 20, b'I', b'D', b'A', b'T', 0x78, 0x9c]);
    png
}

/// A PNG whose header claims 2^31-1 x 2^31-1 pixels.
fn huge_png_header() -> Vec<u8> {
    let mut png = huge_png_header_with(0x7fff_ffff, 0x7fff_ffff);
    png.extend_from_slice(&[0, 0, 0, 0, b'I', b'E', b'N', b'D', 0xAE, 0x42, 0x60, 0x82]);
    png
}

/// A PNG signature and IHDR chunk (RGBA8) of `w` x `h`, CRC included.
fn huge_png_header_with(w: u32, h: u32) -> Vec<u8> {
    let mut chunk = b"IHDR".to_vec();
    chunk.extend_from_slice(&w.to_be_bytes());
    chunk.extend_from_slice(&h.to_be_bytes());
    chunk.extend_from_slice(&[8, 6, 0, 0, 0]);
    let crc = crc32(&chunk);
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend_from_slice(&13u32.to_be_bytes());
    png.extend_from_slice(&chunk);
    png.extend_from_slice(&crc.to_be_bytes());
    png
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

// ------------------------------------------------------------ debugger

/// `wgsim debug` on `tests/debug/loop.wgsl` (global id 3) fed `stdin`.
fn dbg(id: &str, stdin: impl Into<Vec<u8>>, needles: &[&str]) -> Case {
    Case::new(
        format!("dbg-{id}"),
        &[
            "debug",
            "{r}/tests/debug/loop.wgsl",
            "--global-id",
            "3",
            "--dispatch",
            "1",
            "--buffer",
            "0:0:32",
        ],
        session(needles),
    )
    .stdin(stdin)
}

/// A `wgsim debug` invocation with bad arguments.
fn dbg_args(id: &str, args: &[&str], expect: Expect) -> Case {
    let mut all = vec!["debug"];
    all.extend_from_slice(args);
    Case::new(format!("dbg-{id}"), &all, expect)
}

fn debugger() -> Vec<Case> {
    let deep = format!("print {}acc{}\n", "(".repeat(100_000), ")".repeat(100_000));
    let deep_cond = format!(
        "break 19 if {}acc{} > 1.0\n",
        "(".repeat(100_000),
        ")".repeat(100_000)
    );
    let neg_cond = format!("break 19 if {}acc > 1.0\n", "!".repeat(100_000));
    let mb_line = format!("print {}\n", "a".repeat(1 << 20));
    let mb_cmd = format!("{}\n", "z".repeat(1 << 20));
    let many: String = "stepi\n".repeat(5000);
    let loop_shader = "{r}/tests/debug/loop.wgsl";
    let tri = "{r}/shaders/render/triangle.wgsl";
    let mut v = vec![
        dbg("unknown_command", "frobnicate\n", &["frobnicate"]),
        dbg("print_parens_100k", deep, &["error"]),
        dbg("print_minus_chain", "print ------acc\n", &["error"]),
        dbg(
            "print_minus_100k",
            format!("print {}acc\n", "-".repeat(100_000)),
            &["error"],
        ),
        dbg(
            "print_missing_var",
            "print nothing_here\n",
            &["nothing_here"],
        ),
        dbg("print_1mb_name", mb_line, &["error"]),
        dbg(
            "print_index_huge",
            "print gid[99999999999999999999]\n",
            &["error"],
        ),
        dbg("print_index_negative", "print gid[-1]\n", &["error"]),
        dbg("print_index_2pow32", "print gid[4294967296]\n", &["error"]),
        dbg("print_long_swizzle", "print gid.xyzwxyzwxyzw\n", &["error"]),
        dbg("print_trailing_garbage", "print acc acc ]]\n", &["error"]),
        dbg(
            "print_field_chain",
            format!("print gid{}\n", ".x".repeat(50_000)),
            &["error"],
        ),
        dbg("break_zero", "break 0\n", &["line numbers start at 1"]),
        dbg("break_negative", "break -1\n", &["break"]),
        dbg("break_1e20", "break 1e20\n", &["1e20"]),
        dbg(
            "break_20_digits",
            "break 100000000000000000000\n",
            &["100000000000000000000"],
        ),
        dbg("break_2pow32", "break 4294967296\n", &["4294967296"]),
        dbg("break_beyond_file", "break 999\n", &["999"]),
        dbg("break_cond_parens_100k", deep_cond, &["error"]),
        dbg("break_cond_not_100k", neg_cond, &["error"]),
        dbg("break_cond_dangling_op", "break 19 if acc >\n", &["error"]),
        dbg("break_cond_ands", "break 19 if &&&& ||\n", &["error"]),
        dbg(
            "break_cond_huge_number",
            "break 19 if acc > 1e999999\ncontinue\n",
            &["19"],
        ),
        dbg("break_nan_bogus", "break nan bogus\n", &["bogus"]),
        dbg("delete_huge", "delete 99999999999999999999\n", &["error"]),
        dbg("delete_negative", "delete -1\n", &["error"]),
        dbg("delete_missing", "delete 7\n", &["7"]),
        dbg("list_zero", "list 0\n", &["list"]),
        dbg("list_negative", "list -5\n", &["error"]),
        dbg("list_huge", "list 99999999999999999999\n", &["error"]),
        dbg("list_beyond_file", "list 99999\n", &["99999"]),
        dbg(
            "watch_missing_var",
            "watch nothing_here\n",
            &["nothing_here"],
        ),
        dbg(
            "watch_parens",
            format!("watch {}\n", "(".repeat(100_000)),
            &["error"],
        ),
        dbg(
            "lanes_missing_var",
            "lanes nothing_here\n",
            &["nothing_here"],
        ),
        dbg("info_bogus", "info bogus\n", &["bogus"]),
        dbg(
            "binary_garbage",
            (0u32..4096)
                .map(|i| (i.wrapping_mul(2_654_435_761) >> 9) as u8)
                .collect::<Vec<u8>>(),
            &["error"],
        ),
        dbg(
            "invalid_utf8_line",
            b"print \xff\xfe\n".to_vec(),
            &["UTF-8"],
        ),
        dbg("nul_bytes", b"print a\0c\n".to_vec(), &["error"]),
        dbg("1mb_command", mb_cmd, &["error"]),
        dbg("empty_stdin", "", &["debugging"]),
        dbg("whitespace_only", "   \n\t\n\n", &["debugging"]),
        dbg("no_final_newline", "print acc", &["acc"]),
        dbg(
            "continue_past_end",
            "run\ncontinue\ncontinue\nstep\nnext\nfinish\n",
            &["error"],
        ),
        dbg(
            "reverse_at_start",
            "reverse-step\nreverse-continue\n",
            &["(wgsim)"],
        ),
        dbg("finish_at_top", "finish\n", &["(wgsim)"]),
        dbg(
            "stepi_5000_then_reverse",
            format!("{many}reverse-continue\nprint acc\n"),
            &["acc"],
        ),
        dbg("carriage_returns", "print acc\r\nbreak 19\r\n", &["acc"]),
        dbg_args(
            "global_id_outside",
            &[
                loop_shader,
                "--global-id",
                "999999",
                "--dispatch",
                "1",
                "--buffer",
                "0:0:32",
            ],
            fail(&["--global-id", "999999"]),
        ),
        dbg_args(
            "global_id_negative",
            &[
                loop_shader,
                "--global-id=-1",
                "--dispatch",
                "1",
                "--buffer",
                "0:0:32",
            ],
            fail(&["--global-id"]),
        ),
        dbg_args(
            "global_id_letters",
            &[
                loop_shader,
                "--global-id",
                "a,b",
                "--dispatch",
                "1",
                "--buffer",
                "0:0:32",
            ],
            fail(&["--global-id"]),
        ),
        dbg_args(
            "commands_missing",
            &[
                loop_shader,
                "--global-id",
                "3",
                "--dispatch",
                "1",
                "--buffer",
                "0:0:32",
                "--commands",
                "{d}/nope.txt",
            ],
            fail(&["nope.txt"]),
        ),
        dbg_args(
            "commands_directory",
            &[
                loop_shader,
                "--global-id",
                "3",
                "--dispatch",
                "1",
                "--buffer",
                "0:0:32",
                "--commands",
                "{d}",
            ],
            fail(&["{d}"]),
        ),
        dbg_args(
            "commands_dev_zero",
            &[
                loop_shader,
                "--global-id",
                "3",
                "--dispatch",
                "1",
                "--buffer",
                "0:0:32",
                "--commands",
                "/dev/zero",
            ],
            fail(&["/dev/zero"]),
        ),
        dbg_args(
            "pixel_outside",
            &[tri, "--pixel", "99999,99999", "--size", "8x8"],
            fail(&["99999,99999"]),
        ),
        dbg_args(
            "pixel_negative",
            &[tri, "--pixel=-1,0", "--size", "8x8"],
            fail(&["--pixel"]),
        ),
        dbg_args(
            "vertex_huge",
            &[tri, "--vertex", "4000000000", "--size", "8x8"],
            fail(&["vertex 4000000000"]),
        ),
        dbg_args(
            "sample_outside",
            &[tri, "--pixel", "1,1", "--sample", "99", "--size", "8x8"],
            fail(&["--sample"]),
        ),
        dbg_args(
            "pass_outside",
            &[tri, "--pixel", "1,1", "--pass", "99", "--size", "8x8"],
            fail(&["--pass"]),
        ),
        dbg_args(
            "both_pixel_and_global_id",
            &[
                loop_shader,
                "--pixel",
                "1,1",
                "--global-id",
                "3",
                "--dispatch",
                "1",
            ],
            fail(&["--pixel"]),
        ),
        dbg_args(
            "nothing_to_follow",
            &[loop_shader, "--dispatch", "1", "--buffer", "0:0:32"],
            fail(&["--global-id"]),
        ),
    ];
    v.push(
        dbg_args(
            "commands_file_garbage",
            &[
                loop_shader,
                "--global-id",
                "3",
                "--dispatch",
                "1",
                "--buffer",
                "0:0:32",
                "--commands",
                "{d}/c.txt",
            ],
            session(&["error"]),
        )
        .file("c.txt", b"\xff\xfe\x00\x01 break\nprint ((((\n".to_vec()),
    );
    v
}

// ----------------------------------------------------------------- DAP

/// `body` framed with its Content-Length.
fn frame(body: &str) -> Vec<u8> {
    let body = body.replace("{r}", super::root().to_str().unwrap());
    format!("Content-Length: {}\r\n\r\n{body}", body.len()).into_bytes()
}

/// A valid `initialize` request with seq 77: sent after bad input, its
/// response shows the server kept going.
fn init77() -> Vec<u8> {
    frame(r#"{"seq":77,"type":"request","command":"initialize","arguments":{}}"#)
}

const RECOVERED: &str = "\"request_seq\":77";

/// `wgsim dap` fed `bytes`.
fn dap_case(id: &str, bytes: Vec<u8>, needles: &[&str]) -> Case {
    Case::new(format!("dap-{id}"), &["dap"], session(needles)).stdin(bytes)
}

/// Bad bytes, then `initialize`: the server must answer it.
fn dap_recovers(id: &str, bad: &[u8], needles: &[&str]) -> Case {
    let mut bytes = bad.to_vec();
    bytes.extend(init77());
    let mut all = vec![RECOVERED];
    all.extend_from_slice(needles);
    dap_case(id, bytes, &all)
}

/// A request (`seq` 5) after `initialize` (seq 1) and a launch of
/// `tests/dap/scale.wgsl`, then `init77`: the bad request must get a
/// failed response and the server must keep going.
fn dap_request(id: &str, request: &str) -> Case {
    let mut bytes = frame(r#"{"seq":1,"type":"request","command":"initialize","arguments":{}}"#);
    bytes.extend(frame(r#"{"seq":2,"type":"request","command":"launch","arguments":{"program":"{r}/tests/dap/scale.wgsl","globalId":[5,0,0],"dispatch":[1],"buffers":["0:0:32"],"warpSize":4}}"#));
    bytes.extend(frame(request));
    bytes.extend(init77());
    dap_case(
        id,
        bytes,
        &[RECOVERED, "\"request_seq\":5", "\"success\":false"],
    )
}

fn dap() -> Vec<Case> {
    let init = r#"{"seq":1,"type":"request","command":"initialize","arguments":{}}"#;
    let deep = format!(
        r#"{{"seq":5,"type":"request","command":"evaluate","arguments":{{"expression":"{}x{}"}}}}"#,
        "(".repeat(100_000),
        ")".repeat(100_000)
    );
    let deep_json = format!("{}1{}", "[".repeat(100_000), "]".repeat(100_000));
    let mut v = vec![
        dap_case(
            "length_huge",
            b"Content-Length: 99999999999\r\n\r\nhello".to_vec(),
            &["Content-Length"],
        ),
        dap_case(
            "length_2pow64",
            b"Content-Length: 18446744073709551616\r\n\r\n{}".to_vec(),
            &["Content-Length"],
        ),
        dap_case(
            "length_negative",
            b"Content-Length: -5\r\n\r\n{}".to_vec(),
            &["Content-Length"],
        ),
        dap_case(
            "length_letters",
            b"Content-Length: ten\r\n\r\n{}".to_vec(),
            &["Content-Length"],
        ),
        dap_case(
            "length_missing",
            format!("X-Other: 1\r\n\r\n{init}").into_bytes(),
            &["Content-Length"],
        ),
        dap_case(
            "length_empty",
            b"Content-Length:\r\n\r\n{}".to_vec(),
            &["Content-Length"],
        ),
        dap_case(
            "length_duplicate_conflict",
            format!(
                "Content-Length: 2\r\nContent-Length: {}\r\n\r\n{init}",
                init.len()
            )
            .into_bytes(),
            &["Content-Length"],
        ),
        dap_case("header_no_end", b"Content-Length: 10\r\n".to_vec(), &[]),
        dap_case("header_1mb", vec![b'A'; 1 << 20], &[]),
        dap_case("header_endless_lines", b"X: y\r\n".repeat(200_000), &[]),
        dap_case(
            "body_truncated",
            b"Content-Length: 100\r\n\r\n{\"seq\":1".to_vec(),
            &[],
        ),
        dap_case(
            "body_max_length_truncated",
            b"Content-Length: 67108864\r\n\r\n{".to_vec(),
            &[],
        ),
        dap_case("length_zero", b"Content-Length: 0\r\n\r\n".to_vec(), &[]),
        dap_case(
            "binary_garbage",
            (0u32..8192)
                .map(|i| (i.wrapping_mul(2_654_435_761) >> 7) as u8)
                .collect(),
            &[],
        ),
        dap_case("nul_bytes", vec![0u8; 4096], &[]),
        dap_recovers("json_malformed", &frame("{\"seq\":1,"), &["not JSON"]),
        dap_recovers("json_array", &frame("[]"), &["not a request"]),
        dap_recovers("json_number", &frame("42"), &["not a request"]),
        dap_recovers("json_string", &frame("\"request\""), &["not a request"]),
        dap_recovers("json_null", &frame("null"), &["not a request"]),
        dap_recovers("json_deep_100k", &frame(&deep_json), &[]),
        dap_recovers(
            "body_invalid_utf8",
            b"Content-Length: 4\r\n\r\n\xff\xfe\xfd\xfc",
            &[],
        ),
        dap_recovers("body_bom", b"Content-Length: 5\r\n\r\n\xef\xbb\xbf{}", &[]),
        dap_recovers("length_zero_then_more", b"Content-Length: 0\r\n\r\n", &[]),
        dap_recovers("lowercase_header", b"content-length: 2\r\n\r\n{}", &[]),
        dap_recovers(
            "extra_header",
            &format!(
                "Content-Type: application/json\r\nContent-Length: {}\r\n\r\n{init}",
                init.len()
            )
            .into_bytes(),
            &["\"request_seq\":1"],
        ),
        dap_recovers(
            "seq_negative",
            &frame(r#"{"seq":-1,"type":"request","command":"initialize"}"#),
            &[],
        ),
        dap_recovers(
            "seq_string",
            &frame(r#"{"seq":"1","type":"request","command":"initialize"}"#),
            &["not a request"],
        ),
        dap_recovers(
            "seq_huge",
            &frame(r#"{"seq":1e300,"type":"request","command":"initialize"}"#),
            &[],
        ),
        dap_recovers(
            "command_number",
            &frame(r#"{"seq":3,"type":"request","command":7}"#),
            &["not a request"],
        ),
        dap_recovers(
            "type_event",
            &frame(r#"{"seq":3,"type":"event","event":"stopped"}"#),
            &[],
        ),
        dap_recovers(
            "type_response",
            &frame(r#"{"seq":3,"type":"response","request_seq":1,"success":true,"command":"x"}"#),
            &[],
        ),
        dap_recovers(
            "unknown_command",
            &frame(r#"{"seq":3,"type":"request","command":"frobnicate","arguments":{}}"#),
            &["\"request_seq\":3", "\"success\":false"],
        ),
        dap_recovers(
            "arguments_array",
            &frame(r#"{"seq":3,"type":"request","command":"initialize","arguments":[1,2]}"#),
            &["\"request_seq\":3"],
        ),
        dap_recovers(
            "launch_program_number",
            &frame(r#"{"seq":3,"type":"request","command":"launch","arguments":{"program":42}}"#),
            &["\"request_seq\":3", "\"success\":false", "program"],
        ),
        dap_recovers(
            "launch_missing_file",
            &frame(
                r#"{"seq":3,"type":"request","command":"launch","arguments":{"program":"/nonexistent/x.wgsl","globalId":[0],"dispatch":[1],"buffers":["0:0:32"]}}"#,
            ),
            &["\"request_seq\":3", "\"success\":false", "x.wgsl"],
        ),
        dap_recovers(
            "launch_directory",
            &frame(
                r#"{"seq":3,"type":"request","command":"launch","arguments":{"program":"/","globalId":[0],"dispatch":[1]}}"#,
            ),
            &["\"request_seq\":3", "\"success\":false"],
        ),
        dap_recovers(
            "launch_huge_buffer",
            &frame(
                r#"{"seq":3,"type":"request","command":"launch","arguments":{"program":"{r}/tests/dap/scale.wgsl","globalId":[0],"dispatch":[1],"buffers":["0:0:1000000000000"]}}"#,
            ),
            &["\"request_seq\":3", "\"success\":false", "buffer"],
        ),
        dap_recovers(
            "launch_dispatch_huge",
            &frame(
                r#"{"seq":3,"type":"request","command":"launch","arguments":{"program":"{r}/tests/dap/scale.wgsl","globalId":[0],"dispatch":[65535,65535,65535],"buffers":["0:0:32"]}}"#,
            ),
            &["\"request_seq\":3"],
        ),
        dap_recovers(
            "launch_warp_size_bad",
            &frame(
                r#"{"seq":3,"type":"request","command":"launch","arguments":{"program":"{r}/tests/dap/scale.wgsl","globalId":[0],"dispatch":[1],"buffers":["0:0:32"],"warpSize":3}}"#,
            ),
            &["\"request_seq\":3", "\"success\":false", "warp"],
        ),
        dap_recovers(
            "launch_global_id_strings",
            &frame(
                r#"{"seq":3,"type":"request","command":"launch","arguments":{"program":"{r}/tests/dap/scale.wgsl","globalId":["a"],"dispatch":[1],"buffers":["0:0:32"]}}"#,
            ),
            &["\"request_seq\":3", "\"success\":false"],
        ),
        dap_recovers(
            "threads_before_launch",
            &frame(r#"{"seq":3,"type":"request","command":"threads","arguments":{}}"#),
            &["\"request_seq\":3"],
        ),
        dap_recovers(
            "stack_before_launch",
            &frame(
                r#"{"seq":3,"type":"request","command":"stackTrace","arguments":{"threadId":1}}"#,
            ),
            &["\"request_seq\":3", "\"success\":false"],
        ),
        dap_recovers(
            "next_before_launch",
            &frame(r#"{"seq":3,"type":"request","command":"next","arguments":{"threadId":1}}"#),
            &["\"request_seq\":3", "\"success\":false"],
        ),
        dap_recovers("many_initialize", &frame(init).repeat(2000), &[]),
        dap_request(
            "set_breakpoints_string",
            r#"{"seq":5,"type":"request","command":"setBreakpoints","arguments":{"source":{"path":"{r}/tests/dap/scale.wgsl"},"breakpoints":"x"}}"#,
        ),
        dap_request(
            "variables_negative_ref",
            r#"{"seq":5,"type":"request","command":"variables","arguments":{"variablesReference":-1}}"#,
        ),
        dap_request(
            "variables_huge_ref",
            r#"{"seq":5,"type":"request","command":"variables","arguments":{"variablesReference":1e20}}"#,
        ),
        dap_request(
            "scopes_bad_frame",
            r#"{"seq":5,"type":"request","command":"scopes","arguments":{"frameId":999999999}}"#,
        ),
        dap_request("evaluate_parens_100k", &deep),
        dap_request(
            "evaluate_number_arg",
            r#"{"seq":5,"type":"request","command":"evaluate","arguments":{"expression":5}}"#,
        ),
        dap_request(
            "next_bad_thread",
            r#"{"seq":5,"type":"request","command":"next","arguments":{"threadId":"two"}}"#,
        ),
        dap_request(
            "exception_filters_bogus",
            r#"{"seq":5,"type":"request","command":"setExceptionBreakpoints","arguments":{"filters":["bogus"]}}"#,
        ),
    ];
    let mut bps = frame(init);
    bps.extend(frame(r#"{"seq":2,"type":"request","command":"launch","arguments":{"program":"{r}/tests/dap/scale.wgsl","globalId":[5,0,0],"dispatch":[1],"buffers":["0:0:32"],"warpSize":4}}"#));
    bps.extend(frame(r#"{"seq":3,"type":"request","command":"setBreakpoints","arguments":{"source":{"path":"{r}/tests/dap/scale.wgsl"},"breakpoints":[{"line":0},{"line":-1},{"line":1e20},{"line":99999},{"line":18,"condition":"((((("}]}}"#));
    bps.extend(init77());
    v.push(dap_case(
        "breakpoint_lines_hostile",
        bps,
        &[RECOVERED, "\"request_seq\":3"],
    ));
    v
}

// -------------------------------------------------------- output paths

/// `wgsim render` of the bare triangle shader at 8x8 to `-o out`.
fn render_to(id: &str, out: &str, expect: Expect) -> Case {
    Case::new(
        format!("out-{id}"),
        &[
            "render",
            "{r}/shaders/render/triangle.wgsl",
            "--size",
            "8x8",
            "-o",
            out,
        ],
        expect,
    )
}

/// `wgsim render` of a two-target scene (`a`, `b`) to `-o out`.
fn scene_to(id: &str, out: &str, expect: Expect) -> Case {
    let toml = BASE.replace(
        "size = [8, 8]",
        "size = [8, 8]\noutput = [\"color\", \"second\"]",
    ) + "\n[targets.second]\nformat = \"rgba8unorm\"\n";
    Case::new(
        format!("out-{id}"),
        &["render", "{d}/scene.toml", "-o", out],
        expect,
    )
    .file("scene.toml", toml)
    .file("shader.wgsl", SCENE_SHADER)
}

fn symlink(target: impl AsRef<Path>, link: impl AsRef<Path>) {
    std::os::unix::fs::symlink(target, link).unwrap();
}

fn sentinel(d: &Path) {
    std::fs::create_dir_all(d.join("outside")).unwrap();
    std::fs::write(d.join("outside/sentinel.png"), "keep me").unwrap();
}

/// The sentinel file still holds its text.
fn sentinel_kept(d: &Path) -> Result<(), String> {
    match std::fs::read_to_string(d.join("outside/sentinel.png")) {
        Ok(s) if s == "keep me" => Ok(()),
        other => Err(format!("outside/sentinel.png was touched: {other:?}")),
    }
}

fn dev_null_kept(_: &Path) -> Result<(), String> {
    use std::os::unix::fs::FileTypeExt;
    let meta = std::fs::metadata("/dev/null").map_err(|e| e.to_string())?;
    if meta.file_type().is_char_device() {
        Ok(())
    } else {
        Err("/dev/null is no longer a device".into())
    }
}

fn output_paths() -> Vec<Case> {
    let long = format!("{{d}}/{}.png", "n".repeat(300));
    let long_dir = format!("{{d}}/{}/o.png", "n".repeat(300));
    let deep_missing = format!("{{d}}/{}o.png", "x/".repeat(200));
    let bad_shader =
        "@vertex fn vs() -> @builtin(position) vec4<f32> { return vec4<f32>(0.0) +; }\n";
    vec![
        render_to("bare_to_directory", "{d}/adir", fail(&["adir"]))
            .setup(|d| std::fs::create_dir(d.join("adir")).unwrap()),
        render_to("bare_to_dot", "{d}/.", fail(&["{d}/."])),
        render_to("bare_to_root", "/", fail(&["/"])),
        render_to(
            "bare_parent_missing",
            "{d}/no/such/o.png",
            fail(&["{d}/no/such/o.png"]),
        ),
        render_to(
            "bare_parent_is_file",
            "{d}/file.txt/o.png",
            fail(&["file.txt"]),
        )
        .file("file.txt", "x"),
        render_to("bare_trailing_slash", "{d}/o.png/", fail(&["o.png/"])),
        render_to("bare_name_300_bytes", &long, fail(&["nnnnnnnn"])),
        render_to("bare_dir_300_bytes", &long_dir, fail(&["nnnnnnnn"])),
        render_to("bare_200_missing_dirs", &deep_missing, fail(&["x/x/x"])),
        render_to("bare_empty_path", "", usage(&["--output"])),
        render_to("bare_dev_null", "/dev/null", ok(&[])).check(dev_null_kept),
        render_to("bare_dev_full", "/dev/full", fail(&["/dev/full"])),
        render_to(
            "bare_proc",
            "/proc/wgsim-hostile.png",
            fail(&["/proc/wgsim-hostile.png"]),
        ),
        render_to(
            "bare_sys",
            "/sys/wgsim-hostile.png",
            fail(&["/sys/wgsim-hostile.png"]),
        ),
        render_to("bare_through_dir_link", "{d}/link/o.png", ok(&[]))
            .setup(|d| {
                sentinel(d);
                symlink(d.join("outside"), d.join("link"));
            })
            .may_write("outside/o.png")
            .check(sentinel_kept),
        render_to("bare_link_to_file", "{d}/link.png", ok(&[]))
            .setup(|d| {
                sentinel(d);
                symlink(d.join("outside/sentinel.png"), d.join("link.png"));
            })
            .may_write("outside/sentinel.png"),
        render_to(
            "bare_dangling_link_missing_dir",
            "{d}/dangling.png",
            fail(&["dangling.png"]),
        )
        .setup(|d| symlink(d.join("gone/x.png"), d.join("dangling.png"))),
        render_to(
            "bare_dangling_link",
            "{d}/dangling.png",
            clean(&["dangling.png"]),
        )
        .setup(|d| symlink(d.join("x.png"), d.join("dangling.png")))
        .may_write("x.png"),
        render_to("bare_link_loop", "{d}/loop.png", fail(&["loop.png"])).setup(|d| {
            symlink(d.join("loop2.png"), d.join("loop.png"));
            symlink(d.join("loop.png"), d.join("loop2.png"));
        }),
        render_to("bare_link_to_dir", "{d}/dirlink", fail(&["dirlink"]))
            .setup(|d| {
                sentinel(d);
                symlink(d.join("outside"), d.join("dirlink"));
            })
            .check(sentinel_kept),
        render_to("bare_ok_here", "{d}/o.png", ok(&[])).may_write("o.png"),
        render_to("bare_non_utf8_name", "{d}/\u{fffd}.png", ok(&[])).may_write("\u{fffd}.png"),
        Case::new(
            "out-bare_invalid_utf8_path",
            &[
                "render",
                "{r}/shaders/render/triangle.wgsl",
                "--size",
                "8x8",
                "-o",
            ],
            clean(&["-o"]),
        )
        .raw_arg(b"{d}/\xff\xfe.png")
        .may_write("\u{fffd}"),
        Case::new(
            "out-bare_failed_keeps_file",
            &[
                "render",
                "{d}/bad.wgsl",
                "--size",
                "8x8",
                "-o",
                "{d}/outside/sentinel.png",
            ],
            fail(&["bad.wgsl:1:"]),
        )
        .file("bad.wgsl", bad_shader)
        .setup(sentinel)
        .check(sentinel_kept),
        Case::new(
            "out-bare_default_output_here",
            &["render", "{d}/t.wgsl", "--size", "8x8"],
            ok(&[]),
        )
        .file(
            "t.wgsl",
            std::fs::read(super::root().join("shaders/render/triangle.wgsl")).unwrap(),
        )
        .may_write("t.png"),
        scene_to("scene_to_file", "{d}/file.txt", fail(&["file.txt"])).file("file.txt", "x"),
        scene_to(
            "scene_parent_missing",
            "{d}/no/such/dir",
            clean(&["{d}/no/such/dir"]),
        )
        .may_write("no"),
        scene_to("scene_to_dev_null", "/dev/null", fail(&["/dev/null"])).check(dev_null_kept),
        scene_to(
            "scene_to_proc",
            "/proc/wgsim-hostile",
            fail(&["/proc/wgsim-hostile"]),
        ),
        scene_to(
            "scene_trailing_slash_file",
            "{d}/file.txt/",
            fail(&["file.txt"]),
        )
        .file("file.txt", "x"),
        scene_to(
            "scene_name_300_bytes",
            &format!("{{d}}/{}", "n".repeat(300)),
            fail(&["nnnnnnnn"]),
        ),
        scene_to("scene_into_dir_link", "{d}/link", ok(&[]))
            .setup(|d| {
                sentinel(d);
                symlink(d.join("outside"), d.join("link"));
            })
            .may_write("outside/scene-color.png")
            .may_write("outside/scene-second.png")
            .check(sentinel_kept),
        scene_to("scene_dangling_dir_link", "{d}/link", fail(&["link"]))
            .setup(|d| symlink(d.join("gone"), d.join("link"))),
        scene_to("scene_ok", "{d}/out", ok(&[])).may_write("out"),
        scene_to(
            "scene_target_file_is_dir",
            "{d}/out",
            fail(&["scene-second.png"]),
        )
        .setup(|d| {
            std::fs::create_dir_all(d.join("out/scene-second.png")).unwrap();
            std::fs::write(d.join("out/scene-color.png"), "old").unwrap();
            std::fs::write(d.join("out/sentinel.txt"), "keep").unwrap();
        }),
        Case::new(
            "out-scene_failed_keeps_outputs",
            &["render", "{d}/scene.toml", "-o", "{d}/out"],
            fail(&["scene.toml:"]),
        )
        .file(
            "scene.toml",
            BASE.replace(
                "size = [8, 8]",
                "size = [8, 8]\noutput = [\"color\", \"ghost\"]",
            ),
        )
        .file("shader.wgsl", SCENE_SHADER)
        .setup(|d| {
            std::fs::create_dir_all(d.join("out")).unwrap();
            std::fs::write(d.join("out/scene-color.png"), "old").unwrap();
            std::fs::write(d.join("out/sentinel.txt"), "keep").unwrap();
        }),
        Case::new(
            "out-scene_shader_error_keeps_outputs",
            &["render", "{d}/scene.toml", "-o", "{d}/out"],
            fail(&["shader.wgsl:1:"]),
        )
        .file("scene.toml", BASE)
        .file("shader.wgsl", bad_shader)
        .setup(|d| {
            std::fs::create_dir_all(d.join("out")).unwrap();
            std::fs::write(d.join("out/scene-color.png"), "old").unwrap();
        }),
        Case::new(
            "out-heatmap_to_directory",
            &[
                "render",
                "{r}/shaders/render/triangle.wgsl",
                "--size",
                "8x8",
                "-o",
                "{d}/o.png",
                "--heatmap",
                "overdraw",
                "{d}",
            ],
            fail(&["{d}"]),
        ),
        Case::new(
            "out-heatmap_parent_missing",
            &[
                "render",
                "{r}/shaders/render/triangle.wgsl",
                "--size",
                "8x8",
                "-o",
                "{d}/o.png",
                "--heatmap",
                "cost",
                "{d}/no/h.png",
            ],
            fail(&["no/h.png"]),
        )
        .may_write("o.png"),
        Case::new(
            "out-heatmap_bogus_kind",
            &[
                "render",
                "{r}/shaders/render/triangle.wgsl",
                "--size",
                "8x8",
                "-o",
                "{d}/o.png",
                "--heatmap",
                "sparkle",
                "{d}/h.png",
            ],
            fail(&["sparkle"]),
        ),
        Case::new(
            "out-heatmap_dev_full",
            &[
                "render",
                "{r}/shaders/render/triangle.wgsl",
                "--size",
                "8x8",
                "-o",
                "{d}/o.png",
                "--heatmap",
                "simd",
                "/dev/full",
            ],
            fail(&["/dev/full"]),
        )
        .may_write("o.png"),
        Case::new(
            "out-probe_parent_missing",
            &[
                "render",
                "{r}/shaders/render/triangle.wgsl",
                "--size",
                "8x8",
                "-o",
                "{d}/o.png",
                "--probe",
                "in.color@31",
                "{d}/no/p.png",
            ],
            fail(&["no/p.png"]),
        )
        .may_write("o.png"),
        Case::new(
            "out-probe_bad_expr",
            &[
                "render",
                "{r}/shaders/render/triangle.wgsl",
                "--size",
                "8x8",
                "-o",
                "{d}/o.png",
                "--probe",
                "((((@0",
                "{d}/p.png",
            ],
            fail(&["--probe"]),
        ),
        Case::new(
            "out-probe_line_huge",
            &[
                "render",
                "{r}/shaders/render/triangle.wgsl",
                "--size",
                "8x8",
                "-o",
                "{d}/o.png",
                "--probe",
                "color@99999999999999999999",
                "{d}/p.png",
            ],
            fail(&["--probe"]),
        ),
        Case::new(
            "out-bench_accuracy_out_is_file",
            &[
                "bench",
                "accuracy",
                "--quick",
                "--scene",
                "{r}/shaders/scenes/triangle.toml",
                "--out",
                "{d}/file.txt",
            ],
            fail(&["file.txt"]),
        )
        .file("file.txt", "x"),
        Case::new(
            "out-conform_diff_dir_is_file",
            &[
                "conform",
                "{r}/shaders/scenes/triangle.toml",
                "--diff-dir",
                "{d}/file.txt",
            ],
            fail(&["file.txt"]),
        )
        .file("file.txt", "x"),
    ]
}

// ------------------------------------------------- conform and bench

/// `wgsim conform` with `args`.
fn conform(id: &str, args: &[&str], expect: Expect) -> Case {
    let mut all = vec!["conform"];
    all.extend_from_slice(args);
    Case::new(format!("cb-conform_{id}"), &all, expect)
}

/// `wgsim bench` with `args`.
fn bench(id: &str, args: &[&str], expect: Expect) -> Case {
    let mut all = vec!["bench"];
    all.extend_from_slice(args);
    Case::new(format!("cb-bench_{id}"), &all, expect)
}

fn conform_bench() -> Vec<Case> {
    let tri = "{r}/shaders/scenes/triangle.toml";
    vec![
        conform(
            "tolerance_negative",
            &[tri, "--tolerance=-1"],
            fail(&["--tolerance"]),
        ),
        conform(
            "tolerance_nan",
            &[tri, "--tolerance", "nan"],
            fail(&["--tolerance"]),
        ),
        conform(
            "tolerance_inf",
            &[tri, "--tolerance", "inf"],
            fail(&["--tolerance"]),
        ),
        conform(
            "tolerance_letters",
            &[tri, "--tolerance", "abc"],
            usage(&["--tolerance"]),
        ),
        conform(
            "tolerance_1e400",
            &[tri, "--tolerance", "1e400"],
            fail(&["--tolerance"]),
        ),
        conform(
            "max_fraction_2",
            &[tri, "--max-fraction", "2"],
            fail(&["--max-fraction"]),
        ),
        conform(
            "max_fraction_negative",
            &[tri, "--max-fraction=-0.5"],
            fail(&["--max-fraction"]),
        ),
        conform(
            "max_fraction_nan",
            &[tri, "--max-fraction", "nan"],
            fail(&["--max-fraction"]),
        ),
        conform("size_zero", &[tri, "--size", "0x0"], fail(&["--size"])),
        conform(
            "size_huge",
            &[tri, "--size", "99999x99999"],
            fail(&["99999x99999"]),
        ),
        conform("size_letters", &[tri, "--size", "axb"], fail(&["--size"])),
        conform(
            "vertices_zero_bare",
            &["{r}/shaders/render/triangle.wgsl", "--vertices", "0"],
            clean(&["--vertices"]),
        ),
        conform(
            "vertices_huge",
            &[
                "{r}/shaders/render/triangle.wgsl",
                "--vertices",
                "4000000000",
            ],
            fail(&["--vertices"]),
        ),
        conform(
            "vertices_negative",
            &["{r}/shaders/render/triangle.wgsl", "--vertices=-1"],
            usage(&["--vertices"]),
        ),
        conform(
            "dispatch_bad",
            &["{h}/ok.wgsl", "--dispatch", "x", "--buffer", "0:0:64"],
            fail(&["--dispatch"]),
        ),
        conform(
            "buffer_huge",
            &[
                "{h}/ok.wgsl",
                "--dispatch",
                "1",
                "--buffer",
                "0:0:1000000000000",
            ],
            fail(&["--buffer"]),
        ),
        conform(
            "max_ulp_negative",
            &[
                "{h}/ok.wgsl",
                "--dispatch",
                "1",
                "--buffer",
                "0:0:64",
                "--max-ulp=-1",
            ],
            usage(&["--max-ulp"]),
        ),
        conform(
            "max_ulp_letters",
            &[
                "{h}/ok.wgsl",
                "--dispatch",
                "1",
                "--buffer",
                "0:0:64",
                "--max-ulp",
                "lots",
            ],
            usage(&["--max-ulp"]),
        ),
        conform("input_missing", &["{d}/nope.toml"], fail(&["nope.toml"])),
        conform("input_empty_dir", &["{d}/empty"], fail(&["empty"]))
            .setup(|d| std::fs::create_dir(d.join("empty")).unwrap()),
        conform("input_garbage", &["{d}/g.toml"], fail(&["g.toml"]))
            .file("g.toml", b"\x00\xff garbage [[[".to_vec()),
        conform("input_unknown_extension", &["{d}/x.txt"], fail(&["x.txt"])).file("x.txt", "hello"),
        conform("no_input", &[], fail(&["scene, shader or directory"])),
        conform(
            "unknown_flag",
            &[tri, "--frobnicate"],
            usage(&["--frobnicate"]),
        ),
        bench("no_subcommand", &[], usage(&["bench"])),
        bench("unknown_subcommand", &["sprint"], usage(&["sprint"])),
        bench(
            "render_unknown_scene",
            &["render", "--quick", "no-such-scene"],
            fail(&["no-such-scene"]),
        ),
        bench(
            "render_scene_path_missing",
            &["render", "--quick", "{d}/nope.toml"],
            fail(&["nope.toml"]),
        ),
        bench(
            "render_scene_dotdot",
            &["render", "--quick", "../../../../etc/passwd"],
            fail(&["passwd"]),
        ),
        bench(
            "render_scene_empty",
            &["render", "--quick", ""],
            fail(&["scene"]),
        ),
        bench(
            "render_threads_zero",
            &["render", "--quick", "--threads", "0", "minimal"],
            fail(&["--threads"]),
        ),
        bench(
            "render_threads_negative",
            &["render", "--quick", "--threads=-1", "minimal"],
            fail(&["--threads"]),
        ),
        bench(
            "render_threads_empty_item",
            &["render", "--quick", "--threads", "1,,2", "minimal"],
            fail(&["--threads"]),
        ),
        bench(
            "render_threads_huge",
            &["render", "--quick", "--threads", "100000", "minimal"],
            fail(&["--threads"]),
        ),
        bench(
            "render_threads_letters",
            &["render", "--quick", "--threads", "many", "minimal"],
            fail(&["--threads"]),
        ),
        bench(
            "render_sizes_zero",
            &["render", "--quick", "--sizes", "0x0", "minimal"],
            fail(&["--sizes"]),
        ),
        bench(
            "render_sizes_huge",
            &["render", "--quick", "--sizes", "100000x100000", "minimal"],
            fail(&["--sizes"]),
        ),
        bench(
            "render_sizes_letters",
            &["render", "--quick", "--sizes", "big", "minimal"],
            fail(&["--sizes"]),
        ),
        bench(
            "render_sizes_empty",
            &["render", "--quick", "--sizes", "", "minimal"],
            fail(&["--sizes"]),
        ),
        bench(
            "accuracy_scene_missing",
            &[
                "accuracy",
                "--quick",
                "--scene",
                "{d}/nope.toml",
                "--out",
                "{d}/acc",
            ],
            fail(&["nope.toml"]),
        ),
        bench(
            "accuracy_scene_garbage",
            &[
                "accuracy",
                "--quick",
                "--scene",
                "{d}/g.toml",
                "--out",
                "{d}/acc",
            ],
            fail(&["g.toml"]),
        )
        .file("g.toml", "[[[["),
        bench(
            "accuracy_size_zero",
            &["accuracy", "--quick", "--size", "0x0", "--out", "{d}/acc"],
            fail(&["--size"]),
        ),
        bench(
            "accuracy_size_huge",
            &[
                "accuracy",
                "--quick",
                "--size",
                "100000x100000",
                "--out",
                "{d}/acc",
            ],
            fail(&["--size"]),
        ),
        bench(
            "accuracy_size_letters",
            &["accuracy", "--quick", "--size", "wide", "--out", "{d}/acc"],
            fail(&["--size"]),
        ),
        bench(
            "accuracy_runs_zero",
            &["accuracy", "--quick", "--runs", "0", "--out", "{d}/acc"],
            fail(&["--runs"]),
        ),
        bench(
            "accuracy_runs_negative",
            &["accuracy", "--quick", "--runs=-1", "--out", "{d}/acc"],
            usage(&["--runs"]),
        ),
        bench(
            "accuracy_runs_huge",
            &[
                "accuracy",
                "--quick",
                "--runs",
                "1000000000",
                "--scene",
                "{r}/shaders/scenes/triangle.toml",
                "--out",
                "{d}/acc",
            ],
            fail(&["--runs"]),
        ),
        bench(
            "accuracy_readme_missing",
            &[
                "accuracy",
                "--quick",
                "--scene",
                "{r}/shaders/scenes/triangle.toml",
                "--readme",
                "{d}/nope.md",
                "--out",
                "{d}/acc",
            ],
            fail(&["nope.md"]),
        ),
        bench(
            "accuracy_readme_directory",
            &[
                "accuracy",
                "--quick",
                "--scene",
                "{r}/shaders/scenes/triangle.toml",
                "--readme",
                "{d}",
                "--out",
                "{d}/acc",
            ],
            fail(&["{d}"]),
        ),
        bench(
            "accuracy_unknown_flag",
            &["accuracy", "--frobnicate"],
            usage(&["--frobnicate"]),
        ),
    ]
}
