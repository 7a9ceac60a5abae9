//! Cameras and transforms of scene files, computed with glam so that nobody
//! writes a matrix by hand.
//!
//! Conventions (those of WebGPU and glam's `*_rh` functions): right-handed
//! world space with y up, the camera looking down its `-z`, clip space
//! `x, y` in `[-1, 1]` with y up and depth `z` in `[0, 1]`
//! (`Mat4::perspective_rh`, `Mat4::orthographic_rh`). Matrices are
//! column-major, as WGSL's `mat4x4<f32>` stores them.

use glam::{Mat3, Mat4, Vec3};
use serde::Deserialize;

/// One step of a model transform. A list of steps applies to the object
/// in the order written: `[{ scale = 2 }, { translate = [1, 0, 0] }]`
/// scales first, then moves.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum Transform {
    Translate([f32; 3]),
    /// A rotation by `degrees` about `axis` (right-handed: counter-clockwise
    /// looking down the axis towards the origin).
    Rotate {
        axis: [f32; 3],
        degrees: f32,
    },
    /// A uniform or per-axis scale.
    Scale(Scale),
}

/// A uniform (`scale = 2`) or per-axis (`scale = [1, 2, 1]`) scale.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Scale {
    Uniform(f32),
    Axes([f32; 3]),
}

/// The matrix of `steps` applied in order (the first step innermost).
pub fn model_matrix(steps: &[Transform]) -> Result<Mat4, String> {
    let mut m = Mat4::IDENTITY;
    for step in steps {
        let s = match step {
            Transform::Translate(t) => Mat4::from_translation(Vec3::from(*t)),
            Transform::Rotate { axis, degrees } => {
                let axis = Vec3::from(*axis);
                if axis.length_squared() <= 0.0 || !axis.is_finite() {
                    return Err(format!("rotation axis {axis} has no direction"));
                }
                Mat4::from_axis_angle(axis.normalize(), degrees.to_radians())
            }
            Transform::Scale(Scale::Uniform(s)) => Mat4::from_scale(Vec3::splat(*s)),
            Transform::Scale(Scale::Axes(s)) => Mat4::from_scale(Vec3::from(*s)),
        };
        m = s * m;
    }
    if !m.is_finite() {
        return Err("the transform is not finite".into());
    }
    Ok(m)
}

/// The matrix that transforms normals for `model`: the inverse transpose
/// of its upper 3x3, as a `mat4x4` with `(0, 0, 0, 1)` last.
pub fn normal_matrix(model: Mat4) -> Result<Mat4, String> {
    let m = Mat3::from_mat4(model);
    if m.determinant().abs() < 1e-20 {
        return Err("the model transform is singular: normals have no transform".into());
    }
    Ok(Mat4::from_mat3(m.inverse().transpose()))
}

/// A camera of a scene file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct Camera {
    pub eye: [f32; 3],
    #[serde(default)]
    pub target: [f32; 3],
    #[serde(default = "up")]
    pub up: [f32; 3],
    /// Vertical field of view in degrees: a perspective camera.
    pub fov_y: Option<f32>,
    /// `[left, right, bottom, top]` of the view volume: an orthographic
    /// camera (give this or `fov-y`).
    pub ortho: Option<[f32; 4]>,
    #[serde(default = "near")]
    pub near: f32,
    #[serde(default = "far")]
    pub far: f32,
    /// Width over height; the output size's by default.
    pub aspect: Option<f32>,
}

fn up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}

fn near() -> f32 {
    0.1
}

fn far() -> f32 {
    100.0
}

impl Camera {
    /// World to view space.
    pub fn view(&self) -> Result<Mat4, String> {
        let (eye, target, up) = (
            Vec3::from(self.eye),
            Vec3::from(self.target),
            Vec3::from(self.up),
        );
        let forward = target - eye;
        if forward.length_squared().is_nan() || forward.length_squared() <= 0.0 {
            return Err("camera eye and target are the same point".into());
        }
        if forward.cross(up).length_squared() <= 1e-12 * forward.length_squared() {
            return Err("camera up is parallel to its viewing direction".into());
        }
        Ok(Mat4::look_at_rh(eye, target, up))
    }

