//! The base protocol's framing: each message is a JSON body behind a
//! `Content-Length: N` header and a blank line.
//!
//! Limits: a header line is at most [`MAX_HEADER_LINE`] bytes, a header
//! section at most [`MAX_HEADER_LINES`] lines, and a body at most
//! [`MAX_BODY`] bytes. Nothing is allocated beyond them.
//!
//! A malformed frame is an error, and reading goes on after it:
//!
//! - a body over [`MAX_BODY`] behind a well-formed header is skipped
//!   (read and dropped, never held in memory), so the next message is
//!   read as usual;
//! - any other malformed header section (a line that is not `Name: value`,
//!   too long a line or section, a `Content-Length` that is not a decimal
//!   byte count, none, or two) leaves the stream's framing unknown: the
//!   reader skips bytes up to the next `Content-Length:` (in any case,
//!   anywhere in the stream) and reads the next message from there.
//!
//! Only a failed read and the stream's end inside a message
//! ([`FrameError::is_fatal`]) end the stream.

use serde_json::Value as Json;
use std::fmt;
use std::io::{self, BufRead, Read, Write};

/// The largest message body accepted, in bytes (16 MiB: a shader's
/// `launch` is a few hundred bytes; this stops a corrupt or hostile header
/// from allocating gigabytes). A larger body is skipped.
pub(crate) const MAX_BODY: u64 = 16 << 20;

/// The longest header line accepted, in bytes, line ending included.
pub(crate) const MAX_HEADER_LINE: usize = 4096;

/// The most lines a header section may have, its blank line included.
pub(crate) const MAX_HEADER_LINES: usize = 32;

/// The header that every message has, which resynchronisation looks for.
const LENGTH_HEADER: &[u8] = b"content-length:";

/// A malformed frame, or why the stream cannot be read any further.
#[derive(Debug, PartialEq, Eq)]
pub enum FrameError {
    /// Reading failed (fatal).
    Io(String),
    /// A header line that is not `Name: value` (`Name` a token).
    BadHeader(String),
    /// A header line longer than [`MAX_HEADER_LINE`] bytes (its start).
    LongHeaderLine(String),
    /// A header section of more than [`MAX_HEADER_LINES`] lines.
    LongHeader,
    /// A `Content-Length` that is not a decimal byte count.
    BadLength(String),
    /// Two `Content-Length` headers in one message.
    DuplicateLength(String, String),
    /// A header section without a `Content-Length`.
    NoLength,
    /// A body over [`MAX_BODY`] bytes: skipped.
    TooLarge(u64),
    /// The stream ended inside a message (fatal): `got` of `expected`
    /// body bytes, or in the header section (`expected` is `None`).
    Truncated { expected: Option<u64>, got: u64 },
}

impl FrameError {
    /// Whether the stream cannot be read any further.
    pub fn is_fatal(&self) -> bool {
        matches!(self, FrameError::Io(_) | FrameError::Truncated { .. })
    }
}

/// At most 80 characters of `bytes`, for a message.
fn excerpt(bytes: &[u8]) -> String {
    let text = String::from_utf8_lossy(bytes);
    let text = text.trim_end_matches(['\r', '\n']);
    let mut out = String::new();
    for c in text.chars().take(80) {
        match c.is_control() {
            true => out.extend(c.escape_debug()),
            false => out.push(c),
        }
    }
    if text.chars().count() > 80 {
        out.push_str("...");
    }
    out
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FrameError::Io(e) => write!(f, "reading a message: {e}"),
            FrameError::BadHeader(h) => {
                write!(f, "bad header line `{h}` (expected `Name: value`)")
            }
            FrameError::LongHeaderLine(h) => write!(
                f,
                "a header line is longer than {MAX_HEADER_LINE} bytes (`{h}`)"
            ),
            FrameError::LongHeader => write!(
                f,
                "a header section has more than {MAX_HEADER_LINES} lines without the blank line that ends it"
            ),
            FrameError::BadLength(v) => write!(
                f,
                "bad Content-Length `{v}` (expected a decimal byte count)"
            ),
            FrameError::DuplicateLength(a, b) => {
                write!(f, "a message has two Content-Length headers (`{a}` and `{b}`)")
            }
            FrameError::NoLength => f.write_str("a message has no Content-Length header"),
            FrameError::TooLarge(n) => write!(
                f,
                "a message of {n} bytes is over the limit of {MAX_BODY} bytes (16 MiB); its body was skipped"
            ),
            FrameError::Truncated {
                expected: Some(n),
                got,
            } => write!(
                f,
                "the input ended inside a message ({got} of its {n} bytes came)"
            ),
            FrameError::Truncated {
                expected: None, ..
            } => f.write_str("the input ended inside a message's header"),
        }
    }
}

