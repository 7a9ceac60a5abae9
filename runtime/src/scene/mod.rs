//! Scenes: a TOML file declaring meshes, textures, samplers, buffers,
//! cameras, render targets and passes ([`file`]), resolved into resources
//! ([`mesh`], [`uniform`], [`transform`]) and drawn through the render
//! pipeline ([`run`]).

pub mod file;
pub mod mesh;
pub mod run;
pub mod transform;
pub mod uniform;

pub use run::{Scene, SceneOptions, SceneOutput, TargetImage};
