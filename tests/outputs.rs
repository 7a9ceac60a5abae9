//! End-to-end tests of how `wgsim` writes its output files
//! (`runtime/src/output.rs`): a device named as the output stays a
//! device, a symbolic link stays a link and its target gets the image, a
//! directory is refused, a scene cannot name a target that would write
//! outside the output directory, and a run that fails leaves the files it
//! did not finish as they were.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const TRIANGLE: &str = "shaders/render/triangle.wgsl";

fn wgsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wgsim"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run wgsim")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// An empty scratch directory for `test`.
fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("outputs")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The names in `dir`, sorted (temporary files included).
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The size of the PNG image at `path`.
fn png_size(path: &Path) -> (u32, u32) {
    let image = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (image.width(), image.height())
}

/// `scene.toml` (and its shader) in `dir`: one pass drawing into the
/// colour targets `targets`, which are also its outputs, in this order.
fn scene(dir: &Path, targets: &[&str]) -> PathBuf {
    let quoted: Vec<String> = targets.iter().map(|t| format!("{t:?}")).collect();
    let mut text = format!(
        "size = [8, 8]\noutput = [{}]\n\n[meshes.tri]\nkind = \"inline\"\n\
         positions = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\n\n",
        quoted.join(", ")
    );
    for t in &quoted {
        text += &format!("[targets.{t}]\nformat = \"rgba8unorm\"\n\n");
    }
    let colors: Vec<String> = quoted
        .iter()
        .map(|t| format!("{{ target = {t}, clear = [0, 0, 0, 1] }}"))
        .collect();
    text += &format!("[[pass]]\ncolor = [{}]\n\n", colors.join(", "));
    text += "[[pass.draw]]\nshader = \"shader.wgsl\"\nmesh = \"tri\"\n";
    // One `@location` output per target.
    let fields: Vec<String> = (0..targets.len())
        .map(|i| format!("@location({i}) c{i}: vec4<f32>"))
        .collect();
    let values = vec!["vec4(1.0)"; targets.len()].join(", ");
    let shader = format!(
        "struct Out {{ {} }}\n\
         @vertex fn vs(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> {{\n\
         \x20   return vec4(p, 1.0);\n\
         }}\n\
         @fragment fn fs() -> Out {{\n    return Out({values});\n}}\n",
        fields.join(", ")
    );
    std::fs::write(dir.join("shader.wgsl"), shader).unwrap();
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[cfg(unix)]
fn is_char_device(path: &Path) -> bool {
    use std::os::unix::fs::FileTypeExt as _;
    std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_char_device())
}