/// Reads base-protocol messages: headers (`Content-Length` required,
/// others ignored), a blank line, then exactly `Content-Length` bytes.
pub struct FrameReader<R> {
    inner: R,
    /// The framing was lost: skip to the next `Content-Length:`.
    resync: bool,
    /// The start of the next header line, found while skipping (`true`:
    /// the whole line, newline included).
    carried: Option<(Vec<u8>, bool)>,
}

/// Whether `b` may appear in a header name (an RFC 9110 token).
fn is_token_byte(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b"!#$%&'*+-.^_`|~".contains(&b)
}

/// Where `LENGTH_HEADER` starts in `line` (case-insensitively).
fn find_length_header(line: &[u8]) -> Option<usize> {
    line.windows(LENGTH_HEADER.len())
        .position(|w| w.eq_ignore_ascii_case(LENGTH_HEADER))
}

impl<R: BufRead> FrameReader<R> {
    /// A reader of the messages of `inner`.
    pub fn new(inner: R) -> Self {
        FrameReader {
            inner,
            resync: false,
            carried: None,
        }
    }

    /// The next message's body; `None` when the stream ends between
    /// messages. After an error that is not [fatal](FrameError::is_fatal),
    /// the next call reads the next message.
    pub fn read_message(&mut self) -> Result<Option<Vec<u8>>, FrameError> {
        if self.resync {
            self.resync = false;
            match self.skip_to_length_header()? {
                true => self.carried = Some((LENGTH_HEADER.to_vec(), false)),
                false => return Ok(None),
            }
        }
        let mut length: Option<(u64, String)> = None;
        let mut lines = 0;
        let mut started = false;
        let mut headers = false;
        loop {
            if lines == MAX_HEADER_LINES {
                self.resync = true;
                return Err(FrameError::LongHeader);
            }
            lines += 1;
            let line = match self.carried.take() {
                Some((line, true)) => line,
                Some((mut start, false)) => {
                    // The rest of a line whose start was found already.
                    let rest = self.read_line(MAX_HEADER_LINE - start.len())?;
                    start.extend(rest);
                    start
                }
                None => self.read_line(MAX_HEADER_LINE)?,
            };
            if line.is_empty() {
                return if started {
                    Err(FrameError::Truncated {
                        expected: None,
                        got: 0,
                    })
                } else {
                    Ok(None)
                };
            }
            started = true;
            if line.last() != Some(&b'\n') {
                if line.len() < MAX_HEADER_LINE {
                    return Err(FrameError::Truncated {
                        expected: None,
                        got: 0,
                    });
                }
                self.resync = true;
                return Err(FrameError::LongHeaderLine(excerpt(&line)));
            }
            let text = line.strip_suffix(b"\n").unwrap_or(&line);
            let text = text.strip_suffix(b"\r").unwrap_or(text);
            if text.is_empty() {
                if !headers {
                    // A blank line between messages is skipped.
                    lines -= 1;
                    started = false;
                    continue;
                }
                break;
            }
            headers = true;
            let name_end = text.iter().position(|&b| b == b':');
            let name = name_end.map(|i| &text[..i]);
            let Some(name) = name.filter(|n| !n.is_empty() && n.iter().all(|&b| is_token_byte(b)))
            else {
                // A `Content-Length:` inside the line (a body too short
                // for its length runs into the next header) starts the
                // next message.
                if let Some(at) = find_length_header(&line).filter(|&at| at > 0) {
                    self.carried = Some((line[at..].to_vec(), true));
                } else {
                    self.resync = true;
                }
                return Err(FrameError::BadHeader(excerpt(text)));
            };
            if !name.eq_ignore_ascii_case(b"content-length") {
                continue;
            }
            let value = String::from_utf8_lossy(&text[name.len() + 1..])
                .trim()
                .to_string();
            if let Some((_, first)) = &length {
                self.resync = true;
                return Err(FrameError::DuplicateLength(
                    first.clone(),
                    excerpt(value.as_bytes()),
                ));
            }
            let n = Some(&value)
                .filter(|v| !v.is_empty() && v.bytes().all(|b| b.is_ascii_digit()))
                .and_then(|v| v.parse::<u64>().ok());
            let Some(n) = n else {
                self.resync = true;
                return Err(FrameError::BadLength(excerpt(value.as_bytes())));
            };
            length = Some((n, value));
        }
        let Some((length, _)) = length else {
            // The section ended: the next message starts after it.
            return Err(FrameError::NoLength);
        };
        if length > MAX_BODY {
            let skipped = io::copy(&mut (&mut self.inner).take(length), &mut io::sink())
                .map_err(|e| FrameError::Io(e.to_string()))?;
            if skipped < length {
                return Err(FrameError::Truncated {
                    expected: Some(length),
                    got: skipped,
                });
            }
            return Err(FrameError::TooLarge(length));
        }
        // At most MAX_BODY bytes; read into a buffer that grows as they
        // come, so a short stream allocates only what it sends.
        let mut body = Vec::new();
        let got = (&mut self.inner)
            .take(length)
            .read_to_end(&mut body)
            .map_err(|e| FrameError::Io(e.to_string()))?;
        if (got as u64) < length {
            return Err(FrameError::Truncated {
                expected: Some(length),
                got: got as u64,
            });
        }
        Ok(Some(body))
    }

