//! A draw's own vertex and index buffers (`vertex-buffers`,
//! `index-buffer`), its counts (`first-vertex`, `indices`, `first-index`,
//! `base-vertex`, `first-instance`) and its own viewport and scissor,
//! checked at load as WebGPU checks `setVertexBuffer`, `setIndexBuffer`,
//! `setViewport` and `setScissorRect`; and the slices a run binds.

use super::file::{DrawDesc, Spanned};
use super::place::{names, Place};
use super::state::BufferSlice;
use crate::error::RuntimeError;
use crate::limits::MAX_TEXTURE_DIMENSION_2D;
use crate::render::bind::GpuBuffer;
use crate::render::input_assembly::VertexBufferLayout;
use std::collections::BTreeMap;
use std::sync::Arc;
use wgpu_types::{IndexFormat, VertexAttribute};

/// The most vertex buffer slots (WebGPU's `maxVertexBuffers`).
const MAX_VERTEX_BUFFERS: usize = 8;
/// The largest vertex stride (`maxVertexBufferArrayStride`).
const MAX_STRIDE: u64 = 2048;

/// A draw's own buffers, checked.
pub(super) struct DrawInput {
    /// One layout per slot.
    pub(super) layouts: Vec<VertexBufferLayout>,
    pub(super) vertex_buffers: Vec<BufferSlice>,
    pub(super) index_buffer: Option<(BufferSlice, IndexFormat)>,
}

/// `offset..offset + size` of buffer `name` (`size`: to its end), checked
/// to lie inside it with `offset` a multiple of `align`.
fn slice<T>(
    place: &Place,
    at: &Spanned<T>,
    what: &str,
    buffers: &BTreeMap<String, Arc<GpuBuffer>>,
    (name, offset, size): (&str, u64, Option<u64>),
    align: u64,
) -> Result<BufferSlice, RuntimeError> {
    let Some(b) = buffers.get(name) else {
        return Err(place.at(
            at,
            format!(
                "{what}: no buffer named `{name}` (buffers: {})",
                names(buffers)
            ),
        ));
    };
    let len = b.len() as u64;
    let size = match size {
        Some(s) => s,
        None => len.saturating_sub(offset),
    };
    if !offset.is_multiple_of(align) || offset.checked_add(size).is_none_or(|end| end > len) {
        return Err(place.at(
            at,
            format!(
                "{what}: {size} bytes at offset {offset} of buffer `{name}` ({len} bytes): the offset a multiple of {align}, the range inside the buffer"
            ),
        ));
    }
    Ok(BufferSlice {
        name: name.to_string(),
        offset,
        size,
    })
}

/// `draw`'s own vertex and index buffers (`None`: it has neither, and
/// draws a mesh or no vertex buffers at all).
pub(super) fn plan(
    place: &Place,
    draw: &DrawDesc,
    buffers: &BTreeMap<String, Arc<GpuBuffer>>,
) -> Result<Option<DrawInput>, RuntimeError> {
    if draw.vertex_buffers.is_empty() && draw.index_buffer.is_none() {
        if let Some(i) = &draw.indices {
            return Err(place.at(i, "`indices` counts the indices of an `index-buffer`"));
        }
        return Ok(None);
    }
    let first = draw
        .vertex_buffers
        .first()
        .map(Spanned::span)
        .or(draw.index_buffer.as_ref().map(Spanned::span))
        .unwrap_or_default();
    if let Some(m) = &draw.mesh {
        return Err(place.at(
            m,
            "a draw with its own `vertex-buffers` or `index-buffer` has no `mesh`",
        ));
    }
    if let Some(ib) = &draw.instance_buffer {
        return Err(place.at(
            ib,
            "give the instance buffer as one of `vertex-buffers` (step-mode = \"instance\")",
        ));
    }
    if draw.vertex_buffers.len() > MAX_VERTEX_BUFFERS {
        return Err(place.span(
            first,
            format!(
                "{} vertex buffers: at most {MAX_VERTEX_BUFFERS} (maxVertexBuffers)",
                draw.vertex_buffers.len()
            ),
        ));
    }
    let mut layouts = Vec::new();
    let mut vertex_buffers = Vec::new();
    for (k, vb) in draw.vertex_buffers.iter().enumerate() {
        let d = vb.get_ref();
        let what = format!("vertex buffer {k}");
        if !d.stride.is_multiple_of(4) || d.stride > MAX_STRIDE {
            return Err(place.at(
                vb,
                format!(
                    "{what}: stride {} must be a multiple of 4, at most {MAX_STRIDE}",
                    d.stride
                ),
            ));
        }
        for a in &d.attributes {
            let end = a.offset.checked_add(a.format.size());
            if !a.offset.is_multiple_of(4.min(a.format.size()))
                || (d.stride > 0 && end.is_none_or(|e| e > d.stride))
                || end.is_none_or(|e| e > MAX_STRIDE)
            {
                return Err(place.at(
                    vb,
                    format!(
                        "{what}: attribute @location({}) ({:?} at offset {}) must be aligned and fit in the stride {}",
                        a.location, a.format, a.offset, d.stride
                    ),
                ));
            }
        }
        vertex_buffers.push(slice(
            place,
            vb,
            &what,
            buffers,
            (&d.buffer, d.offset, d.size),
            4,
        )?);
        layouts.push(VertexBufferLayout {
            array_stride: d.stride,
            step_mode: d.step_mode,
            attributes: d
                .attributes
                .iter()
                .map(|a| VertexAttribute {
                    format: a.format,
                    offset: a.offset,
                    shader_location: a.location,
                })
                .collect(),
        });
    }
    let index_buffer = match &draw.index_buffer {
        Some(ib) => {
            let d = ib.get_ref();
            let s = slice(
                place,
                ib,
                "index-buffer",
                buffers,
                (&d.buffer, d.offset, d.size),
                d.format.byte_size() as u64,
            )?;
            Some((s, d.format))
        }
        None => None,
    };
    Ok(Some(DrawInput {
        layouts,
        vertex_buffers,
        index_buffer,
    }))
}

