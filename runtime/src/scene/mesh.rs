//! Triangle meshes for scenes: generated shapes and Wavefront OBJ files,
//! as the interleaved vertex buffer and `u32` index buffer a draw binds.
//!
//! Conventions (those of WebGPU and glTF): a right-handed, y-up space;
//! indexed triangle lists whose front faces are counter-clockwise seen from
//! outside; texture coordinates with `(0, 0)` at the top-left of the image
//! (`v` grows downwards in the image); and tangents whose `w` is the
//! handedness of the tangent frame: the bitangent `cross(n, t.xyz) * t.w`
//! points along increasing `v` (`dP/dv`), so a normal map's green channel
//! follows the image's rows.
//!
//! The vertex layout ([`Mesh::vertex_layout`]) interleaves, in 48 bytes:
//!
//! | location | attribute | format | offset |
//! |---|---|---|---|
//! | 0 | position | `float32x3` | 0 |
//! | 1 | normal | `float32x3` | 12 |
//! | 2 | uv | `float32x2` | 24 |
//! | 3 | tangent | `float32x4` | 32 |

use std::f32::consts::{PI, TAU};
use std::path::Path;

use glam::{Vec2, Vec3};
use wgpu_types::{VertexAttribute, VertexFormat, VertexStepMode};

use crate::error::RuntimeError;
use crate::render::input_assembly::VertexBufferLayout;

/// Bytes of one interleaved vertex.
pub const VERTEX_STRIDE: u64 = 48;

/// An indexed triangle list with per-vertex attributes (all attribute
/// vectors have one entry per position).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Object-space positions.
    pub positions: Vec<[f32; 3]>,
    /// Unit normals.
    pub normals: Vec<[f32; 3]>,
    /// Texture coordinates, `(0, 0)` top-left.
    pub uvs: Vec<[f32; 2]>,
    /// Unit tangents along increasing `u`, orthogonal to the normal, and
    /// the handedness sign in `w` (see the module documentation).
    pub tangents: Vec<[f32; 4]>,
    /// Three indices per triangle.
    pub indices: Vec<u32>,
}

/// A `RuntimeError::Render` for a bad generator parameter.
fn bad(shape: &str, message: String) -> RuntimeError {
    RuntimeError::Render {
        message: format!("{shape} mesh: {message}"),
    }
}

/// Check that a size parameter is finite and positive.
fn positive(shape: &str, name: &str, value: f32) -> Result<(), RuntimeError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(bad(
            shape,
            format!("{name} must be finite and positive, got {value}"),
        ))
    }
}

/// Check that a count parameter is at least `min` and small enough that
/// the vertex count fits a `u32` index.
fn count(shape: &str, name: &str, value: u32, min: u32) -> Result<(), RuntimeError> {
    const MAX: u32 = 4096;
    if (min..=MAX).contains(&value) {
        Ok(())
    } else {
        Err(bad(
            shape,
            format!("{name} must be between {min} and {MAX}, got {value}"),
        ))
    }
}

/// A grid of `(a + 1) x (b + 1)` vertices within wgsim's limit on
/// generated meshes.
fn grid(shape: &str, a: u32, b: u32) -> Result<(), RuntimeError> {
    let n = (u64::from(a) + 1) * (u64::from(b) + 1);
    crate::limits::MAX_MESH_VERTICES
        .check(format!("its vertex count ({} x {})", a + 1, b + 1), n)
        .map_err(|e| bad(shape, e))
}

impl Mesh {
    /// An axis-aligned cube of edge `size` centred at the origin: 24
    /// vertices (4 per face, flat face normals), 12 triangles. On each
    /// face, `uv` covers `[0, 1]^2` with `u` to the right and `v` downwards
    /// as seen from outside with +y (or, on the top and bottom faces, -z
    /// and +z) up.
    pub fn cube(size: f32) -> Result<Mesh, RuntimeError> {
        positive("cube", "size", size)?;
        let h = size / 2.0;
        // (normal, right, up) with right x up = normal.
        let faces = [
            (Vec3::X, Vec3::NEG_Z, Vec3::Y),
            (Vec3::NEG_X, Vec3::Z, Vec3::Y),
            (Vec3::Y, Vec3::X, Vec3::NEG_Z),
            (Vec3::NEG_Y, Vec3::X, Vec3::Z),
            (Vec3::Z, Vec3::X, Vec3::Y),
            (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
        ];
        let mut mesh = Mesh::default();
        for (f, (n, right, up)) in faces.into_iter().enumerate() {
            for (x, y) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let p = (n + right * x + up * y) * h;
                mesh.push_vertex(p, n, Vec2::new((x + 1.0) / 2.0, (1.0 - y) / 2.0));
            }
            let b = 4 * f as u32;
            mesh.indices.extend([b, b + 1, b + 2, b, b + 2, b + 3]);
        }
        mesh.compute_tangents();
        Ok(mesh)
    }

