//! Bind groups (WebGPU "Bind Groups" / `setBindGroup`): the buffers a draw
//! binds at `@group(g) @binding(b)`, matched against what each shader
//! declares.
//!
//! Buffers are shared words ([`AtomicU32`]), so fragment shaders running on
//! several tiles at once may write storage buffers without undefined
//! behaviour; as in WebGPU, the order of such writes from different
//! fragments is unspecified.

use crate::error::RuntimeError;
use std::collections::BTreeMap;
use std::sync::atomic::AtomicU32;
use std::sync::Arc;
use wgsim_vm::bytecode::{MemoryKind, Program};
use wgsim_vm::exec::{bytes_from_words, words_from_bytes};

/// A GPU buffer's contents.
#[derive(Debug)]
pub struct GpuBuffer {
    words: Vec<AtomicU32>,
    len: usize,
}

impl GpuBuffer {
    /// A buffer holding `bytes` (zero-padded to whole words).
    pub fn new(bytes: &[u8]) -> GpuBuffer {
        GpuBuffer {
            words: words_from_bytes(bytes),
            len: bytes.len(),
        }
    }

    /// Its size in bytes.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// A copy of its bytes.
    pub fn bytes(&self) -> Vec<u8> {
        let mut out = vec![0; self.words.len() * 4];
        bytes_from_words(&self.words, &mut out);
        out.truncate(self.len);
        out
    }

    pub(crate) fn words(&self) -> &[AtomicU32] {
        &self.words
    }
}

/// The buffers of a draw's bind groups, by `(group, binding)`.
#[derive(Clone, Debug, Default)]
pub struct BindGroups {
    buffers: BTreeMap<(u32, u32), Arc<GpuBuffer>>,
}

impl BindGroups {
    pub fn new() -> BindGroups {
        BindGroups::default()
    }

    /// Bind `buffer` at `@group(group) @binding(binding)`.
    pub fn bind_buffer(&mut self, group: u32, binding: u32, buffer: Arc<GpuBuffer>) {
        self.buffers.insert((group, binding), buffer);
    }

    /// The buffer at `(group, binding)`.
    pub fn buffer(&self, group: u32, binding: u32) -> Option<&Arc<GpuBuffer>> {
        self.buffers.get(&(group, binding))
    }
}

/// The memories of one program in one draw: `program.memories[i]` is
/// backed by `backing[i]`.
pub struct ProgramMemories {
    backing: Vec<Backing>,
}

enum Backing {
    Bound(Arc<GpuBuffer>),
    /// Private memory of a stage without bindings (zeroed).
    Private(Vec<AtomicU32>),
}

impl ProgramMemories {
    /// Match `program`'s uniform and storage declarations with `groups`:
    /// a missing binding or a buffer smaller than the declared type is an
    /// error naming the variable.
    pub fn new(program: &Program, groups: &BindGroups) -> Result<ProgramMemories, RuntimeError> {
        let mut backing = Vec::with_capacity(program.memories.len());
        for slot in &program.memories {
            match (slot.kind, slot.binding) {
                (MemoryKind::Uniform | MemoryKind::Storage { .. }, Some((g, b))) => {
                    let Some(buffer) = groups.buffer(g, b) else {
                        return Err(RuntimeError::MissingBinding {
                            group: g,
                            binding: b,
                            name: slot.name.clone(),
                            type_name: slot.type_name.clone(),
                            kind: slot.kind,
                        });
                    };
                    if buffer.len() < slot.min_size as usize {
                        return Err(RuntimeError::BufferTooSmall {
                            group: g,
                            binding: b,
                            name: slot.name.clone(),
                            type_name: slot.type_name.clone(),
                            size: buffer.len(),
                            min_size: slot.min_size as usize,
                        });
                    }
                    backing.push(Backing::Bound(buffer.clone()));
                }
                _ => backing.push(Backing::Private(
                    (0..(slot.min_size as usize).div_ceil(4))
                        .map(|_| AtomicU32::new(0))
                        .collect(),
                )),
            }
        }
        Ok(ProgramMemories { backing })
    }

    /// Per memory: the buffer's identity (its address, the same in every
    /// draw that binds it) and size in words, or `None` for private
    /// memory (for the race checker).
    pub fn identities(&self) -> Vec<Option<(usize, usize)>> {
        self.backing
            .iter()
            .map(|b| match b {
                Backing::Bound(buf) => Some((Arc::as_ptr(buf) as usize, buf.words().len())),
                Backing::Private(_) => None,
            })
            .collect()
    }

    /// The slices the VM runs with.
    pub fn slices(&self) -> Vec<&[AtomicU32]> {
        self.backing
            .iter()
            .map(|b| match b {
                Backing::Bound(buf) => buf.words(),
                Backing::Private(words) => &words[..],
            })
            .collect()
    }
}
