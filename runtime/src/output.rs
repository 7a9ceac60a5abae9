//! Writing the files a command produces (rendered targets, heat maps,
//! probes, diff images, benchmark tables and charts, generated
//! documents): one function, [`write_with`] (and [`write_file`] for bytes
//! already in memory), used for every output, so that naming a path can
//! never damage what the path names.
//!
//! The rule, by what the destination is when the write starts:
//!
//! - **absent, or a regular file**: the bytes go to a new temporary file in
//!   the same directory (`.NAME.PID-N.tmp`, created with `create_new`, so
//!   nothing is clobbered), which is then renamed over the destination. A
//!   reader sees the old file or the complete new one, never a part; on
//!   any error the temporary file is removed and the destination is left
//!   as it was. A replaced file keeps its permission bits.
//! - **a symbolic link**: the same rule applied to the link's final target
//!   (the temporary file goes beside the target); the link stays a link.
//!   A dangling link gets its target created.
//! - **a character or block device, FIFO or socket** (`/dev/null`,
//!   `/dev/stdout`): opened for writing, without creating or truncating,
//!   and written in place. Nothing is renamed over it.
//! - **a directory**: refused.
//!
//! Errors ([`OutputError`]) name the path and the reason; nothing panics.
//! The destination is classified once, before writing: a path that
//! another process changes meanwhile gets whatever that change allows.
//!
//! A command writing several outputs stages them in one [`Batch`]: each
//! is written to its temporary file (a device's bytes are held), and only
//! when every one of them was written are they renamed into place (and
//! devices written). When one fails, the batch's temporary files are
//! removed and no destination has changed: a failed run leaves earlier
//! outputs as they were.
//!
//! [`check_file_name`] is the other half: a name from a scene file that
//! becomes part of an output's file name must be one plain file name, so
//! that outputs stay inside the directory they are written to.

use std::ffi::OsString;
use std::fmt;
use std::fs::{self, File, OpenOptions, Permissions};
use std::io::{self, BufWriter, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// An output that could not be written: the path as given, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OutputError {
    /// The path the caller asked to write.
    pub path: PathBuf,
    /// What went wrong (naming the link's target when the path is a link).
    pub reason: String,
}

impl fmt::Display for OutputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "cannot write {}: {}", self.path.display(), self.reason)
    }
}

impl std::error::Error for OutputError {}

impl From<OutputError> for String {
    fn from(e: OutputError) -> String {
        e.to_string()
    }
}

/// Write `bytes` to `path` by the module's rule.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_with(path, |w| w.write_all(bytes))
}

/// Write to `path` by the module's rule what `write` writes to the
/// (buffered) writer it is given: for encoders that stream their output.
/// An error from `write` fails the whole output like any other.
pub fn write_with(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), OutputError> {
    let mut batch = Batch::new();
    batch.write_with(path, write)?;
    batch.commit()
}

/// Outputs written together or not at all: see the module documentation.
/// Dropping a batch without [`Batch::commit`] removes what it staged.
#[derive(Default)]
pub struct Batch {
    staged: Vec<Staged>,
}

/// One output of a [`Batch`], written but not yet in place.
enum Staged {
    /// A complete temporary file, renamed over `target` at commit.
    Rename {
        path: PathBuf,
        tmp: PathBuf,
        target: PathBuf,
    },
    /// The bytes for a device, FIFO or socket, written at commit.
    Device { path: PathBuf, bytes: Vec<u8> },
}

impl Batch {
    /// An empty batch.
    pub fn new() -> Batch {
        Batch::default()
    }

    /// Stage `bytes` for `path`.
    pub fn write_file(&mut self, path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
        self.write_with(path, |w| w.write_all(bytes))
    }

