//! Perspective division and the viewport transform: clip space to
//! framebuffer ("window") coordinates (WebGPU "Rasterization", framebuffer
//! coordinates, <https://www.w3.org/TR/webgpu/#rasterization>; Vulkan
//! "Coordinate Transformations").
//!
//! Lavapipe's arithmetic, which matters because snapping turns the last bit
//! of a window coordinate into coverage:
//!
//! - NDC is `x * (1/w)`: a multiply by the `f32` reciprocal, not a division.
//!   The reciprocal is also kept as the vertex's `1/w` for perspective-correct
//!   interpolation.
//! - wgpu flips y with a negative Vulkan viewport height (`y + height`,
//!   `-height`), so NDC y = +1 is row 0 and framebuffer y points down.
//!   Lavapipe turns the viewport into `scale = (w/2, h'/2, max - min)`,
//!   `translate = (x + w/2, y' + h'/2, min)` with `h' = -height`, `y' = y +
//!   height`, in `f32` (`get_viewport_xform`).
//! - Vertices straight from the vertex shader ([`VertexOrigin::Original`])
//!   take `fma(ndc, scale, translate)`, one rounding (the vertex shader's
//!   fused viewport transform on an FMA-capable CPU); vertices made by the
//!   clipper ([`VertexOrigin::Clipped`]) take `ndc * scale + translate`, two
//!   roundings (`draw_pipe_clip.c`'s `interp`).
//!
//! Decided where lavapipe has no defined result: a vertex with `w <= 0` (after
//! clipping only the eye point, `x = y = w = 0`, reaches this; every segment
//! from it projects to a single point, so its triangles have no area), a
//! non-finite position, reciprocal or window coordinate gives `None`, never
//! NaN.

use super::clipping::VertexOrigin;

/// A viewport as `GPURenderPassEncoder.setViewport` takes it: a rectangle in
/// framebuffer pixels (y down) and a depth range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Viewport {
    pub x: f32,
    pub y: f32,
    pub width: f32,
    pub height: f32,
    pub min_depth: f32,
    pub max_depth: f32,
}

impl Viewport {
    /// The default viewport of a `width` x `height` render target: the whole
    /// target, depth `[0, 1]`.
    pub fn covering(width: u32, height: u32) -> Viewport {
        Viewport {
            x: 0.0,
            y: 0.0,
            width: width as f32,
            height: height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }
    }

    /// `[min_depth, max_depth]`, the range fragment depth is clamped to.
    pub fn depth_range(&self) -> [f32; 2] {
        [self.min_depth, self.max_depth]
    }

    /// Lavapipe's scale and translate for this viewport, with wgpu's y flip.
    pub fn transform(&self) -> ViewportTransform {
        // What wgpu hands Vulkan: the rectangle flipped vertically.
        let vk_y = self.y + self.height;
        let vk_height = -self.height;
        let half_width = 0.5 * self.width;
        let half_height = 0.5 * vk_height;
        ViewportTransform {
            scale: [half_width, half_height, self.max_depth - self.min_depth],
            translate: [half_width + self.x, half_height + vk_y, self.min_depth],
        }
    }
}

/// `window = ndc * scale + translate`, per component.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewportTransform {
    pub scale: [f32; 3],
    pub translate: [f32; 3],
}

/// A vertex in framebuffer coordinates: x, y in pixels (y down), z the
/// depth before clamping, and `1/w` of its clip position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowVertex {
    pub x: f32,
    pub y: f32,
    pub z: f32,
    pub inv_w: f32,
}

/// NDC and `1/w` of a clip-space position: `(x * (1/w), y * (1/w), z *
/// (1/w))`. `None` when `w <= 0` or anything is not finite.
pub fn perspective_divide(clip: [f32; 4]) -> Option<([f32; 3], f32)> {
    let w = clip[3];
    if w.is_nan() || w <= 0.0 {
        return None;
    }
    let inv_w = 1.0 / w;
    let ndc = [clip[0] * inv_w, clip[1] * inv_w, clip[2] * inv_w];
    (inv_w.is_finite() && ndc.iter().all(|c| c.is_finite())).then_some((ndc, inv_w))
}

