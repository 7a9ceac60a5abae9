//! Input assembly: vertex buffers, vertex formats, index buffers and the
//! assembly of primitives out of a draw's vertex sequence.
//!
//! This implements WebGPU "Vertex Processing"
//! (<https://www.w3.org/TR/webgpu/#vertex-processing>) up to the vertex
//! shader's inputs, and the index part of "Primitive Assembly"
//! (<https://www.w3.org/TR/webgpu/#primitive-assembly>), with the conversion
//! rules of Vulkan "Fixed-Function Vertex Processing" (vertex input
//! extraction, "Fixed-Point Data Conversions") and the primitive orders of
//! Vulkan "Drawing Commands" / "Primitive Topologies".
//!
//! The pieces, in pipeline order (the first and last in their own
//! modules, re-exported here):
//!
//! 1. [`index_sequence`] ([`super::topology`]) turns an indexed draw's
//!    index buffer range into the draw's vertex sequence (`None` marks a
//!    primitive restart); a non-indexed draw's sequence is just `first..first
//!    + count` ([`VertexSequence::Sequential`], never materialised).
//! 2. [`VertexInput`] (here) matches the vertex shader's `@location` inputs
//!    with the attributes of the pipeline's [`VertexBufferLayout`]s
//!    (validated as WebGPU's `createRenderPipeline` does) and fetches one
//!    vertex's input registers from the bound [`VertexBufferBinding`]s
//!    ([`VertexInput::fetch`]), converting each attribute as
//!    [`super::vertex_format`] says ([`decode`]).
//! 3. [`PrimitiveAssembler`] (or [`assemble`], [`super::topology`]) groups
//!    the positions of the vertex sequence into [`Primitive`]s for a
//!    [`wgpu_types::PrimitiveTopology`].
//!
//! **Out-of-bounds vertex reads.** WebGPU validates non-indexed draws
//! against the bound buffers' sizes ([`VertexInput::validate_draw`]), so a
//! valid non-indexed draw never reads past a buffer. Indexed draws are not
//! validated against vertex buffer sizes (the indices are data); there an
//! attribute whose bytes are not all inside the bound range reads as if its
//! bytes were all zero: its components are 0 and the components the format
//! lacks are filled as usual, so a `vec4<f32>` from `float32x3` reads
//! `(0, 0, 0, 1)`. This is one of the results WebGPU allows for
//! out-of-bounds accesses ("robust buffer access") and what Vulkan's
//! `robustBufferAccess2` gives.

use super::vertex_format::decode_info;
use crate::error::RuntimeError;
use std::ops::Range;
use wgpu_types::{VertexAttribute, VertexStepMode};
use wgsim_vm::bytecode::{IoBinding, Program, Reg, ScalarKind};

pub use super::topology::{
    assemble, index_sequence, sequential, Primitive, PrimitiveAssembler, VertexSequence,
};
pub use super::vertex_format::{decode, format_info, Encoding, FormatInfo};

/// WebGPU's default `maxVertexBuffers`.
pub const MAX_VERTEX_BUFFERS: usize = 8;
/// WebGPU's default `maxVertexAttributes`.
pub const MAX_VERTEX_ATTRIBUTES: usize = 16;
/// WebGPU's default `maxVertexBufferArrayStride`.
pub const MAX_VERTEX_BUFFER_ARRAY_STRIDE: u64 = 2048;

/// How one vertex buffer is laid out (an owned `GPUVertexBufferLayout`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VertexBufferLayout {
    /// Bytes between consecutive elements; 0 makes every vertex (or
    /// instance) read the same element.
    pub array_stride: u64,
    /// Whether elements advance per vertex or per instance.
    pub step_mode: VertexStepMode,
    /// The attributes read from each element.
    pub attributes: Vec<VertexAttribute>,
}

/// A vertex buffer bound for a draw (`setVertexBuffer(slot, buffer,
/// offset)`): the buffer's bytes and where the bound range starts. The
/// bound range runs to the end of `data`.
#[derive(Clone, Copy, Debug)]
pub struct VertexBufferBinding<'a> {
    /// The whole buffer.
    pub data: &'a [u8],
    /// Byte offset of element 0.
    pub offset: u64,
}

impl VertexBufferBinding<'_> {
    /// The size of the bound range, `None` when `offset` is past the end.
    fn size(&self) -> Option<u64> {
        (self.data.len() as u64).checked_sub(self.offset)
    }
}