    /// Stage for `path` what `write` writes (see [`write_with`]).
    pub fn write_with(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
    ) -> Result<(), OutputError> {
        let staged = match destination(path)? {
            Destination::Replace {
                target,
                permissions,
            } => {
                let tmp = stage(path, &target, permissions, write)?;
                Staged::Rename {
                    path: path.to_path_buf(),
                    tmp,
                    target,
                }
            }
            Destination::InPlace => {
                let mut bytes = Vec::new();
                write(&mut bytes).map_err(|e| OutputError {
                    path: path.to_path_buf(),
                    reason: e.to_string(),
                })?;
                Staged::Device {
                    path: path.to_path_buf(),
                    bytes,
                }
            }
        };
        self.staged.push(staged);
        Ok(())
    }

    /// Stage `pixels` as a PNG image at `path` (see [`write_png`]).
    pub fn write_png(
        &mut self,
        path: &Path,
        width: u32,
        height: u32,
        color: image::ExtendedColorType,
        pixels: &[u8],
    ) -> Result<(), OutputError> {
        use image::ImageEncoder as _;
        let expected =
            (u64::from(width) * u64::from(height) * u64::from(color.bits_per_pixel())).div_ceil(8);
        if expected != pixels.len() as u64 {
            return Err(OutputError {
                path: path.to_path_buf(),
                reason: format!(
                    "{} bytes of pixels for a {width}x{height} {color:?} image of {expected} bytes",
                    pixels.len()
                ),
            });
        }
        self.write_with(path, |w| {
            image::codecs::png::PngEncoder::new(w)
                .write_image(pixels, width, height, color)
                .map_err(|e| match e {
                    image::ImageError::IoError(e) => e,
                    e => io::Error::other(e),
                })
        })
    }

    /// Put every staged output in place: devices are written first (a
    /// full or closed device fails the batch before any file is
    /// replaced), then the temporary files are renamed over their
    /// destinations, in the order staged. The first failure stops the
    /// commit; temporaries not yet renamed are removed.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let staged = std::mem::take(&mut self.staged);
        let (devices, renames): (Vec<_>, Vec<_>) = staged
            .into_iter()
            .partition(|s| matches!(s, Staged::Device { .. }));
        // Until renamed, the temporaries are removed on drop.
        self.staged = renames;
        for device in devices {
            if let Staged::Device { path, bytes } = device {
                in_place(&path, |w| w.write_all(&bytes))?;
            }
        }
        // Renamed ones leave the list; on a failure, drop removes the rest.
        while let Some(Staged::Rename { path, tmp, target }) = self.staged.first() {
            if let Err(e) = fs::rename(tmp, target) {
                return Err(OutputError {
                    path: path.clone(),
                    reason: if target == path {
                        e.to_string()
                    } else {
                        format!("{}: {e}", target.display())
                    },
                });
            }
            self.staged.remove(0);
        }
        Ok(())
    }
}

impl Drop for Batch {
    fn drop(&mut self) {
        for staged in &self.staged {
            if let Staged::Rename { tmp, .. } = staged {
                let _ = fs::remove_file(tmp);
            }
        }
    }
}

/// Write `pixels` (rows from the top, `color`'s layout, 8 bits a channel)
/// as a PNG image at `path`, by the module's rule.
pub fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    color: image::ExtendedColorType,
    pixels: &[u8],
) -> Result<(), OutputError> {
    let mut batch = Batch::new();
    batch.write_png(path, width, height, color, pixels)?;
    batch.commit()
}

/// Whether `path` (its links followed) is a character or block device, a
/// FIFO or a socket: a destination written in place, which a command may
/// take for one file where it would otherwise expect a directory.
pub fn is_device(path: &Path) -> bool {
    fs::metadata(path).is_ok_and(|m| is_device_like(&m.file_type()))
}

/// Check that `name`, which a scene gives and which becomes part of an
/// output's file name, is one plain file name: not empty, not `.` or
/// `..`, without `/`, `\` or NUL, not absolute. The error is the reason.
pub fn check_file_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("the name is empty".into());
    }
    if name.contains('\0') {
        return Err("the name contains a NUL character".into());
    }
    if name.contains(['/', '\\']) {
        return Err("the name contains a path separator".into());
    }
    if name == "." || name == ".." {
        return Err(format!("`{name}` names a directory, not a file"));
    }
    // What is left could still be special to the platform (a Windows
    // drive prefix `C:`): the name must read as one plain component.
    let mut components = Path::new(name).components();
    match (components.next(), components.next()) {
        (Some(Component::Normal(c)), None) if c == name => Ok(()),
        _ => Err("the name is not a plain file name".into()),
    }
}

