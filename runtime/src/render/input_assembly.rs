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
//! The pieces, in pipeline order:
//!
//! 1. [`index_sequence`] turns an indexed draw's index buffer range into the
//!    draw's vertex sequence (`None` marks a primitive restart); a
//!    non-indexed draw's sequence is just `first..first + count`
//!    ([`VertexSequence::Sequential`], never materialised).
//! 2. [`VertexInput`] matches the vertex shader's `@location` inputs with
//!    the attributes of the pipeline's [`VertexBufferLayout`]s (validated as
//!    WebGPU's `createRenderPipeline` does) and fetches one vertex's input
//!    registers from the bound [`VertexBufferBinding`]s ([`VertexInput::fetch`]),
//!    converting each attribute with [`decode`].
//! 3. [`PrimitiveAssembler`] (or [`assemble`]) groups the positions of the
//!    vertex sequence into [`Primitive`]s for a [`PrimitiveTopology`].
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

use std::ops::Range;

use crate::error::RuntimeError;
use wgpu_types::{IndexFormat, PrimitiveTopology, VertexAttribute, VertexFormat, VertexStepMode};
use wgsim_vm::bytecode::{IoBinding, Program, Reg, ScalarKind};

/// WebGPU's default `maxVertexBuffers`.
pub const MAX_VERTEX_BUFFERS: usize = 8;
/// WebGPU's default `maxVertexAttributes`.
pub const MAX_VERTEX_ATTRIBUTES: usize = 16;
/// WebGPU's default `maxVertexBufferArrayStride`.
pub const MAX_VERTEX_BUFFER_ARRAY_STRIDE: u64 = 2048;

/// The bits of `1.0f32`, the default `w` of a float attribute.
const ONE_F32: u32 = 0x3f80_0000;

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

/// How a format's components are stored and converted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// Unsigned integers, zero-extended to `u32`.
    Uint,
    /// Signed integers, sign-extended to `i32`.
    Sint,
    /// Unsigned normalized: `c / (2^n - 1)`.
    Unorm,
    /// Signed normalized: `max(c / (2^(n-1) - 1), -1)`.
    Snorm,
    /// IEEE binary16 or binary32 floats.
    Float,
    /// `unorm10-10-10-2`: one little-endian `u32` with r in bits 0..10, g
    /// in 10..20, b in 20..30 and a in 30..32 (Vulkan's
    /// `A2B10G10R10_UNORM_PACK32`).
    Unorm10_10_10_2,
    /// `unorm8x4-bgra`: bytes b, g, r, a in memory, seen as (r, g, b, a).
    Unorm8x4Bgra,
}

/// What a [`VertexFormat`] holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FormatInfo {
    /// Components the format provides (1 to 4).
    pub components: u32,
    /// The shader type it converts to: `Float` for float, unorm and snorm
    /// formats, `Uint` or `Sint` for integer ones.
    pub kind: ScalarKind,
    /// Bytes of one attribute value.
    pub size: u32,
    /// Bytes of one component (0 for the packed formats).
    pub component_size: u32,
    /// How the components are converted.
    pub encoding: Encoding,
}

/// Describe `format`. The `Float64*` formats (a native-only wgpu extension,
/// not in WebGPU) are an error.
pub fn format_info(format: VertexFormat) -> Result<FormatInfo, RuntimeError> {
    use Encoding as E;
    use ScalarKind::{Float, Sint, Uint};
    use VertexFormat as F;
    let (components, component_size, encoding) = match format {
        F::Uint8 => (1, 1, E::Uint),
        F::Uint8x2 => (2, 1, E::Uint),
        F::Uint8x4 => (4, 1, E::Uint),
        F::Sint8 => (1, 1, E::Sint),
        F::Sint8x2 => (2, 1, E::Sint),
        F::Sint8x4 => (4, 1, E::Sint),
        F::Unorm8 => (1, 1, E::Unorm),
        F::Unorm8x2 => (2, 1, E::Unorm),
        F::Unorm8x4 => (4, 1, E::Unorm),
        F::Snorm8 => (1, 1, E::Snorm),
        F::Snorm8x2 => (2, 1, E::Snorm),
        F::Snorm8x4 => (4, 1, E::Snorm),
        F::Uint16 => (1, 2, E::Uint),
        F::Uint16x2 => (2, 2, E::Uint),
        F::Uint16x4 => (4, 2, E::Uint),
        F::Sint16 => (1, 2, E::Sint),
        F::Sint16x2 => (2, 2, E::Sint),
        F::Sint16x4 => (4, 2, E::Sint),
        F::Unorm16 => (1, 2, E::Unorm),
        F::Unorm16x2 => (2, 2, E::Unorm),
        F::Unorm16x4 => (4, 2, E::Unorm),
        F::Snorm16 => (1, 2, E::Snorm),
        F::Snorm16x2 => (2, 2, E::Snorm),
        F::Snorm16x4 => (4, 2, E::Snorm),
        F::Float16 => (1, 2, E::Float),
        F::Float16x2 => (2, 2, E::Float),
        F::Float16x4 => (4, 2, E::Float),
        F::Float32 => (1, 4, E::Float),
        F::Float32x2 => (2, 4, E::Float),
        F::Float32x3 => (3, 4, E::Float),
        F::Float32x4 => (4, 4, E::Float),
        F::Uint32 => (1, 4, E::Uint),
        F::Uint32x2 => (2, 4, E::Uint),
        F::Uint32x3 => (3, 4, E::Uint),
        F::Uint32x4 => (4, 4, E::Uint),
        F::Sint32 => (1, 4, E::Sint),
        F::Sint32x2 => (2, 4, E::Sint),
        F::Sint32x3 => (3, 4, E::Sint),
        F::Sint32x4 => (4, 4, E::Sint),
        F::Unorm10_10_10_2 => (4, 0, E::Unorm10_10_10_2),
        F::Unorm8x4Bgra => (4, 1, E::Unorm8x4Bgra),
        F::Float64 | F::Float64x2 | F::Float64x3 | F::Float64x4 => {
            return Err(RuntimeError::Render {
                message: format!(
                    "vertex format {format:?} is not a WebGPU vertex format \
                     (64-bit vertex attributes are not supported)"
                ),
            })
        }
    };
    let kind = match encoding {
        E::Uint => Uint,
        E::Sint => Sint,
        _ => Float,
    };
    let size = if component_size == 0 {
        4
    } else {
        components * component_size
    };
    Ok(FormatInfo {
        components,
        kind,
        size,
        component_size,
        encoding,
    })
}

