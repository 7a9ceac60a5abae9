//! The `wgsim` command line: argument parsing ([`cli`]) and dispatch to
//! the library crates (`wgsim-compiler`, `wgsim-runtime`, `wgsim-bench`,
//! `wgsim-dap`, and `wgsim-conformance` with the `conform` feature), whose
//! shared arguments are `wgsim-args`'.

// Output that stops quietly when the reader goes away (`wgsim ... | head`)
// instead of panicking on a broken pipe.
macro_rules! println {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

macro_rules! print {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}

// After the macros, so that every command prints through them.
mod check_cmd;
mod cli;
mod compute_cmd;
mod debug_cmd;
mod interrupt;
mod render_cmd;

use std::process::ExitCode;

fn main() -> ExitCode {
    match cli::run() {
        Ok(code) => code,
        Err(message) => {
            eprintln!("error: {message}");
            // 128 + SIGINT, as a shell reports a run ended by Ctrl-C.
            ExitCode::from(if interrupt::interrupted() { 130 } else { 1 })
        }
    }
}
