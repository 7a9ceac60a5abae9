//! Raw bytes on the DAP server's input -> its frame reader and the whole
//! request loop, answering into memory, until the input ends.
//!
//! The frame reader, the `launch` request and the server are private to
//! `wgsim-dap`, so their files are compiled into this target as modules of
//! the same names; [`serve`] is the loop of `wgsim_dap::serve`, reading
//! from memory and writing into a buffer. Malformed frames, bodies and
//! requests must be answered or reported and the loop must end at the
//! input's end: no panic, no hang.
//!
//! The server's `launch` reads the shader and buffer files it names and
//! may change the working directory (`cwd`): each input starts in a
//! scratch directory holding `scale.wgsl`, `loop.wgsl` and `nan.wgsl`, and the working
//! directory is put back after it.

#![no_main]

#[allow(dead_code)]
#[path = "../../dap/src/framing.rs"]
mod framing;
#[allow(dead_code)]
#[path = "../../dap/src/launch.rs"]
mod launch;
#[allow(dead_code)]
#[path = "../../dap/src/server.rs"]
mod server;

use framing::FrameReader;
use libfuzzer_sys::fuzz_target;
use server::Server;
use std::io::{self, BufRead, Write};
use std::path::PathBuf;
use std::sync::OnceLock;

/// The shaders a `launch` can name (relative to the scratch directory).
const SHADERS: &[(&str, &str)] = &[
    ("scale.wgsl", include_str!("../../tests/dap/scale.wgsl")),
    ("loop.wgsl", include_str!("../../tests/debug/loop.wgsl")),
    ("nan.wgsl", include_str!("../../tests/dap/nan.wgsl")),
];

/// The scratch directory of this process, with the shaders written.
fn scratch() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("wgsim-fuzz-dap-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("create the scratch directory");
        for (name, text) in SHADERS {
            std::fs::write(dir.join(name), text).expect("write a shader");
        }
        dir
    })
}

/// `wgsim_dap::serve`: read requests and answer them until the client
/// disconnects or the input ends.
fn serve<R: BufRead, W: Write>(
    reader: &mut FrameReader<R>,
    server: &mut Server<W>,
) -> Result<(), String> {
    let write_error = |e: io::Error| format!("wgsim dap: writing a message: {e}");
    loop {
        let body = match reader.read_message() {
            Ok(Some(body)) => body,
            Ok(None) => return Ok(()),
            Err(e) if e.is_fatal() => {
                let _ = server.notify(&format!("{e}; the server ends"));
                return Err(format!("wgsim dap: {e}"));
            }
            Err(e) => {
                server.notify(&e.to_string()).map_err(write_error)?;
                continue;
            }
        };
        match server.handle(&body) {
            Ok(true) => {}
            Ok(false) => return Ok(()),
            Err(e) => return Err(write_error(e)),
        }
    }
}

fuzz_target!(|data: &[u8]| {
    // The frame reader alone: every message to the end, or to a fatal error.
    let mut reader = FrameReader::new(io::Cursor::new(data));
    let mut errors = 0usize;
    loop {
        match reader.read_message() {
            Ok(Some(_)) => {}
            Ok(None) => break,
            Err(e) if e.is_fatal() => break,
            Err(_) => {
                // Each malformed frame consumes input: a reader that
                // reports more errors than bytes is stuck.
                errors += 1;
                assert!(errors <= data.len() + 1, "the frame reader is stuck");
            }
        }
    }
    // The whole server, answering into memory.
    let home = std::env::current_dir().expect("the working directory");
    std::env::set_current_dir(scratch()).expect("enter the scratch directory");
    let mut reader = FrameReader::new(io::Cursor::new(data));
    let mut server = Server::new(Vec::new());
    let _ = serve(&mut reader, &mut server);
    std::env::set_current_dir(home).expect("go back to the working directory");
    // What the server wrote is well framed: it reads back without errors.
    let mut replies = FrameReader::new(io::Cursor::new(&server.out[..]));
    while let Some(body) = replies
        .read_message()
        .expect("the server's output is well framed")
    {
        serde_json::from_slice::<serde_json::Value>(&body).expect("the server writes JSON");
    }
});
