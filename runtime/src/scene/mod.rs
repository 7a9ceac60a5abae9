//! Scenes: a TOML file declaring meshes, textures, samplers, buffers,
//! cameras, render targets and passes, loaded into a fully resolved
//! [`Scene`] and drawn through the render pipeline.
//!
//! The modules, in the order they depend on each other (each imports only
//! those before it):
//!
//! | module | holds |
//! |---|---|
//! | [`transform`], [`uniform`], [`mesh`] | cameras and transforms; buffer contents laid out with WGSL's rules; generated and OBJ meshes |
//! | [`settings`] | the knobs both the file and the command line set: [`SceneOptions`], filtering, shading technique |
//! | [`file`] | the file's TOML schema (serde, unknown keys rejected, names kept with their position) |
//! | [`state`] | a loaded scene's state: resources, compiled and checked draws per pass ([`Scene`]) |
//! | `place` | where a mistake is reported (`file:line:col`), shader modules read once |
//! | [`load`], [`bindings`], [`draw_input`], [`copy`] | `file` to `state`: builds and checks everything (draws' own vertex and index buffers, copy passes), reporting `file:line:col` |
//! | [`run`] | runs the passes of a loaded scene (draws, dispatches, copies) and returns its targets and buffers |

pub mod bindings;
pub mod copy;
pub mod draw_input;
pub mod file;
pub mod load;
pub mod mesh;
mod place;
pub mod run;
pub mod settings;
pub mod state;
pub mod transform;
pub mod uniform;

pub use run::SceneOutput;
pub use run::TargetImage;
pub use settings::SceneOptions;
pub use state::Scene;
