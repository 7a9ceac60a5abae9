//! wgsim's SIMT virtual machine.
//!
//! The VM executes [`bytecode::Program`]s on warps of `W` lanes (1 to 64)
//! with an exec mask per warp and a stack of saved masks for structured
//! control flow. It knows nothing of WGSL or naga (the bytecode is the whole
//! interface) and nothing of triangles: a runtime hands it a program, lane
//! inputs, memories, a [`texture::TextureUnit`] and an initial exec mask
//! (plus, for fragment quads, the helper lanes).
//!
//! Start reading at [`bytecode`] (the instruction set and its invariants),
//! then [`exec`] (the interpreter).

pub mod bytecode;
pub mod disasm;
pub mod exec;
pub mod math;
pub mod precision;
pub mod scalar;
pub mod texture;
