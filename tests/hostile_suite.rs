//! The hostile-input suite: several hundred nasty inputs to the `wgsim`
//! binary (WGSL, command-line arguments, scene files, debugger commands,
//! Debug Adapter Protocol bytes, output paths, conformance and benchmark
//! flags), each run in its own process under a wall-clock bound and a
//! 4 GiB address-space limit.
//!
//! Every case must end cleanly: the exit status it expects (1 for an
//! error; clap's usage errors exit with 2), never a signal or a panic's
//! 101, no crash text on stderr, the place named in the message (a
//! per-case needle: `file:line`, an argument name, a field), and no file
//! in the case's scratch directory written, replaced or removed unless
//! the case says so.
//!
//! Cases that fail today are listed in [`PENDING`] with the reason: they
//! run like the others and are printed instead of failing the test, and
//! a pending case that starts passing fails it (so the list stays true).
//! All failures are reported in one assertion message.
//!
//! The cases live in `tests/hostile/`: `wgsl/*.wgsl` files with
//! `// expect:` and `// args:` header lines, `scenes/*.toml` files with
//! `# expect:` headers, and the generated and table-driven cases of
//! `tests/hostile/cases.rs`.

#[path = "hostile/cases.rs"]
mod cases;
#[path = "hostile/pending.rs"]
mod pending;

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

pub use pending::PENDING;

/// How long one case may run before it is killed (a hang).
pub const TIMEOUT: Duration = Duration::from_secs(20);

/// The address-space limit of every case's process.
const ADDRESS_SPACE: u64 = 4 << 30;

/// Text on stderr that means a crash rather than an error message.
const CRASH_TEXT: &[&str] = &[
    "panicked",
    "has overflowed its stack",
    "stack overflow",
    "with overflow",
    "fatal runtime error",
    "RUST_BACKTRACE",
    "memory allocation of",
    "SIGSEGV",
    "Segmentation fault",
    "Aborted",
];

/// What a case must end with.
#[derive(Clone, Debug)]
pub enum Expect {
    /// Exit status `code` (1 for wgsim's errors, 2 for clap's usage
    /// errors) and every needle on stderr.
    Fail { code: i32, needles: Vec<String> },
    /// Success, with every needle on stdout or stderr.
    Ok { needles: Vec<String> },
    /// Either success, or exit 1 with every needle on stderr: inputs whose
    /// acceptance is the implementation's choice.
    Clean { needles: Vec<String> },
    /// An interactive session (the debugger, DAP) fed bad input: exit 0 or
    /// 1 at the end of its input, every needle on stdout or stderr.
    Session { needles: Vec<String> },
}

/// A check run after the process ended, on the case's scratch directory.
pub type Check = fn(&Path) -> Result<(), String>;

/// A setup step run on the case's scratch directory before the process.
pub type Setup = fn(&Path);

/// One hostile input.
pub struct Case {
    /// Short unique id (`family-name`), shown in reports.
    pub id: String,
    /// Arguments; `{d}` is the case's scratch directory, `{h}` the
    /// `tests/hostile` directory and `{r}` the repository root.
    pub args: Vec<String>,
    /// Raw arguments appended after `args` (for bytes that are not UTF-8).
    pub raw_args: Vec<Vec<u8>>,
    /// Bytes on stdin (then it is closed).
    pub stdin: Vec<u8>,
    /// Files written into the scratch directory first (name, contents).
    pub files: Vec<(String, Vec<u8>)>,
    /// Extra setup (symbolic links, directories, sentinels).
    pub setup: Option<Setup>,
    /// Extra checks after the run.
    pub check: Option<Check>,
    /// Names (relative to the scratch directory) the run may create or
    /// replace; anything else changed there is a failure.
    pub may_write: Vec<String>,
    /// How it must end.
    pub expect: Expect,
}

impl Case {
    /// A case with no stdin, no files and no extra checks.
    pub fn new(id: impl Into<String>, args: &[&str], expect: Expect) -> Case {
        Case {
            id: id.into(),
            args: args.iter().map(|s| s.to_string()).collect(),
            raw_args: Vec::new(),
            stdin: Vec::new(),
            files: Vec::new(),
            setup: None,
            check: None,
            may_write: Vec::new(),
            expect,
        }
    }

    /// With this stdin.
    pub fn stdin(mut self, bytes: impl Into<Vec<u8>>) -> Case {
        self.stdin = bytes.into();
        self
    }

    /// With this file in the scratch directory.
    pub fn file(mut self, name: &str, contents: impl Into<Vec<u8>>) -> Case {
        self.files.push((name.to_string(), contents.into()));
        self
    }

    /// With a setup step.
    pub fn setup(mut self, f: Setup) -> Case {
        self.setup = Some(f);
        self
    }

