//! The texture unit's error: what is wrong with a texture, a sampler or a
//! binding of them, as a message (bad input is never a panic). Kept apart
//! from the modules that report it so that each of them depends only on
//! the ones before it.

use std::fmt;

/// An error about a texture, a sampler or a binding of them: bad input,
/// never a panic.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TextureError(pub String);

impl TextureError {
    pub(crate) fn new(message: impl Into<String>) -> Self {
        TextureError(message.into())
    }
}

impl fmt::Display for TextureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for TextureError {}

impl From<TextureError> for wgsim_vm::texture::TextureError {
    fn from(e: TextureError) -> Self {
        wgsim_vm::texture::TextureError(e.0)
    }
}