/// One shader input read from one attribute.
#[derive(Clone, Debug)]
struct AttributeFetch {
    /// Byte offset within an element.
    offset: u64,
    info: FormatInfo,
    /// The input's first register and how many components it has.
    first: Reg,
    components: u32,
}

/// One vertex buffer slot of the pipeline.
#[derive(Clone, Debug)]
struct BufferFetch {
    stride: u64,
    step_mode: VertexStepMode,
    /// `lastStride` of WebGPU's draw validation: the end of the attribute
    /// that ends last within an element (0 without attributes).
    last_stride: u64,
    /// The attributes the shader reads.
    fetches: Vec<AttributeFetch>,
}

/// The vertex shader's `@location` inputs, matched with the attributes of
/// the pipeline's vertex buffer layouts.
#[derive(Clone, Debug)]
pub struct VertexInput {
    buffers: Vec<BufferFetch>,
}

/// A `RuntimeError::Render` with `message`.
fn render_error(message: String) -> RuntimeError {
    RuntimeError::Render { message }
}

impl VertexInput {
    /// Validate `layouts` as WebGPU's `createRenderPipeline` does
    /// ("validating GPUVertexBufferLayout", "validating GPUVertexState",
    /// default limits) and match every `@location` input of `program` with
    /// the attribute of that location. A location the shader reads that no
    /// attribute provides, or an attribute whose format converts to another
    /// scalar kind than the input's (float, unorm and snorm formats for
    /// `f32` inputs, uint for `u32`, sint for `i32`), is an error.
    /// Attributes the shader does not read are allowed and never fetched.
    pub fn new(program: &Program, layouts: &[VertexBufferLayout]) -> Result<Self, RuntimeError> {
        if layouts.len() > MAX_VERTEX_BUFFERS {
            return Err(render_error(format!(
                "{} vertex buffer layouts, more than maxVertexBuffers ({MAX_VERTEX_BUFFERS})",
                layouts.len()
            )));
        }
        let total: usize = layouts.iter().map(|l| l.attributes.len()).sum();
        if total > MAX_VERTEX_ATTRIBUTES {
            return Err(render_error(format!(
                "{total} vertex attributes, more than maxVertexAttributes ({MAX_VERTEX_ATTRIBUTES})"
            )));
        }
        // (buffer, attribute index, info) of each location.
        let mut by_location: [Option<(usize, usize, FormatInfo)>; MAX_VERTEX_ATTRIBUTES] =
            [None; MAX_VERTEX_ATTRIBUTES];
        let mut buffers = Vec::with_capacity(layouts.len());
        for (b, layout) in layouts.iter().enumerate() {
            let last_stride = validate_layout(b, layout, &mut by_location)?;
            buffers.push(BufferFetch {
                stride: layout.array_stride,
                step_mode: layout.step_mode,
                last_stride,
                fetches: Vec::new(),
            });
        }
        for input in &program.inputs {
            let IoBinding::Location(location) = input.binding else {
                continue;
            };
            let found = by_location.get(location as usize).copied().flatten();
            let Some((b, a, info)) = found else {
                return Err(render_error(format!(
                    "the vertex shader reads @location({location}) `{}`, but no vertex \
                     buffer layout has an attribute with shader location {location}",
                    input.name
                )));
            };
            let attribute = &layouts[b].attributes[a];
            // Float formats feed `f32` and `f16` inputs (an `f16` input
            // rounds the value itself, on entry).
            let compatible = info.kind == input.kind
                || (info.kind == ScalarKind::Float && input.kind == ScalarKind::Half);
            if !compatible {
                return Err(render_error(format!(
                    "vertex buffer {b} attribute {a} (shader location {location}) has format \
                     {:?}, which converts to {}, but the shader's @location({location}) `{}` \
                     is {}",
                    attribute.format,
                    info.kind.wgsl_name(),
                    input.name,
                    input.kind.wgsl_name()
                )));
            }
            buffers[b].fetches.push(AttributeFetch {
                offset: attribute.offset,
                info,
                first: input.first,
                components: input.components.min(4),
            });
        }
        Ok(VertexInput { buffers })
    }

    /// The number of vertex buffer slots the pipeline has.
    pub fn buffer_count(&self) -> usize {
        self.buffers.len()
    }