    /// With a check after the run.
    pub fn check(mut self, f: Check) -> Case {
        self.check = Some(f);
        self
    }

    /// Allowed to write `name` in the scratch directory.
    pub fn may_write(mut self, name: &str) -> Case {
        self.may_write.push(name.to_string());
        self
    }

    /// With a raw (possibly non-UTF-8) argument after the others.
    pub fn raw_arg(mut self, bytes: &[u8]) -> Case {
        self.raw_args.push(bytes.to_vec());
        self
    }
}

/// `Expect::Fail` with exit status 1.
pub fn fail(needles: &[&str]) -> Expect {
    Expect::Fail {
        code: 1,
        needles: needles.iter().map(|s| s.to_string()).collect(),
    }
}

/// `Expect::Fail` with clap's usage-error status 2.
pub fn usage(needles: &[&str]) -> Expect {
    Expect::Fail {
        code: 2,
        needles: needles.iter().map(|s| s.to_string()).collect(),
    }
}

/// `Expect::Ok`.
pub fn ok(needles: &[&str]) -> Expect {
    Expect::Ok {
        needles: needles.iter().map(|s| s.to_string()).collect(),
    }
}

/// `Expect::Clean`.
pub fn clean(needles: &[&str]) -> Expect {
    Expect::Clean {
        needles: needles.iter().map(|s| s.to_string()).collect(),
    }
}

/// `Expect::Session`.
pub fn session(needles: &[&str]) -> Expect {
    Expect::Session {
        needles: needles.iter().map(|s| s.to_string()).collect(),
    }
}

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `tests/hostile`.
pub fn data_dir() -> PathBuf {
    root().join("tests/hostile")
}

/// The scratch directory of case `id`.
fn scratch_of(id: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("hostile_suite")
        .join(id)
}

/// Remove `dir` (links are removed, never followed) and make it afresh.
fn fresh_dir(dir: &Path) {
    if dir.symlink_metadata().is_ok() {
        make_writable(dir);
        std::fs::remove_dir_all(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    }
    std::fs::create_dir_all(dir).unwrap();
}

/// Undo the read-only modes cases set, so the directory can be removed.
fn make_writable(dir: &Path) {
    use std::os::unix::fs::PermissionsExt;
    let Ok(meta) = dir.symlink_metadata() else {
        return;
    };
    if meta.is_dir() {
        let _ = std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o755));
        if let Ok(entries) = std::fs::read_dir(dir) {
            for e in entries.flatten() {
                make_writable(&e.path());
            }
        }
    }
}

/// What a file looks like, to tell whether a run touched it.
#[derive(Debug, PartialEq)]
enum Entry {
    File { len: u64, hash: u64, inode: u64 },
    Dir,
    Link(PathBuf),
    Other,
}

/// Every entry under `dir`, by path relative to it (links not followed).
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Entry> {
    use std::hash::{Hash, Hasher};
    use std::os::unix::fs::MetadataExt;
    let mut out = BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let path = e.path();
            let rel = path.strip_prefix(dir).unwrap().to_path_buf();
            let Ok(meta) = path.symlink_metadata() else {
                continue;
            };
            let entry = if meta.file_type().is_symlink() {
                Entry::Link(std::fs::read_link(&path).unwrap_or_default())
            } else if meta.is_dir() {
                todo.push(path.clone());
                Entry::Dir
            } else if meta.is_file() {
                let mut h = std::collections::hash_map::DefaultHasher::new();
                if meta.len() <= 1 << 24 {
                    std::fs::read(&path).unwrap_or_default().hash(&mut h);
                }
                Entry::File {
                    len: meta.len(),
                    hash: h.finish(),
                    inode: meta.ino(),
                }
            } else {
                Entry::Other
            };
            out.insert(rel, entry);
        }
    }
    out
}

fn expand(arg: &str, dir: &Path) -> String {
    arg.replace("{d}", dir.to_str().unwrap())
        .replace("{h}", data_dir().to_str().unwrap())
        .replace("{r}", root().to_str().unwrap())
}

/// `bytes` with every `from` replaced by `to`.
fn replace_bytes(bytes: &[u8], from: &[u8], to: &[u8]) -> Vec<u8> {
    let mut v = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i..].starts_with(from) {
            v.extend_from_slice(to);
            i += from.len();
        } else {
            v.push(bytes[i]);
            i += 1;
        }
    }
    v
}

/// What one run gave.
struct Run {
    status: Option<ExitStatus>,
    timed_out: bool,
    elapsed: Duration,
    stdout: String,
    stderr: String,
}