/// `-o /dev/null` writes into the device; it used to rename a PNG over
/// it (which, run as root, replaced the device node with a file).
#[cfg(unix)]
#[test]
fn dev_null_stays_a_character_device() {
    let null = Path::new("/dev/null");
    if !is_char_device(null) {
        eprintln!("/dev/null is not a character device here: skipped");
        return;
    }
    let o = wgsim(&["render", TRIANGLE, "--size", "16x16", "-o", "/dev/null"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Written to a device, the message goes to stderr (see below).
    assert!(stderr(&o).contains("wrote /dev/null"), "{}", stderr(&o));
    assert!(is_char_device(null), "/dev/null is no longer a device");
    // A scene with one output takes a device for its file, not for a
    // directory to create.
    let dir = scratch("dev-null-scene");
    let scene = scene(&dir, &["color"]);
    let o = wgsim(&["render", s(&scene), "-o", "/dev/null"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(is_char_device(null), "/dev/null is no longer a device");
    assert_eq!(names(&dir), ["scene.toml", "shader.wgsl"]);
}

/// `-o LINK` keeps the link and writes its target; a dangling link gets
/// its target created.
#[cfg(unix)]
#[test]
fn a_symlink_output_stays_a_link_and_its_target_is_written() {
    let dir = scratch("symlink");
    let real = dir.join("real");
    std::fs::create_dir(&real).unwrap();
    std::fs::write(real.join("image.png"), "not yet an image").unwrap();
    let link = dir.join("link.png");
    std::os::unix::fs::symlink("real/image.png", &link).unwrap();
    let o = wgsim(&["render", TRIANGLE, "--size", "16x8", "-o", s(&link)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let meta = std::fs::symlink_metadata(&link).unwrap();
    assert!(meta.file_type().is_symlink(), "the link was replaced");
    assert_eq!(
        std::fs::read_link(&link).unwrap(),
        Path::new("real/image.png")
    );
    assert_eq!(png_size(&real.join("image.png")), (16, 8));

    let dangling = dir.join("dangling.png");
    std::os::unix::fs::symlink("real/new.png", &dangling).unwrap();
    let o = wgsim(&["render", TRIANGLE, "--size", "4x4", "-o", s(&dangling)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::symlink_metadata(&dangling)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(png_size(&real.join("new.png")), (4, 4));
    assert_eq!(names(&dir), ["dangling.png", "link.png", "real"]);
    assert_eq!(names(&real), ["image.png", "new.png"]);
}

/// `-o DIR` for a bare shader's one image is an error naming the
/// directory, which is left as it was.
#[test]
fn a_directory_output_is_refused() {
    let dir = scratch("directory");
    let target = dir.join("images");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("keep.txt"), "kept").unwrap();
    let o = wgsim(&["render", TRIANGLE, "--size", "4x4", "-o", s(&target)]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains(s(&target)), "{err}");
    assert!(err.contains("it is a directory; name a file"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(names(&dir), ["images"]);
    assert_eq!(names(&target), ["keep.txt"]);
}

/// A scene's target names become file names (`SCENE-TARGET.png`): a
/// name with a separator or `..` is refused when the scene is loaded,
/// at its line, and nothing is written anywhere.
#[test]
fn scene_target_names_must_be_file_names() {
    for (case, name) in [
        ("parent", ".."),
        ("escape", "../escape"),
        ("sub", "a/b"),
        ("up", "x/../../escaped"),
        ("backslash", "a\\b"),
        ("empty", ""),
    ] {
        let dir = scratch(&format!("names-{case}"));
        let scene = scene(&dir, &[name]);
        let out = dir.join("out");
        // Where the old `out/scene-x/../../escaped.png` would have
        // landed: `dir/escaped.png`, outside `out`.
        std::fs::create_dir_all(out.join("scene-x")).unwrap();
        let o = wgsim(&["render", s(&scene), "-o", s(&out)]);
        assert!(!o.status.success(), "{case}: {}", stdout(&o));
        let err = stderr(&o);
        let text = std::fs::read_to_string(&scene).unwrap();
        let line = text
            .lines()
            .position(|l| l.starts_with("[targets."))
            .unwrap()
            + 1;
        let at = format!("error: {}:{line}:", scene.display());
        assert!(err.starts_with(&at), "{case}: want `{at}`: {err}");
        assert!(err.contains(&format!("{name:?}")), "{case}: {err}");
        assert!(err.contains("cannot name an output file"), "{case}: {err}");
        assert_eq!(names(&dir), ["out", "scene.toml", "shader.wgsl"], "{case}");
        assert_eq!(names(&out), ["scene-x"], "{case}");
        assert!(names(&out.join("scene-x")).is_empty(), "{case}");
    }
}

/// A run that fails while writing an output leaves that file as it was
/// (it used to be truncated and half written for probes and heat maps).
/// The write is made to fail by a file size limit (`ulimit -f`) below
/// the probe image's size.
#[cfg(unix)]
#[test]
fn a_failed_write_leaves_the_existing_file_unchanged() {
    let dir = scratch("failed-write");
    let probe = dir.join("probe.png");
    let earlier = vec![b'e'; 64 * 1024];
    std::fs::write(&probe, &earlier).unwrap();
    let out = dir.join("out.png");
    // A SIGXFSZ ignored by the shell stays ignored in wgsim, whose
    // writes past the limit then fail with EFBIG.
    let o = Command::new("sh")
        .args(["-c", "trap '' XFSZ; ulimit -f 4 && exec \"$@\"", "sh"])
        .arg(env!("CARGO_BIN_EXE_wgsim"))
        .args(["render", TRIANGLE, "-o", s(&out)])
        .args(["--probe", "in.color@31", s(&probe)])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output();
    let Ok(o) = o else {
        eprintln!("no sh: skipped");
        return;
    };
    assert!(!o.status.success(), "the probe image fit in the limit");
    let err = stderr(&o);
    assert!(err.contains(s(&probe)), "{err}");
    let now = std::fs::read(&probe).unwrap();
    assert!(now == earlier, "probe.png changed: {} bytes now", now.len());
    // The run stopped there: nothing else written, no temporary file.
    assert_eq!(names(&dir), ["probe.png"]);
}

/// A scene writing several outputs: when one cannot be written, the ones
/// before it are complete files, the failing one is untouched, and the
/// error names it.
#[test]
fn a_failed_output_leaves_every_output_as_it_was() {
    let dir = scratch("several");
    let scene = scene(&dir, &["a", "b", "c"]);
    let out = dir.join("out");
    std::fs::create_dir(&out).unwrap();
    // `scene-b.png` is a directory: the second output cannot be written.
    std::fs::create_dir(out.join("scene-b.png")).unwrap();
    std::fs::write(out.join("scene-a.png"), "earlier a").unwrap();
    std::fs::write(out.join("scene-c.png"), "earlier c").unwrap();
    let o = wgsim(&["render", s(&scene), "-o", s(&out)]);
    assert!(!o.status.success(), "{}", stdout(&o));
    let err = stderr(&o);
    assert!(err.contains(s(&out.join("scene-b.png"))), "{err}");
    assert!(err.contains("it is a directory; name a file"), "{err}");
    assert!(!stdout(&o).contains("wrote"), "{}", stdout(&o));
    // The outputs of a run are written together or not at all: the one
    // before the failure is unchanged too, and no temporary file is left.
    for (name, text) in [("scene-a.png", "earlier a"), ("scene-c.png", "earlier c")] {
        assert_eq!(std::fs::read_to_string(out.join(name)).unwrap(), text);
    }
    assert!(out.join("scene-b.png").is_dir());
    assert_eq!(names(&out), ["scene-a.png", "scene-b.png", "scene-c.png"]);
}

/// Every output of a successful run is written, and said so.
#[test]
fn a_run_writes_all_its_outputs() {
    let dir = scratch("all");
    let scene = scene(&dir, &["a", "b"]);
    let out = dir.join("out");
    let o = wgsim(&["render", s(&scene), "-o", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(png_size(&out.join("scene-a.png")), (8, 8));
    assert_eq!(png_size(&out.join("scene-b.png")), (8, 8));
    assert_eq!(stdout(&o).matches("wrote ").count(), 2, "{}", stdout(&o));
    assert_eq!(names(&out), ["scene-a.png", "scene-b.png"]);
}

/// `-o /dev/stdout` into a pipe: stdout is the PNG and nothing else (the
/// "wrote" line goes to stderr), so `wgsim render ... -o /dev/stdout |
/// other-tool` gets a clean image.
#[test]
fn a_png_written_to_stdout_is_the_whole_of_stdout() {
    if !Path::new("/dev/stdout").exists() {
        return;
    }
    let o = wgsim(&["render", TRIANGLE, "--size", "16x8", "-o", "/dev/stdout"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let iend = [0, 0, 0, 0, b'I', b'E', b'N', b'D', 0xae, 0x42, 0x60, 0x82];
    assert!(
        o.stdout.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{:?}",
        &o.stdout[..o.stdout.len().min(16)]
    );
    assert!(
        o.stdout.ends_with(&iend),
        "stdout has bytes after the PNG: {}",
        stdout(&o)
    );
    let image = image::load_from_memory(&o.stdout).unwrap();
    assert_eq!((image.width(), image.height()), (16, 8));
    assert!(stderr(&o).contains("wrote /dev/stdout"), "{}", stderr(&o));
}
