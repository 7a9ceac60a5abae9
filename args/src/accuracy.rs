//! The accuracy knobs of a render (`wgsim render`, `wgsim debug`): sub-pixel
//! bits, samples, interpolation, filtering, math precision and shading
//! technique, each overriding the scene's own setting only when given.

use clap::Args;
use wgsim_runtime::raster::SubpixelBits;
use wgsim_runtime::render::RenderOptions;
use wgsim_runtime::scene::run::{FilterSetting, ShadingTechnique};
use wgsim_runtime::scene::SceneOptions;
use wgsim_vm::precision::{MathMode, Precision};

/// The accuracy knobs of a render (`wgsim render`, `wgsim debug`): each
/// given flag overrides the scene's own setting.
#[derive(Args, Clone, Default)]
pub struct AccuracyArgs {
    /// Accuracy knob: fractional bits of the rasterizer's fixed-point grid
    /// (4 to 16; lavapipe uses 8).
    #[arg(long, value_name = "BITS")]
    pub subpixel_bits: Option<u32>,
    /// Accuracy knob: samples per pixel of every target of a scene
    /// (1, 2, 4, 8, 16).
    #[arg(long, value_name = "N")]
    pub samples: Option<u32>,
    /// Accuracy knob: `perspective` (correct) or `affine` (screen-space
    /// linear) interpolation of perspective varyings.
    #[arg(long, value_name = "MODE")]
    pub interpolation: Option<String>,
    /// Accuracy knob: filtering of every sampler of a scene: nearest,
    /// bilinear, trilinear, aniso2 ... aniso16.
    #[arg(long, value_name = "FILTER")]
    pub filter: Option<String>,
    /// Accuracy knob: math precision of float built-ins (exact, spec, fast).
    #[arg(long)]
    pub precision: Option<String>,
    /// Accuracy knob: flush subnormal inputs and results of float built-ins.
    #[arg(long)]
    pub flush_denormals: bool,
    /// Accuracy knob: the shading technique (flat, gouraud, phong) of a
    /// scene's draws that offer several.
    #[arg(long, value_name = "TECHNIQUE")]
    pub shading: Option<String>,
}

impl AccuracyArgs {
    /// `options` with the sub-pixel bits, interpolation and math the flags
    /// give (`--samples` checked too: it applies to the targets).
    pub fn apply(&self, options: &mut RenderOptions) -> Result<(), String> {
        if let Some(b) = self.subpixel_bits {
            options.subpixel_bits =
                SubpixelBits::new(b).ok_or_else(|| format!("--subpixel-bits {b}: from 4 to 16"))?;
        }
        options.affine = match self.interpolation.as_deref() {
            None | Some("perspective") => false,
            Some("affine") => true,
            Some(other) => {
                return Err(format!(
                    "--interpolation {other}: `perspective` or `affine`"
                ))
            }
        };
        let precision = match &self.precision {
            Some(p) => p
                .parse::<Precision>()
                .map_err(|e| format!("--precision {p}: {e}"))?,
            None => Precision::default(),
        };
        options.math = MathMode {
            precision,
            flush_denormals: self.flush_denormals,
        };
        if let Some(n) = self.samples {
            if !matches!(n, 1 | 2 | 4 | 8 | 16) {
                return Err(format!("--samples {n}: one of 1, 2, 4, 8, 16"));
            }
        }
        Ok(())
    }

    /// The scene options of a render of a scene file, from the command
    /// line: refuses the bare-shader flags that were given (`bare_flags`:
    /// each flag with whether it was), parses `--size`, then
    /// [`Self::scene_options`].
    pub fn scene_file_options(
        &self,
        bare_flags: &[(&str, bool)],
        size: Option<&str>,
        render: RenderOptions,
    ) -> Result<SceneOptions, String> {
        if let Some((flag, _)) = bare_flags.iter().find(|(_, given)| *given) {
            return Err(format!(
                "{flag} applies to a bare shader; a scene names its entry points and overrides per draw"
            ));
        }
        let size = match size {
            Some(s) => {
                let (w, h) = crate::resources::parse_size(s)?;
                Some([w, h])
            }
            None => None,
        };
        self.scene_options(size, render)
    }

    /// The scene options of a render with `render` options (from
    /// [`Self::apply`]): only the flags given override the scene.
    pub fn scene_options(
        &self,
        size: Option<[u32; 2]>,
        render: RenderOptions,
    ) -> Result<SceneOptions, String> {
        let filter = match &self.filter {
            Some(f) => Some(
                f.parse::<FilterSetting>()
                    .map_err(|e| format!("--filter {f}: {e}"))?,
            ),
            None => None,
        };
        let shading = match &self.shading {
            Some(t) => Some(
                t.parse::<ShadingTechnique>()
                    .map_err(|e| format!("--shading {t}: {e}"))?,
            ),
            None => None,
        };
        Ok(SceneOptions {
            size,
            samples: self.samples,
            filter,
            shading,
            subpixel_bits: self.subpixel_bits.map(|_| render.subpixel_bits),
            affine: self.interpolation.as_ref().map(|_| render.affine),
            precision: self.precision.as_ref().map(|_| render.math.precision),
            flush_denormals: self.flush_denormals.then_some(true),
            render,
            checks: Default::default(),
            frames: 0,
        })
    }

    /// An error naming the first flag that only applies to scenes.
    pub fn check_bare(&self) -> Result<(), String> {
        if self.filter.is_some() {
            return Err("--filter applies to scenes (a bare shader has no samplers)".into());
        }
        if self.shading.is_some() {
            return Err(
                "--shading applies to scenes whose draws offer techniques (a bare shader has one)"
                    .into(),
            );
        }
        Ok(())
    }
}