    /// WebGPU's draw-time validation of the vertex buffers for a
    /// non-indexed draw of `vertices` and `instances` (for an indexed
    /// draw, pass `0..0` as `vertices`: only the per-instance buffers are
    /// checked against their sizes): every slot has a buffer,
    /// offsets are multiples of 4, and for each slot with `strideCount =
    /// vertices.end` (step mode vertex) or `instances.end` (instance)
    /// non-zero, `(strideCount - 1) * arrayStride + lastStride` fits in the
    /// bound range.
    pub fn validate_draw(
        &self,
        buffers: &[VertexBufferBinding],
        vertices: Range<u32>,
        instances: Range<u32>,
    ) -> Result<(), RuntimeError> {
        for (what, range) in [("vertex", &vertices), ("instance", &instances)] {
            if range.start > range.end {
                return Err(render_error(format!(
                    "draw {what} range {}..{} is reversed",
                    range.start, range.end
                )));
            }
        }
        for (b, buffer) in self.buffers.iter().enumerate() {
            let binding = buffers.get(b).ok_or_else(|| {
                render_error(format!(
                    "the pipeline has a layout for vertex buffer {b}, but no buffer is bound there"
                ))
            })?;
            if !binding.offset.is_multiple_of(4) {
                return Err(render_error(format!(
                    "vertex buffer {b} is bound at offset {}, not a multiple of 4",
                    binding.offset
                )));
            }
            let size = binding.size().ok_or_else(|| {
                render_error(format!(
                    "vertex buffer {b} is bound at offset {}, past its end ({} bytes)",
                    binding.offset,
                    binding.data.len()
                ))
            })?;
            let (what, count) = match buffer.step_mode {
                VertexStepMode::Vertex => ("vertices", vertices.end),
                VertexStepMode::Instance => ("instances", instances.end),
            };
            if count == 0 {
                continue;
            }
            let needed = u64::from(count - 1) * buffer.stride + buffer.last_stride;
            if needed > size {
                return Err(render_error(format!(
                    "vertex buffer {b} is too small: {count} {what} with array stride {} \
                     need {needed} bytes, but {size} bytes are bound (buffer of {} bytes \
                     at offset {})",
                    buffer.stride,
                    binding.data.len(),
                    binding.offset
                )));
            }
        }
        Ok(())
    }

    /// Fetch the inputs of vertex `vertex_index` of instance
    /// `instance_index`: `out(register, bits)` is called once for every
    /// component register of every `@location` input. Buffers with step
    /// mode vertex use `vertex_index`, instance ones `instance_index`. An
    /// attribute not entirely inside its bound range reads as zero bytes
    /// (see the module documentation). Fewer `buffers` than the pipeline has
    /// slots is an error; nothing is allocated.
    pub fn fetch(
        &self,
        buffers: &[VertexBufferBinding],
        vertex_index: u32,
        instance_index: u32,
        out: &mut impl FnMut(Reg, u32),
    ) -> Result<(), RuntimeError> {
        const ZEROS: [u8; 16] = [0; 16];
        for (b, buffer) in self.buffers.iter().enumerate() {
            if buffer.fetches.is_empty() {
                continue;
            }
            let binding = buffers.get(b).ok_or_else(|| {
                render_error(format!(
                    "the vertex shader reads vertex buffer {b}, but no buffer is bound there"
                ))
            })?;
            let index = match buffer.step_mode {
                VertexStepMode::Vertex => vertex_index,
                VertexStepMode::Instance => instance_index,
            };
            // Checked: a huge index or offset reads zeros, never wraps.
            let element = u64::from(index)
                .checked_mul(buffer.stride)
                .and_then(|e| e.checked_add(binding.offset));
            for fetch in &buffer.fetches {
                let bytes = element
                    .and_then(|e| e.checked_add(fetch.offset))
                    .and_then(|start| {
                        let start = usize::try_from(start).ok()?;
                        binding
                            .data
                            .get(start..start.checked_add(fetch.info.size as usize)?)
                    })
                    .unwrap_or(&ZEROS);
                let bits = decode_info(&fetch.info, bytes);
                for (c, &v) in bits.iter().take(fetch.components as usize).enumerate() {
                    out(fetch.first.offset(c as u32), v);
                }
            }
        }
        Ok(())
    }
}