    /// View to clip space, for a target of `aspect` (width over height)
    /// unless the camera fixes its own.
    pub fn projection(&self, aspect: f32) -> Result<Mat4, String> {
        let aspect = self.aspect.unwrap_or(aspect);
        if !(self.near > 0.0 && self.far > self.near) {
            return Err(format!(
                "camera needs 0 < near < far (near = {}, far = {})",
                self.near, self.far
            ));
        }
        match (self.fov_y, self.ortho) {
            (Some(fov), None) => {
                if !(fov > 0.0 && fov < 180.0) {
                    return Err(format!("fov-y = {fov} is not between 0 and 180 degrees"));
                }
                if !(aspect > 0.0 && aspect.is_finite()) {
                    return Err(format!("aspect ratio {aspect} is not positive"));
                }
                Ok(Mat4::perspective_rh(
                    fov.to_radians(),
                    aspect,
                    self.near,
                    self.far,
                ))
            }
            (None, Some([l, r, b, t])) => {
                if !(r != l && t != b) {
                    return Err("ortho volume has zero width or height".into());
                }
                Ok(Mat4::orthographic_rh(l, r, b, t, self.near, self.far))
            }
            (Some(_), Some(_)) => Err("a camera has either fov-y or ortho, not both".into()),
            (None, None) => Err("a camera needs fov-y (perspective) or ortho".into()),
        }
    }

    /// World to clip space.
    pub fn view_projection(&self, aspect: f32) -> Result<Mat4, String> {
        Ok(self.projection(aspect)? * self.view()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec4;

    fn close(a: Vec4, b: Vec4) -> bool {
        (a - b).abs().max_element() < 1e-5
    }

    #[test]
    fn steps_apply_in_the_order_written() {
        let m = model_matrix(&[
            Transform::Scale(Scale::Uniform(2.0)),
            Transform::Translate([1.0, 0.0, 0.0]),
        ])
        .unwrap();
        // (1, 0, 0) scaled to (2, 0, 0), then moved to (3, 0, 0).
        assert!(close(
            m * Vec4::new(1.0, 0.0, 0.0, 1.0),
            Vec4::new(3.0, 0.0, 0.0, 1.0)
        ));
        let r = model_matrix(&[Transform::Rotate {
            axis: [0.0, 0.0, 2.0],
            degrees: 90.0,
        }])
        .unwrap();
        // Counter-clockwise about +z: x goes to y.
        assert!(close(
            r * Vec4::new(1.0, 0.0, 0.0, 0.0),
            Vec4::new(0.0, 1.0, 0.0, 0.0)
        ));
    }

    #[test]
    fn bad_transforms_are_errors() {
        assert!(model_matrix(&[Transform::Rotate {
            axis: [0.0; 3],
            degrees: 1.0
        }])
        .is_err());
        assert!(normal_matrix(Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0))).is_err());
    }

    #[test]
    fn normal_matrix_keeps_normals_perpendicular() {
        let m = model_matrix(&[Transform::Scale(Scale::Axes([1.0, 4.0, 1.0]))]).unwrap();
        let n = normal_matrix(m).unwrap();
        // The plane x + y = 0 has normal (1, 1, 0) and tangent (1, -1, 0).
        let t = m * Vec4::new(1.0, -1.0, 0.0, 0.0);
        let normal = n * Vec4::new(1.0, 1.0, 0.0, 0.0);
        assert!(t.dot(normal).abs() < 1e-6);
    }

    #[test]
    fn perspective_maps_near_and_far_to_zero_and_one() {
        let cam = Camera {
            eye: [0.0, 0.0, 5.0],
            target: [0.0; 3],
            up: up(),
            fov_y: Some(90.0),
            ortho: None,
            near: 1.0,
            far: 9.0,
            aspect: None,
        };
        let vp = cam.view_projection(1.0).unwrap();
        let near = vp * Vec4::new(0.0, 0.0, 4.0, 1.0);
        let far = vp * Vec4::new(0.0, 0.0, -4.0, 1.0);
        assert!((near.z / near.w).abs() < 1e-6);
        assert!((far.z / far.w - 1.0).abs() < 1e-6);
        // 90 degrees: the top of the frustum at distance 1 is y = 1.
        let top = vp * Vec4::new(0.0, 1.0, 4.0, 1.0);
        assert!((top.y / top.w - 1.0).abs() < 1e-6);
    }

    #[test]
    fn bad_cameras_are_errors() {
        let mut cam = Camera {
            eye: [0.0; 3],
            target: [0.0; 3],
            up: up(),
            fov_y: Some(60.0),
            ortho: None,
            near: 0.1,
            far: 10.0,
            aspect: None,
        };
        assert!(cam.view().is_err());
        cam.eye = [0.0, 5.0, 0.0];
        assert!(cam.view().unwrap_err().contains("parallel"));
        cam.near = 0.0;
        assert!(cam.projection(1.0).is_err());
        cam.near = 0.1;
        cam.ortho = Some([-1.0, 1.0, -1.0, 1.0]);
        assert!(cam.projection(1.0).unwrap_err().contains("not both"));
    }
}