/// `dir` joined with `file_name`, once [`check_file_name`] accepts it: the
/// path of an output named from a scene, which stays inside `dir`.
pub fn path_in(dir: &Path, file_name: &str) -> Result<PathBuf, OutputError> {
    check_file_name(file_name).map_err(|reason| OutputError {
        path: dir.join(file_name),
        reason: format!(
            "`{file_name}` is not a file name inside {}: {reason}",
            shown(dir)
        ),
    })?;
    Ok(dir.join(file_name))
}

/// A directory for display: the empty path is the current directory.
fn shown(dir: &Path) -> String {
    if dir.as_os_str().is_empty() {
        ".".into()
    } else {
        dir.display().to_string()
    }
}

/// How an output reaches its destination.
enum Destination {
    /// Through a temporary file renamed over `target` (the path itself,
    /// or a link's final target); `permissions` of the file replaced.
    Replace {
        target: PathBuf,
        permissions: Option<Permissions>,
    },
    /// Written straight into the path (a device, FIFO or socket).
    InPlace,
}

/// The most symbolic links followed to find a dangling link's target
/// (Linux's limit).
const MAX_LINKS: usize = 40;

/// Classify `path` (see the module documentation).
fn destination(path: &Path) -> Result<Destination, OutputError> {
    let error = |reason: String| OutputError {
        path: path.to_path_buf(),
        reason,
    };
    if path.as_os_str().is_empty() {
        return Err(error("the path is empty".into()));
    }
    let meta = match fs::symlink_metadata(path) {
        Ok(meta) => meta,
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            return Ok(Destination::Replace {
                target: path.to_path_buf(),
                permissions: None,
            })
        }
        Err(e) => return Err(error(e.to_string())),
    };
    if !meta.file_type().is_symlink() {
        return classify(path, None, &meta).map_err(error);
    }
    // A link: what it finally points to decides.
    match fs::metadata(path) {
        Ok(meta) if meta.is_file() => {
            let target = fs::canonicalize(path).map_err(|e| error(e.to_string()))?;
            classify(path, Some(&target), &meta).map_err(error)
        }
        // A device or directory behind the link: written through the
        // link (the kernel follows it, `/dev/stdout` included) or refused.
        Ok(meta) => classify(path, Some(path), &meta).map_err(error),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(Destination::Replace {
            target: dangling_target(path).map_err(error)?,
            permissions: None,
        }),
        Err(e) => Err(error(e.to_string())),
    }
}

/// The destination for the existing `path` of type `meta`; `link`: the
/// target to replace when `path` is a symbolic link.
fn classify(path: &Path, link: Option<&Path>, meta: &fs::Metadata) -> Result<Destination, String> {
    let kind = meta.file_type();
    if kind.is_dir() {
        let what = if link.is_some() {
            "a link to a directory"
        } else {
            "a directory"
        };
        Err(format!("it is {what}; name a file"))
    } else if kind.is_file() {
        Ok(Destination::Replace {
            target: link.unwrap_or(path).to_path_buf(),
            permissions: Some(meta.permissions()),
        })
    } else if is_device_like(&kind) {
        Ok(Destination::InPlace)
    } else {
        Err("it is not a regular file, device or FIFO".into())
    }
}

/// Character and block devices, FIFOs and sockets.
#[cfg(unix)]
fn is_device_like(kind: &fs::FileType) -> bool {
    use std::os::unix::fs::FileTypeExt as _;
    kind.is_char_device() || kind.is_block_device() || kind.is_fifo() || kind.is_socket()
}

/// How long a write to a FIFO waits for a process to open it for reading.
const READER_WAIT: std::time::Duration = std::time::Duration::from_secs(10);