/// Run `wgsim` with `args` in `dir`, `stdin` on its standard input, under
/// [`TIMEOUT`] and the address-space limit.
fn run_wgsim(args: &[std::ffi::OsString], stdin: &[u8], dir: &Path) -> Run {
    use std::os::unix::process::CommandExt;
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_wgsim"));
    cmd.args(args)
        .current_dir(dir)
        .env_remove("RUST_BACKTRACE")
        .env_remove("RUST_LIB_BACKTRACE")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    // SAFETY: `setrlimit` is async-signal-safe and touches no memory of the
    // parent; the hook allocates nothing.
    unsafe {
        cmd.pre_exec(|| {
            let limit = libc::rlimit {
                rlim_cur: ADDRESS_SPACE as libc::rlim_t,
                rlim_max: ADDRESS_SPACE as libc::rlim_t,
            };
            if libc::setrlimit(libc::RLIMIT_AS, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let start = Instant::now();
    let mut child = cmd.spawn().expect("start wgsim");
    let mut child_in = child.stdin.take().unwrap();
    let input = stdin.to_vec();
    // A broken pipe (the process stopped reading) is not the case's fault.
    let writer = std::thread::spawn(move || {
        let _ = child_in.write_all(&input);
    });
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let out_reader = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = out.read_to_end(&mut v);
        v
    });
    let err_reader = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = err.read_to_end(&mut v);
        v
    });
    let mut timed_out = false;
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break Some(s),
            Ok(None) if start.elapsed() > TIMEOUT => {
                timed_out = true;
                let _ = child.kill();
                break child.wait().ok();
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(_) => break None,
        }
    };
    let elapsed = start.elapsed();
    let _ = writer.join();
    let stdout = out_reader.join().unwrap_or_default();
    let stderr = err_reader.join().unwrap_or_default();
    Run {
        status,
        timed_out,
        elapsed,
        stdout: String::from_utf8_lossy(&stdout).into_owned(),
        stderr: String::from_utf8_lossy(&stderr).into_owned(),
    }
}

/// The first `n` lines of `text`, each cut to 200 characters.
fn head(text: &str, n: usize) -> String {
    let lines: Vec<String> = text
        .lines()
        .take(n)
        .map(|l| l.chars().take(200).collect())
        .collect();
    lines.join(" | ")
}

/// Run `case`; `Err` with what went wrong.
fn run_case(case: &Case) -> (Result<(), String>, Duration) {
    use std::os::unix::ffi::OsStringExt;
    let dir = scratch_of(&case.id);
    fresh_dir(&dir);
    for (name, contents) in &case.files {
        let path = dir.join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).unwrap();
        }
        std::fs::write(&path, contents).unwrap();
    }
    if let Some(setup) = case.setup {
        setup(&dir);
    }
    let before = snapshot(&dir);
    let mut args: Vec<std::ffi::OsString> =
        case.args.iter().map(|a| expand(a, &dir).into()).collect();
    for raw in &case.raw_args {
        let bytes = replace_bytes(raw, b"{d}", dir.to_str().unwrap().as_bytes());
        args.push(std::ffi::OsString::from_vec(bytes));
    }
    let stdin = replace_bytes(&case.stdin, b"{r}", root().to_str().unwrap().as_bytes());
    let stdin = replace_bytes(&stdin, b"{d}", dir.to_str().unwrap().as_bytes());
    let run = run_wgsim(&args, &stdin, &dir);
    let result = judge(case, &run, &dir, &before);
    (result, run.elapsed)
}

