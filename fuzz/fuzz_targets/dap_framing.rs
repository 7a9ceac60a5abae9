//! Raw bytes on the DAP server's input -> its frame reader and the whole
//! request loop, answering into memory, until the input ends.
//!
//! `wgsim_dap::framing::FrameReader` reads the input alone first, then
//! `wgsim_dap::serve_stream` serves it as `wgsim dap` serves standard
//! input, writing into a buffer. Malformed frames, bodies and requests
//! must be answered or reported and the loop must end at the input's end:
//! no panic, no hang.
//!
//! The server's `launch` reads the shader and buffer files it names and
//! may change the working directory (`cwd`): each input starts in a
//! scratch directory holding `scale.wgsl`, `loop.wgsl` and `nan.wgsl`, and the working
//! directory is put back after it.

#![no_main]

use libfuzzer_sys::fuzz_target;
use std::io;
use std::path::PathBuf;
use std::sync::OnceLock;
use wgsim_dap::framing::FrameReader;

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
    let (out, _) = wgsim_dap::serve_stream(io::Cursor::new(data), Vec::new(), |_| {});
    std::env::set_current_dir(home).expect("go back to the working directory");
    // What the server wrote is well framed: it reads back without errors.
    let mut replies = FrameReader::new(io::Cursor::new(&out[..]));
    while let Some(body) = replies
        .read_message()
        .expect("the server's output is well framed")
    {
        serde_json::from_slice::<serde_json::Value>(&body).expect("the server writes JSON");
    }
});
