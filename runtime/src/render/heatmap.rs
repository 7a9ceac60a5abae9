//! Heat maps of fragment shading (`--heatmap`): per pixel, how many
//! fragment shader invocations ran (overdraw), the SIMD efficiency of the
//! warps that ran them, or the instructions those warps issued (cost),
//! drawn with a perceptual black-purple-orange-yellow ramp scaled to the
//! image's maximum. Pixels nobody shaded are black.

use super::report::PixelHeat;
use std::str::FromStr;

/// What a heat map shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeatKind {
    Overdraw,
    Simd,
    Cost,
}

impl FromStr for HeatKind {
    type Err = String;

    fn from_str(s: &str) -> Result<HeatKind, String> {
        match s {
            "overdraw" => Ok(HeatKind::Overdraw),
            "simd" => Ok(HeatKind::Simd),
            "cost" => Ok(HeatKind::Cost),
            _ => Err(format!(
                "unknown heat map `{s}` (one of overdraw, simd, cost)"
            )),
        }
    }
}

/// The value a pixel shows, `None` when it was never shaded.
fn value(h: &PixelHeat, kind: HeatKind) -> Option<f64> {
    (h.invocations > 0).then(|| match kind {
        HeatKind::Overdraw => h.invocations as f64,
        HeatKind::Simd => h.simd as f64 / h.invocations as f64,
        HeatKind::Cost => h.cost as f64,
    })
}

/// The ramp at `t` in `[0, 1]`: piecewise linear through black, purple,
/// orange and pale yellow.
pub fn ramp(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [0.45, 0.1, 0.55],
        [0.95, 0.45, 0.1],
        [1.0, 1.0, 0.75],
    ];
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) } * 3.0;
    let i = (t.floor() as usize).min(2);
    let f = t - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    [0, 1, 2].map(|c| ((a[c] + (b[c] - a[c]) * f) * 255.0 + 0.5) as u8)
}

/// RGBA8 pixels of the heat map and the largest value shown (SIMD
/// efficiency is scaled to 1, not to its maximum).
pub fn render(heat: &[PixelHeat], kind: HeatKind) -> (Vec<u8>, f64) {
    let max = match kind {
        HeatKind::Simd => 1.0,
        _ => heat
            .iter()
            .filter_map(|h| value(h, kind))
            .fold(0.0, f64::max),
    };
    let mut out = Vec::with_capacity(heat.len() * 4);
    for h in heat {
        let rgb = match value(h, kind) {
            // Shaded pixels start a little above black so they show.
            Some(v) if max > 0.0 => ramp(0.08 + 0.92 * v / max),
            _ => [0, 0, 0],
        };
        out.extend_from_slice(&[rgb[0], rgb[1], rgb[2], 255]);
    }
    (out, max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_ends_and_kinds() {
        assert_eq!(ramp(0.0), [0, 0, 0]);
        assert_eq!(ramp(1.0), [255, 255, 191]);
        assert_eq!(ramp(f64::NAN), [0, 0, 0]);
        assert!("heat".parse::<HeatKind>().is_err());
        assert_eq!("simd".parse::<HeatKind>(), Ok(HeatKind::Simd));
    }

    #[test]
    fn values_scale_to_the_maximum() {
        let heat = [
            PixelHeat::default(),
            PixelHeat {
                invocations: 1,
                cost: 10,
                simd: 0.5,
            },
            PixelHeat {
                invocations: 4,
                cost: 40,
                simd: 4.0,
            },
        ];
        let (px, max) = render(&heat, HeatKind::Overdraw);
        assert_eq!(max, 4.0);
        assert_eq!(&px[0..4], &[0, 0, 0, 255]);
        assert_eq!(&px[8..11], &ramp(1.0));
        let (px, max) = render(&heat, HeatKind::Simd);
        assert_eq!(max, 1.0);
        assert_eq!(&px[4..7], &ramp(0.08 + 0.92 * 0.5));
        assert_eq!(render(&heat, HeatKind::Cost).1, 40.0);
    }
}