/// The indices an indexed draw of `input` draws: `indices` from
/// `first-index` (every index of the slice from there without it),
/// checked to lie in the index buffer's slice.
pub(super) fn index_range(
    place: &Place,
    draw: &DrawDesc,
    (slice, format): &(BufferSlice, IndexFormat),
) -> Result<std::ops::Range<u32>, RuntimeError> {
    let available = slice.size / format.byte_size() as u64;
    let first = u64::from(draw.first_index);
    let count = draw
        .indices
        .as_ref()
        .map_or(available.saturating_sub(first), |i| u64::from(*i.get_ref()));
    if first + count > available {
        let message = format!(
            "indices {first}..{} reach past the {available} indices of index-buffer `{}`",
            first + count,
            slice.name
        );
        return Err(match (&draw.indices, &draw.index_buffer) {
            (Some(i), _) => place.at(i, message),
            (None, Some(ib)) => place.at(ib, message),
            (None, None) => place.whole(message),
        });
    }
    // Below 2^32: the slice is inside a buffer under the size limit.
    Ok(first as u32..(first + count) as u32)
}

/// Where a draw's occlusion query counts (a `u64` inside a buffer).
pub(super) fn occlusion_query(
    place: &Place,
    draw: &DrawDesc,
    buffers: &BTreeMap<String, Arc<GpuBuffer>>,
) -> Result<Option<(String, u64)>, RuntimeError> {
    let Some(q) = &draw.occlusion_query else {
        return Ok(None);
    };
    let d = q.get_ref();
    let s = slice(
        place,
        q,
        "occlusion-query",
        buffers,
        (&d.buffer, d.offset, Some(8)),
        8,
    )?;
    Ok(Some((s.name, s.offset)))
}

/// A draw's own viewport and scissor, checked against its attachments'
/// `size`.
pub(super) fn view_state(
    place: &Place,
    draw: &DrawDesc,
    size: [u32; 2],
) -> Result<
    (
        Option<crate::raster::viewport::Viewport>,
        Option<crate::raster::Rect>,
    ),
    RuntimeError,
> {
    let viewport = match &draw.viewport {
        Some(v) => {
            let d = v.get_ref();
            check_viewport(d).map_err(|e| place.at(v, format!("viewport: {e}")))?;
            Some(crate::raster::viewport::Viewport {
                x: d.x,
                y: d.y,
                width: d.width,
                height: d.height,
                min_depth: d.min_depth,
                max_depth: d.max_depth,
            })
        }
        None => None,
    };
    let scissor = match &draw.scissor {
        Some(s) => {
            let [x, y, width, height] = *s.get_ref();
            check_scissor([x, y, width, height], size)
                .map_err(|e| place.at(s, format!("scissor: {e}")))?;
            Some(crate::raster::Rect {
                x,
                y,
                width,
                height,
            })
        }
        None => None,
    };
    Ok((viewport, scissor))
}

/// `setScissorRect`'s rule: inside the attachments.
pub(super) fn check_scissor([x, y, w, h]: [u32; 4], [tw, th]: [u32; 2]) -> Result<(), String> {
    if u64::from(x) + u64::from(w) > u64::from(tw) || u64::from(y) + u64::from(h) > u64::from(th) {
        return Err(format!(
            "[{x}, {y}, {w}, {h}] reaches beyond the {tw}x{th} attachments"
        ));
    }
    Ok(())
}

/// `setViewport`'s rules as wgpu checks them: a size from 0 to
/// `maxTextureDimension2D`, a rectangle within twice that range on either
/// side of the origin (it may reach past the attachments: what falls
/// outside is clipped), and a depth range inside `[0, 1]`, not reversed.
pub(super) fn check_viewport(v: &super::file::ViewportDesc) -> Result<(), String> {
    let values = [v.x, v.y, v.width, v.height, v.min_depth, v.max_depth];
    if values.iter().any(|c| !c.is_finite()) {
        return Err(format!("every value must be finite, not {values:?}"));
    }
    let max = MAX_TEXTURE_DIMENSION_2D.max as f32;
    if !(0.0..=max).contains(&v.width) || !(0.0..=max).contains(&v.height) {
        return Err(format!(
            "width {} and height {} must be between 0 and {max} ({MAX_TEXTURE_DIMENSION_2D})",
            v.width, v.height
        ));
    }
    let range = 2.0 * max;
    if v.x < -range || v.y < -range || v.x + v.width > range - 1.0 || v.y + v.height > range - 1.0 {
        return Err(format!(
            "the rectangle [{}, {}] + [{}, {}] must lie within [-{range}, {}]",
            v.x,
            v.y,
            v.width,
            v.height,
            range - 1.0
        ));
    }
    if !(0.0..=1.0).contains(&v.min_depth)
        || !(0.0..=1.0).contains(&v.max_depth)
        || v.min_depth > v.max_depth
    {
        return Err(format!(
            "min-depth {} and max-depth {} must be in [0, 1], min-depth <= max-depth",
            v.min_depth, v.max_depth
        ));
    }
    Ok(())
}