    /// A UV sphere of `radius` centred at the origin, with `segments`
    /// columns around the y axis (at least 3) and `rings` rows from pole to
    /// pole (at least 2), smooth normals. `u` grows with the longitude
    /// (from +z towards +x), `v` from the north (+y) pole (0) to the south
    /// pole (1). The seam column and the pole rows are duplicated so each
    /// vertex has one `uv`; pole rows make one triangle per segment.
    pub fn sphere(radius: f32, segments: u32, rings: u32) -> Result<Mesh, RuntimeError> {
        positive("sphere", "radius", radius)?;
        count("sphere", "segments", segments, 3)?;
        count("sphere", "rings", rings, 2)?;
        grid("sphere", segments, rings)?;
        let mut mesh = Mesh::default();
        for i in 0..=rings {
            let theta = PI * i as f32 / rings as f32;
            let (sin_t, cos_t) = match i {
                0 => (0.0, 1.0),
                _ if i == rings => (0.0, -1.0),
                _ => theta.sin_cos(),
            };
            for j in 0..=segments {
                // The seam column repeats column 0's position exactly.
                let phi = TAU * (j % segments) as f32 / segments as f32;
                let (sin_p, cos_p) = phi.sin_cos();
                let n = Vec3::new(sin_t * sin_p, cos_t, sin_t * cos_p);
                let uv = Vec2::new(j as f32 / segments as f32, i as f32 / rings as f32);
                mesh.push_vertex(n * radius, n, uv);
            }
        }
        let row = segments + 1;
        for i in 0..rings {
            for j in 0..segments {
                let (tl, tr) = (i * row + j, i * row + j + 1);
                let (bl, br) = (tl + row, tr + row);
                if i != 0 {
                    mesh.indices.extend([tl, br, tr]);
                }
                if i != rings - 1 {
                    mesh.indices.extend([tl, bl, br]);
                }
            }
        }
        mesh.compute_tangents();
        Ok(mesh)
    }

    /// A square of edge `size` in the XZ plane centred at the origin,
    /// normal +y, split into `subdivisions` x `subdivisions` cells (at
    /// least 1). `u` grows along +x and `v` along +z (the image's top is at
    /// -z, seen from above).
    pub fn plane(size: f32, subdivisions: u32) -> Result<Mesh, RuntimeError> {
        positive("plane", "size", size)?;
        count("plane", "subdivisions", subdivisions, 1)?;
        grid("plane", subdivisions, subdivisions)?;
        let n = subdivisions;
        let mut mesh = Mesh::default();
        for i in 0..=n {
            for j in 0..=n {
                let uv = Vec2::new(j as f32 / n as f32, i as f32 / n as f32);
                let p = Vec3::new(uv.x - 0.5, 0.0, uv.y - 0.5) * size;
                mesh.push_vertex(p, Vec3::Y, uv);
            }
        }
        let row = n + 1;
        for i in 0..n {
            for j in 0..n {
                let (tl, tr) = (i * row + j, i * row + j + 1);
                let (bl, br) = (tl + row, tr + row);
                mesh.indices.extend([tl, bl, br, tl, br, tr]);
            }
        }
        mesh.compute_tangents();
        Ok(mesh)
    }

    /// A torus around the y axis: a tube of radius `minor` whose centre
    /// circle has radius `major` (`0 < minor < major`), with `segments`
    /// columns around the y axis and `sides` around the tube (at least 3
    /// each), smooth normals. `u` grows with the angle around y (from +z
    /// towards +x), `v` with the angle around the tube (from the outer
    /// equator upwards).
    pub fn torus(major: f32, minor: f32, segments: u32, sides: u32) -> Result<Mesh, RuntimeError> {
        positive("torus", "major radius", major)?;
        positive("torus", "minor radius", minor)?;
        if minor >= major {
            return Err(bad(
                "torus",
                format!("the minor radius ({minor}) must be less than the major one ({major})"),
            ));
        }
        count("torus", "segments", segments, 3)?;
        count("torus", "sides", sides, 3)?;
        grid("torus", segments, sides)?;
        let mut mesh = Mesh::default();
        for i in 0..=sides {
            let theta = TAU * (i % sides) as f32 / sides as f32;
            let (sin_t, cos_t) = theta.sin_cos();
            for j in 0..=segments {
                let phi = TAU * (j % segments) as f32 / segments as f32;
                let (sin_p, cos_p) = phi.sin_cos();
                let outward = Vec3::new(sin_p, 0.0, cos_p);
                let n = outward * cos_t + Vec3::Y * sin_t;
                let p = outward * major + n * minor;
                let uv = Vec2::new(j as f32 / segments as f32, i as f32 / sides as f32);
                mesh.push_vertex(p, n, uv);
            }
        }
        // Around y, then around the tube: d/dphi x d/dtheta points outwards.
        let row = segments + 1;
        for i in 0..sides {
            for j in 0..segments {
                let (a, b) = (i * row + j, i * row + j + 1);
                let (c, d) = (a + row, b + row);
                mesh.indices.extend([a, b, d, a, d, c]);
            }
        }
        mesh.compute_tangents();
        Ok(mesh)
    }