/// Open `path` (a device, FIFO or socket) for writing. Opening a FIFO
/// that no process reads blocks until one does, maybe forever: wait for
/// a reader at most `patience` instead (a non-blocking open fails with
/// `ENXIO` while there is none), then refuse. The descriptor that found
/// the reader is the one written (made blocking again): closing it and
/// opening again would let a reader that was waiting in `open` see the
/// end of the stream before the data.
#[cfg(unix)]
fn open_device(path: &Path, patience: std::time::Duration) -> io::Result<File> {
    use std::os::unix::fs::{FileTypeExt as _, OpenOptionsExt as _};
    use std::os::unix::io::AsRawFd as _;
    if !fs::metadata(path)?.file_type().is_fifo() {
        return OpenOptions::new().write(true).open(path);
    }
    let started = std::time::Instant::now();
    loop {
        let probe = OpenOptions::new()
            .write(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(path);
        match probe {
            Ok(file) => {
                let fd = file.as_raw_fd();
                // SAFETY: `fd` is open for as long as `file` lives; F_GETFL
                // and F_SETFL only read and set its status flags.
                let flags = unsafe { libc::fcntl(fd, libc::F_GETFL) };
                if flags < 0
                    || unsafe { libc::fcntl(fd, libc::F_SETFL, flags & !libc::O_NONBLOCK) } < 0
                {
                    return Err(io::Error::last_os_error());
                }
                return Ok(file);
            }
            Err(e) if e.raw_os_error() == Some(libc::ENXIO) => {
                if started.elapsed() >= patience {
                    return Err(io::Error::other(format!(
                        "it is a FIFO that no process read within {} s",
                        patience.as_secs_f32()
                    )));
                }
                std::thread::sleep(std::time::Duration::from_millis(10));
            }
            Err(e) => return Err(e),
        }
    }
}

#[cfg(not(unix))]
fn open_device(path: &Path, _: std::time::Duration) -> io::Result<File> {
    OpenOptions::new().write(true).open(path)
}

/// Elsewhere: whatever is neither a file, a directory nor a link.
#[cfg(not(unix))]
fn is_device_like(kind: &fs::FileType) -> bool {
    !kind.is_file() && !kind.is_dir() && !kind.is_symlink()
}

/// The path a dangling link `path` finally points to (following links to
/// links), which the write creates.
fn dangling_target(path: &Path) -> Result<PathBuf, String> {
    let mut current = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        let link = fs::read_link(&current).map_err(|e| e.to_string())?;
        let next = match current.parent() {
            Some(dir) if link.is_relative() => dir.join(link),
            _ => link,
        };
        match fs::symlink_metadata(&next) {
            Ok(meta) if meta.file_type().is_symlink() => current = next,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(next),
            Ok(_) => return Err(format!("{} appeared while it was resolved", next.display())),
            Err(e) => return Err(format!("{}: {e}", next.display())),
        }
    }
    Err("too many levels of symbolic links".into())
}

/// One temporary file name per call in this process.
static TEMPORARIES: AtomicU64 = AtomicU64::new(0);

