//! Buffer contents of scene files: a list of typed fields laid out with
//! WGSL's rules for a struct of those members (WGSL "Memory Layout":
//! `AlignOf` and `SizeOf` of each type, offsets rounded up to the member's
//! alignment, the struct's size rounded up to its largest alignment), so a
//! scene lists the members of the shader's struct in order and gets the
//! bytes the shader expects in both uniform and storage buffers.
//!
//! ```toml
//! [buffers.object]
//! fields = [
//!     { mat4 = { mvp = { camera = "main", model = [{ rotate = { axis = [0, 1, 0], degrees = 30 } }] } } },
//!     { mat4 = { normal = [{ rotate = { axis = [0, 1, 0], degrees = 30 } }] } },
//!     { vec3 = [1.0, 0.5, 0.2] },
//!     { f32 = 32.0 },
//! ]
//! ```

use super::transform::{model_matrix, normal_matrix, Camera, Transform};
use glam::Mat4;
use serde::Deserialize;
use std::collections::BTreeMap;

/// One member of a buffer's struct, by its WGSL type.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum Field {
    F32(f32),
    U32(u32),
    I32(i32),
    Vec2([f32; 2]),
    Vec3([f32; 3]),
    Vec4([f32; 4]),
    Vec4u([u32; 4]),
    Vec4i([i32; 4]),
    /// A `mat3x3<f32>` (three columns of `vec3`, each padded to 16 bytes).
    Mat3(Matrix),
    /// A `mat4x4<f32>`.
    Mat4(Matrix),
    /// A camera's world-space eye position as a `vec3<f32>`.
    CameraPosition(String),
    /// An `array<f32, N>`.
    ArrayF32(Vec<f32>),
    /// An `array<u32, N>`.
    ArrayU32(Vec<u32>),
    /// An `array<vec4<f32>, N>`.
    ArrayVec4(Vec<[f32; 4]>),
    /// A value of the frame being rendered (`--frames`): `"index"` (a
    /// `u32` from 0) or `"time"` (an `f32`, index times `frame-time`).
    Frame(FrameValue),
}

/// What a [`Field::Frame`] holds.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum FrameValue {
    Index,
    Time,
}

impl Field {
    /// Whether the field changes from frame to frame.
    pub fn per_frame(&self) -> bool {
        matches!(self, Field::Frame(_))
    }
}

/// Where a matrix comes from.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum Matrix {
    /// Written out: four columns (a `mat3` uses the upper-left 3x3).
    Columns([[f32; 4]; 4]),
    /// A model transform.
    Model(ModelRef),
    /// The normal matrix (inverse transpose) of a model transform.
    Normal(ModelRef),
    /// A camera's world-to-view matrix.
    View(String),
    /// A camera's view-to-clip matrix.
    Projection(String),
    /// A camera's world-to-clip matrix.
    ViewProjection(String),
    /// The inverse of a camera's world-to-clip matrix (clip to world, for
    /// sky boxes and screen-space reconstruction).
    InverseViewProjection(String),
    /// `projection * view * model`.
    Mvp {
        camera: String,
        #[serde(default)]
        model: ModelRef,
    },
}

/// A model transform: steps written out, or the name of one of the
/// scene's `[transforms]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum ModelRef {
    Named(String),
    Steps(Vec<Transform>),
}

impl Default for ModelRef {
    fn default() -> Self {
        ModelRef::Steps(Vec::new())
    }
}

/// What a buffer's fields can refer to.
pub struct Context<'a> {
    pub cameras: &'a BTreeMap<String, Camera>,
    /// Named model transforms.
    pub transforms: &'a BTreeMap<String, Vec<Transform>>,
    /// Width over height of the output, for cameras without their own.
    pub aspect: f32,
    /// The frame (from 0) and the seconds between frames.
    pub frame: u32,
    pub frame_time: f32,
}