fn judge(
    case: &Case,
    run: &Run,
    dir: &Path,
    before: &BTreeMap<PathBuf, Entry>,
) -> Result<(), String> {
    use std::os::unix::process::ExitStatusExt;
    let err_head = head(&run.stderr, 3);
    if run.timed_out {
        return Err(format!(
            "hung: killed after {} s; stderr: {err_head}",
            TIMEOUT.as_secs()
        ));
    }
    let Some(status) = run.status else {
        return Err("no exit status".into());
    };
    if let Some(sig) = status.signal() {
        return Err(format!("killed by signal {sig}; stderr: {err_head}"));
    }
    let code = status.code().unwrap_or(-1);
    for crash in CRASH_TEXT {
        if run.stderr.contains(crash) {
            return Err(format!(
                "exit {code}, crash text `{crash}` on stderr: {err_head}"
            ));
        }
    }
    if run.stdout.contains("panicked") {
        return Err(format!("exit {code}, `panicked` on stdout"));
    }
    let both = format!("{}\n{}", run.stdout, run.stderr);
    let missing = |needles: &[String], text: &str| -> Option<String> {
        needles
            .iter()
            .map(|n| expand(n, dir))
            .find(|n| !text.contains(n.as_str()))
    };
    let verdict = match &case.expect {
        Expect::Fail {
            code: want,
            needles,
        } => {
            if code != *want {
                Err(format!("exit {code}, want {want}; stderr: {err_head}"))
            } else if let Some(n) = missing(needles, &run.stderr) {
                Err(format!("exit {code}, stderr lacks `{n}`: {err_head}"))
            } else {
                Ok(())
            }
        }
        Expect::Ok { needles } => {
            if code != 0 {
                Err(format!("exit {code}, want 0; stderr: {err_head}"))
            } else if let Some(n) = missing(needles, &both) {
                Err(format!("exit 0, output lacks `{n}`: {}", head(&both, 3)))
            } else {
                Ok(())
            }
        }
        Expect::Clean { needles } => match code {
            0 => Ok(()),
            1 => match missing(needles, &run.stderr) {
                Some(n) => Err(format!("exit 1, stderr lacks `{n}`: {err_head}")),
                None => Ok(()),
            },
            _ => Err(format!("exit {code}, want 0 or 1; stderr: {err_head}")),
        },
        Expect::Session { needles } => {
            if code != 0 && code != 1 {
                Err(format!("exit {code}, want 0 or 1; stderr: {err_head}"))
            } else if let Some(n) = missing(needles, &both) {
                Err(format!(
                    "exit {code}, output lacks `{n}`: {}",
                    head(&run.stderr, 2)
                ))
            } else {
                Ok(())
            }
        }
    };
    verdict?;
    let failed = code != 0;
    let after = snapshot(dir);
    let allowed = |p: &Path| {
        !failed
            && case
                .may_write
                .iter()
                .any(|m| p.to_string_lossy().starts_with(m.as_str()))
    };
    for (path, entry) in &after {
        match before.get(path) {
            Some(old) if old == entry => {}
            _ if allowed(path) => {}
            Some(_) => return Err(format!("exit {code}, changed {}", path.display())),
            None => return Err(format!("exit {code}, created {}", path.display())),
        }
    }
    for path in before.keys() {
        if !after.contains_key(path) && !allowed(path) {
            return Err(format!("exit {code}, removed {}", path.display()));
        }
    }
    if let Some(check) = case.check {
        check(dir).map_err(|e| format!("exit {code}: {e}"))?;
    }
    Ok(())
}

#[test]
fn hostile_inputs_end_in_clear_errors() {
    let start = Instant::now();
    let all = cases::all();
    let mut ids = std::collections::BTreeSet::new();
    for c in &all {
        assert!(ids.insert(c.id.clone()), "duplicate case id {}", c.id);
    }
    let pending: BTreeMap<&str, &str> = PENDING.iter().copied().collect();
    let mut problems = Vec::new();
    for id in pending.keys() {
        if !ids.contains(*id) {
            problems.push(format!("PENDING names `{id}`, which is no case"));
        }
    }
    assert_eq!(pending.len(), PENDING.len(), "a case is pending twice");

    let next = AtomicUsize::new(0);
    let results = Mutex::new(Vec::new());
    let workers = std::env::var("WGSIM_HOSTILE_THREADS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2usize)
        .max(1);
    let only = std::env::var("WGSIM_HOSTILE_ONLY").ok();
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(case) = all.get(i) else { break };
                if only.as_ref().is_some_and(|o| !case.id.contains(o.as_str())) {
                    continue;
                }
                let (r, t) = run_case(case);
                results.lock().unwrap().push((case.id.clone(), r, t));
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by(|a, b| a.0.cmp(&b.0));

    let mut still_pending = Vec::new();
    let mut slow = Vec::new();
    for (id, result, t) in &results {
        if *t > Duration::from_secs(5) {
            slow.push(format!("{id}: {:.1} s", t.as_secs_f64()));
        }
        match (result, pending.get(id.as_str())) {
            (Ok(()), Some(why)) => problems.push(format!(
                "{id}: passes now, remove it from PENDING (was: {why})"
            )),
            (Ok(()), None) => {}
            (Err(e), Some(why)) => still_pending.push(format!("{id} [{why}]: {e}")),
            (Err(e), None) => problems.push(format!("{id}: {e}")),
        }
    }
    let mut families = BTreeMap::new();
    for (id, _, _) in &results {
        *families.entry(id.split('-').next().unwrap()).or_insert(0) += 1;
    }
    println!(
        "hostile suite: {} cases in {:.1} s, {} pending; by family: {families:?}",
        results.len(),
        start.elapsed().as_secs_f64(),
        still_pending.len()
    );
    for p in &still_pending {
        println!("pending {p}");
    }
    for s in &slow {
        println!("slow {s}");
    }
    if only.is_none() {
        assert!(
            results.len() >= 300,
            "only {} cases: the suite wants 300 or more",
            results.len()
        );
    }
    assert!(
        problems.is_empty(),
        "{} hostile cases failed:\n{}",
        problems.len(),
        problems.join("\n")
    );
}