    /// One line of at most `limit` bytes (its newline included), or less
    /// at the end of the stream.
    fn read_line(&mut self, limit: usize) -> Result<Vec<u8>, FrameError> {
        let mut line = Vec::new();
        (&mut self.inner)
            .take(limit as u64)
            .read_until(b'\n', &mut line)
            .map_err(|e| FrameError::Io(e.to_string()))?;
        Ok(line)
    }

    /// Skip bytes up to and including the next `Content-Length:`; `false`
    /// when the stream ends first.
    fn skip_to_length_header(&mut self) -> Result<bool, FrameError> {
        let mut matched = 0;
        loop {
            let buf = match self.inner.fill_buf() {
                Ok(b) => b,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(FrameError::Io(e.to_string())),
            };
            if buf.is_empty() {
                return Ok(false);
            }
            let mut used = 0;
            let mut found = false;
            for &b in buf {
                used += 1;
                let b = b.to_ascii_lowercase();
                if b == LENGTH_HEADER[matched] {
                    matched += 1;
                } else {
                    // `c` appears only first in the pattern.
                    matched = usize::from(b == LENGTH_HEADER[0]);
                }
                if matched == LENGTH_HEADER.len() {
                    found = true;
                    break;
                }
            }
            self.inner.consume(used);
            if found {
                return Ok(true);
            }
        }
    }
}

/// Write `message` with its `Content-Length` header, and flush.
pub fn write_message(out: &mut impl Write, message: &Json) -> io::Result<()> {
    let body = message.to_string();
    write!(out, "Content-Length: {}\r\n\r\n{body}", body.len())?;
    out.flush()
}