impl Context<'_> {
    fn camera(&self, name: &str) -> Result<&Camera, String> {
        self.cameras.get(name).ok_or_else(|| {
            let known: Vec<&str> = self.cameras.keys().map(|k| k.as_str()).collect();
            format!("no camera named `{name}` (cameras: {known:?})")
        })
    }

    fn model(&self, m: &ModelRef) -> Result<Mat4, String> {
        match m {
            ModelRef::Steps(steps) => model_matrix(steps),
            ModelRef::Named(name) => {
                let steps = self.transforms.get(name).ok_or_else(|| {
                    let known: Vec<&str> = self.transforms.keys().map(|k| k.as_str()).collect();
                    format!("no transform named `{name}` (transforms: {known:?})")
                })?;
                model_matrix(steps)
            }
        }
    }

    fn matrix(&self, m: &Matrix) -> Result<Mat4, String> {
        let named = |name: &str, what: &str, r: Result<Mat4, String>| {
            r.map_err(|e| format!("camera `{name}` ({what}): {e}"))
        };
        match m {
            Matrix::Columns(c) => Ok(Mat4::from_cols_array_2d(c)),
            Matrix::Model(m) => self.model(m),
            Matrix::Normal(m) => normal_matrix(self.model(m)?),
            Matrix::View(c) => named(c, "view", self.camera(c)?.view()),
            Matrix::Projection(c) => {
                named(c, "projection", self.camera(c)?.projection(self.aspect))
            }
            Matrix::ViewProjection(c) => named(
                c,
                "view-projection",
                self.camera(c)?.view_projection(self.aspect),
            ),
            Matrix::InverseViewProjection(c) => {
                let vp = named(
                    c,
                    "view-projection",
                    self.camera(c)?.view_projection(self.aspect),
                )?;
                if vp.determinant().abs() < 1e-30 {
                    return Err(format!("camera `{c}`: its view-projection has no inverse"));
                }
                Ok(vp.inverse())
            }
            Matrix::Mvp { camera, model } => {
                let vp = named(
                    camera,
                    "view-projection",
                    self.camera(camera)?.view_projection(self.aspect),
                )?;
                Ok(vp * self.model(model)?)
            }
        }
    }
}

/// WGSL `AlignOf` and `SizeOf` of a field's type.
fn align_size(field: &Field) -> (usize, usize) {
    match field {
        Field::F32(_) | Field::U32(_) | Field::I32(_) | Field::Frame(_) => (4, 4),
        Field::Vec2(_) => (8, 8),
        Field::Vec3(_) | Field::CameraPosition(_) => (16, 12),
        Field::Vec4(_) | Field::Vec4u(_) | Field::Vec4i(_) => (16, 16),
        Field::Mat3(_) => (16, 48),
        Field::Mat4(_) => (16, 64),
        Field::ArrayF32(v) => (4, 4 * v.len()),
        Field::ArrayU32(v) => (4, 4 * v.len()),
        Field::ArrayVec4(v) => (16, 16 * v.len()),
    }
}

