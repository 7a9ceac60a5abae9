//! The interpolation qualifiers of a varying (WGSL `@interpolate(type,
//! sampling)`, <https://www.w3.org/TR/WGSL/#interpolation>): how each
//! component is carried from the vertices to a fragment.
//!
//! They are declared by the shaders and read by every stage from clipping
//! on: [`super::clipping`] interpolates clipped vertices with the type,
//! [`super::interpolation`] sets up plane equations with it and evaluates
//! them at the sampling point. Kept apart from both so that each stage
//! depends only on the ones before it.

/// How a varying is interpolated (WGSL's interpolation types, naga's
/// `Interpolation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Interpolation {
    /// Perspective-correct (WGSL's default).
    #[default]
    Perspective,
    /// Linear in screen space (`noperspective` in other APIs).
    Linear,
    /// The provoking vertex's value.
    Flat,
}

/// Where a varying is sampled (WGSL's interpolation sampling, naga's
/// `Sampling`, less the flat-only `first`/`either`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Sampling {
    /// The pixel centre (WGSL's default).
    #[default]
    Center,
    /// A covered point of the pixel; see [`super::interpolation`].
    Centroid,
    /// The location of the sample being shaded (per-sample shading).
    Sample,
}
