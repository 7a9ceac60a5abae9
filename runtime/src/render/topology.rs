//! Index buffers, primitive restart and primitive topologies: the draw's
//! vertex sequence and how its positions group into points, lines and
//! triangles (WebGPU "Primitive Assembly",
//! <https://www.w3.org/TR/webgpu/#primitive-assembly>, and `drawIndexed`;
//! Vulkan "Drawing Commands" and "Primitive Topologies").
//!
//! [`index_sequence`] turns an indexed draw's index buffer range into its
//! [`VertexSequence`] (`None` marks a restart); a non-indexed draw's
//! sequence is a range, never materialised. [`PrimitiveAssembler`] (or
//! [`assemble`], [`sequential`]) groups positions of the sequence into
//! [`Primitive`]s, provoking vertex first. Vertex indices are what the
//! vertex shader sees; positions are what primitives are made of.

use super::vertex_format::little_endian;
use crate::error::RuntimeError;
use std::ops::Range;
use wgpu_types::{IndexFormat, PrimitiveTopology};

/// A `RuntimeError::Render` with `message`.
fn render_error(message: String) -> RuntimeError {
    RuntimeError::Render { message }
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

    fn message(e: RuntimeError) -> String {
        match e {
            RuntimeError::Render { message } => message,
            other => panic!("expected a render error, got {other:?}"),
        }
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
