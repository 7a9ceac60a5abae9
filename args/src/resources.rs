//! Resources given on the command line: storage and uniform buffers
//! (`G:B:SIZE`, `G:B=FILE`), workgroup counts (`X[,Y[,Z]]`) and target
//! sizes (`WxH`).

use wgsim_runtime::compute::Buffer;
use wgsim_runtime::limits::MAX_BUFFER_SIZE;

/// `G:B` of a binding argument.
fn parse_binding(arg: &str, flag: &str, text: &str) -> Result<(u32, u32), String> {
    let (g, b) = text
        .split_once(':')
        .ok_or_else(|| format!("{flag} {arg}: expected G:B (group and binding)"))?;
    let num = |s: &str, what: &str| {
        s.trim()
            .parse::<u32>()
            .map_err(|_| format!("{flag} {arg}: {what} `{s}` is not a non-negative integer"))
    };
    Ok((num(g, "group")?, num(b, "binding")?))
}

/// A buffer argument of `flag`: `G:B=FILE` (its bytes) or, with
/// `allow_size`, `G:B:SIZE` (zero-filled).
pub fn parse_buffer(arg: &str, flag: &str, allow_size: bool) -> Result<Buffer, String> {
    if let Some((binding, file)) = arg.split_once('=') {
        let (g, b) = parse_binding(arg, flag, binding)?;
        let cannot = |e: std::io::Error| format!("{flag} {arg}: cannot read {file}: {e}");
        let meta = std::fs::metadata(file).map_err(cannot)?;
        if !meta.is_file() {
            return Err(format!("{flag} {arg}: {file} is not a regular file"));
        }
        MAX_BUFFER_SIZE.check(format!("{flag} {arg}: the size of {file}"), meta.len())?;
        let data = std::fs::read(file).map_err(cannot)?;
        MAX_BUFFER_SIZE.check(
            format!("{flag} {arg}: the size of {file}"),
            data.len() as u64,
        )?;
        return Ok(Buffer {
            group: g,
            binding: b,
            data,
        });
    }
    if !allow_size {
        return Err(format!("{flag} {arg}: expected G:B=FILE"));
    }
    let mut parts = arg.rsplitn(2, ':');
    let size = parts.next().unwrap_or_default();
    let binding = parts
        .next()
        .ok_or_else(|| format!("{flag} {arg}: expected G:B:SIZE or G:B=FILE"))?;
    let (g, b) = parse_binding(arg, flag, binding)?;
    let size: u64 = size
        .parse()
        .map_err(|_| format!("{flag} {arg}: size `{size}` is not a byte count"))?;
    MAX_BUFFER_SIZE.check(format!("{flag} {arg}: the buffer size"), size)?;
    Ok(Buffer::zeroed(g, b, size as usize))
}

/// `--dispatch X[,Y[,Z]]`: workgroup counts (missing ones are 1).
pub fn parse_dispatch(text: &str) -> Result<[u32; 3], String> {
    let parts: Vec<&str> = text.split(',').collect();
    if parts.is_empty() || parts.len() > 3 {
        return Err(format!("--dispatch {text}: expected X[,Y[,Z]]"));
    }
    let mut out = [1u32; 3];
    for (i, p) in parts.iter().enumerate() {
        out[i] = p
            .trim()
            .parse()
            .map_err(|_| format!("--dispatch {text}: `{p}` is not a workgroup count"))?;
    }
    Ok(out)
}

/// The largest target side `render` accepts (WebGPU's default
/// `maxTextureDimension2D`).
pub const MAX_SIDE: u32 = 8192;

/// `--size WxH`, each side from 1 to [`MAX_SIDE`].
pub fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let bad = || {
        format!("--size {text}: expected WxH (like 256x256), each side from 1 to {MAX_SIDE} pixels")
    };
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let side = |s: &str| {
        s.trim()
            .parse::<u32>()
            .ok()
            .filter(|v| (1..=MAX_SIDE).contains(v))
            .ok_or_else(bad)
    };
    Ok((side(w)?, side(h)?))
}
