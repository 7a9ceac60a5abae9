//! Scenes: what a render draws, beyond shaders (meshes today).

pub mod mesh;