/// The register bits the shader sees for one attribute of `format` stored
/// in `bytes` (the attribute's first [`FormatInfo::size`] bytes; more are
/// ignored): `f32` bits for float kinds, `u32`/`i32` bits for integer
/// kinds. Components the format lacks are `(0, 0, 0, 1)` in the format's
/// kind (Vulkan "Vertex Input Extraction"). A 64-bit format, or fewer
/// bytes than the format needs, is an error.
pub fn decode(format: VertexFormat, bytes: &[u8]) -> Result<[u32; 4], RuntimeError> {
    let info = format_info(format)?;
    let bytes = bytes
        .get(..info.size as usize)
        .ok_or_else(|| RuntimeError::Render {
            message: format!(
                "vertex format {format:?} needs {} bytes, got {}",
                info.size,
                bytes.len()
            ),
        })?;
    Ok(decode_info(&info, bytes))
}

/// [`decode`] with `bytes.len() >= info.size` already checked.
fn decode_info(info: &FormatInfo, bytes: &[u8]) -> [u32; 4] {
    let one = if info.kind == ScalarKind::Float {
        ONE_F32
    } else {
        1
    };
    let mut out = [0, 0, 0, one];
    match info.encoding {
        Encoding::Unorm10_10_10_2 => {
            let word = u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]);
            for (c, (shift, bits)) in [(0, 10), (10, 10), (20, 10), (30, 2)].iter().enumerate() {
                out[c] = unorm((word >> shift) & ((1 << bits) - 1), *bits);
            }
        }
        Encoding::Unorm8x4Bgra => {
            for (c, byte) in [2, 1, 0, 3].iter().enumerate() {
                out[c] = unorm(bytes[*byte] as u32, 8);
            }
        }
        encoding => {
            let n = info.component_size as usize;
            for (c, slot) in out.iter_mut().take(info.components as usize).enumerate() {
                let raw = little_endian(&bytes[c * n..(c + 1) * n]);
                let bits = 8 * n as u32;
                *slot = match encoding {
                    Encoding::Uint => raw,
                    Encoding::Sint => sign_extend(raw, bits) as u32,
                    Encoding::Unorm => unorm(raw, bits),
                    Encoding::Snorm => snorm(raw, bits),
                    _ if n == 2 => half::f16::from_bits(raw as u16).to_f32().to_bits(),
                    _ => raw,
                };
            }
        }
    }
    out
}

/// Up to four little-endian bytes as a `u32`.
fn little_endian(bytes: &[u8]) -> u32 {
    bytes
        .iter()
        .rev()
        .fold(0, |acc, &b| (acc << 8) | u32::from(b))
}

/// The low `bits` bits of `raw` as a two's complement integer.
fn sign_extend(raw: u32, bits: u32) -> i32 {
    let shift = 32 - bits;
    ((raw << shift) as i32) >> shift
}

/// Unsigned normalized conversion (Vulkan "Conversion from Normalized
/// Fixed-Point to Floating-Point"): `c / (2^bits - 1)`, as `f32` bits.
/// Both operands are exact in `f32` (`bits <= 16`), so the one division
/// rounds the exact quotient.
fn unorm(c: u32, bits: u32) -> u32 {
    (c as f32 / ((1u32 << bits) - 1) as f32).to_bits()
}

