//! `wgsim check FILE...`: whether wgsim can run each entry point of each
//! WGSL file, one line per entry point (`ok`, `unsupported: <feature>`,
//! `error: <diagnostic>`), then a summary; `--json` for tools. Exit
//! status 0 when every entry point compiles.

use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;
use wgsim_compiler::{compile, CompileOptions, ShaderModule};

#[derive(Args)]
pub(crate) struct CheckArgs {
    /// WGSL files.
    #[arg(required = true, value_name = "FILE")]
    pub(crate) files: Vec<PathBuf>,
    /// One JSON object: per file, its entry points and their status.
    #[arg(long)]
    pub(crate) json: bool,
}

/// What became of one entry point.
enum Status {
    Ok,
    /// A WGSL feature wgsim does not run (the compiler's message).
    Unsupported(String),
    /// Anything else: the diagnostic, with its place.
    Error(String),
}

struct EntryResult {
    name: String,
    stage: String,
    status: Status,
}

struct FileResult {
    file: String,
    /// The file did not read, parse or validate.
    error: Option<String>,
    entries: Vec<EntryResult>,
}

fn check_file(path: &std::path::Path) -> FileResult {
    let file = path.display().to_string();
    let source = match std::fs::read_to_string(path) {
        Ok(s) => s,
        Err(e) => {
            return FileResult {
                file: file.clone(),
                error: Some(format!("cannot read {file}: {e}")),
                entries: Vec::new(),
            }
        }
    };
    let module = match ShaderModule::parse(&file, &source) {
        Ok(m) => m,
        Err(d) => {
            return FileResult {
                file,
                error: Some(one_line(&d)),
                entries: Vec::new(),
            }
        }
    };
    let mut entries = Vec::new();
    for (name, stage, runs) in module.all_entry_points() {
        let status = if runs {
            compile_entry(&module, &name)
        } else {
            Status::Unsupported(format!("{stage} shaders"))
        };
        entries.push(EntryResult {
            name,
            stage: stage.to_string(),
            status,
        });
    }
    FileResult {
        file,
        error: None,
        entries,
    }
}

/// Compile one entry point, with every `override` that has no default
/// given 0 (its value arrives with the pipeline; any value shows whether
/// wgsim runs the shader).
fn compile_entry(module: &ShaderModule, name: &str) -> Status {
    let mut options = CompileOptions::default();
    for key in module.overrides_without_default() {
        options.overrides.insert(key, 0.0);
    }
    // The compiler reports what it cannot do; a panic would be a bug, but
    // one entry point's must not hide the others'.
    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        compile(module, Some(name), &options)
    }));
    match run {
        Ok(Ok(_)) => Status::Ok,
        Ok(Err(d)) if d.message.starts_with("unsupported: ") => {
            let place = if d.line > 0 {
                format!(" ({}:{}:{})", d.file, d.line, d.column)
            } else {
                String::new()
            };
            Status::Unsupported(format!(
                "{}{place}",
                d.message.trim_start_matches("unsupported: ")
            ))
        }
        Ok(Err(d)) => Status::Error(one_line(&d)),
        Err(_) => Status::Error("internal compiler error (a panic; please report it)".into()),
    }
}

/// A diagnostic on one line: `file:line:column: message`.
fn one_line(d: &wgsim_compiler::Diagnostic) -> String {
    if d.line > 0 {
        format!("{}:{}:{}: {}", d.file, d.line, d.column, d.message)
    } else {
        format!("{}: {}", d.file, d.message)
    }
}

/// Run `wgsim check`.
pub(crate) fn check_cmd(args: CheckArgs) -> Result<ExitCode, String> {
    let results: Vec<FileResult> = args.files.iter().map(|f| check_file(f)).collect();
    let (mut ok, mut unsupported, mut errors) = (0, 0, 0);
    for r in &results {
        if r.error.is_some() {
            errors += 1;
        }
        for e in &r.entries {
            match e.status {
                Status::Ok => ok += 1,
                Status::Unsupported(_) => unsupported += 1,
                Status::Error(_) => errors += 1,
            }
        }
    }
    let entries: usize = results.iter().map(|r| r.entries.len()).sum();
    if args.json {
        let files: Vec<serde_json::Value> = results
            .iter()
            .map(|r| {
                let eps: Vec<serde_json::Value> = r
                    .entries
                    .iter()
                    .map(|e| {
                        let (status, message) = match &e.status {
                            Status::Ok => ("ok", None),
                            Status::Unsupported(m) => ("unsupported", Some(m)),
                            Status::Error(m) => ("error", Some(m)),
                        };
                        serde_json::json!({
                            "name": e.name,
                            "stage": e.stage,
                            "status": status,
                            "message": message,
                        })
                    })
                    .collect();
                serde_json::json!({ "file": r.file, "error": r.error, "entry_points": eps })
            })
            .collect();
        println!(
            "{}",
            serde_json::json!({
                "files": files,
                "summary": { "files": results.len(), "entry_points": entries, "ok": ok, "unsupported": unsupported, "errors": errors },
            })
        );
    } else {
        for r in &results {
            if let Some(e) = &r.error {
                println!("{}: error: {e}", r.file);
            }
            if r.error.is_none() && r.entries.is_empty() {
                println!("{}: no entry points", r.file);
            }
            for e in &r.entries {
                let status = match &e.status {
                    Status::Ok => "ok".to_string(),
                    Status::Unsupported(m) => format!("unsupported: {m}"),
                    Status::Error(m) => format!("error: {m}"),
                };
                println!("{}: {} ({}): {status}", r.file, e.name, e.stage);
            }
        }
        println!(
            "{entries} entry points in {} files: {ok} ok, {unsupported} unsupported, {errors} errors",
            results.len()
        );
    }
    Ok(if unsupported == 0 && errors == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
