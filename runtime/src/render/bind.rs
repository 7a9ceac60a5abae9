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
use wgsim_vm::exec::{bytes_from_words, read_word_bytes, words_from_bytes, write_word_bytes};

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

    /// A buffer of `len` zero bytes.
    pub fn zeroed(len: usize) -> GpuBuffer {
        GpuBuffer {
            words: (0..len.div_ceil(4)).map(|_| AtomicU32::new(0)).collect(),
            len,
        }
    }

    /// A copy of its bytes.
    pub fn bytes(&self) -> Vec<u8> {
        let mut out = vec![0; self.words.len() * 4];
        bytes_from_words(&self.words, &mut out);
        out.truncate(self.len);
        out
    }

    /// A copy of the bytes in `range` (which must lie inside the buffer).
    pub fn read(&self, range: std::ops::Range<usize>) -> Vec<u8> {
        read_word_bytes(&self.words, range)
    }

    /// Write `data` at byte `offset` (the range must lie inside the
    /// buffer).
    pub fn write(&self, offset: usize, data: &[u8]) {
        write_word_bytes(&self.words, offset, data);
    }

    /// Its words, as the VM's memories are (the last one zero-padded).
    pub fn words(&self) -> &[AtomicU32] {
        &self.words
    }
}

/// A buffer bound at a binding, and the byte range of it the shader sees
/// (WebGPU's `GPUBufferBinding`: offset and size, 4-byte aligned).
#[derive(Clone, Debug)]
struct BoundRange {
    buffer: Arc<GpuBuffer>,
    offset: usize,
    size: usize,
}

/// The buffers of a draw's bind groups, by `(group, binding)`.
#[derive(Clone, Debug, Default)]
pub struct BindGroups {
    buffers: BTreeMap<(u32, u32), BoundRange>,
}

impl BindGroups {
    pub fn new() -> BindGroups {
        BindGroups::default()
    }

    /// Bind the whole of `buffer` at `@group(group) @binding(binding)`.
    pub fn bind_buffer(&mut self, group: u32, binding: u32, buffer: Arc<GpuBuffer>) {
        let size = buffer.len();
        self.buffers.insert(
            (group, binding),
            BoundRange {
                buffer,
                offset: 0,
                size,
            },
        );
    }

    /// Set the draw's immediate data (`var<immediate>`, WebGPU
    /// `setImmediates`): `data` from byte 0.
    pub fn set_immediates(&mut self, data: &[u8]) {
        let (g, b) = wgsim_vm::bytecode::IMMEDIATE_DATA;
        self.bind_buffer(g, b, Arc::new(GpuBuffer::new(data)));
    }

    /// Bind `size` bytes of `buffer` from `offset` (both multiples of 4,
    /// inside the buffer: an error otherwise).
    pub fn bind_range(
        &mut self,
        group: u32,
        binding: u32,
        buffer: Arc<GpuBuffer>,
        offset: usize,
        size: usize,
    ) -> Result<(), RuntimeError> {
        if !offset.is_multiple_of(4)
            || !size.is_multiple_of(4)
            || offset
                .checked_add(size)
                .is_none_or(|end| end > buffer.len())
        {
            return Err(RuntimeError::Render {
                message: format!(
                    "@group({group}) @binding({binding}): {size} bytes at offset {offset} of a buffer of {} bytes (both multiples of 4, inside it)",
                    buffer.len()
                ),
            });
        }
        self.buffers.insert(
            (group, binding),
            BoundRange {
                buffer,
                offset,
                size,
            },
        );
        Ok(())
    }

    /// The buffer at `(group, binding)`.
    pub fn buffer(&self, group: u32, binding: u32) -> Option<&Arc<GpuBuffer>> {
        self.buffers.get(&(group, binding)).map(|b| &b.buffer)
    }
}

/// The memories of one program in one draw: `program.memories[i]` is
/// backed by `backing[i]`.
pub struct ProgramMemories {
    backing: Vec<Backing>,
}

enum Backing {
    /// A buffer's words `range` (the bound byte range).
    Bound(Arc<GpuBuffer>, std::ops::Range<usize>),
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
                (MemoryKind::Immediate, Some((g, b))) => {
                    let Some(bound) = groups.buffers.get(&(g, b)) else {
                        return Err(RuntimeError::MissingBinding {
                            group: g,
                            binding: b,
                            name: slot.name.clone(),
                            type_name: slot.type_name.clone(),
                            kind: slot.kind,
                        });
                    };
                    crate::compute::check_immediates(slot, bound.size)?;
                    let words = bound.offset / 4..(bound.offset + bound.size).div_ceil(4);
                    backing.push(Backing::Bound(bound.buffer.clone(), words));
                }
                (MemoryKind::Uniform | MemoryKind::Storage { .. }, Some((g, b))) => {
                    let Some(bound) = groups.buffers.get(&(g, b)) else {
                        return Err(RuntimeError::MissingBinding {
                            group: g,
                            binding: b,
                            name: slot.name.clone(),
                            type_name: slot.type_name.clone(),
                            kind: slot.kind,
                        });
                    };
                    if bound.size < slot.min_size as usize {
                        return Err(RuntimeError::BufferTooSmall {
                            group: g,
                            binding: b,
                            name: slot.name.clone(),
                            type_name: slot.type_name.clone(),
                            size: bound.size,
                            min_size: slot.min_size as usize,
                        });
                    }
                    let words = bound.offset / 4..(bound.offset + bound.size).div_ceil(4);
                    backing.push(Backing::Bound(bound.buffer.clone(), words));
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
                // A range is its own memory: its first word's address.
                Backing::Bound(buf, words) => {
                    Some((Arc::as_ptr(buf) as usize + 4 * words.start, words.len()))
                }
                Backing::Private(_) => None,
            })
            .collect()
    }

    /// The slices the VM runs with.
    pub fn slices(&self) -> Vec<&[AtomicU32]> {
        self.backing
            .iter()
            .map(|b| match b {
                Backing::Bound(buf, words) => &buf.words()[words.clone()],
                Backing::Private(words) => &words[..],
            })
            .collect()
    }
}