/// Signed normalized conversion: `max(c / (2^(bits-1) - 1), -1)`, as
/// `f32` bits (the most negative value and the one above it both give -1).
fn snorm(raw: u32, bits: u32) -> u32 {
    let c = sign_extend(raw, bits) as f32;
    (c / ((1u32 << (bits - 1)) - 1) as f32).max(-1.0).to_bits()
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
            if info.kind != input.kind {
                return Err(render_error(format!(
                    "vertex buffer {b} attribute {a} (shader location {location}) has format \
                     {:?}, which converts to {}, but the shader's @location({location}) `{}` \
                     is {}",
                    attribute.format,
                    kind_name(info.kind),
                    input.name,
                    kind_name(input.kind)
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

/// The WGSL scalar type of a kind, for messages.
fn kind_name(kind: ScalarKind) -> &'static str {
    match kind {
        ScalarKind::Float => "f32",
        ScalarKind::Uint => "u32",
        ScalarKind::Sint => "i32",
        ScalarKind::Bool => "bool",
    }
}

/// The vertex sequence of a draw: for each position `k` of the draw, the
/// vertex index the vertex shader sees (`None`: a primitive restart).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum VertexSequence {
    /// A non-indexed draw of these vertex indices (no restarts).
    Sequential(Range<u32>),
    /// An indexed draw (from [`index_sequence`]).
    Indexed(Vec<Option<u32>>),
}

impl VertexSequence {
    /// The number of positions (restarts included).
    pub fn len(&self) -> usize {
        match self {
            VertexSequence::Sequential(r) => r.len(),
            VertexSequence::Indexed(v) => v.len(),
        }
    }

    /// Whether the draw has no positions.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The vertex index at position `k` (`None`: a restart, or past the end).
    pub fn vertex_index(&self, k: usize) -> Option<u32> {
        match self {
            VertexSequence::Sequential(r) => {
                let k = u32::try_from(k).ok()?;
                r.start.checked_add(k).filter(|&v| v < r.end)
            }
            VertexSequence::Indexed(v) => v.get(k).copied().flatten(),
        }
    }

    /// The primitives of the sequence for `topology`, in order.
    pub fn primitives(&self, topology: PrimitiveTopology) -> Vec<Primitive> {
        match self {
            VertexSequence::Sequential(r) => sequential(topology, r.len() as u32).collect(),
            VertexSequence::Indexed(v) => assemble(topology, v),
        }
    }
}

/// Read indices `indices` of an index buffer of `format` bound at byte
/// `offset` of `data` (WebGPU `drawIndexed`), as the draw's vertex
/// sequence. With `strip` (strip topologies, where WebGPU always enables
/// primitive restart) the all-ones value of the format (0xFFFF, 0xFFFFFFFF)
/// is a restart (`None`), tested before `base_vertex` is added; otherwise
/// it is an ordinary index. Each other index becomes `index + base_vertex`
/// (wrapping, as a `u32` vertex index). An offset that is not a multiple of
/// the index size, or a range past the end of the bound indices, is an
/// error naming the sizes.
pub fn index_sequence(
    format: IndexFormat,
    data: &[u8],
    offset: u64,
    indices: Range<u32>,
    base_vertex: i32,
    strip: bool,
) -> Result<Vec<Option<u32>>, RuntimeError> {
    let size = u64::from(format.byte_size());
    if !offset.is_multiple_of(size) {
        return Err(render_error(format!(
            "index buffer offset {offset} is not a multiple of the {format:?} index size ({size})"
        )));
    }
    if indices.start > indices.end {
        return Err(render_error(format!(
            "index range {}..{} is reversed",
            indices.start, indices.end
        )));
    }
    let Some(bytes) = (data.len() as u64).checked_sub(offset) else {
        return Err(render_error(format!(
            "index buffer offset {offset} is past the end of the index buffer ({} bytes)",
            data.len()
        )));
    };
    let bound = bytes / size;
    if u64::from(indices.end) > bound {
        return Err(render_error(format!(
            "index range {}..{} is past the end of the index buffer: {} bytes at offset \
             {offset} hold {bound} {format:?} indices",
            indices.start,
            indices.end,
            data.len()
        )));
    }
    let restart = match format {
        IndexFormat::Uint16 => 0xFFFF,
        IndexFormat::Uint32 => 0xFFFF_FFFF,
    };
    let n = size as usize;
    let start = offset as usize + indices.start as usize * n;
    let end = offset as usize + indices.end as usize * n;
    Ok(data[start..end]
        .chunks_exact(n)
        .map(|bytes| {
            let index = little_endian(bytes);
            (!(strip && index == restart)).then(|| index.wrapping_add_signed(base_vertex))
        })
        .collect())
}

/// One assembled primitive; the numbers are positions in the draw's vertex
/// sequence (the `k`-th vertex of the draw), the provoking vertex first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Primitive {
    /// A point (point list).
    Point(u32),
    /// A line (line list or strip).
    Line([u32; 2]),
    /// A triangle (triangle list or strip), in its winding order.
    Triangle([u32; 3]),
}

/// Groups the positions of a vertex sequence into primitives, one position
/// at a time (Vulkan "Primitive Topologies", first-vertex provoking
/// convention as WebGPU):
///
/// - point list: point `i` is vertex `i`;
/// - line list: line `i` is `(2i, 2i+1)`; line strip: `(i, i+1)`;
/// - triangle list: triangle `i` is `(3i, 3i+1, 3i+2)`;
/// - triangle strip: triangle `i` is `(i, i+1, i+2)` for even `i` and
///   `(i, i+2, i+1)` for odd `i` (Vulkan's order: the winding alternates so
///   that every triangle has the strip's orientation, and the provoking
///   vertex `i` stays first).
///
/// A restart drops an incomplete primitive and starts the strip again;
/// the incomplete primitive at the end of a list is dropped.
#[derive(Clone, Debug)]
pub struct PrimitiveAssembler {
    topology: PrimitiveTopology,
    /// The previous positions (oldest first); `pending` of them are valid.
    window: [u32; 2],
    pending: usize,
    /// Triangles assembled since the strip (re)started.
    strip_triangles: u32,
}

impl PrimitiveAssembler {
    /// An assembler at the start of a draw.
    pub fn new(topology: PrimitiveTopology) -> Self {
        PrimitiveAssembler {
            topology,
            window: [0; 2],
            pending: 0,
            strip_triangles: 0,
        }
    }

    /// A primitive restart: forget the incomplete primitive or strip.
    pub fn restart(&mut self) {
        self.pending = 0;
        self.strip_triangles = 0;
    }

    /// Add the vertex at `position`; returns the primitive it completes.
    pub fn push(&mut self, position: u32) -> Option<Primitive> {
        use PrimitiveTopology as T;
        let [a, b] = self.window;
        match (self.topology, self.pending) {
            (T::PointList, _) => Some(Primitive::Point(position)),
            (T::LineList, 1) => {
                self.pending = 0;
                Some(Primitive::Line([a, position]))
            }
            (T::LineStrip, 1) => {
                self.window[0] = position;
                Some(Primitive::Line([a, position]))
            }
            (T::TriangleList, 2) => {
                self.pending = 0;
                Some(Primitive::Triangle([a, b, position]))
            }
            (T::TriangleStrip, 2) => {
                let odd = self.strip_triangles % 2 == 1;
                self.strip_triangles = self.strip_triangles.wrapping_add(1);
                self.window = [b, position];
                Some(Primitive::Triangle(if odd {
                    [a, position, b]
                } else {
                    [a, b, position]
                }))
            }
            (_, pending) => {
                self.window[pending] = position;
                self.pending += 1;
                None
            }
        }
    }
}

/// The primitives of an indexed draw's vertex sequence (from
/// [`index_sequence`]; `None` is a restart). Positions past `u32::MAX`
/// (more than a draw can have) are ignored.
pub fn assemble(topology: PrimitiveTopology, sequence: &[Option<u32>]) -> Vec<Primitive> {
    let mut assembler = PrimitiveAssembler::new(topology);
    let mut out = Vec::with_capacity(primitive_bound(topology, sequence.len()));
    for (vertex, k) in sequence.iter().zip(0..=u32::MAX) {
        match vertex {
            None => assembler.restart(),
            Some(_) => out.extend(assembler.push(k)),
        }
    }
    out
}

/// The primitives of a non-indexed draw of `count` vertices, without
/// materialising its sequence.
pub fn sequential(topology: PrimitiveTopology, count: u32) -> impl Iterator<Item = Primitive> {
    let mut assembler = PrimitiveAssembler::new(topology);
    (0..count).filter_map(move |k| assembler.push(k))
}

/// At most how many primitives `n` positions make.
fn primitive_bound(topology: PrimitiveTopology, n: usize) -> usize {
    match topology {
        PrimitiveTopology::PointList => n,
        PrimitiveTopology::LineList => n / 2,
        PrimitiveTopology::LineStrip => n.saturating_sub(1),
        PrimitiveTopology::TriangleList => n / 3,
        PrimitiveTopology::TriangleStrip => n.saturating_sub(2),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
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

    fn dec(format: VertexFormat, bytes: &[u8]) -> [u32; 4] {
        decode(format, bytes).unwrap()
    }

    fn message(e: RuntimeError) -> String {
        match e {
            RuntimeError::Render { message } => message,
            other => panic!("expected a render error, got {other:?}"),
        }
    }

    #[test]
    fn eight_bit_integer_formats() {
        use VertexFormat as F;
        assert_eq!(dec(F::Uint8, &[200]), [200, 0, 0, 1]);
        assert_eq!(dec(F::Uint8x2, &[1, 2]), [1, 2, 0, 1]);
        assert_eq!(dec(F::Uint8x4, &[1, 2, 3, 255]), [1, 2, 3, 255]);
        assert_eq!(dec(F::Sint8, &[0x80]), [-128i32 as u32, 0, 0, 1]);
        assert_eq!(dec(F::Sint8x2, &[0xff, 0x7f]), [-1i32 as u32, 127, 0, 1]);
        assert_eq!(
            dec(F::Sint8x4, &[0x80, 0xff, 0, 1]),
            [-128i32 as u32, -1i32 as u32, 0, 1]
        );
    }

    #[test]
    fn eight_bit_normalized_formats() {
        use VertexFormat as F;
        assert_eq!(dec(F::Unorm8, &[255]), [ONE, 0, 0, ONE]);
        assert_eq!(dec(F::Unorm8, &[0]), [0, 0, 0, ONE]);
        // 51 / 255 = 0.2 and 102 / 255 = 0.4 exactly.
        assert_eq!(dec(F::Unorm8x2, &[51, 255]), [f(0.2), ONE, 0, ONE]);
        assert_eq!(
            dec(F::Unorm8x4, &[255, 0, 51, 102]),
            [ONE, 0, f(0.2), f(0.4)]
        );
        // -128 and -127 both clamp to -1; 127 is 1.
        assert_eq!(dec(F::Snorm8, &[0x80]), [f(-1.0), 0, 0, ONE]);
        assert_eq!(dec(F::Snorm8x2, &[0x81, 0x7f]), [f(-1.0), ONE, 0, ONE]);
        assert_eq!(
            dec(F::Snorm8x4, &[0, 0xc1, 0x80, 0x7f]),
            // 0xc1 = -63: -63 / 127.
            [0, f(-63.0 / 127.0), f(-1.0), ONE]
        );
    }

    #[test]
    fn sixteen_bit_integer_and_normalized_formats() {
        use VertexFormat as F;
        assert_eq!(dec(F::Uint16, &[0x34, 0x12]), [0x1234, 0, 0, 1]);
        assert_eq!(dec(F::Uint16x2, &[0xff, 0xff, 1, 0]), [0xffff, 1, 0, 1]);
        assert_eq!(
            dec(F::Uint16x4, &[1, 0, 2, 0, 3, 0, 4, 1]),
            [1, 2, 3, 0x0104]
        );
        assert_eq!(dec(F::Sint16, &[0, 0x80]), [-32768i32 as u32, 0, 0, 1]);
        assert_eq!(
            dec(F::Sint16x2, &[0xff, 0xff, 0xff, 0x7f]),
            [-1i32 as u32, 32767, 0, 1]
        );
        assert_eq!(
            dec(F::Sint16x4, &[0xfe, 0xff, 0, 0, 5, 0, 0, 0x80]),
            [-2i32 as u32, 0, 5, -32768i32 as u32]
        );
        // 0x3333 / 0xffff = 0.2 exactly.
        assert_eq!(dec(F::Unorm16, &[0xff, 0xff]), [ONE, 0, 0, ONE]);
        assert_eq!(dec(F::Unorm16x2, &[0x33, 0x33, 0, 0]), [f(0.2), 0, 0, ONE]);
        assert_eq!(
            dec(F::Unorm16x4, &[0, 0, 0xff, 0xff, 0x33, 0x33, 1, 0]),
            [0, ONE, f(0.2), f(1.0 / 65535.0)]
        );
        assert_eq!(dec(F::Snorm16, &[0, 0x80]), [f(-1.0), 0, 0, ONE]);
        assert_eq!(
            dec(F::Snorm16x2, &[1, 0x80, 0xff, 0x7f]),
            [f(-1.0), ONE, 0, ONE]
        );
        assert_eq!(
            dec(F::Snorm16x4, &[0xff, 0xff, 1, 0, 0, 0, 0, 0x40]),
            [f(-1.0 / 32767.0), f(1.0 / 32767.0), 0, f(16384.0 / 32767.0)]
        );
    }

    #[test]
    fn half_float_formats() {
        use VertexFormat as F;
        // 0x3c00 = 1, 0xc000 = -2, 0x3555 = 0.333251953125.
        assert_eq!(dec(F::Float16, &[0x00, 0x3c]), [ONE, 0, 0, ONE]);
        assert_eq!(
            dec(F::Float16x2, &[0x00, 0xc0, 0x55, 0x35]),
            [f(-2.0), f(0.333_251_95), 0, ONE]
        );
        // +inf, -inf, the smallest denormal 2^-24, -0.
        let v = dec(
            F::Float16x4,
            &[0x00, 0x7c, 0x00, 0xfc, 0x01, 0x00, 0x00, 0x80],
        );
        assert_eq!(
            v,
            [
                f(f32::INFINITY),
                f(f32::NEG_INFINITY),
                0x3380_0000,
                0x8000_0000
            ]
        );
        // The largest denormal, (1023 / 1024) * 2^-14.
        let v = dec(F::Float16, &[0xff, 0x03]);
        assert_eq!(f32::from_bits(v[0]), 1023.0 / 1024.0 / 16384.0);
        let nan = dec(F::Float16, &[0x00, 0x7e]);
        assert!(f32::from_bits(nan[0]).is_nan());
    }

    #[test]
    fn thirty_two_bit_formats() {
        use VertexFormat as F;
        let words = |w: &[u32]| w.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        assert_eq!(dec(F::Float32, &words(&[f(1.5)])), [f(1.5), 0, 0, ONE]);
        assert_eq!(
            dec(F::Float32x2, &words(&[f(-0.0), f(2.0)])),
            [0x8000_0000, f(2.0), 0, ONE]
        );
        assert_eq!(dec(F::Float32x3, &words(&[1, 2, 3])), [1, 2, 3, ONE]);
        assert_eq!(dec(F::Float32x4, &words(&[1, 2, 3, 4])), [1, 2, 3, 4]);
        assert_eq!(dec(F::Uint32, &words(&[u32::MAX])), [u32::MAX, 0, 0, 1]);
        assert_eq!(dec(F::Uint32x2, &words(&[7, 8])), [7, 8, 0, 1]);
        assert_eq!(dec(F::Uint32x3, &words(&[7, 8, 9])), [7, 8, 9, 1]);
        assert_eq!(dec(F::Uint32x4, &words(&[7, 8, 9, 10])), [7, 8, 9, 10]);
        let m5 = -5i32 as u32;
        assert_eq!(dec(F::Sint32, &words(&[m5])), [m5, 0, 0, 1]);
        assert_eq!(dec(F::Sint32x2, &words(&[m5, 6])), [m5, 6, 0, 1]);
        assert_eq!(dec(F::Sint32x3, &words(&[m5, 6, 7])), [m5, 6, 7, 1]);
        assert_eq!(dec(F::Sint32x4, &words(&[m5, 6, 7, 8])), [m5, 6, 7, 8]);
    }

    #[test]
    fn packed_formats() {
        use VertexFormat as F;
        // r = 1023, g = 0, b = 511, a = 3; then r = 0, g = 1, b = 0, a = 1.
        let word: u32 = 1023 | (511 << 20) | (3 << 30);
        let v = dec(F::Unorm10_10_10_2, &word.to_le_bytes());
        assert_eq!(v, [ONE, 0, f((511.0f64 / 1023.0) as f32), ONE]);
        let word: u32 = (1 << 10) | (1 << 30);
        let v = dec(F::Unorm10_10_10_2, &word.to_le_bytes());
        assert_eq!(
            v,
            [0, f((1.0f64 / 1023.0) as f32), 0, f((1.0f64 / 3.0) as f32)]
        );
        // Memory order b, g, r, a.
        assert_eq!(
            dec(F::Unorm8x4Bgra, &[0, 51, 255, 102]),
            [ONE, f(0.2), 0, f(0.4)]
        );
    }

    /// binary16 by its definition (sign, 5-bit exponent biased by 15,
    /// 10-bit fraction), in f64.
    fn half_by_definition(bits: u16) -> f64 {
        let sign = if bits & 0x8000 != 0 { -1.0 } else { 1.0 };
        let exp = i32::from((bits >> 10) & 0x1f);
        let frac = f64::from(bits & 0x3ff);
        sign * match exp {
            0 => frac * 2f64.powi(-24),
            31 if frac == 0.0 => f64::INFINITY,
            31 => f64::NAN,
            _ => (1024.0 + frac) * 2f64.powi(exp - 25),
        }
    }

    #[test]
    fn every_sixteen_bit_value() {
        use VertexFormat as F;
        for c in 0..=u16::MAX {
            let b = c.to_le_bytes();
            // The exact quotients are never within 2^-41 of an f32 rounding
            // boundary, so rounding through f64 gives the correctly rounded
            // f32.
            let unorm = (f64::from(c) / 65535.0) as f32;
            assert_eq!(dec(F::Unorm16, &b)[0], f(unorm), "unorm16 {c}");
            let signed = c as i16;
            let snorm = (f64::from(signed) / 32767.0).max(-1.0) as f32;
            assert_eq!(dec(F::Snorm16, &b)[0], f(snorm), "snorm16 {c}");
            assert_eq!(dec(F::Sint16, &b)[0], i32::from(signed) as u32);
            assert_eq!(dec(F::Uint16, &b)[0], u32::from(c));
            let half = f32::from_bits(dec(F::Float16, &b)[0]);
            let expected = half_by_definition(c);
            if expected.is_nan() {
                assert!(half.is_nan(), "float16 {c:#x}");
            } else {
                // Every binary16 value is exact in f32.
                assert_eq!(f64::from(half), expected, "float16 {c:#x}");
                assert_eq!(half.is_sign_negative(), c & 0x8000 != 0);
            }
        }
        for c in 0..=u8::MAX {
            let unorm = (f64::from(c) / 255.0) as f32;
            assert_eq!(dec(F::Unorm8, &[c])[0], f(unorm), "unorm8 {c}");
            let snorm = (f64::from(c as i8) / 127.0).max(-1.0) as f32;
            assert_eq!(dec(F::Snorm8, &[c])[0], f(snorm), "snorm8 {c}");
        }
    }

    #[test]
    fn format_sizes_match_wgpu() {
        use VertexFormat as F;
        let all = [
            F::Uint8,
            F::Uint8x2,
            F::Uint8x4,
            F::Sint8,
            F::Sint8x2,
            F::Sint8x4,
            F::Unorm8,
            F::Unorm8x2,
            F::Unorm8x4,
            F::Snorm8,
            F::Snorm8x2,
            F::Snorm8x4,
            F::Uint16,
            F::Uint16x2,
            F::Uint16x4,
            F::Sint16,
            F::Sint16x2,
            F::Sint16x4,
            F::Unorm16,
            F::Unorm16x2,
            F::Unorm16x4,
            F::Snorm16,
            F::Snorm16x2,
            F::Snorm16x4,
            F::Float16,
            F::Float16x2,
            F::Float16x4,
            F::Float32,
            F::Float32x2,
            F::Float32x3,
            F::Float32x4,
            F::Uint32,
            F::Uint32x2,
            F::Uint32x3,
            F::Uint32x4,
            F::Sint32,
            F::Sint32x2,
            F::Sint32x3,
            F::Sint32x4,
            F::Unorm10_10_10_2,
            F::Unorm8x4Bgra,
        ];
        for format in all {
            let info = format_info(format).unwrap();
            assert_eq!(u64::from(info.size), format.size(), "{format:?}");
            let name = format!("{format:?}");
            let expected_kind = if name.starts_with("Uint") {
                ScalarKind::Uint
            } else if name.starts_with("Sint") {
                ScalarKind::Sint
            } else {
                ScalarKind::Float
            };
            assert_eq!(info.kind, expected_kind, "{format:?}");
            let components = match name.rsplit_once('x') {
                _ if name.contains("10_10_10_2") || name.contains("Bgra") => 4,
                Some((_, n)) => n.parse().unwrap(),
                None => 1,
            };
            assert_eq!(info.components, components, "{format:?}");
        }
        for format in [F::Float64, F::Float64x2, F::Float64x3, F::Float64x4] {
            assert!(message(format_info(format).unwrap_err()).contains("Float64"));
            assert!(decode(format, &[0; 32]).is_err());
        }
        assert!(message(decode(F::Float32x2, &[0; 7]).unwrap_err()).contains("needs 8 bytes"));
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

    fn tri(a: u32, b: u32, c: u32) -> Primitive {
        Primitive::Triangle([a, b, c])
    }

    fn line(a: u32, b: u32) -> Primitive {
        Primitive::Line([a, b])
    }

    fn all(n: u32) -> Vec<Option<u32>> {
        (0..n).map(Some).collect()
    }

    #[test]
    fn list_topologies_drop_the_incomplete_primitive() {
        use PrimitiveTopology as T;
        assert_eq!(
            assemble(T::TriangleList, &all(8)),
            vec![tri(0, 1, 2), tri(3, 4, 5)]
        );
        assert_eq!(assemble(T::LineList, &all(5)), vec![line(0, 1), line(2, 3)]);
        assert_eq!(
            assemble(T::PointList, &all(3)),
            vec![
                Primitive::Point(0),
                Primitive::Point(1),
                Primitive::Point(2)
            ]
        );
        assert!(assemble(T::TriangleList, &all(2)).is_empty());
        assert!(assemble(T::TriangleStrip, &all(2)).is_empty());
        assert!(assemble(T::LineStrip, &all(1)).is_empty());
    }

    #[test]
    fn strips_alternate_winding_and_restart() {
        use PrimitiveTopology as T;
        assert_eq!(
            assemble(T::TriangleStrip, &all(5)),
            vec![tri(0, 1, 2), tri(1, 3, 2), tri(2, 3, 4)]
        );
        let seq = [
            Some(9),
            Some(9),
            Some(9),
            Some(9),
            None,
            Some(1),
            Some(1),
            Some(1),
            Some(1),
        ];
        assert_eq!(
            assemble(T::TriangleStrip, &seq),
            // After the restart the strip starts over (even again).
            vec![tri(0, 1, 2), tri(1, 3, 2), tri(5, 6, 7), tri(6, 8, 7)]
        );
        assert_eq!(
            assemble(T::LineStrip, &all(4)),
            vec![line(0, 1), line(1, 2), line(2, 3)]
        );
        let seq = [Some(0), Some(0), None, Some(0), None, Some(0), Some(0)];
        assert_eq!(assemble(T::LineStrip, &seq), vec![line(0, 1), line(5, 6)]);
        // A zig-zag strip: every triangle has the first one's orientation.
        let p = |k: u32| [(k / 2) as f32 + (k % 2) as f32 * 0.5, (k % 2) as f32];
        let area = |[a, b, c]: [u32; 3]| {
            let (a, b, c) = (p(a), p(b), p(c));
            (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        };
        for prim in assemble(T::TriangleStrip, &all(9)) {
            let Primitive::Triangle(t) = prim else {
                unreachable!()
            };
            assert!(area(t) < 0.0, "{t:?}");
        }
    }

    #[test]
    fn sequential_matches_assemble() {
        use PrimitiveTopology as T;
        for topology in [
            T::PointList,
            T::LineList,
            T::LineStrip,
            T::TriangleList,
            T::TriangleStrip,
        ] {
            for n in 0..8 {
                let a: Vec<_> = sequential(topology, n).collect();
                assert_eq!(a, assemble(topology, &all(n)), "{topology:?} {n}");
                let s = VertexSequence::Sequential(10..10 + n);
                assert_eq!(s.primitives(topology), a);
                assert_eq!(s.len(), n as usize);
            }
        }
        let s = VertexSequence::Sequential(10..13);
        assert_eq!(
            (s.vertex_index(0), s.vertex_index(2), s.vertex_index(3)),
            (Some(10), Some(12), None)
        );
        let s = VertexSequence::Indexed(vec![Some(4), None]);
        assert_eq!(
            (s.vertex_index(0), s.vertex_index(1), s.is_empty()),
            (Some(4), None, false)
        );
    }

    #[test]
    fn index_sequences() {
        use IndexFormat::{Uint16, Uint32};
        let u16s: Vec<u8> = [7u16, 0, 1, 2, 0xffff, 3]
            .iter()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        // Offset 2 skips the 7; base vertex 10.
        assert_eq!(
            index_sequence(Uint16, &u16s, 2, 0..5, 10, true).unwrap(),
            vec![Some(10), Some(11), Some(12), None, Some(13)]
        );
        // Not a strip: 0xffff is an ordinary index.
        assert_eq!(
            index_sequence(Uint16, &u16s, 2, 2..5, 10, false).unwrap(),
            vec![Some(12), Some(0xffff + 10), Some(13)]
        );
        let u32s: Vec<u8> = [5u32, 0xffff, u32::MAX, 1]
            .iter()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        assert_eq!(
            index_sequence(Uint32, &u32s, 0, 0..4, -2, true).unwrap(),
            vec![Some(3), Some(0xfffd), None, Some(u32::MAX)]
        );
        assert_eq!(
            index_sequence(Uint32, &u32s, 8, 0..2, 1, false).unwrap(),
            vec![Some(0), Some(2)]
        );
        let e = message(index_sequence(Uint32, &u32s, 4, 1..4, 0, false).unwrap_err());
        assert!(
            e.contains("1..4") && e.contains("16 bytes at offset 4 hold 3"),
            "{e}"
        );
        assert!(index_sequence(Uint32, &u32s, 4, 0..3, 0, false).is_ok());
        assert!(
            message(index_sequence(Uint16, &u16s, 1, 0..1, 0, false).unwrap_err())
                .contains("multiple")
        );
        assert!(
            message(index_sequence(Uint32, &u32s, 2, 0..1, 0, false).unwrap_err())
                .contains("multiple")
        );
        assert!(index_sequence(Uint32, &u32s, 20, 0..1, 0, false).is_err());
        assert_eq!(
            index_sequence(Uint32, &u32s, 16, 0..0, 0, false).unwrap(),
            vec![]
        );
        let e = message(index_sequence(Uint32, &u32s, 20, 0..0, 0, false).unwrap_err());
        assert!(e.contains("offset 20") && e.contains("16 bytes"), "{e}");
    }

    proptest! {
        #[test]
        fn triangle_strip_triangles(n in 0u32..300) {
            let tris = assemble(PrimitiveTopology::TriangleStrip, &all(n));
            prop_assert_eq!(tris.len() as u32, n.saturating_sub(2));
            for (i, t) in tris.iter().enumerate() {
                let Primitive::Triangle([a, b, c]) = *t else { panic!("{t:?}") };
                let i = i as u32;
                // The provoking vertex is i; the three are i, i+1, i+2.
                prop_assert_eq!(a, i);
                let mut s = [a, b, c];
                s.sort();
                prop_assert_eq!(s, [i, i + 1, i + 2]);
            }
        }

        #[test]
        fn unorm10_10_10_2_fields(word in any::<u32>()) {
            let v = dec(VertexFormat::Unorm10_10_10_2, &word.to_le_bytes());
            let field = |shift: u32, max: u32| ((f64::from((word >> shift) & max)) / f64::from(max)) as f32;
            prop_assert_eq!(v, [field(0, 1023), field(10, 1023), field(20, 1023), field(30, 3)].map(f));
        }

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

        #[test]
        fn restarts_split_strips(lengths in proptest::collection::vec(0u32..12, 0..6)) {
            let mut seq = Vec::new();
            let mut expected = 0;
            for len in &lengths {
                seq.extend((0..*len).map(Some));
                seq.push(None);
                expected += len.saturating_sub(2);
            }
            let tris = assemble(PrimitiveTopology::TriangleStrip, &seq);
            prop_assert_eq!(tris.len() as u32, expected);
            for t in tris {
                let Primitive::Triangle(v) = t else { panic!() };
                for k in v {
                    prop_assert!(seq[k as usize].is_some());
                }
            }
        }
    }
}