/// The bytes of a struct with `fields` as its members, in order.
pub fn pack(fields: &[Field], ctx: &Context) -> Result<Vec<u8>, String> {
    let mut out: Vec<u8> = Vec::new();
    let mut max_align = 4;
    let words = |out: &mut Vec<u8>, w: &[u32]| {
        for x in w {
            out.extend_from_slice(&x.to_le_bytes());
        }
    };
    for (i, field) in fields.iter().enumerate() {
        let (align, _) = align_size(field);
        max_align = max_align.max(align);
        out.resize(out.len().next_multiple_of(align), 0);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<u32>>();
        match field {
            Field::F32(x) => words(&mut out, &[x.to_bits()]),
            Field::U32(x) => words(&mut out, &[*x]),
            Field::I32(x) => words(&mut out, &[*x as u32]),
            Field::Vec2(v) => words(&mut out, &bits(v)),
            Field::Vec3(v) => words(&mut out, &bits(v)),
            Field::Vec4(v) => words(&mut out, &bits(v)),
            Field::Vec4u(v) => words(&mut out, v),
            Field::Vec4i(v) => words(&mut out, &v.map(|x| x as u32)),
            Field::CameraPosition(c) => words(
                &mut out,
                &bits(&ctx.camera(c).map_err(|e| format!("field {i}: {e}"))?.eye),
            ),
            Field::Mat3(m) | Field::Mat4(m) => {
                let m = ctx.matrix(m).map_err(|e| format!("field {i}: {e}"))?;
                let cols = m.to_cols_array_2d();
                if matches!(field, Field::Mat3(_)) {
                    for c in &cols[..3] {
                        words(&mut out, &bits(&[c[0], c[1], c[2], 0.0]));
                    }
                } else {
                    for c in &cols {
                        words(&mut out, &bits(c));
                    }
                }
            }
            Field::ArrayF32(v) => words(&mut out, &bits(v)),
            Field::ArrayU32(v) => words(&mut out, v),
            Field::Frame(FrameValue::Index) => words(&mut out, &[ctx.frame]),
            Field::Frame(FrameValue::Time) => {
                words(&mut out, &[(ctx.frame as f32 * ctx.frame_time).to_bits()])
            }
            Field::ArrayVec4(v) => {
                for x in v {
                    words(&mut out, &bits(x));
                }
            }
        }
    }
    out.resize(out.len().next_multiple_of(max_align), 0);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ctx() -> (BTreeMap<String, Camera>, f32) {
        let mut cams = BTreeMap::new();
        cams.insert(
            "main".to_string(),
            Camera {
                eye: [1.0, 2.0, 3.0],
                target: [0.0; 3],
                up: [0.0, 1.0, 0.0],
                fov_y: Some(60.0),
                ortho: None,
                near: 0.1,
                far: 10.0,
                aspect: None,
            },
        );
        (cams, 1.5)
    }

    fn f32_at(bytes: &[u8], offset: usize) -> f32 {
        f32::from_le_bytes(bytes[offset..offset + 4].try_into().unwrap())
    }

    #[test]
    fn frame_fields_hold_the_frame_index_and_time() {
        let (cams, aspect) = ctx();
        let t = BTreeMap::new();
        let c = Context {
            cameras: &cams,
            transforms: &t,
            aspect,
            frame: 3,
            frame_time: 0.25,
        };
        let fields = [
            Field::Frame(FrameValue::Index),
            Field::Vec2([1.0, 2.0]),
            Field::Frame(FrameValue::Time),
        ];
        let bytes = pack(&fields, &c).unwrap();
        // u32 at 0, vec2 at 8, f32 at 16; size 24 (align 8).
        assert_eq!(bytes.len(), 24);
        assert_eq!(u32::from_le_bytes(bytes[0..4].try_into().unwrap()), 3);
        assert_eq!(f32_at(&bytes, 16), 0.75);
        assert!(fields[0].per_frame() && !fields[1].per_frame());
    }

    #[test]
    fn layout_follows_wgsl_alignment() {
        let (cams, aspect) = ctx();
        let t = BTreeMap::new();
        let c = Context {
            cameras: &cams,
            transforms: &t,
            aspect,
            frame: 0,
            frame_time: 0.0,
        };
        // struct { a: f32, b: vec3<f32>, c: f32, d: vec2<f32>, e: mat3x3<f32> }
        // offsets 0, 16, 28, 32, 48; size 96 (align 16).
        let bytes = pack(
            &[
                Field::F32(1.0),
                Field::Vec3([2.0, 3.0, 4.0]),
                Field::F32(5.0),
                Field::Vec2([6.0, 7.0]),
                Field::Mat3(Matrix::Columns([
                    [8.0, 9.0, 10.0, 99.0],
                    [11.0, 12.0, 13.0, 99.0],
                    [14.0, 15.0, 16.0, 99.0],
                    [0.0; 4],
                ])),
            ],
            &c,
        )
        .unwrap();
        assert_eq!(bytes.len(), 96);
        for (offset, v) in [
            (0, 1.0),
            (16, 2.0),
            (24, 4.0),
            (28, 5.0),
            (32, 6.0),
            (36, 7.0),
            (48, 8.0),
            (56, 10.0),
            (60, 0.0),
            (64, 11.0),
            (80, 14.0),
        ] {
            assert_eq!(f32_at(&bytes, offset), v, "offset {offset}");
        }
        // A struct of scalars only is 4-aligned.
        assert_eq!(
            pack(&[Field::U32(1), Field::F32(2.0), Field::I32(-1)], &c)
                .unwrap()
                .len(),
            12
        );
    }

    #[test]
    fn matrices_come_from_cameras_and_transforms() {
        let (cams, aspect) = ctx();
        let t = BTreeMap::new();
        let c = Context {
            cameras: &cams,
            transforms: &t,
            aspect,
            frame: 0,
            frame_time: 0.0,
        };
        let vp = cams["main"].view_projection(aspect).unwrap();
        let bytes = pack(
            &[Field::Mat4(Matrix::Mvp {
                camera: "main".into(),
                model: ModelRef::Steps(vec![Transform::Translate([0.0, 1.0, 0.0])]),
            })],
            &c,
        )
        .unwrap();
        let expected = vp * Mat4::from_translation(glam::Vec3::Y);
        for (i, v) in expected.to_cols_array().iter().enumerate() {
            assert_eq!(f32_at(&bytes, 4 * i), *v);
        }
        let err = pack(&[Field::Mat4(Matrix::View("side".into()))], &c).unwrap_err();
        assert!(err.contains("no camera named `side`"), "{err}");
        let eye = pack(&[Field::CameraPosition("main".into())], &c).unwrap();
        assert_eq!((eye.len(), f32_at(&eye, 8)), (16, 3.0));
    }
}
