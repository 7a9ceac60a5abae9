//! Multisampling: where in a pixel the samples are, and where the snapping
//! grid has its origin (Vulkan "Multisampling", table "Standard sample
//! locations"; WebGPU adopts the 1- and 4-sample ones, see
//! `shared/wgsl-accuracy.md`).
//!
//! Locations are fractions of a pixel from its top-left corner, y down. As
//! in lavapipe, the grid origin depends on the sample count:
//!
//! - **1 sample:** window positions are snapped as `(x - 0.5) * 2^bits`, so
//!   integer fixed-point coordinates `pixel << bits` are pixel *centres*, and
//!   the one sample sits at offset 0 from there.
//! - **2 or more samples:** positions are snapped as `x * 2^bits`
//!   (`pixel_offset` 0, lavapipe's `setup->multisample ? 0.0 :
//!   setup->pixel_offset`), `pixel << bits` is the pixel's corner, and sample
//!   `s` sits at offset `round(location_s * 2^bits)` from it (stored rounded
//!   as lavapipe's `fixed_sample_pos`; every standard location is a multiple
//!   of 1/16, so with 4 or more bits the rounding is exact).
//!
//! Each sample is then tested with the same edge functions and biases as a
//! single-sample pixel centre ([`crate::raster::coverage`]).

use super::grid::SubpixelBits;

/// The most samples per pixel supported (coverage masks are `u16`).
pub const MAX_SAMPLES: usize = 16;

/// 1 sample: the pixel centre.
pub const STANDARD_LOCATIONS_1: [[f32; 2]; 1] = [[0.5, 0.5]];

/// 2 samples (Vulkan's standard locations).
pub const STANDARD_LOCATIONS_2: [[f32; 2]; 2] = [[0.75, 0.75], [0.25, 0.25]];

/// 4 samples (Vulkan's and WebGPU's standard locations; lavapipe's
/// `lp_sample_pos_4x`).
pub const STANDARD_LOCATIONS_4: [[f32; 2]; 4] = [
    [0.375, 0.125],
    [0.875, 0.375],
    [0.125, 0.625],
    [0.625, 0.875],
];

/// 8 samples (Vulkan's standard locations).
pub const STANDARD_LOCATIONS_8: [[f32; 2]; 8] = [
    [0.5625, 0.3125],
    [0.4375, 0.6875],
    [0.8125, 0.5625],
    [0.3125, 0.1875],
    [0.1875, 0.8125],
    [0.0625, 0.4375],
    [0.6875, 0.9375],
    [0.9375, 0.0625],
];

/// 16 samples (Vulkan's standard locations).
pub const STANDARD_LOCATIONS_16: [[f32; 2]; 16] = [
    [0.5625, 0.5625],
    [0.4375, 0.3125],
    [0.3125, 0.625],
    [0.75, 0.4375],
    [0.1875, 0.375],
    [0.625, 0.8125],
    [0.8125, 0.6875],
    [0.6875, 0.1875],
    [0.375, 0.875],
    [0.5, 0.0625],
    [0.25, 0.125],
    [0.125, 0.75],
    [0.0, 0.5],
    [0.9375, 0.25],
    [0.875, 0.9375],
    [0.0625, 0.0],
];

/// The standard locations for `count` samples, `None` for other counts.
pub fn standard_locations(count: u32) -> Option<&'static [[f32; 2]]> {
    Some(match count {
        1 => &STANDARD_LOCATIONS_1,
        2 => &STANDARD_LOCATIONS_2,
        4 => &STANDARD_LOCATIONS_4,
        8 => &STANDARD_LOCATIONS_8,
        16 => &STANDARD_LOCATIONS_16,
        _ => return None,
    })
}

/// The samples of a pixel at one sub-pixel precision: locations, their
/// snapped offsets and the snapping origin.
#[derive(Clone, Debug, PartialEq)]
pub struct SamplePattern {
    count: u32,
    bits: SubpixelBits,
    locations: [[f32; 2]; MAX_SAMPLES],
    fixed: [[i64; 2]; MAX_SAMPLES],
    pixel_offset: f32,
}

impl SamplePattern {
    /// The standard pattern for `count` samples (1, 2, 4, 8, 16).
    pub fn standard(count: u32, bits: SubpixelBits) -> Option<SamplePattern> {
        let locs = standard_locations(count)?;
        let mut locations = [[0.0; 2]; MAX_SAMPLES];
        let mut fixed = [[0; 2]; MAX_SAMPLES];
        for (i, l) in locs.iter().enumerate() {
            locations[i] = *l;
            if count > 1 {
                // lavapipe: util_iround(pos * FIXED_ONE); positions are >= 0.
                fixed[i] = [
                    (l[0] * bits.one_f32()).round() as i64,
                    (l[1] * bits.one_f32()).round() as i64,
                ];
            }
        }
        Some(SamplePattern {
            count,
            bits,
            locations,
            fixed,
            pixel_offset: if count == 1 { 0.5 } else { 0.0 },
        })
    }