/// Validate buffer `b`'s layout and record its attributes' locations in
/// `by_location`; returns the layout's `lastStride`.
fn validate_layout(
    b: usize,
    layout: &VertexBufferLayout,
    by_location: &mut [Option<(usize, usize, FormatInfo)>; MAX_VERTEX_ATTRIBUTES],
) -> Result<u64, RuntimeError> {
    let stride = layout.array_stride;
    if stride > MAX_VERTEX_BUFFER_ARRAY_STRIDE {
        return Err(render_error(format!(
            "vertex buffer {b} has array stride {stride}, more than \
             maxVertexBufferArrayStride ({MAX_VERTEX_BUFFER_ARRAY_STRIDE})"
        )));
    }
    if !stride.is_multiple_of(4) {
        return Err(render_error(format!(
            "vertex buffer {b} has array stride {stride}, not a multiple of 4"
        )));
    }
    let mut last_stride = 0;
    for (a, attribute) in layout.attributes.iter().enumerate() {
        let info = format_info(attribute.format).map_err(|e| {
            render_error(format!(
                "vertex buffer {b} attribute {a} (shader location {}): {e}",
                attribute.shader_location
            ))
        })?;
        let name = format!(
            "vertex buffer {b} attribute {a} (shader location {}, format {:?}, offset {})",
            attribute.shader_location, attribute.format, attribute.offset
        );
        let size = u64::from(info.size);
        let end = attribute.offset.saturating_add(size);
        let limit = if stride == 0 {
            MAX_VERTEX_BUFFER_ARRAY_STRIDE
        } else {
            stride
        };
        if end > limit {
            return Err(render_error(format!(
                "{name} ends at byte {end}, past the {} ({limit} bytes)",
                if stride == 0 {
                    "maxVertexBufferArrayStride limit"
                } else {
                    "array stride"
                }
            )));
        }
        let align = size.min(4);
        if !attribute.offset.is_multiple_of(align) {
            return Err(render_error(format!(
                "{name}: the offset is not a multiple of {align}"
            )));
        }
        let location = attribute.shader_location as usize;
        let Some(entry) = by_location.get_mut(location) else {
            return Err(render_error(format!(
                "{name}: shader location {location} is not below maxVertexAttributes \
                 ({MAX_VERTEX_ATTRIBUTES})"
            )));
        };
        if let Some((other_b, other_a, _)) = *entry {
            return Err(render_error(format!(
                "{name}: shader location {location} is already used by vertex buffer \
                 {other_b} attribute {other_a}"
            )));
        }
        *entry = Some((b, a, info));
        last_stride = last_stride.max(end);
    }
    Ok(last_stride)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use wgpu_types::VertexFormat;
    use wgsim_vm::bytecode::{BuiltIn, DebugInfo, Interpolation, IoSlot, Op, Sampling, Stage};

    /// A vertex program with these `(location, first register, components,
    /// kind)` inputs (and `@builtin(vertex_index)` in register 100).
    fn program(inputs: &[(u32, u32, u32, ScalarKind)]) -> Program {
        let slot = |binding, first, components, kind| IoSlot {
            binding,
            first: Reg(first),
            components,
            kind,
            interpolation: Interpolation::Perspective,
            sampling: Sampling::Center,
            name: format!("in{first}"),
        };
        let mut slots: Vec<IoSlot> = inputs
            .iter()
            .map(|&(l, f, c, k)| slot(IoBinding::Location(l), f, c, k))
            .collect();
        slots.push(slot(
            IoBinding::BuiltIn(BuiltIn::VertexIndex),
            100,
            1,
            ScalarKind::Uint,
        ));
        Program {
            entry: "vs".into(),
            stage: Stage::Vertex,
            workgroup_size: [1, 1, 1],
            code: vec![Op::End],
            num_regs: 128,
            constants: Vec::new(),
            inputs: slots,
            outputs: Vec::new(),
            memories: Vec::new(),
            textures: Vec::new(),
            samplers: Vec::new(),
            image_ops: Vec::new(),
            uses_derivatives: false,
            functions: Vec::new(),
            debug: DebugInfo::default(),
        }
    }

    fn attr(format: VertexFormat, offset: u64, shader_location: u32) -> VertexAttribute {
        VertexAttribute {
            format,
            offset,
            shader_location,
        }
    }

    fn layout(
        stride: u64,
        step_mode: VertexStepMode,
        attributes: &[VertexAttribute],
    ) -> VertexBufferLayout {
        VertexBufferLayout {
            array_stride: stride,
            step_mode,
            attributes: attributes.to_vec(),
        }
    }

    fn f(x: f32) -> u32 {
        x.to_bits()
    }

    const ONE: u32 = 0x3f80_0000;

    fn message(e: RuntimeError) -> String {
        match e {
            RuntimeError::Render { message } => message,
            other => panic!("expected a render error, got {other:?}"),
        }
    }

    #[test]
    fn layout_validation() {
        use VertexFormat as F;
        use VertexStepMode::Vertex;
        let p = program(&[(0, 0, 4, ScalarKind::Float)]);
        let err =
            |layouts: &[VertexBufferLayout]| message(VertexInput::new(&p, layouts).unwrap_err());
        let ok = |layouts: &[VertexBufferLayout]| VertexInput::new(&p, layouts).unwrap();
        assert!(
            err(&[layout(6, Vertex, &[attr(F::Float32, 0, 0)])]).contains("not a multiple of 4")
        );
        assert!(err(&[layout(2052, Vertex, &[attr(F::Float32, 0, 0)])])
            .contains("maxVertexBufferArrayStride"));
        let e = err(&[layout(16, Vertex, &[attr(F::Float32x4, 8, 0)])]);
        assert!(
            e.contains("vertex buffer 0 attribute 0") && e.contains("ends at byte 24"),
            "{e}"
        );
        ok(&[layout(16, Vertex, &[attr(F::Float32x4, 0, 0)])]);
        // Stride 0: the attribute must end within maxVertexBufferArrayStride.
        assert!(err(&[layout(0, Vertex, &[attr(F::Float32x4, 2040, 0)])]).contains("2056"));
        ok(&[layout(0, Vertex, &[attr(F::Float32x4, 2032, 0)])]);
        // Offsets aligned to min(4, size).
        assert!(err(&[layout(16, Vertex, &[attr(F::Float32, 2, 0)])]).contains("multiple of 4"));
        assert!(err(&[layout(8, Vertex, &[attr(F::Unorm8x2, 1, 0)])]).contains("multiple of 2"));
        ok(&[layout(8, Vertex, &[attr(F::Unorm8x2, 2, 0)])]);
        ok(&[layout(8, Vertex, &[attr(F::Unorm8, 3, 0)])]);
        // Buffer and attribute counts, locations.
        let nine: Vec<_> = (0..9).map(|_| layout(4, Vertex, &[])).collect();
        assert!(err(&nine).contains("maxVertexBuffers"));
        let many: Vec<_> = (0..17).map(|l| attr(F::Uint8, l, l as u32 % 16)).collect();
        assert!(err(&[layout(20, Vertex, &many)]).contains("maxVertexAttributes"));
        let e = err(&[
            layout(4, Vertex, &[attr(F::Float32, 0, 0)]),
            layout(4, Vertex, &[attr(F::Float32, 0, 0)]),
        ]);
        assert!(
            e.contains("already used by vertex buffer 0 attribute 0"),
            "{e}"
        );
        assert!(
            err(&[layout(4, Vertex, &[attr(F::Float32, 0, 16)])]).contains("shader location 16")
        );
        assert!(err(&[layout(8, Vertex, &[attr(F::Float64, 0, 0)])]).contains("64-bit"));
    }

    #[test]
    fn shader_inputs_need_a_matching_attribute() {
        use VertexFormat as F;
        use VertexStepMode::Vertex;
        let p = program(&[
            (0, 0, 4, ScalarKind::Float),
            (3, 4, 2, ScalarKind::Uint),
            (5, 6, 1, ScalarKind::Sint),
        ]);
        let good = [
            layout(
                8,
                Vertex,
                &[attr(F::Unorm8x4, 0, 0), attr(F::Uint16x2, 4, 3)],
            ),
            layout(4, Vertex, &[attr(F::Sint8, 0, 5), attr(F::Float32, 0, 9)]),
        ];
        let input = VertexInput::new(&p, &good).unwrap();
        assert_eq!(input.buffer_count(), 2);
        let missing = [layout(
            8,
            Vertex,
            &[attr(F::Unorm8x4, 0, 0), attr(F::Uint16x2, 4, 3)],
        )];
        let e = message(VertexInput::new(&p, &missing).unwrap_err());
        assert!(e.contains("@location(5) `in6`"), "{e}");
        let mismatch = [
            layout(8, Vertex, &[attr(F::Uint32, 0, 0), attr(F::Uint16x2, 4, 3)]),
            layout(4, Vertex, &[attr(F::Sint8, 0, 5)]),
        ];
        let e = message(VertexInput::new(&p, &mismatch).unwrap_err());
        assert!(
            e.contains("Uint32") && e.contains("u32") && e.contains("is f32"),
            "{e}"
        );
        let mismatch = [
            layout(
                8,
                Vertex,
                &[attr(F::Float32, 0, 0), attr(F::Unorm16x2, 4, 3)],
            ),
            layout(4, Vertex, &[attr(F::Sint8, 0, 5)]),
        ];
        let e = message(VertexInput::new(&p, &mismatch).unwrap_err());
        assert!(
            e.contains("vertex buffer 0 attribute 1 (shader location 3)"),
            "{e}"
        );
        let mismatch = [
            layout(
                8,
                Vertex,
                &[attr(F::Float32, 0, 0), attr(F::Uint16x2, 4, 3)],
            ),
            layout(4, Vertex, &[attr(F::Uint8, 0, 5)]),
        ];
        assert!(VertexInput::new(&p, &mismatch).is_err());
    }

    /// The registers `fetch` writes, as `(register, bits)` in order.
    fn fetch(
        input: &VertexInput,
        buffers: &[VertexBufferBinding],
        v: u32,
        i: u32,
    ) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        input
            .fetch(buffers, v, i, &mut |r: Reg, bits| out.push((r.0, bits)))
            .unwrap();
        out
    }

    fn bytes_of(words: &[u32]) -> Vec<u8> {
        words.iter().flat_map(|w| w.to_le_bytes()).collect()
    }

    #[test]
    fn fetch_steps_by_vertex_instance_and_stride_zero() {
        use VertexFormat as F;
        use VertexStepMode::{Instance, Vertex};
        let p = program(&[
            (0, 0, 2, ScalarKind::Float),
            (1, 2, 4, ScalarKind::Uint),
            (2, 6, 4, ScalarKind::Float),
        ]);
        let layouts = [
            layout(8, Vertex, &[attr(F::Float32x2, 0, 0)]),
            layout(4, Instance, &[attr(F::Uint8x4, 0, 1)]),
            layout(0, Vertex, &[attr(F::Float32, 4, 2)]),
        ];
        let input = VertexInput::new(&p, &layouts).unwrap();
        // Bound at offset 8: element 0 is (2, 3).
        let positions = bytes_of(&[f(0.0), f(1.0), f(2.0), f(3.0), f(4.0), f(5.0)]);
        let colors = [1, 2, 3, 4, 5, 6, 7, 8];
        let constant = bytes_of(&[f(9.0), f(7.5)]);
        let buffers = [
            VertexBufferBinding {
                data: &positions,
                offset: 8,
            },
            VertexBufferBinding {
                data: &colors,
                offset: 0,
            },
            VertexBufferBinding {
                data: &constant,
                offset: 0,
            },
        ];
        assert_eq!(
            fetch(&input, &buffers, 1, 1),
            vec![
                (0, f(4.0)),
                (1, f(5.0)),
                (2, 5),
                (3, 6),
                (4, 7),
                (5, 8),
                (6, f(7.5)),
                (7, 0),
                (8, 0),
                (9, ONE)
            ]
        );
        assert_eq!(
            fetch(&input, &buffers, 0, 0)[..3],
            [(0, f(2.0)), (1, f(3.0)), (2, 1)]
        );
        // Vertex 2 is past the bound range: zeros (indexed-draw robustness);
        // instance 2 too (uint8x4 has a w, read as zero).
        let v = fetch(&input, &buffers, 2, 2);
        assert_eq!(v[..6], [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (5, 0)]);
        // Huge indices do not overflow.
        let v = fetch(&input, &buffers, u32::MAX, u32::MAX);
        assert_eq!(v[..2], [(0, 0), (1, 0)]);
        let e = input
            .fetch(&buffers[..2], 0, 0, &mut |_, _| {})
            .unwrap_err();
        assert!(message(e).contains("vertex buffer 2"));
    }

    #[test]
    fn out_of_bounds_attributes_read_zero_bytes() {
        use VertexFormat as F;
        let p = program(&[(0, 0, 4, ScalarKind::Float)]);
        let layouts = [layout(
            12,
            VertexStepMode::Vertex,
            &[attr(F::Float32x3, 0, 0)],
        )];
        let input = VertexInput::new(&p, &layouts).unwrap();
        // One and a half elements: element 1 is cut short.
        let data = bytes_of(&[f(1.0), f(2.0), f(3.0), f(4.0), f(5.0)]);
        let buffers = [VertexBufferBinding {
            data: &data,
            offset: 0,
        }];
        let v = fetch(&input, &buffers, 0, 0);
        assert_eq!(v, vec![(0, f(1.0)), (1, f(2.0)), (2, f(3.0)), (3, ONE)]);
        let v = fetch(&input, &buffers, 1, 0);
        assert_eq!(v, vec![(0, 0), (1, 0), (2, 0), (3, ONE)]);
        // A binding offset past the end reads zeros too.
        let buffers = [VertexBufferBinding {
            data: &data,
            offset: 64,
        }];
        assert_eq!(fetch(&input, &buffers, 0, 0)[3], (3, ONE));
    }

    #[test]
    fn draw_validation_names_buffer_and_sizes() {
        use VertexFormat as F;
        use VertexStepMode::{Instance, Vertex};
        let p = program(&[(0, 0, 2, ScalarKind::Float), (1, 2, 1, ScalarKind::Uint)]);
        let layouts = [
            layout(12, Vertex, &[attr(F::Float32x2, 0, 0)]),
            layout(4, Instance, &[attr(F::Uint32, 0, 1)]),
        ];
        let input = VertexInput::new(&p, &layouts).unwrap();
        // 3 vertices: 2 * 12 + 8 = 32 bytes; 2 instances: 4 + 4 = 8 bytes.
        let vb = [0u8; 36];
        let ib = [0u8; 8];
        let ok = [
            VertexBufferBinding {
                data: &vb,
                offset: 4,
            },
            VertexBufferBinding {
                data: &ib,
                offset: 0,
            },
        ];
        input.validate_draw(&ok, 0..3, 0..2).unwrap();
        // 28 bytes bound at offset 8.
        let small = [
            VertexBufferBinding {
                data: &vb,
                offset: 8,
            },
            VertexBufferBinding {
                data: &ib,
                offset: 0,
            },
        ];
        let e = message(input.validate_draw(&small, 0..3, 0..2).unwrap_err());
        assert!(
            e.contains("vertex buffer 0") && e.contains("need 32 bytes") && e.contains("28 bytes"),
            "{e}"
        );
        // The range's end counts: vertices 2..3 need as much as 0..3.
        assert!(input.validate_draw(&small, 2..3, 0..2).is_err());
        input.validate_draw(&small, 0..2, 0..2).unwrap();
        let e = message(input.validate_draw(&ok, 0..3, 1..3).unwrap_err());
        assert!(
            e.contains("vertex buffer 1") && e.contains("3 instances"),
            "{e}"
        );
        // An indexed draw checks only the instance buffers: vertices 0..0.
        input.validate_draw(&small, 0..0, 0..2).unwrap();
        let e = message(input.validate_draw(&small, 0..0, 0..3).unwrap_err());
        assert!(
            e.contains("vertex buffer 1") && e.contains("3 instances"),
            "{e}"
        );
        // As WebGPU's strideCount, the end counts even for empty ranges.
        assert!(input.validate_draw(&small, 3..3, 0..0).is_err());
        let e = message(input.validate_draw(&ok[..1], 0..3, 0..1).unwrap_err());
        assert!(
            e.contains("no buffer is bound") && e.contains("vertex buffer 1"),
            "{e}"
        );
        let odd = [
            VertexBufferBinding {
                data: &vb,
                offset: 2,
            },
            VertexBufferBinding {
                data: &ib,
                offset: 0,
            },
        ];
        assert!(message(input.validate_draw(&odd, 0..1, 0..1).unwrap_err()).contains("offset 2"));
        let past = [
            VertexBufferBinding {
                data: &vb,
                offset: 40,
            },
            VertexBufferBinding {
                data: &ib,
                offset: 0,
            },
        ];
        assert!(
            message(input.validate_draw(&past, 0..1, 0..1).unwrap_err()).contains("past its end")
        );
        #[allow(clippy::reversed_empty_ranges)]
        let reversed = 3..1;
        assert!(input.validate_draw(&ok, reversed, 0..1).is_err());
    }

    #[test]
    fn compiled_shader_reads_a_mesh_vertex_buffer() {
        use crate::scene::mesh::Mesh;
        use wgsim_compiler::{compile, CompileOptions, ShaderModule};
        let source = "
            struct In {
                @location(0) position: vec3<f32>,
                @location(2) uv: vec2<f32>,
                @location(3) tangent: vec4<f32>,
                @location(5) id: u32,
            }
            @vertex fn vs(v: In, @builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
                return vec4<f32>(v.position + v.tangent.xyz, v.uv.x + f32(v.id + i));
            }";
        let module = ShaderModule::parse("mesh.wgsl", source).unwrap();
        let program = compile(&module, None, &CompileOptions::default()).unwrap();
        let mesh = Mesh::quad();
        let vertices = mesh.vertex_bytes();
        let ids: Vec<u8> = [40u32, 41].iter().flat_map(|i| i.to_le_bytes()).collect();
        let mut layouts = vec![Mesh::vertex_layout()];
        // The mesh layout leaves location 5 to a per-instance buffer.
        let e = message(VertexInput::new(&program, &layouts).unwrap_err());
        assert!(e.contains("@location(5) `id`"), "{e}");
        layouts.push(layout(
            4,
            VertexStepMode::Instance,
            &[attr(VertexFormat::Uint32, 0, 5)],
        ));
        let input = VertexInput::new(&program, &layouts).unwrap();
        let buffers = [
            VertexBufferBinding {
                data: &vertices,
                offset: 0,
            },
            VertexBufferBinding {
                data: &ids,
                offset: 0,
            },
        ];
        input.validate_draw(&buffers, 0..4, 0..2).unwrap();
        assert!(input.validate_draw(&buffers, 0..5, 0..2).is_err());
        assert!(input.validate_draw(&buffers, 0..4, 0..3).is_err());
        let mut regs = vec![None; program.num_regs as usize];
        input
            .fetch(&buffers, 2, 1, &mut |r: Reg, bits| {
                regs[r.idx()] = Some(bits)
            })
            .unwrap();
        let slot = |name: &str| {
            let s = program.inputs.iter().find(|s| s.name == name).unwrap();
            (0..s.components)
                .map(|c| regs[s.first.offset(c).idx()].unwrap())
                .collect::<Vec<u32>>()
        };
        let floats = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<u32>>();
        assert_eq!(slot("position"), floats(&mesh.positions[2]));
        assert_eq!(slot("uv"), floats(&mesh.uvs[2]));
        assert_eq!(slot("tangent"), floats(&mesh.tangents[2]));
        assert_eq!(slot("id"), vec![41]);
        // Only the location inputs' registers are written.
        let written = regs.iter().filter(|r| r.is_some()).count();
        assert_eq!(written, 3 + 2 + 4 + 1);
    }

    proptest! {
        #[test]
        fn fetch_reads_the_element_bytes(
            stride in (1u64..16).prop_map(|s| 4 * s),
            offset in (0u64..4).prop_map(|o| 4 * o),
            index in 0u32..20,
            data in proptest::collection::vec(any::<u8>(), 0..200),
        ) {
            let p = program(&[(0, 0, 2, ScalarKind::Uint)]);
            let attr_offset = stride - 4;
            let layouts = [layout(stride, VertexStepMode::Vertex, &[attr(VertexFormat::Uint16x2, attr_offset, 0)])];
            let input = VertexInput::new(&p, &layouts).unwrap();
            let buffers = [VertexBufferBinding { data: &data, offset }];
            let start = (offset + u64::from(index) * stride + attr_offset) as usize;
            let expected = match data.get(start..start + 4) {
                Some(b) => vec![(0, u32::from(b[0]) | u32::from(b[1]) << 8), (1, u32::from(b[2]) | u32::from(b[3]) << 8)],
                None => vec![(0, 0), (1, 0)],
            };
            prop_assert_eq!(fetch(&input, &buffers, index, 0), expected);
            // Here the attribute ends the element, so a draw of vertices
            // 0..=index validates exactly when it never reads past the end.
            let valid = input.validate_draw(&buffers, 0..index + 1, 0..1).is_ok();
            prop_assert_eq!(valid, start + 4 <= data.len());
        }
    }
}