impl ViewportTransform {
    /// Window coordinates of a clip-space position, on the fused path for
    /// original vertices and the unfused one for clipped vertices.
    pub fn to_window(&self, clip: [f32; 4], origin: VertexOrigin) -> Option<WindowVertex> {
        let (ndc, inv_w) = perspective_divide(clip)?;
        let [x, y, z] = [0, 1, 2].map(|k| match origin {
            VertexOrigin::Original(_) => ndc[k].mul_add(self.scale[k], self.translate[k]),
            VertexOrigin::Clipped => ndc[k] * self.scale[k] + self.translate[k],
        });
        (x.is_finite() && y.is_finite() && z.is_finite()).then_some(WindowVertex { x, y, z, inv_w })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ndc_corners_map_to_the_viewport_with_y_down() {
        let t = Viewport::covering(8, 4).transform();
        assert_eq!(t.scale, [4.0, -2.0, 1.0]);
        assert_eq!(t.translate, [4.0, 2.0, 0.0]);
        let top_left = t
            .to_window([-1.0, 1.0, 0.0, 1.0], VertexOrigin::Original(0))
            .unwrap();
        assert_eq!((top_left.x, top_left.y, top_left.z), (0.0, 0.0, 0.0));
        let bottom_right = t
            .to_window([2.0, -2.0, 2.0, 2.0], VertexOrigin::Clipped)
            .unwrap();
        assert_eq!(
            (bottom_right.x, bottom_right.y, bottom_right.z),
            (8.0, 4.0, 1.0)
        );
        assert_eq!(bottom_right.inv_w, 0.5);

        let v = Viewport {
            x: 10.0,
            y: 20.0,
            width: 100.0,
            height: 50.0,
            min_depth: 0.25,
            max_depth: 0.75,
        };
        let t = v.transform();
        let c = t
            .to_window([0.0, 0.0, 0.5, 1.0], VertexOrigin::Original(0))
            .unwrap();
        assert_eq!((c.x, c.y, c.z), (60.0, 45.0, 0.5));
        let top = t
            .to_window([0.0, 1.0, 1.0, 1.0], VertexOrigin::Original(0))
            .unwrap();
        assert_eq!((top.y, top.z), (20.0, 0.75));
        assert_eq!(v.depth_range(), [0.25, 0.75]);
    }

    #[test]
    fn ndc_multiplies_by_the_reciprocal_and_only_originals_fuse() {
        // An x where x * fl(1/w) != x / w.
        let (x, w) = (5.0f32, 3.0f32);
        assert_ne!(x * (1.0 / w), x / w);
        let (ndc, inv_w) = perspective_divide([x, 0.0, 0.0, w]).unwrap();
        assert_eq!(ndc[0], x * (1.0 / w));
        assert_eq!(inv_w, 1.0 / w);

        // Find an NDC x where fma and mul+add differ in the last bit.
        let t = ViewportTransform {
            scale: [0.1, 1.0, 1.0],
            translate: [0.3, 0.0, 0.0],
        };
        let ndc_x = (1..1000)
            .map(|k| k as f32 / 997.0)
            .find(|x| x.mul_add(0.1, 0.3) != x * 0.1 + 0.3)
            .unwrap();
        let fused = t
            .to_window([ndc_x, 0.0, 0.0, 1.0], VertexOrigin::Original(1))
            .unwrap();
        let unfused = t
            .to_window([ndc_x, 0.0, 0.0, 1.0], VertexOrigin::Clipped)
            .unwrap();
        assert_eq!(fused.x, ndc_x.mul_add(0.1, 0.3));
        assert_eq!(unfused.x, ndc_x * 0.1 + 0.3);
        assert_ne!(fused.x, unfused.x);
    }

    #[test]
    fn the_eye_point_and_non_finite_values_have_no_window_position() {
        let t = Viewport::covering(4, 4).transform();
        assert!(t
            .to_window([0.0, 0.0, 0.0, 0.0], VertexOrigin::Original(0))
            .is_none());
        assert!(t
            .to_window([0.0, 0.0, 0.0, -1.0], VertexOrigin::Original(0))
            .is_none());
        assert!(t
            .to_window([1.0, 0.0, 0.0, f32::from_bits(1)], VertexOrigin::Clipped)
            .is_none());
        assert!(t
            .to_window([f32::MAX, 0.0, 0.0, 1e-30], VertexOrigin::Clipped)
            .is_none());
        assert!(t
            .to_window([0.0, f32::NAN, 0.0, 1.0], VertexOrigin::Clipped)
            .is_none());
    }
}