    /// Samples per pixel.
    pub fn count(&self) -> u32 {
        self.count
    }

    /// The sub-pixel precision the offsets are snapped to.
    pub fn bits(&self) -> SubpixelBits {
        self.bits
    }

    /// Location of sample `s` in the pixel, from its top-left corner.
    pub fn location(&self, s: usize) -> [f32; 2] {
        self.locations[s]
    }

    /// All locations, in sample order.
    pub fn locations(&self) -> &[[f32; 2]] {
        &self.locations[..self.count as usize]
    }

    /// Offset of sample `s` from the pixel's fixed-point reference point
    /// `pixel << bits`, in fixed-point units.
    pub fn fixed_offset(&self, s: usize) -> [i64; 2] {
        self.fixed[s]
    }

    /// All fixed-point offsets, in sample order.
    pub fn fixed_offsets(&self) -> &[[i64; 2]] {
        &self.fixed[..self.count as usize]
    }

    /// Fixed-point coordinates of sample `s` of pixel `(px, py)`.
    pub fn sample_point(&self, px: u32, py: u32, s: usize) -> [i64; 2] {
        let b = self.bits.get();
        [
            (i64::from(px) << b) + self.fixed[s][0],
            (i64::from(py) << b) + self.fixed[s][1],
        ]
    }

    /// What is subtracted from window coordinates before snapping, and the
    /// origin of plane equations: 0.5 for one sample (the grid's integer
    /// points are pixel centres), 0 for several (pixel corners).
    pub fn pixel_offset(&self) -> f32 {
        self.pixel_offset
    }

    /// The mask with every sample's bit set.
    pub fn full_mask(&self) -> u16 {
        if self.count as usize == MAX_SAMPLES {
            u16::MAX
        } else {
            (1u16 << self.count) - 1
        }
    }

    /// The least and greatest fixed offsets, `[[min_x, min_y], [max_x,
    /// max_y]]` (for block classification).
    pub fn offset_range(&self) -> [[i64; 2]; 2] {
        let mut r = [[i64::MAX; 2], [i64::MIN; 2]];
        for o in self.fixed_offsets() {
            for k in 0..2 {
                r[0][k] = r[0][k].min(o[k]);
                r[1][k] = r[1][k].max(o[k]);
            }
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_samples_are_webgpus_positions_snapped_exactly() {
        let p = SamplePattern::standard(4, SubpixelBits::LAVAPIPE).unwrap();
        assert_eq!(p.locations(), &STANDARD_LOCATIONS_4);
        assert_eq!(
            p.fixed_offsets(),
            &[[96, 32], [224, 96], [32, 160], [160, 224]]
        );
        assert_eq!(p.pixel_offset(), 0.0);
        assert_eq!(p.full_mask(), 0b1111);
        assert_eq!(p.sample_point(2, 3, 1), [512 + 224, 768 + 96]);
    }

    #[test]
    fn one_sample_is_the_centre_of_a_centre_relative_grid() {
        let p = SamplePattern::standard(1, SubpixelBits::new(4).unwrap()).unwrap();
        assert_eq!(p.fixed_offsets(), &[[0, 0]]);
        assert_eq!(p.pixel_offset(), 0.5);
        assert_eq!(p.location(0), [0.5, 0.5]);
        assert_eq!(p.sample_point(3, 1, 0), [48, 16]);
        assert_eq!(p.full_mask(), 1);
    }

    #[test]
    fn every_standard_location_is_exact_at_four_bits() {
        let bits = SubpixelBits::new(4).unwrap();
        for count in [2, 4, 8, 16] {
            let p = SamplePattern::standard(count, bits).unwrap();
            assert_eq!(p.locations().len(), count as usize);
            for (l, f) in p.locations().iter().zip(p.fixed_offsets()) {
                assert_eq!([f[0] as f32 / 16.0, f[1] as f32 / 16.0], *l);
                assert!((0.0..1.0).contains(&l[0]) && (0.0..1.0).contains(&l[1]));
            }
        }
        assert_eq!(
            SamplePattern::standard(16, bits).unwrap().full_mask(),
            0xffff
        );
        assert!(SamplePattern::standard(3, bits).is_none());
    }
}
