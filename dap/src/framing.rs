//! The base protocol's framing: each message is a JSON body behind a
//! `Content-Length: N` header and a blank line. Reading stops at the first
//! malformed frame (the stream cannot be followed after it).

use serde_json::Value as Json;
use std::fmt;
use std::io::{self, BufRead, Read, Write};

/// The largest message body accepted (a shader's launch is a few hundred
/// bytes; this only stops a corrupt header from allocating gigabytes).
pub(crate) const MAX_BODY: usize = 64 << 20;

/// The longest header line accepted.
pub(crate) const MAX_HEADER_LINE: u64 = 4096;

/// Why the message stream cannot be followed any further.
#[derive(Debug, PartialEq, Eq)]
pub enum FrameError {
    /// Reading failed.
    Io(String),
    /// A header line that is not `Name: value`, or too long.
    BadHeader(String),
    /// `Content-Length` is not a number, or too large.
    BadLength(String),
    /// The headers ended without a `Content-Length`.
    NoLength,
    /// The stream ended inside a message.
    Truncated,
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FrameError::Io(e) => write!(f, "reading a message: {e}"),
            FrameError::BadHeader(h) => write!(f, "bad header line `{h}` (expected `Name: value`)"),
            FrameError::BadLength(v) => write!(
                f,
                "bad Content-Length `{v}` (expected a byte count up to {MAX_BODY})"
            ),
            FrameError::NoLength => f.write_str("a message has no Content-Length header"),
            FrameError::Truncated => f.write_str("the input ended inside a message"),
        }
    }
}

/// Reads base-protocol messages: headers (`Content-Length` required,
/// others ignored), a blank line, then exactly `Content-Length` bytes.
pub struct FrameReader<R> {
    inner: R,
}

impl<R: BufRead> FrameReader<R> {
    pub fn new(inner: R) -> Self {
        FrameReader { inner }
    }

    /// The next message's body; `None` when the stream ends between
    /// messages.
    pub fn read_message(&mut self) -> Result<Option<Vec<u8>>, FrameError> {
        let mut length = None;
        let mut first = true;
        loop {
            let mut line = Vec::new();
            let n = (&mut self.inner)
                .take(MAX_HEADER_LINE)
                .read_until(b'\n', &mut line)
                .map_err(|e| FrameError::Io(e.to_string()))?;
            if n == 0 {
                return if first {
                    Ok(None)
                } else {
                    Err(FrameError::Truncated)
                };
            }
            first = false;
            if line.last() != Some(&b'\n') {
                let text = String::from_utf8_lossy(&line).into_owned();
                return Err(if n as u64 == MAX_HEADER_LINE {
                    FrameError::BadHeader(text)
                } else {
                    FrameError::Truncated
                });
            }
            let text = String::from_utf8_lossy(&line);
            let text = text.trim_end_matches(['\r', '\n']);
            if text.is_empty() {
                break;
            }
            let (name, value) = text
                .split_once(':')
                .ok_or_else(|| FrameError::BadHeader(text.to_string()))?;
            if name.trim().eq_ignore_ascii_case("content-length") {
                let value = value.trim();
                let n: usize = value
                    .parse()
                    .ok()
                    .filter(|&n| n <= MAX_BODY)
                    .ok_or_else(|| FrameError::BadLength(value.to_string()))?;
                length = Some(n);
            }
        }
        let length = length.ok_or(FrameError::NoLength)?;
        let mut body = vec![0; length];
        self.inner
            .read_exact(&mut body)
            .map_err(|e| match e.kind() {
                io::ErrorKind::UnexpectedEof => FrameError::Truncated,
                _ => FrameError::Io(e.to_string()),
            })?;
        Ok(Some(body))
    }
}

/// Write `message` with its `Content-Length` header, and flush.
pub fn write_message(out: &mut impl Write, message: &Json) -> io::Result<()> {
    let body = message.to_string();
    write!(out, "Content-Length: {}\r\n\r\n{body}", body.len())?;
    out.flush()
}