/// Write a complete temporary file beside `target` (to be renamed over
/// it); its path.
fn stage(
    path: &Path,
    target: &Path,
    permissions: Option<Permissions>,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<PathBuf, OutputError> {
    let error = |e: &dyn fmt::Display| OutputError {
        path: path.to_path_buf(),
        reason: if target == path {
            e.to_string()
        } else {
            format!("{}: {e}", target.display())
        },
    };
    let Some(name) = target.file_name() else {
        return Err(error(&"the path names no file"));
    };
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let (tmp, file) = create_temporary(dir, name).map_err(|e| error(&e))?;
    let result = (|| {
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        let file = out.into_inner().map_err(|e| e.into_error())?;
        if let Some(p) = permissions {
            file.set_permissions(plain(p))?;
        }
        file.sync_data().or_else(|e| {
            // Some file systems cannot sync; the data is written anyway.
            if e.kind() == io::ErrorKind::Unsupported {
                Ok(())
            } else {
                Err(e)
            }
        })
    })();
    match result {
        Ok(()) => Ok(tmp),
        Err(e) => {
            let _ = fs::remove_file(&tmp);
            Err(error(&e))
        }
    }
}

/// `p` without set-user-id, set-group-id and sticky bits: a replaced
/// file's permissions, for its replacement.
#[cfg(unix)]
fn plain(p: Permissions) -> Permissions {
    use std::os::unix::fs::PermissionsExt as _;
    Permissions::from_mode(p.mode() & 0o777)
}

#[cfg(not(unix))]
fn plain(p: Permissions) -> Permissions {
    p
}

/// A new file `.NAME.PID-N.tmp` in `dir`, never one that exists.
fn create_temporary(dir: &Path, name: &std::ffi::OsStr) -> io::Result<(PathBuf, File)> {
    for _ in 0..1000 {
        let n = TEMPORARIES.fetch_add(1, Ordering::Relaxed);
        let mut tmp_name = OsString::from(".");
        tmp_name.push(name);
        tmp_name.push(format!(".{}-{n}.tmp", std::process::id()));
        let tmp = dir.join(tmp_name);
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(file) => return Ok((tmp, file)),
            // Left by another process (or an earlier run with our id).
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(io::Error::new(
        io::ErrorKind::AlreadyExists,
        format!("no free temporary file name in {}", dir.display()),
    ))
}

/// Write straight into a device, FIFO or socket.
fn in_place(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), OutputError> {
    let result = (|| {
        let file = open_device(path, READER_WAIT)?;
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        out.flush()
    })();
    result.map_err(|e| OutputError {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh scratch directory for `test`.
    fn scratch(test: &str) -> PathBuf {
        let dir = std::env::temp_dir()
            .join(format!("wgsim-output-{}", std::process::id()))
            .join(test);
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// The names in `dir`, sorted.
    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn an_absent_file_is_created_and_a_regular_one_replaced() {
        let dir = scratch("regular");
        let path = dir.join("out.bin");
        write_file(&path, b"first").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"first");
        write_file(&path, b"second, longer").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"second, longer");
        write_file(&path, b"3").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"3");
        assert_eq!(names(&dir), ["out.bin"], "no temporary file is left");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_replaced_file_keeps_its_permission_bits() {
        use std::os::unix::fs::PermissionsExt as _;
        let dir = scratch("permissions");
        let path = dir.join("out.txt");
        fs::write(&path, "old").unwrap();
        fs::set_permissions(&path, Permissions::from_mode(0o640)).unwrap();
        write_file(&path, b"new").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"new");
        let mode = fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o640);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failing_writer_leaves_the_destination_and_no_temporary() {
        let dir = scratch("failing-writer");
        let path = dir.join("out.txt");
        fs::write(&path, "earlier output").unwrap();
        let e = write_with(&path, |w| {
            w.write_all(b"half of it")?;
            Err(io::Error::other("the encoder failed"))
        })
        .unwrap_err();
        assert_eq!(e.path, path);
        assert!(e.to_string().contains("out.txt"), "{e}");
        assert!(e.to_string().contains("the encoder failed"), "{e}");
        assert_eq!(fs::read_to_string(&path).unwrap(), "earlier output");
        assert_eq!(names(&dir), ["out.txt"]);
        // An absent destination stays absent.
        let absent = dir.join("absent.txt");
        write_with(&absent, |_| Err(io::Error::other("no"))).unwrap_err();
        assert!(!absent.exists());
        assert_eq!(names(&dir), ["out.txt"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_symlink_to_a_file_stays_a_link_and_its_target_is_written() {
        let dir = scratch("symlink");
        fs::create_dir(dir.join("real")).unwrap();
        let target = dir.join("real").join("image.png");
        fs::write(&target, "old").unwrap();
        let link = dir.join("link.png");
        std::os::unix::fs::symlink("real/image.png", &link).unwrap();
        // and a link to that link
        let link2 = dir.join("link2.png");
        std::os::unix::fs::symlink(&link, &link2).unwrap();
        write_file(&link, b"new").unwrap();
        assert!(fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(fs::read_link(&link).unwrap(), Path::new("real/image.png"));
        assert_eq!(fs::read(&target).unwrap(), b"new");
        write_file(&link2, b"newer").unwrap();
        assert!(fs::symlink_metadata(&link2)
            .unwrap()
            .file_type()
            .is_symlink());
        assert!(fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(fs::read(&target).unwrap(), b"newer");
        assert_eq!(names(&dir), ["link.png", "link2.png", "real"]);
        assert_eq!(names(&dir.join("real")), ["image.png"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_dangling_symlink_gets_its_target_created() {
        let dir = scratch("dangling");
        fs::create_dir(dir.join("real")).unwrap();
        let link = dir.join("link.png");
        std::os::unix::fs::symlink("real/new.png", &link).unwrap();
        let link2 = dir.join("link2.png");
        std::os::unix::fs::symlink("link.png", &link2).unwrap();
        write_file(&link2, b"made").unwrap();
        assert!(fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert!(fs::symlink_metadata(&link2)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(fs::read(dir.join("real/new.png")).unwrap(), b"made");
        assert_eq!(names(&dir.join("real")), ["new.png"]);
        // A link into a directory that does not exist: an error naming both.
        let lost = dir.join("lost.png");
        std::os::unix::fs::symlink("nowhere/x.png", &lost).unwrap();
        let e = write_file(&lost, b"x").unwrap_err().to_string();
        assert!(e.contains("lost.png") && e.contains("nowhere"), "{e}");
        // A loop of links.
        let a = dir.join("a");
        std::os::unix::fs::symlink("b", &a).unwrap();
        std::os::unix::fs::symlink("a", dir.join("b")).unwrap();
        let e = write_file(&a, b"x").unwrap_err().to_string();
        assert!(e.contains(&*a.to_string_lossy()), "{e}");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn dev_null_stays_a_character_device() {
        use std::os::unix::fs::FileTypeExt as _;
        let null = Path::new("/dev/null");
        let is_char =
            |p: &Path| fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_char_device());
        if !is_char(null) {
            return;
        }
        write_file(null, b"discarded").unwrap();
        write_png(null, 1, 1, image::ExtendedColorType::Rgba8, &[1, 2, 3, 4]).unwrap();
        assert!(is_char(null));
        // Through a link, as /dev/stdout is one.
        let dir = scratch("dev-null-link");
        let link = dir.join("null");
        std::os::unix::fs::symlink(null, &link).unwrap();
        write_file(&link, b"discarded").unwrap();
        assert!(fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert!(is_char(null));
        assert!(is_device(null) && is_device(&link) && !is_device(&dir));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_nobody_reads_is_refused_not_waited_on() {
        let dir = scratch("fifo-unread");
        let fifo = dir.join("pipe");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !made.is_ok_and(|s| s.success()) {
            eprintln!("mkfifo is not available: skipped");
            return;
        }
        let e = open_device(&fifo, std::time::Duration::from_millis(50)).unwrap_err();
        assert!(e.to_string().contains("no process read"), "{e}");
        // Anything but a FIFO is opened at once.
        let file = dir.join("plain");
        fs::write(&file, b"x").unwrap();
        open_device(&file, std::time::Duration::ZERO).unwrap();
    }

    #[test]
    #[cfg(unix)]
    fn a_fifo_is_written_in_place() {
        use std::os::unix::fs::FileTypeExt as _;
        let dir = scratch("fifo");
        let fifo = dir.join("pipe");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !made.is_ok_and(|s| s.success()) {
            eprintln!("mkfifo is not available: skipped");
            return;
        }
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || fs::read(fifo).unwrap())
        };
        write_file(&fifo, b"through the pipe").unwrap();
        assert_eq!(reader.join().unwrap(), b"through the pipe");
        assert!(fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
        assert_eq!(names(&dir), ["pipe"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_directory_is_refused() {
        let dir = scratch("directory");
        let e = write_file(&dir, b"x").unwrap_err();
        assert_eq!(e.path, dir);
        let text = e.to_string();
        assert!(text.contains(&*dir.to_string_lossy()), "{text}");
        assert!(text.contains("is a directory"), "{text}");
        #[cfg(unix)]
        {
            let link = dir.join("link");
            std::os::unix::fs::symlink(".", &link).unwrap();
            let text = write_file(&link, b"x").unwrap_err().to_string();
            assert!(text.contains("link to a directory"), "{text}");
            assert!(fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink());
        }
        assert!(write_file(Path::new(""), b"x").is_err());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn an_unwritable_directory_is_an_error_and_leaves_nothing() {
        use std::os::unix::fs::PermissionsExt as _;
        let dir = scratch("unwritable");
        let locked = dir.join("locked");
        fs::create_dir(&locked).unwrap();
        fs::write(locked.join("old.png"), "old").unwrap();
        fs::set_permissions(&locked, Permissions::from_mode(0o555)).unwrap();
        // root writes anyway: then a directory of /proc stands for one.
        let probe = locked.join(".probe");
        if File::create(&probe).is_ok() {
            let _ = fs::remove_file(&probe);
            fs::set_permissions(&locked, Permissions::from_mode(0o755)).unwrap();
            fs::remove_dir_all(&dir).unwrap();
            let proc = Path::new("/proc/self");
            if !proc.is_dir() {
                eprintln!("no unwritable directory (root, no /proc): skipped");
                return;
            }
            let before = names(proc);
            let path = proc.join("wgsim-output.png");
            let e = write_file(&path, b"x").unwrap_err();
            assert!(e.to_string().contains("wgsim-output.png"), "{e}");
            assert_eq!(names(proc), before);
            return;
        }
        for name in ["old.png", "new.png"] {
            let path = locked.join(name);
            let e = write_file(&path, b"x").unwrap_err();
            assert!(e.to_string().contains(&*path.to_string_lossy()), "{e}");
        }
        assert_eq!(names(&locked), ["old.png"]);
        assert_eq!(fs::read_to_string(locked.join("old.png")).unwrap(), "old");
        fs::set_permissions(&locked, Permissions::from_mode(0o755)).unwrap();
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_missing_directory_is_an_error_naming_the_path() {
        let dir = scratch("missing");
        let path = dir.join("no-such-dir").join("x.png");
        let e = write_file(&path, b"x").unwrap_err().to_string();
        assert!(e.contains("no-such-dir"), "{e}");
        assert!(!dir.join("no-such-dir").exists());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn png_encoding_and_a_wrong_pixel_count() {
        let dir = scratch("png");
        let path = dir.join("grey.png");
        write_png(&path, 2, 1, image::ExtendedColorType::L8, &[0, 255]).unwrap();
        let back = image::open(&path).unwrap().to_luma8();
        assert_eq!(back.as_raw(), &[0, 255]);
        let e = write_png(&path, 2, 2, image::ExtendedColorType::L8, &[0, 255]).unwrap_err();
        assert!(e.to_string().contains("grey.png"), "{e}");
        assert_eq!(image::open(&path).unwrap().to_luma8().as_raw(), &[0, 255]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn file_names_from_scenes() {
        for good in ["color", "a.b", "final-pass_2", "..a", "a..b", "émoji ✓"] {
            assert_eq!(check_file_name(good), Ok(()), "{good}");
        }
        for bad in [
            "",
            ".",
            "..",
            "../escape",
            "a/b",
            "/abs",
            "a\\b",
            "nul\0",
            "C:\\x",
        ] {
            assert!(check_file_name(bad).is_err(), "{bad:?}");
        }
        let dir = Path::new("out");
        assert_eq!(
            path_in(dir, "s-color.png").unwrap(),
            dir.join("s-color.png")
        );
        let e = path_in(dir, "s-../x.png").unwrap_err().to_string();
        assert!(e.contains("s-../x.png") && e.contains("separator"), "{e}");
    }
}
