//! Scenes: a TOML file declaring meshes, textures, samplers, buffers,
//! cameras, render targets and passes ([`file`]), resolved into resources
//! and drawn through the render pipeline.

pub mod file;
pub mod transform;
pub mod uniform;
pub mod run;

pub use run::{Scene, SceneOptions, SceneOutput, TargetImage};