    /// The square from (-1, -1) to (1, 1) in the XY plane (a full-screen
    /// quad in clip space), normal +z, `uv` (0, 0) at the top-left (-1, 1)
    /// and (1, 1) at the bottom-right (1, -1), as WebGPU textures expect.
    pub fn quad() -> Mesh {
        let mut mesh = Mesh::default();
        for (x, y) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let uv = Vec2::new((x + 1.0) / 2.0, (1.0 - y) / 2.0);
            mesh.push_vertex(Vec3::new(x, y, 0.0), Vec3::Z, uv);
        }
        mesh.indices = vec![0, 1, 2, 0, 2, 3];
        mesh.compute_tangents();
        mesh
    }

    /// Load a Wavefront OBJ file: faces are triangulated, each distinct
    /// (position, uv, normal) combination becomes one vertex, and all the
    /// file's objects are merged into one mesh. OBJ texture coordinates
    /// have their origin at the bottom-left, so `v` is flipped to
    /// `1 - v`; a file without them gets `(0, 0)`. An object without
    /// normals gets smooth ones ([`Mesh::compute_normals`]), the file's
    /// normals are normalised; tangents are always
    /// computed ([`Mesh::compute_tangents`]). Materials are ignored.
    pub fn load_obj(path: &Path) -> Result<Mesh, RuntimeError> {
        let name = path.display();
        let error = |message: String| RuntimeError::Render {
            message: format!("{name}: {message}"),
        };
        let options = tobj::LoadOptions {
            triangulate: true,
            single_index: true,
            ignore_points: true,
            ignore_lines: true,
        };
        let (models, _materials) =
            tobj::load_obj(path, &options).map_err(|e| error(format!("cannot load OBJ: {e}")))?;
        let mut mesh = Mesh::default();
        // Vertices of objects without normals in the file.
        let mut computed = Vec::new();
        for model in &models {
            let m = &model.mesh;
            let base = mesh.positions.len() as u32;
            let count = m.positions.len() / 3;
            mesh.positions
                .extend(m.positions.chunks_exact(3).map(|p| [p[0], p[1], p[2]]));
            let has_normals = m.normals.len() == m.positions.len();
            if has_normals {
                mesh.normals.extend(
                    m.normals
                        .chunks_exact(3)
                        .map(|n| Vec3::new(n[0], n[1], n[2]).normalize_or(Vec3::Y).to_array()),
                );
            } else {
                mesh.normals.extend((0..count).map(|_| [0.0; 3]));
            }
            computed.extend((0..count).map(|_| !has_normals));
            if m.texcoords.len() == 2 * count {
                mesh.uvs
                    .extend(m.texcoords.chunks_exact(2).map(|t| [t[0], 1.0 - t[1]]));
            } else {
                mesh.uvs.extend((0..count).map(|_| [0.0; 2]));
            }
            for &index in &m.indices {
                if index as usize >= count {
                    return Err(error(format!(
                        "object `{}` has vertex index {index} but only {count} vertices",
                        model.name
                    )));
                }
                mesh.indices.push(base + index);
            }
        }
        if mesh.indices.is_empty() {
            return Err(error("the file has no faces".into()));
        }
        if computed.contains(&true) {
            let from_file = mesh.normals.clone();
            mesh.compute_normals();
            for ((n, file), computed) in mesh.normals.iter_mut().zip(from_file).zip(computed) {
                if !computed {
                    *n = file;
                }
            }
        }
        mesh.compute_tangents();
        Ok(mesh)
    }

    /// Smooth normals: each vertex gets the normalised sum of the
    /// (area-weighted) normals of the triangles using it; a vertex of no
    /// or only degenerate triangles gets +y.
    pub fn compute_normals(&mut self) {
        let mut sums = vec![Vec3::ZERO; self.positions.len()];
        for t in self.triangles() {
            let [a, b, c] = t.map(|i| Vec3::from(self.positions[i]));
            // Twice the area times the unit normal.
            let n = (b - a).cross(c - a);
            for i in t {
                sums[i] += n;
            }
        }
        self.normals = sums
            .into_iter()
            .map(|n| n.normalize_or(Vec3::Y).into())
            .collect();
    }

    /// Tangents from the texture coordinates (Lengyel's method, the
    /// per-triangle accumulation MikkTSpace refines): each triangle's
    /// `dP/du` and `dP/dv` are summed into its vertices, then the tangent is
    /// `dP/du` made orthogonal to the normal (Gram-Schmidt) and normalised,
    /// and `w` is the sign of `dot(cross(n, t), dP/dv)`. A vertex without a
    /// usable `uv` gradient gets some unit vector orthogonal to its normal
    /// and `w = 1`. Missing normals or uvs count as +y and (0, 0).
    pub fn compute_tangents(&mut self) {
        let n = self.positions.len();
        self.normals.resize(n, [0.0, 1.0, 0.0]);
        self.uvs.resize(n, [0.0; 2]);
        let mut du = vec![Vec3::ZERO; n];
        let mut dv = vec![Vec3::ZERO; n];
        for t in self.triangles() {
            let [p0, p1, p2] = t.map(|i| Vec3::from(self.positions[i]));
            let [w0, w1, w2] = t.map(|i| Vec2::from(self.uvs[i]));
            let (e1, e2) = (p1 - p0, p2 - p0);
            let (s1, s2) = (w1 - w0, w2 - w0);
            let det = s1.x * s2.y - s2.x * s1.y;
            if det.abs() <= f32::EPSILON * s1.length() * s2.length() || !det.is_finite() {
                continue;
            }
            let r = 1.0 / det;
            let dpdu = (e1 * s2.y - e2 * s1.y) * r;
            let dpdv = (e2 * s1.x - e1 * s2.x) * r;
            for i in t {
                du[i] += dpdu;
                dv[i] += dpdv;
            }
        }
        self.tangents = (0..n)
            .map(|i| {
                let normal = Vec3::from(self.normals[i]).normalize_or(Vec3::Y);
                let t = (du[i] - normal * normal.dot(du[i])).normalize_or_zero();
                if t == Vec3::ZERO {
                    return normal.any_orthonormal_vector().extend(1.0).into();
                }
                let w = if normal.cross(t).dot(dv[i]) < 0.0 {
                    -1.0
                } else {
                    1.0
                };
                t.extend(w).into()
            })
            .collect();
    }

    /// The interleaved vertex buffer of [`Mesh::vertex_layout`], little
    /// endian. A vertex whose normal, uv or tangent is missing gets +y,
    /// (0, 0) or (1, 0, 0, 1).
    pub fn vertex_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.positions.len() * VERTEX_STRIDE as usize);
        for (i, p) in self.positions.iter().enumerate() {
            let n = self.normals.get(i).copied().unwrap_or([0.0, 1.0, 0.0]);
            let uv = self.uvs.get(i).copied().unwrap_or([0.0; 2]);
            let t = self
                .tangents
                .get(i)
                .copied()
                .unwrap_or([1.0, 0.0, 0.0, 1.0]);
            for x in p.iter().chain(&n).chain(&uv).chain(&t) {
                out.extend(x.to_le_bytes());
            }
        }
        out
    }

    /// The layout of [`Mesh::vertex_bytes`]: one per-vertex buffer of
    /// stride 48 with position, normal, uv and tangent at locations 0 to 3.
    pub fn vertex_layout() -> VertexBufferLayout {
        let attribute = |format, offset, shader_location| VertexAttribute {
            format,
            offset,
            shader_location,
        };
        VertexBufferLayout {
            array_stride: VERTEX_STRIDE,
            step_mode: VertexStepMode::Vertex,
            attributes: vec![
                attribute(VertexFormat::Float32x3, 0, 0),
                attribute(VertexFormat::Float32x3, 12, 1),
                attribute(VertexFormat::Float32x2, 24, 2),
                attribute(VertexFormat::Float32x4, 32, 3),
            ],
        }
    }

    /// The index buffer: `u32` little endian (`IndexFormat::Uint32`).
    pub fn index_bytes(&self) -> Vec<u8> {
        self.indices.iter().flat_map(|i| i.to_le_bytes()).collect()
    }

    /// The number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Append a vertex (its tangent comes from [`Mesh::compute_tangents`]).
    fn push_vertex(&mut self, position: Vec3, normal: Vec3, uv: Vec2) {
        self.positions.push(position.into());
        self.normals.push(normal.into());
        self.uvs.push(uv.into());
    }

    /// The triangles whose three indices are in range.
    fn triangles(&self) -> impl Iterator<Item = [usize; 3]> + '_ {
        let n = self.positions.len();
        self.indices
            .chunks_exact(3)
            .map(|t| [t[0] as usize, t[1] as usize, t[2] as usize])
            .filter(move |t| t.iter().all(|&i| i < n))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn v(a: [f32; 3]) -> Vec3 {
        Vec3::from(a)
    }

    /// The triangles as position triples.
    fn triangles(mesh: &Mesh) -> Vec<[Vec3; 3]> {
        mesh.indices
            .chunks_exact(3)
            .map(|t| [0, 1, 2].map(|k| v(mesh.positions[t[k] as usize])))
            .collect()
    }

    /// Indices in range, a whole number of triangles, one attribute of each
    /// kind per vertex, uvs in [0, 1].
    fn check_basics(mesh: &Mesh) {
        let n = mesh.positions.len();
        assert_eq!(mesh.indices.len() % 3, 0);
        assert!(mesh.indices.iter().all(|&i| (i as usize) < n));
        assert_eq!(mesh.normals.len(), n);
        assert_eq!(mesh.uvs.len(), n);
        assert_eq!(mesh.tangents.len(), n);
        for uv in &mesh.uvs {
            assert!(
                (0.0..=1.0).contains(&uv[0]) && (0.0..=1.0).contains(&uv[1]),
                "{uv:?}"
            );
        }
        for (normal, t) in mesh.normals.iter().zip(&mesh.tangents) {
            let (normal, t3) = (v(*normal), Vec3::new(t[0], t[1], t[2]));
            assert!((normal.length() - 1.0).abs() < 1e-5, "{normal}");
            assert!((t3.length() - 1.0).abs() < 1e-5, "{t:?}");
            assert!(normal.dot(t3).abs() < 1e-5, "{normal} {t:?}");
            assert!(t[3] == 1.0 || t[3] == -1.0, "{t:?}");
        }
    }

    /// Every triangle faces the way its vertices' normals point (so the
    /// winding is counter-clockwise seen from the side the normals point
    /// to), and each vertex's tangent frame follows the triangle's uv
    /// gradient: `t` along `dP/du`, `cross(n, t) * w` along `dP/dv`.
    fn check_winding_and_tangents(mesh: &Mesh) {
        for t in mesh.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| t[k] as usize);
            let (p0, p1, p2) = (
                v(mesh.positions[a]),
                v(mesh.positions[b]),
                v(mesh.positions[c]),
            );
            let face = (p1 - p0).cross(p2 - p0);
            assert!(face.length() > 0.0, "degenerate triangle {t:?}");
            let [w0, w1, w2] = [a, b, c].map(|i| Vec2::from(mesh.uvs[i]));
            // Solve e1 = s1.x dpdu + s1.y dpdv, e2 = s2.x dpdu + s2.y dpdv.
            let (e1, e2, s1, s2) = (p1 - p0, p2 - p0, w1 - w0, w2 - w0);
            let det = s1.x * s2.y - s1.y * s2.x;
            for i in [a, b, c] {
                let n = v(mesh.normals[i]);
                assert!(
                    n.dot(face) > 0.0,
                    "triangle {t:?} faces away from its normals"
                );
                if det.abs() > 1e-9 {
                    let dpdu = (e1 * s2.y - e2 * s1.y) / det;
                    let dpdv = (e2 * s1.x - e1 * s2.x) / det;
                    let tan = &mesh.tangents[i];
                    let t3 = Vec3::new(tan[0], tan[1], tan[2]);
                    assert!(
                        t3.dot(dpdu) > 0.0,
                        "vertex {i}: tangent {tan:?} vs dP/du {dpdu}"
                    );
                    let bitangent = n.cross(t3) * tan[3];
                    assert!(
                        bitangent.dot(dpdv) > 0.0,
                        "vertex {i}: bitangent {bitangent} vs dP/dv {dpdv}"
                    );
                }
            }
        }
    }

    /// Closed and consistently oriented: after welding equal positions,
    /// every directed edge appears once and its reverse once.
    fn check_closed(mesh: &Mesh) {
        let key = |p: [f32; 3]| p.map(|x| (x * 1e4).round() as i64);
        let mut ids: HashMap<[i64; 3], usize> = HashMap::new();
        let welded: Vec<usize> = mesh
            .positions
            .iter()
            .map(|&p| {
                let next = ids.len();
                *ids.entry(key(p)).or_insert(next)
            })
            .collect();
        let mut edges: HashMap<(usize, usize), u32> = HashMap::new();
        for t in mesh.indices.chunks_exact(3) {
            let w = [0, 1, 2].map(|k| welded[t[k] as usize]);
            assert!(
                w[0] != w[1] && w[1] != w[2] && w[0] != w[2],
                "collapsed triangle {t:?}"
            );
            for k in 0..3 {
                *edges.entry((w[k], w[(k + 1) % 3])).or_default() += 1;
            }
        }
        for (&(a, b), &count) in &edges {
            assert_eq!(count, 1, "edge {a}->{b} used {count} times");
            assert_eq!(
                edges.get(&(b, a)),
                Some(&1),
                "edge {a}->{b} has no opposite"
            );
        }
    }

    /// Signed volume (divergence theorem): positive for outward winding.
    fn volume(mesh: &Mesh) -> f64 {
        triangles(mesh)
            .iter()
            .map(|[a, b, c]| f64::from(a.dot(b.cross(*c))) / 6.0)
            .sum()
    }

    #[test]
    fn cube() {
        let mesh = Mesh::cube(2.0).unwrap();
        assert_eq!((mesh.positions.len(), mesh.indices.len()), (24, 36));
        check_basics(&mesh);
        check_winding_and_tangents(&mesh);
        check_closed(&mesh);
        assert!((volume(&mesh) - 8.0).abs() < 1e-5);
        for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
            // Flat normals: an axis, and the position's coordinate along it is 1.
            let n = v(*n);
            assert_eq!(n.abs().max_element(), 1.0);
            assert_eq!(n.dot(v(*p)), 1.0);
            assert!(p.iter().all(|x| x.abs() == 1.0));
        }
        // The +z face seen from +z: uv (0, 0) at the top-left (-1, 1),
        // tangent +x, bitangent (increasing v) -y, so w = -1.
        let i = mesh
            .positions
            .iter()
            .zip(&mesh.normals)
            .position(|(p, n)| *p == [-1.0, 1.0, 1.0] && *n == [0.0, 0.0, 1.0])
            .unwrap();
        assert_eq!(mesh.uvs[i], [0.0, 0.0]);
        assert_eq!(mesh.tangents[i], [1.0, 0.0, 0.0, -1.0]);
    }

    #[test]
    fn sphere() {
        let (segments, rings) = (24, 12);
        let mesh = Mesh::sphere(1.5, segments, rings).unwrap();
        assert_eq!(mesh.positions.len() as u32, (segments + 1) * (rings + 1));
        assert_eq!(mesh.indices.len() as u32, 3 * 2 * segments * (rings - 1));
        check_basics(&mesh);
        check_winding_and_tangents(&mesh);
        check_closed(&mesh);
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 1.5f64.powi(3);
        let vol = volume(&mesh);
        assert!(vol > 0.95 * exact && vol < exact, "{vol} vs {exact}");
        for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
            assert!((v(*p).length() - 1.5).abs() < 1e-5);
            assert!((v(*p) / 1.5 - v(*n)).length() < 1e-5, "{p:?} {n:?}");
        }
        // The poles.
        assert_eq!(mesh.positions[0], [0.0, 1.5, 0.0]);
        assert_eq!(*mesh.positions.last().unwrap(), [0.0, -1.5, 0.0]);
        assert_eq!(mesh.uvs[0], [0.0, 0.0]);
        assert_eq!(*mesh.uvs.last().unwrap(), [1.0, 1.0]);
    }

    #[test]
    fn torus() {
        let (segments, sides) = (32, 16);
        let mesh = Mesh::torus(2.0, 0.5, segments, sides).unwrap();
        assert_eq!(mesh.positions.len() as u32, (segments + 1) * (sides + 1));
        assert_eq!(mesh.indices.len() as u32, 6 * segments * sides);
        check_basics(&mesh);
        check_winding_and_tangents(&mesh);
        check_closed(&mesh);
        let exact = 2.0 * std::f64::consts::PI.powi(2) * 2.0 * 0.25;
        let vol = volume(&mesh);
        // Inscribed polygons: about cos-factor 0.974 (16 sides) x 0.994 (32 segments).
        assert!(vol > 0.95 * exact && vol < exact, "{vol} vs {exact}");
        for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
            let p = v(*p);
            let centre = Vec3::new(p.x, 0.0, p.z).normalize() * 2.0;
            assert!(((p - centre) / 0.5 - v(*n)).length() < 1e-5, "{p} {n:?}");
        }
    }

    #[test]
    fn plane() {
        let mesh = Mesh::plane(4.0, 3).unwrap();
        assert_eq!((mesh.positions.len(), mesh.indices.len()), (16, 54));
        check_basics(&mesh);
        check_winding_and_tangents(&mesh);
        for ((p, n), t) in mesh.positions.iter().zip(&mesh.normals).zip(&mesh.tangents) {
            assert_eq!(p[1], 0.0);
            assert!(p[0].abs() <= 2.0 && p[2].abs() <= 2.0);
            assert_eq!(*n, [0.0, 1.0, 0.0]);
            // u along +x, v along +z = cross(+y, +x) * -1.
            assert!((v([t[0], t[1], t[2]]) - Vec3::X).length() < 1e-6 && t[3] == -1.0);
        }
        let area: f32 = triangles(&mesh)
            .iter()
            .map(|[a, b, c]| (*b - *a).cross(*c - *a).y / 2.0)
            .sum();
        assert!((area - 16.0).abs() < 1e-4, "{area}");
        assert_eq!(mesh.positions[0], [-2.0, 0.0, -2.0]);
        assert_eq!(mesh.uvs[0], [0.0, 0.0]);
    }

    #[test]
    fn quad() {
        let mesh = Mesh::quad();
        check_basics(&mesh);
        check_winding_and_tangents(&mesh);
        let uv_of = |p: [f32; 3]| mesh.uvs[mesh.positions.iter().position(|q| *q == p).unwrap()];
        assert_eq!(uv_of([-1.0, 1.0, 0.0]), [0.0, 0.0]);
        assert_eq!(uv_of([1.0, 1.0, 0.0]), [1.0, 0.0]);
        assert_eq!(uv_of([1.0, -1.0, 0.0]), [1.0, 1.0]);
        assert_eq!(uv_of([-1.0, -1.0, 0.0]), [0.0, 1.0]);
        assert!(mesh.normals.iter().all(|n| *n == [0.0, 0.0, 1.0]));
        assert!(mesh.tangents.iter().all(|t| *t == [1.0, 0.0, 0.0, -1.0]));
    }

    #[test]
    fn nonsensical_parameters_are_errors() {
        let err = |r: Result<Mesh, RuntimeError>| match r {
            Err(RuntimeError::Render { message }) => message,
            other => panic!("expected an error, got {other:?}"),
        };
        assert!(err(Mesh::cube(0.0)).contains("size"));
        assert!(err(Mesh::cube(-1.0)).contains("cube"));
        assert!(err(Mesh::cube(f32::NAN)).contains("NaN"));
        assert!(err(Mesh::cube(f32::INFINITY)).contains("finite"));
        assert!(err(Mesh::sphere(1.0, 2, 8)).contains("segments"));
        assert!(err(Mesh::sphere(1.0, 0, 8)).contains("segments"));
        assert!(err(Mesh::sphere(1.0, 8, 1)).contains("rings"));
        assert!(err(Mesh::sphere(-1.0, 8, 8)).contains("radius"));
        assert!(err(Mesh::plane(1.0, 0)).contains("subdivisions"));
        assert!(err(Mesh::plane(f32::NAN, 1)).contains("plane"));
        assert!(err(Mesh::torus(1.0, 1.0, 8, 8)).contains("less than"));
        assert!(err(Mesh::torus(1.0, 0.0, 8, 8)).contains("minor"));
        assert!(err(Mesh::torus(1.0, 0.5, 2, 8)).contains("segments"));
        assert!(err(Mesh::torus(1.0, 0.5, 8, 0)).contains("sides"));
        assert!(err(Mesh::sphere(1.0, 100_000, 8)).contains("between"));
    }

    #[test]
    fn vertex_and_index_bytes_follow_the_layout() {
        use crate::render::input_assembly::decode;
        let mesh = Mesh::sphere(1.0, 5, 3).unwrap();
        let bytes = mesh.vertex_bytes();
        let layout = Mesh::vertex_layout();
        assert_eq!(layout.array_stride, 48);
        assert_eq!(bytes.len(), 48 * mesh.positions.len());
        let locations: Vec<u32> = layout
            .attributes
            .iter()
            .map(|a| a.shader_location)
            .collect();
        assert_eq!(locations, [0, 1, 2, 3]);
        for i in 0..mesh.positions.len() {
            let read = |a: usize| {
                let attr = &layout.attributes[a];
                let start = 48 * i + attr.offset as usize;
                decode(attr.format, &bytes[start..])
                    .unwrap()
                    .map(f32::from_bits)
            };
            let p = mesh.positions[i];
            assert_eq!(read(0), [p[0], p[1], p[2], 1.0]);
            let n = mesh.normals[i];
            assert_eq!(read(1), [n[0], n[1], n[2], 1.0]);
            let uv = mesh.uvs[i];
            assert_eq!(read(2), [uv[0], uv[1], 0.0, 1.0]);
            assert_eq!(read(3), mesh.tangents[i]);
        }
        let ib = mesh.index_bytes();
        assert_eq!(ib.len(), 4 * mesh.indices.len());
        assert_eq!(ib[4..8], mesh.indices[1].to_le_bytes());
    }

    /// A file under the temp dir with a name unique to this process.
    fn temp_file(name: &str, contents: &str) -> std::path::PathBuf {
        let path = std::env::temp_dir().join(format!("wgsim-mesh-{}-{name}", std::process::id()));
        std::fs::write(&path, contents).unwrap();
        path
    }

    #[test]
    fn obj_with_normals_and_uvs() {
        let path = temp_file(
            "quad.obj",
            "# a unit square\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
             vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 2\n\
             f 1/1/1 2/2/1 3/3/1 4/4/1\n",
        );
        let mesh = Mesh::load_obj(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!((mesh.positions.len(), mesh.indices.len()), (4, 6));
        check_basics(&mesh);
        check_winding_and_tangents(&mesh);
        for i in 0..4 {
            let p = mesh.positions[i];
            // OBJ's v = y here; flipped to the top-left convention.
            assert_eq!(mesh.uvs[i], [p[0], 1.0 - p[1]]);
            assert_eq!(mesh.normals[i], [0.0, 0.0, 1.0]);
            assert_eq!(mesh.tangents[i], [1.0, 0.0, 0.0, -1.0]);
        }
    }

    #[test]
    fn obj_without_normals_gets_smooth_outward_ones() {
        // A tetrahedron wound outwards, with no normals and no uvs.
        let path = temp_file(
            "tetra.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n\
             o tetra\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
        );
        let mesh = Mesh::load_obj(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!((mesh.positions.len(), mesh.indices.len()), (4, 12));
        check_basics(&mesh);
        check_closed(&mesh);
        assert!((volume(&mesh) - 1.0 / 6.0).abs() < 1e-6);
        let centroid = Vec3::splat(0.25);
        for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
            assert!(v(*n).dot(v(*p) - centroid) > 0.0, "{p:?} {n:?}");
        }
        // The origin's normal: the sum of the three axis-aligned faces'
        // (equal areas) normals, -(1, 1, 1) / sqrt(3).
        let origin = mesh.positions.iter().position(|p| *p == [0.0; 3]).unwrap();
        let expected = Vec3::splat(-1.0 / 3f32.sqrt());
        assert!((v(mesh.normals[origin]) - expected).length() < 1e-6);
    }

    #[test]
    fn obj_objects_with_and_without_normals() {
        // Object a has (tilted, unnormalised) normals; object b none.
        let path = temp_file(
            "mixed.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 3 4\n\
             o a\nf 1//1 2//1 3//1\n\
             v 0 0 1\nv 0 1 1\nv 1 0 1\n\
             o b\nf 4 5 6\n",
        );
        let mesh = Mesh::load_obj(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!((mesh.positions.len(), mesh.indices.len()), (6, 6));
        check_basics(&mesh);
        for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
            let expected = if p[2] == 0.0 {
                [0.0, 0.6, 0.8]
            } else {
                [0.0, 0.0, -1.0]
            };
            assert!((v(*n) - v(expected)).length() < 1e-6, "{p:?} {n:?}");
        }
    }

    #[test]
    fn obj_errors_name_the_file() {
        let missing =
            std::env::temp_dir().join(format!("wgsim-mesh-{}-missing.obj", std::process::id()));
        let message = format!("{}", Mesh::load_obj(&missing).unwrap_err());
        assert!(message.contains("missing.obj"), "{message}");
        let path = temp_file("empty.obj", "v 0 0 0\nv 1 0 0\n");
        let message = format!("{}", Mesh::load_obj(&path).unwrap_err());
        std::fs::remove_file(&path).unwrap();
        assert!(
            message.contains("empty.obj") && message.contains("no faces"),
            "{message}"
        );
        let path = temp_file("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
        let result = Mesh::load_obj(&path);
        std::fs::remove_file(&path).unwrap();
        let message = format!("{}", result.unwrap_err());
        assert!(message.contains("bad.obj"), "{message}");
    }
}
