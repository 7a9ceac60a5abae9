//! Where the benchmarks find their scenes: the workspace's `shaders/`
//! directory, one level above this crate.

use std::path::{Path, PathBuf};

/// The workspace's root directory (scene paths are shown relative to it).
pub fn workspace_root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the bench crate lies inside the workspace")
}

/// The directory of the synthetic scenes.
pub fn bench_dir() -> PathBuf {
    workspace_root().join("shaders/bench")
}

/// The directory of the shipped scenes.
pub fn scenes_dir() -> PathBuf {
    workspace_root().join("shaders/scenes")
}
