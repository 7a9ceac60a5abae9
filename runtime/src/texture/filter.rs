//! Texel filtering, after the Vulkan specification's "Image Operations"
//! chapter (<https://registry.khronos.org/vulkan/specs/latest/html/vkspec.html#textures>).
//!
//! A sample goes through, in order:
//!
//! 1. **Cube map face selection** ("Cube Map Face Selection and
//!    Transformations"): the direction's major axis picks the face with
//!    Vulkan's table, `s = (sc / |rc| + 1) / 2`, `t = (tc / |rc| + 1) / 2`,
//!    and the gradients are transformed with the derivative of that
//!    projection. Ties between axes pick z, then y, then x. Filtering is
//!    seamless, as Vulkan requires of cube maps (the sampler's address
//!    modes do not apply): a texel index past a face's edge is replaced by
//!    the texel of the adjacent face that the direction through the
//!    outside texel's centre, extrapolated on the face's plane, selects
//!    (so a corner texel comes from one of the two faces beside it).
//! 2. **Scale factor and LOD** ("Scale Factor Operation, LOD Operation and
//!    Image Level(s) Selection"): the gradients scaled by the base level's
//!    size, `rho = max(|ddx|, |ddy|)`, `lambda = log2(rho) + bias`
//!    (an explicit level is `lambda` itself), clamped by the sampler's
//!    `lod_min_clamp..=lod_max_clamp`. `lambda <= 0` magnifies (mag
//!    filter), otherwise minifies (min filter). The level is
//!    `d' = clamp(lambda, 0, q)` over the view's `q + 1` levels: mipmap
//!    nearest takes `ceil(d' + 0.5) - 1`, mipmap linear blends
//!    `floor(d')` and the next level by `frac(d')`.
//! 3. **Anisotropy** ("Texel Anisotropic Filtering", whose details Vulkan
//!    leaves to the implementation): with `max_anisotropy` `M > 1`,
//!    `N = min(ceil(rho_max / rho_min), M)` probes are spread evenly along
//!    the major gradient (at `(k + 0.5) / N - 0.5` of it, `k < N`), each
//!    filtered normally at `lambda = log2(rho_max / N) + bias`, and averaged
//!    with equal weights.
//! 4. **Texel coordinates and wrapping** ("Texel Coordinate Systems" and
//!    the wrapping operation of "(u,v,w,a) to (i,j,k,l,n) Transformation"):
//!    `u = s * width + offset`; nearest takes `i = floor(u)`, linear the
//!    2 (2x2, 2x2x2) texels from `floor(u - 0.5)` with weights from
//!    `frac(u - 0.5)`; every texel index is wrapped by its axis' address
//!    mode, and a texel outside the level with clamp-to-border is the
//!    border colour.
//! 5. **Depth comparison** ("Depth Compare Operation"): each texel (border
//!    texels included) becomes 1 if `ref op texel` passes and 0 otherwise
//!    before the weights apply, so linear filtering gives the weighted
//!    average of the 2x2 results (PCF). `ref` is clamped to `[0, 1]` for
//!    unorm depth formats.
//!
//! Non-finite inputs are defined, never a panic: a NaN texel coordinate
//! reads as 0, texel coordinates are clamped to `±2^24` (so infinities
//! read the far edge under clamping modes), and a NaN level of detail
//! (from NaN gradients, bias or level) is `-inf`, which the lod clamps turn
//! into `lod_min_clamp`.

use super::format::{decode_bits, is_unorm_depth, sample_type, SampleType};
use super::memory::Texture;
use super::sampler::Sampler;
use wgpu_types::{
    AddressMode, CompareFunction, FilterMode, MipmapFilterMode, TextureViewDimension,
};

/// Texel coordinates are clamped to this magnitude before flooring.
const MAX_TEXEL_COORD: f32 = 16_777_216.0;

/// A texture view resolved against its texture: the levels and layers a
/// binding sees.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ViewRef<'a> {
    pub texture: &'a Texture,
    pub dimension: TextureViewDimension,
    pub base_level: u32,
    pub level_count: u32,
    pub base_layer: u32,
    pub layer_count: u32,
}

impl ViewRef<'_> {
    /// Texel-space axes of the view (1, 2 or 3).
    pub fn axes(&self) -> usize {
        match self.dimension {
            TextureViewDimension::D1 => 1,
            TextureViewDimension::D3 => 3,
            _ => 2,
        }
    }

    /// Whether the view is a cube or cube array.
    pub fn is_cube(&self) -> bool {
        matches!(
            self.dimension,
            TextureViewDimension::Cube | TextureViewDimension::CubeArray
        )
    }

    /// Size of the view's level `level` (relative to its base) along each
    /// texel axis; axes past the view's are 1.
    pub fn level_size(&self, level: u32) -> [u32; 3] {
        let [w, h, d] = self
            .texture
            .level_extent(self.base_level.saturating_add(level));
        match self.dimension {
            TextureViewDimension::D1 => [w, 1, 1],
            TextureViewDimension::D3 => [w, h, d],
            _ => [w, h, 1],
        }
    }

    /// Layers a shader sees (cubes count as one layer each).
    pub fn shader_layers(&self) -> u32 {
        if self.is_cube() {
            self.layer_count / 6
        } else {
            self.layer_count
        }
    }
}

/// How a sample chooses its level of detail.
#[derive(Clone, Copy, Debug)]
pub(crate) enum LodInput {
    /// An explicit level of detail (`textureSampleLevel`).
    Level(f32),
    /// Coordinate gradients along window x and y, plus a bias.
    Gradient {
        ddx: [f32; 3],
        ddy: [f32; 3],
        bias: f32,
    },
}

/// The operands of one lane's sample.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SampleInput {
    /// Normalised coordinates (a direction for cubes).
    pub coords: [f32; 3],
    /// The shader's array index, before clamping (0 for non-arrayed views).
    pub array_index: i64,
    pub lod: LodInput,
    /// Constant texel offset.
    pub offset: [i32; 3],
    /// The comparison reference of comparison samplers.
    pub depth_ref: Option<f32>,
    /// `textureGather*`'s component (see [`LevelFilter::gather`]).
    pub gather: Option<u8>,
}

/// A cube map face, numbered like WebGPU's and Vulkan's array layers.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum CubeFace {
    /// Layer 0, major axis +x.
    PositiveX = 0,
    /// Layer 1, major axis -x.
    NegativeX = 1,
    /// Layer 2, major axis +y.
    PositiveY = 2,
    /// Layer 3, major axis -y.
    NegativeY = 3,
    /// Layer 4, major axis +z.
    PositiveZ = 4,
    /// Layer 5, major axis -z.
    NegativeZ = 5,
}

impl CubeFace {
    /// All faces in layer order.
    pub const ALL: [CubeFace; 6] = [
        CubeFace::PositiveX,
        CubeFace::NegativeX,
        CubeFace::PositiveY,
        CubeFace::NegativeY,
        CubeFace::PositiveZ,
        CubeFace::NegativeZ,
    ];

    /// Vulkan's face table: which direction component (and sign) is `sc`,
    /// which is `tc`, and which is the major axis `rc`.
    fn axes(self) -> ((usize, f32), (usize, f32), usize) {
        match self {
            CubeFace::PositiveX => ((2, -1.0), (1, -1.0), 0),
            CubeFace::NegativeX => ((2, 1.0), (1, -1.0), 0),
            CubeFace::PositiveY => ((0, 1.0), (2, 1.0), 1),
            CubeFace::NegativeY => ((0, 1.0), (2, -1.0), 1),
            CubeFace::PositiveZ => ((0, 1.0), (1, -1.0), 2),
            CubeFace::NegativeZ => ((0, -1.0), (1, -1.0), 2),
        }
    }

    /// The direction through face coordinates `(s, t)` in `[0, 1]` (the
    /// inverse of [`select_cube_face`], not normalised).
    pub fn direction(self, s: f32, t: f32) -> [f32; 3] {
        let ((si, ss), (ti, ts), mi) = self.axes();
        let mut d = [0.0; 3];
        d[mi] = if (self as u32).is_multiple_of(2) {
            1.0
        } else {
            -1.0
        };
        d[si] = ss * (2.0 * s - 1.0);
        d[ti] = ts * (2.0 * t - 1.0);
        d
    }
}

/// The major axis of `dir`: z on ties with x or y, then y over x.
fn major_axis(dir: [f32; 3]) -> usize {
    let [x, y, z] = dir.map(f32::abs);
    if z >= x && z >= y {
        2
    } else if y >= x {
        1
    } else {
        0
    }
}

/// Cube map face selection: the face `dir` points at and the face
/// coordinates `(s, t)` in `[0, 1]` (Vulkan's table; a zero or non-finite
/// direction reads the face's centre).
pub fn select_cube_face(dir: [f32; 3]) -> (CubeFace, f32, f32) {
    let face = match (
        major_axis(dir),
        dir[major_axis(dir)] >= 0.0 || dir[major_axis(dir)].is_nan(),
    ) {
        (0, true) => CubeFace::PositiveX,
        (0, false) => CubeFace::NegativeX,
        (1, true) => CubeFace::PositiveY,
        (1, false) => CubeFace::NegativeY,
        (_, true) => CubeFace::PositiveZ,
        (_, false) => CubeFace::NegativeZ,
    };
    let ((si, ss), (ti, ts), mi) = face.axes();
    let ma = dir[mi].abs();
    let project = |c: f32| {
        let q = c / ma;
        if q.is_finite() {
            0.5 * (q + 1.0)
        } else {
            0.5
        }
    };
    (face, project(ss * dir[si]), project(ts * dir[ti]))
}

/// The gradient of the face coordinates `(s, t)` for a direction gradient
/// `dd` ("Cube Map Derivative Transformation"):
/// `ds = (dsc * |rc| - sc * d|rc|) / (2 rc^2)`.
fn cube_gradient(face: CubeFace, dir: [f32; 3], dd: [f32; 3]) -> [f32; 3] {
    let ((si, ss), (ti, ts), mi) = face.axes();
    let rc = dir[mi];
    let d_abs_rc = rc.signum() * dd[mi];
    let derive = |c: f32, dc: f32| (dc * rc.abs() - c * d_abs_rc) / (2.0 * rc * rc);
    [
        derive(ss * dir[si], ss * dd[si]),
        derive(ts * dir[ti], ts * dd[ti]),
        0.0,
    ]
}

/// Vulkan's wrapping operation for one texel index along an axis of
/// `size` texels; `None` is a border texel.
pub(crate) fn wrap(i: i64, size: u32, mode: AddressMode) -> Option<u32> {
    let n = i64::from(size);
    match mode {
        AddressMode::Repeat => Some(i.rem_euclid(n) as u32),
        AddressMode::MirrorRepeat => {
            let mirror = |a: i64| if a >= 0 { a } else { -(1 + a) };
            Some(((n - 1) - mirror(i.rem_euclid(2 * n) - n)) as u32)
        }
        AddressMode::ClampToEdge => Some(i.clamp(0, n - 1) as u32),
        AddressMode::ClampToBorder => (0..n).contains(&i).then_some(i as u32),
    }
}

/// Whether `reference op texel` passes.
pub(crate) fn compare(function: CompareFunction, reference: f32, texel: f32) -> bool {
    match function {
        CompareFunction::Never => false,
        CompareFunction::Less => reference < texel,
        CompareFunction::Equal => reference == texel,
        CompareFunction::LessEqual => reference <= texel,
        CompareFunction::Greater => reference > texel,
        CompareFunction::NotEqual => reference != texel,
        CompareFunction::GreaterEqual => reference >= texel,
        CompareFunction::Always => true,
    }
}

/// `log2` of the larger length of the scaled gradients, or, with
/// anisotropy, of `rho_max / N`; returns `(lambda_base, N, major gradient)`.
pub(crate) fn scale_factor(
    ddx: [f32; 3],
    ddy: [f32; 3],
    size: [u32; 3],
    axes: usize,
    max_anisotropy: u16,
) -> (f32, u32, [f32; 3]) {
    let length = |g: [f32; 3]| {
        let mut sum = 0.0f32;
        for a in 0..axes {
            let v = g[a] * size[a] as f32;
            sum += v * v;
        }
        sum.sqrt()
    };
    let (rx, ry) = (length(ddx), length(ddy));
    if rx.is_nan() || ry.is_nan() {
        return (f32::NAN, 1, [0.0; 3]);
    }
    let (rho_max, rho_min, major) = if rx >= ry {
        (rx, ry, ddx)
    } else {
        (ry, rx, ddy)
    };
    if max_anisotropy <= 1 || rho_max == 0.0 || !rho_max.is_finite() {
        return (rho_max.log2(), 1, major);
    }
    let max = f32::from(max_anisotropy);
    let n = if rho_min == 0.0 {
        max
    } else {
        (rho_max / rho_min).ceil().min(max)
    };
    ((rho_max / n).log2(), n as u32, major)
}

/// The levels to filter (relative to the view's base) and their weights,
/// from a clamped `lambda`.
pub(crate) fn select_levels(
    lambda: f32,
    level_count: u32,
    filter: MipmapFilterMode,
) -> [(u32, f32); 2] {
    let q = level_count.saturating_sub(1) as f32;
    let d = lambda.clamp(0.0, q);
    match filter {
        MipmapFilterMode::Nearest => {
            let level = ((d + 0.5).ceil() - 1.0).clamp(0.0, q) as u32;
            [(level, 1.0), (level, 0.0)]
        }
        MipmapFilterMode::Linear => {
            let hi = d.floor();
            let delta = d - hi;
            let lo = (hi + 1.0).min(q);
            [(hi as u32, 1.0 - delta), (lo as u32, delta)]
        }
    }
}

/// The final level of detail: `lambda_base + bias`, NaN as `-inf`,
/// clamped by the sampler.
pub(crate) fn clamp_lambda(lambda_base: f32, bias: f32, sampler: &Sampler) -> f32 {
    let bias = if bias.is_nan() {
        0.0
    } else {
        bias.clamp(-16.0, 15.99)
    };
    let lambda = lambda_base + bias;
    let lambda = if lambda.is_nan() {
        f32::NEG_INFINITY
    } else {
        lambda
    };
    lambda.clamp(sampler.lod_min_clamp, sampler.lod_max_clamp)
}

/// A coordinate in texel space, made finite.
fn texel_coord(s: f32, size: u32) -> f32 {
    let u = s * size as f32;
    if u.is_nan() {
        0.0
    } else {
        u.clamp(-MAX_TEXEL_COORD, MAX_TEXEL_COORD)
    }
}

/// What one level's filter needs besides the coordinates.
struct LevelFilter<'a> {
    view: &'a ViewRef<'a>,
    sampler: &'a Sampler,
    filter: FilterMode,
    /// The array layer of the texture (absolute), for 1D/2D/cube views.
    slice: u32,
    /// The face of a cube view (`slice` is then the face's layer).
    face: Option<CubeFace>,
    offset: [i32; 3],
    depth_ref: Option<(CompareFunction, f32)>,
}

impl LevelFilter<'_> {
    /// The texel at wrapped indices, or the border colour, after the
    /// depth comparison.
    fn texel(&self, level: u32, idx: [i64; 3], size: [u32; 3]) -> [f32; 4] {
        let modes = [
            self.sampler.address_mode_u,
            self.sampler.address_mode_v,
            self.sampler.address_mode_w,
        ];
        let axes = self.view.axes();
        let mut at = [0u32, 0, self.slice];
        let mut border = false;
        if let Some(face) = self.face {
            at = self.cube_texel(face, idx, size[0]);
        } else {
            for a in 0..axes {
                match wrap(idx[a], size[a], modes[a]) {
                    Some(i) => at[a] = i,
                    None => border = true,
                }
            }
        }
        let value = if border {
            self.sampler.border_rgba()
        } else {
            self.view
                .texture
                .texel_f32(self.view.base_level + level, at, 0)
        };
        match self.depth_ref {
            Some((function, reference)) => {
                let pass = compare(function, reference, value[0]);
                [if pass { 1.0 } else { 0.0 }, 0.0, 0.0, 1.0]
            }
            None => value,
        }
    }

    /// Seamless cube addressing: texel `(i, j)` of `face` (faces of `n` x
    /// `n` texels), moved to the adjacent face when it lies outside.
    fn cube_texel(&self, face: CubeFace, [i, j, _]: [i64; 3], n: u32) -> [u32; 3] {
        let n_i = i64::from(n);
        let cube_base = self.slice - face as u32;
        if (0..n_i).contains(&i) && (0..n_i).contains(&j) {
            return [i as u32, j as u32, self.slice];
        }
        let centre = |k: i64| (k as f32 + 0.5) / n as f32;
        let (next, s, t) = select_cube_face(face.direction(centre(i), centre(j)));
        let index = |c: f32| ((c * n as f32).floor() as i64).clamp(0, n_i - 1) as u32;
        [index(s), index(t), cube_base + next as u32]
    }

    /// `textureGather`: component `c` of the four texels linear filtering
    /// reads at level 0 around normalised `coords`, in WebGPU's (and
    /// Vulkan's) order `(u0, v1), (u1, v1), (u1, v0), (u0, v0)`, as
    /// register bits (`f32` bits; the values of integer textures; for a
    /// comparison, the four results).
    fn gather(&self, coords: [f32; 3], c: usize) -> [u32; 4] {
        let size = self.view.level_size(0);
        let mut first = [0i64; 3];
        for a in 0..2 {
            let u = texel_coord(coords[a], size[a]) + self.offset[a] as f32 - 0.5;
            first[a] = u.floor() as i64;
        }
        let format = self.view.texture.format();
        let integer = sample_type(format) == SampleType::Uint;
        let at = |dx: i64, dy: i64| {
            let mut idx = first;
            idx[0] += dx;
            idx[1] += dy;
            if integer && self.depth_ref.is_none() {
                self.texel_bits(idx, size)[c]
            } else {
                self.texel(0, idx, size)[c].to_bits()
            }
        };
        [at(0, 1), at(1, 1), at(1, 0), at(0, 0)]
    }

    /// An integer texture's texel at level 0 as its values (the border
    /// colour's components as integers outside, with `clamp-to-border`).
    fn texel_bits(&self, idx: [i64; 3], size: [u32; 3]) -> [u32; 4] {
        let modes = [self.sampler.address_mode_u, self.sampler.address_mode_v];
        let mut at = [0u32, 0, self.slice];
        if let Some(face) = self.face {
            at = self.cube_texel(face, idx, size[0]);
        } else {
            for a in 0..2.min(self.view.axes()) {
                match wrap(idx[a], size[a], modes[a]) {
                    Some(i) => at[a] = i,
                    None => return self.sampler.border_rgba().map(|v| v as u32),
                }
            }
        }
        let bytes = self.view.texture.read_texel(self.view.base_level, at, 0);
        decode_bits(self.view.texture.format(), &bytes)
    }

    /// Nearest or linear filtering of one level at normalised `coords`.
    fn filter_level(&self, level: u32, coords: [f32; 3]) -> [f32; 4] {
        let size = self.view.level_size(level);
        let axes = self.view.axes();
        // Per axis: the first texel index and the two weights.
        let mut first = [0i64; 3];
        let mut weights = [[1.0f32, 0.0]; 3];
        for a in 0..axes {
            let u = texel_coord(coords[a], size[a]) + self.offset[a] as f32;
            match self.filter {
                FilterMode::Nearest => first[a] = u.floor() as i64,
                FilterMode::Linear => {
                    let u = u - 0.5;
                    let i = u.floor();
                    let alpha = u - i;
                    first[a] = i as i64;
                    weights[a] = [1.0 - alpha, alpha];
                }
            }
        }
        let corners = match self.filter {
            FilterMode::Nearest => 1,
            FilterMode::Linear => 1 << axes,
        };
        let mut sum = [0.0f32; 4];
        for corner in 0..corners {
            let mut w = 1.0f32;
            let mut idx = first;
            for a in 0..axes {
                let bit = (corner >> a) & 1;
                w *= weights[a][bit];
                idx[a] += bit as i64;
            }
            if w == 0.0 {
                continue;
            }
            let t = self.texel(level, idx, size);
            for c in 0..4 {
                sum[c] += w * t[c];
            }
        }
        sum
    }
}

/// `textureGather*` for one lane (`input.gather` names the component):
/// the four texels' register bits (see [`LevelFilter::gather`]).
pub(crate) fn gather(view: &ViewRef, sampler: &Sampler, input: &SampleInput) -> [u32; 4] {
    let (coords, _, slice, face) = locate(view, input);
    let level_filter = LevelFilter {
        view,
        sampler,
        filter: FilterMode::Linear,
        slice,
        face,
        offset: input.offset,
        depth_ref: depth_reference(view, sampler, input),
    };
    level_filter.gather(coords, usize::from(input.gather.unwrap_or(0) & 3))
}

/// The comparison of a comparison sampler: its function and the
/// reference (clamped to `[0, 1]` for unorm depth formats).
fn depth_reference(
    view: &ViewRef,
    sampler: &Sampler,
    input: &SampleInput,
) -> Option<(CompareFunction, f32)> {
    match (sampler.compare, input.depth_ref) {
        (Some(function), Some(r)) => {
            let r = if is_unorm_depth(view.texture.format()) {
                r.clamp(0.0, 1.0)
            } else {
                r
            };
            Some((function, r))
        }
        _ => None,
    }
}

/// Where a lane samples: its coordinates (on the cube face for cubes),
/// level-of-detail input (gradients on the face), the texture's layer
/// and the cube face.
fn locate(view: &ViewRef, input: &SampleInput) -> ([f32; 3], LodInput, u32, Option<CubeFace>) {
    let layers = view.shader_layers().max(1);
    let layer = input.array_index.clamp(0, i64::from(layers) - 1) as u32;
    if view.is_cube() {
        let (face, s, t) = select_cube_face(input.coords);
        let lod = match input.lod {
            LodInput::Gradient { ddx, ddy, bias } => LodInput::Gradient {
                ddx: cube_gradient(face, input.coords, ddx),
                ddy: cube_gradient(face, input.coords, ddy),
                bias,
            },
            level => level,
        };
        (
            [s, t, 0.0],
            lod,
            view.base_layer + layer * 6 + face as u32,
            Some(face),
        )
    } else {
        (input.coords, input.lod, view.base_layer + layer, None)
    }
}

/// Samples `view` with `sampler` for one lane: the filtered RGBA (or the
/// comparison result in component 0).
pub(crate) fn sample(view: &ViewRef, sampler: &Sampler, input: &SampleInput) -> [f32; 4] {
    let axes = view.axes();
    // 1. Cube face selection, and the gradients on the face.
    let (coords, lod, slice, face) = locate(view, input);
    // 2. and 3. Level of detail and anisotropy.
    let base_size = view.level_size(0);
    let (lambda_base, bias, probes, major) = match lod {
        LodInput::Level(level) => (level, 0.0, 1, [0.0; 3]),
        LodInput::Gradient { ddx, ddy, bias } => {
            let (lambda, n, major) =
                scale_factor(ddx, ddy, base_size, axes, sampler.max_anisotropy);
            (lambda, bias, n, major)
        }
    };
    let lambda = clamp_lambda(lambda_base, bias, sampler);
    let filter = if lambda <= 0.0 {
        sampler.mag_filter
    } else {
        sampler.min_filter
    };
    let depth_ref = depth_reference(view, sampler, input);
    let level_filter = LevelFilter {
        view,
        sampler,
        filter,
        slice,
        face,
        offset: input.offset,
        depth_ref,
    };
    // 4. and 5. Filter each level (each probe), blend the levels.
    let mut out = [0.0f32; 4];
    for (level, weight) in select_levels(lambda, view.level_count, sampler.mipmap_filter) {
        if weight == 0.0 {
            continue;
        }
        let mut level_sum = [0.0f32; 4];
        for k in 0..probes {
            let t = (k as f32 + 0.5) / probes as f32 - 0.5;
            let mut at = coords;
            if probes > 1 {
                for a in 0..axes {
                    at[a] += major[a] * t;
                }
            }
            let v = level_filter.filter_level(level, at);
            for c in 0..4 {
                level_sum[c] += v[c];
            }
        }
        for c in 0..4 {
            out[c] += weight * (level_sum[c] / probes as f32);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::memory::TextureDescriptor;
    use super::*;
    use proptest::prelude::*;
    use wgpu_types::{Extent3d, SamplerBorderColor, TextureDimension, TextureFormat};

    /// An r32float texture of one level from row-major values.
    fn r32(w: u32, h: u32, layers: u32, dimension: TextureDimension, values: &[f32]) -> Texture {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let size = Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: layers,
        };
        Texture::from_bytes(TextureFormat::R32Float, size, dimension, &bytes).unwrap()
    }

    fn view(texture: &Texture, dimension: TextureViewDimension) -> ViewRef<'_> {
        ViewRef {
            texture,
            dimension,
            base_level: 0,
            level_count: texture.mip_level_count(),
            base_layer: 0,
            layer_count: texture.array_layer_count(),
        }
    }

    fn input(coords: [f32; 3], lod: LodInput) -> SampleInput {
        SampleInput {
            gather: None,
            coords,
            array_index: 0,
            lod,
            offset: [0; 3],
            depth_ref: None,
        }
    }

    fn at_level(view: &ViewRef, sampler: &Sampler, coords: [f32; 3], level: f32) -> [f32; 4] {
        sample(view, sampler, &input(coords, LodInput::Level(level)))
    }

    fn nearest(address: AddressMode) -> Sampler {
        Sampler {
            address_mode_u: address,
            address_mode_v: address,
            address_mode_w: address,
            ..Sampler::default()
        }
    }

    #[test]
    fn wrapping_at_and_beyond_the_edges() {
        let repeat: Vec<_> = [-5, -4, -1, 0, 3, 4, 7]
            .map(|i| wrap(i, 4, AddressMode::Repeat))
            .to_vec();
        assert_eq!(repeat, [3, 0, 3, 0, 3, 0, 3].map(Some).to_vec());
        // Mirror repeat over 4 texels has period 8: 0 1 2 3 3 2 1 0.
        let mirror: Vec<_> = (-8..12)
            .map(|i| wrap(i, 4, AddressMode::MirrorRepeat).unwrap())
            .collect();
        let expected: Vec<u32> = (-8i64..12)
            .map(|i| {
                let p = i.rem_euclid(8);
                (if p < 4 { p } else { 7 - p }) as u32
            })
            .collect();
        assert_eq!(mirror, expected);
        assert_eq!(wrap(-1, 4, AddressMode::MirrorRepeat), Some(0));
        assert_eq!(wrap(4, 4, AddressMode::MirrorRepeat), Some(3));
        assert_eq!(wrap(-3, 4, AddressMode::ClampToEdge), Some(0));
        assert_eq!(wrap(9, 4, AddressMode::ClampToEdge), Some(3));
        assert_eq!(wrap(-1, 4, AddressMode::ClampToBorder), None);
        assert_eq!(wrap(4, 4, AddressMode::ClampToBorder), None);
        assert_eq!(wrap(3, 4, AddressMode::ClampToBorder), Some(3));
        assert_eq!(wrap(0, 1, AddressMode::MirrorRepeat), Some(0));
    }

    #[test]
    fn address_modes_when_sampling_outside() {
        let t = r32(4, 1, 1, TextureDimension::D2, &[10.0, 20.0, 30.0, 40.0]);
        let v = view(&t, TextureViewDimension::D2);
        let get = |mode, s: f32| at_level(&v, &nearest(mode), [s, 0.5, 0.0], 0.0)[0];
        // s = -0.125 is texel -1; s = 1.375 is texel 5.
        assert_eq!(get(AddressMode::Repeat, -0.125), 40.0);
        assert_eq!(get(AddressMode::MirrorRepeat, -0.125), 10.0);
        assert_eq!(get(AddressMode::ClampToEdge, -0.125), 10.0);
        assert_eq!(get(AddressMode::ClampToBorder, -0.125), 0.0);
        assert_eq!(get(AddressMode::Repeat, 1.375), 20.0);
        assert_eq!(get(AddressMode::MirrorRepeat, 1.375), 30.0);
        assert_eq!(get(AddressMode::ClampToEdge, 1.375), 40.0);
        // Exactly 1.0 is texel 4: past the edge.
        assert_eq!(get(AddressMode::Repeat, 1.0), 10.0);
        assert_eq!(get(AddressMode::ClampToEdge, 1.0), 40.0);
    }

    #[test]
    fn border_colours() {
        let t = r32(2, 2, 1, TextureDimension::D2, &[0.5; 4]);
        let v = view(&t, TextureViewDimension::D2);
        for (color, rgba) in [
            (SamplerBorderColor::TransparentBlack, [0.0, 0.0, 0.0, 0.0]),
            (SamplerBorderColor::OpaqueBlack, [0.0, 0.0, 0.0, 1.0]),
            (SamplerBorderColor::OpaqueWhite, [1.0, 1.0, 1.0, 1.0]),
        ] {
            let s = Sampler {
                border_color: color,
                ..nearest(AddressMode::ClampToBorder)
            };
            assert_eq!(at_level(&v, &s, [-0.25, 0.5, 0.0], 0.0), rgba);
            assert_eq!(at_level(&v, &s, [0.5, 1.5, 0.0], 0.0), rgba);
            // Linear at the left edge (u = 0): half border, half texel (0.5, 0, 0, 1).
            let linear = Sampler {
                mag_filter: FilterMode::Linear,
                ..s
            };
            let got = at_level(&v, &linear, [0.0, 0.5, 0.0], 0.0);
            let expected = [0, 1, 2, 3].map(|c| 0.5 * rgba[c] + 0.5 * [0.5, 0.0, 0.0, 1.0][c]);
            assert_eq!(got, expected);
        }
    }

    #[test]
    fn nearest_and_linear_weights() {
        // value(x, y) = x + 10 y on 4x2 texels.
        let values: Vec<f32> = (0..8)
            .map(|i| (i % 4) as f32 + 10.0 * (i / 4) as f32)
            .collect();
        let t = r32(4, 2, 1, TextureDimension::D2, &values);
        let v = view(&t, TextureViewDimension::D2);
        // Texel space (1.25, 1.0): nearest is texel (1, 1).
        let c = [1.25 / 4.0, 1.0 / 2.0, 0.0];
        assert_eq!(
            at_level(&v, &nearest(AddressMode::ClampToEdge), c, 0.0)[0],
            11.0
        );
        // Linear: u - 0.5 = 0.75 -> texels 0, 1 weights 0.25, 0.75;
        // v - 0.5 = 0.5 -> rows 0, 1 weights 0.5, 0.5.
        let lin = Sampler::linear(AddressMode::ClampToEdge);
        let expected = 0.25 * 0.5 * 0.0 + 0.75 * 0.5 * 1.0 + 0.25 * 0.5 * 10.0 + 0.75 * 0.5 * 11.0;
        assert_eq!(at_level(&v, &lin, c, 0.0)[0], expected);
        // At a texel centre linear returns the texel.
        assert_eq!(at_level(&v, &lin, [2.5 / 4.0, 0.5 / 2.0, 0.0], 0.0)[0], 2.0);
        // Weights apply to the texels' squares too (not affine): row 0 of
        // x^2: [0, 1, 4, 9] at u = 2.2: 0.3 * 1 + 0.7 * 4.
        let sq = r32(4, 1, 1, TextureDimension::D2, &[0.0, 1.0, 4.0, 9.0]);
        let vs = view(&sq, TextureViewDimension::D2);
        let got = at_level(&vs, &lin, [2.2 / 4.0, 0.5, 0.0], 0.0)[0];
        assert!((got - (0.3 * 1.0 + 0.7 * 4.0)).abs() < 1e-5, "{got}");
    }

    /// A 16x16 r32float texture with all 5 levels, level `l` filled with `l`.
    fn level_numbers() -> Texture {
        let t = Texture::new(TextureDescriptor {
            format: TextureFormat::R32Float,
            size: Extent3d {
                width: 16,
                height: 16,
                depth_or_array_layers: 1,
            },
            dimension: TextureDimension::D2,
            mip_level_count: 5,
            sample_count: 1,
        })
        .unwrap();
        for level in 0..5 {
            let [w, h, _] = t.level_extent(level);
            for y in 0..h {
                for x in 0..w {
                    t.set_texel_f32(level, [x, y, 0], [level as f32, 0.0, 0.0, 1.0]);
                }
            }
        }
        t
    }

    fn grad(rho_x: f32, rho_y: f32, bias: f32) -> LodInput {
        LodInput::Gradient {
            ddx: [rho_x / 16.0, 0.0, 0.0],
            ddy: [0.0, rho_y / 16.0, 0.0],
            bias,
        }
    }

    #[test]
    fn lod_from_gradients() {
        let t = level_numbers();
        let v = view(&t, TextureViewDimension::D2);
        let s = Sampler::default();
        let level = |lod: LodInput, s: &Sampler| sample(&v, s, &input([0.3, 0.6, 0.0], lod))[0];
        // rho = max(|ddx|, |ddy|) in texels: exact powers of two.
        assert_eq!(level(grad(1.0, 1.0, 0.0), &s), 0.0);
        assert_eq!(level(grad(4.0, 1.0, 0.0), &s), 2.0);
        assert_eq!(level(grad(1.0, 8.0, 0.0), &s), 3.0);
        assert_eq!(level(grad(0.25, 0.5, 0.0), &s), 0.0);
        // Bias adds to log2(rho).
        assert_eq!(level(grad(4.0, 1.0, 1.0), &s), 3.0);
        assert_eq!(level(grad(4.0, 1.0, -2.0), &s), 0.0);
        // Past the last level: clamped to q = 4.
        assert_eq!(level(grad(1024.0, 1.0, 0.0), &s), 4.0);
        // The sampler's clamps.
        let max1 = Sampler {
            lod_max_clamp: 1.0,
            ..s
        };
        assert_eq!(level(grad(8.0, 1.0, 0.0), &max1), 1.0);
        let min3 = Sampler {
            lod_min_clamp: 3.0,
            ..s
        };
        assert_eq!(level(grad(1.0, 1.0, 0.0), &min3), 3.0);
        // Mipmap nearest: d = ceil(d' + 0.5) - 1, so 1.5 rounds down and
        // 1.51 up.
        assert_eq!(level(LodInput::Level(1.5), &s), 1.0);
        assert_eq!(level(LodInput::Level(1.51), &s), 2.0);
        // Both gradient components count: |(3, 4)| = 5 texels, log2 5 = 2.32 -> 2.
        let diag = LodInput::Gradient {
            ddx: [3.0 / 16.0, 4.0 / 16.0, 0.0],
            ddy: [0.0; 3],
            bias: 0.0,
        };
        assert_eq!(level(diag, &s), 2.0);
    }

    #[test]
    fn lod_helpers() {
        let (l, n, _) = scale_factor([0.5, 0.0, 0.0], [0.0, 0.125, 0.0], [16, 16, 1], 2, 1);
        assert_eq!((l, n), (3.0, 1));
        // Anisotropy: rho_max 8, rho_min 2 -> N = 4, lambda = log2(8 / 4).
        let (l, n, major) = scale_factor([0.5, 0.0, 0.0], [0.0, 0.125, 0.0], [16, 16, 1], 2, 16);
        assert_eq!((l, n, major), (1.0, 4, [0.5, 0.0, 0.0]));
        // N is capped by max_anisotropy.
        let (l, n, _) = scale_factor([0.0, 1.0, 0.0], [1.0 / 16.0, 0.0, 0.0], [16, 16, 1], 2, 4);
        assert_eq!((l, n), (2.0, 4));
        assert_eq!(
            select_levels(2.25, 5, MipmapFilterMode::Linear),
            [(2, 0.75), (3, 0.25)]
        );
        assert_eq!(
            select_levels(7.0, 5, MipmapFilterMode::Linear),
            [(4, 1.0), (4, 0.0)]
        );
        assert_eq!(
            select_levels(-3.0, 5, MipmapFilterMode::Nearest),
            [(0, 1.0), (0, 0.0)]
        );
        let s = Sampler::default();
        assert_eq!(clamp_lambda(f32::NAN, 0.0, &s), 0.0);
        assert_eq!(clamp_lambda(f32::INFINITY, 0.0, &s), 32.0);
        assert_eq!(clamp_lambda(1.0, 100.0, &s), 16.99);
    }

    #[test]
    fn mag_and_min_filters_switch_at_lambda_zero() {
        let t = r32(4, 1, 1, TextureDimension::D2, &[0.0, 10.0, 20.0, 30.0]);
        let v = view(&t, TextureViewDimension::D2);
        let s = Sampler {
            mag_filter: FilterMode::Nearest,
            min_filter: FilterMode::Linear,
            ..Sampler::default()
        };
        let c = [1.25 / 4.0, 0.5, 0.0];
        // lambda = 0 magnifies: nearest texel 1.
        assert_eq!(at_level(&v, &s, c, 0.0)[0], 10.0);
        // lambda = 0.5 minifies (still level 0 of a one-level view): linear 0.75 * 0 + ... = 7.5.
        assert_eq!(at_level(&v, &s, c, 0.5)[0], 7.5);
        let flipped = Sampler {
            mag_filter: FilterMode::Linear,
            min_filter: FilterMode::Nearest,
            ..s
        };
        assert_eq!(at_level(&v, &flipped, c, -1.0)[0], 7.5);
        assert_eq!(at_level(&v, &flipped, c, 0.01)[0], 10.0);
    }

    #[test]
    fn trilinear_blends_two_levels() {
        let t = level_numbers();
        let v = view(&t, TextureViewDimension::D2);
        let s = Sampler::linear(AddressMode::Repeat);
        // Levels 1 and 2 hold 1 and 2: lambda 1.25 gives 0.75 * 1 + 0.25 * 2.
        assert_eq!(at_level(&v, &s, [0.4, 0.7, 0.0], 1.25)[0], 1.25);
        let g = sample(
            &v,
            &s,
            &input([0.4, 0.7, 0.0], grad(2f32.powf(3.5), 1.0, 0.0)),
        )[0];
        assert!((g - 3.5).abs() < 1e-5, "{g}");
        // A view of levels 1..3: its level 0 is the texture's level 1.
        let sub = ViewRef {
            base_level: 1,
            level_count: 2,
            ..v
        };
        assert_eq!(at_level(&sub, &s, [0.4, 0.7, 0.0], 0.0)[0], 1.0);
        assert_eq!(at_level(&sub, &s, [0.4, 0.7, 0.0], 0.5)[0], 1.5);
        assert_eq!(at_level(&sub, &s, [0.4, 0.7, 0.0], 9.0)[0], 2.0);
    }

    #[test]
    fn offsets_are_in_texels_of_each_level() {
        // 4x4 with value = x; level 1 (2x2) value = its x.
        let values: Vec<f32> = (0..16).map(|i| (i % 4) as f32).collect();
        let mut t = r32(4, 4, 1, TextureDimension::D2, &values);
        t.generate_mips().unwrap();
        let v = view(&t, TextureViewDimension::D2);
        let s = nearest(AddressMode::ClampToEdge);
        let mut i = input([0.1, 0.1, 0.0], LodInput::Level(0.0));
        i.offset = [2, 0, 0];
        assert_eq!(sample(&v, &s, &i)[0], 2.0);
        // At level 1, texel 0 + 1 is level 1's texel 1 = (2 + 3) / 2.
        i.lod = LodInput::Level(1.0);
        i.offset = [1, 0, 0];
        assert_eq!(sample(&v, &s, &i)[0], 2.5);
    }

    #[test]
    fn anisotropic_filtering_keeps_detail_across_the_minor_axis() {
        // 64x64 stripes along x, 4 rows on, 4 rows off.
        let stripe = |y: u32| ((y / 4) % 2) as f32;
        let values: Vec<f32> = (0..64 * 64).map(|i| stripe(i / 64)).collect();
        let mut t = r32(64, 64, 1, TextureDimension::D2, &values);
        t.generate_mips().unwrap();
        let v = view(&t, TextureViewDimension::D2);
        // A footprint 8 texels wide and 1 tall: the exact box average over
        // it at each row centre is that row's stripe value.
        let lod = LodInput::Gradient {
            ddx: [8.0 / 64.0, 0.0, 0.0],
            ddy: [0.0, 1.0 / 64.0, 0.0],
            bias: 0.0,
        };
        let error = |s: &Sampler| {
            let mut sum = 0.0;
            for y in 0..64 {
                for x in [5u32, 20, 37] {
                    let c = [(x as f32 + 0.5) / 64.0, (y as f32 + 0.5) / 64.0, 0.0];
                    sum += (sample(&v, s, &input(c, lod))[0] - stripe(y)).abs();
                }
            }
            sum / (64.0 * 3.0)
        };
        let iso = error(&Sampler::linear(AddressMode::Repeat));
        let aniso = error(&Sampler {
            max_anisotropy: 16,
            ..Sampler::linear(AddressMode::Repeat)
        });
        // Isotropic filtering at lambda = 3 averages 8 rows: 0.5 everywhere.
        assert!((iso - 0.5).abs() < 1e-6, "isotropic error {iso}");
        assert!(aniso < 0.05, "anisotropic error {aniso}");
    }

    #[test]
    fn anisotropic_probes_remove_aliasing_without_mips() {
        // 64x4 columns alternating 0, 1 (period 2 texels) and a single
        // level: an isotropic sample of an 8-texel-wide footprint reads one
        // bilinear footprint and aliases; the true average is 0.5.
        let values: Vec<f32> = (0..64 * 4).map(|i| (i % 2) as f32).collect();
        let t = r32(64, 4, 1, TextureDimension::D2, &values);
        let v = view(&t, TextureViewDimension::D2);
        let lod = LodInput::Gradient {
            ddx: [8.0 / 64.0, 0.0, 0.0],
            ddy: [0.0, 1.0 / 4.0, 0.0],
            bias: 0.0,
        };
        let error = |s: &Sampler| {
            let mut sum = 0.0;
            for x in 8..56 {
                let c = [(x as f32 + 0.5) / 64.0, 0.5, 0.0];
                sum += (sample(&v, s, &input(c, lod))[0] - 0.5).abs();
            }
            sum / 48.0
        };
        let iso = error(&Sampler::linear(AddressMode::Repeat));
        let aniso = error(&Sampler {
            max_anisotropy: 8,
            ..Sampler::linear(AddressMode::Repeat)
        });
        // At texel centres the isotropic sample is the texel: 0 or 1.
        assert_eq!(iso, 0.5);
        // Eight probes one texel apart average four 0s and four 1s.
        assert_eq!(aniso, 0.0);
    }

    #[test]
    fn textures_1d_use_one_axis() {
        let t = Texture::from_bytes(
            TextureFormat::R32Float,
            Extent3d {
                width: 4,
                height: 1,
                depth_or_array_layers: 1,
            },
            TextureDimension::D1,
            &[1.0f32, 2.0, 4.0, 8.0]
                .iter()
                .flat_map(|v| v.to_le_bytes())
                .collect::<Vec<_>>(),
        )
        .unwrap();
        let v = view(&t, TextureViewDimension::D1);
        // The unused coordinates do not matter, even NaN.
        let c = [0.5, f32::NAN, f32::NAN];
        assert_eq!(
            at_level(&v, &Sampler::linear(AddressMode::Repeat), c, 0.0)[0],
            3.0
        );
        assert_eq!(
            at_level(&v, &Sampler::default(), [0.3, 9.0, 0.0], 0.0)[0],
            2.0
        );
    }

    #[test]
    fn cube_face_selection_table() {
        let axes = [
            ([1.0, 0.0, 0.0], CubeFace::PositiveX),
            ([-1.0, 0.0, 0.0], CubeFace::NegativeX),
            ([0.0, 1.0, 0.0], CubeFace::PositiveY),
            ([0.0, -1.0, 0.0], CubeFace::NegativeY),
            ([0.0, 0.0, 1.0], CubeFace::PositiveZ),
            ([0.0, 0.0, -1.0], CubeFace::NegativeZ),
        ];
        for (dir, face) in axes {
            assert_eq!(select_cube_face(dir), (face, 0.5, 0.5), "{dir:?}");
        }
        // Off-centre, Vulkan's table (sc, tc) per face, with |ma| = 2 and
        // the other two components a = 0.5, b = -1.0:
        // +X: sc = -rz, tc = -ry; -X: sc = +rz, tc = -ry;
        // +Y: sc = +rx, tc = +rz; -Y: sc = +rx, tc = -rz;
        // +Z: sc = +rx, tc = -ry; -Z: sc = -rx, tc = -ry.
        let st = |sc: f32, tc: f32| (0.5 * (sc / 2.0 + 1.0), 0.5 * (tc / 2.0 + 1.0));
        let cases = [
            ([2.0, 0.5, -1.0], CubeFace::PositiveX, st(1.0, -0.5)),
            ([-2.0, 0.5, -1.0], CubeFace::NegativeX, st(-1.0, -0.5)),
            ([0.5, 2.0, -1.0], CubeFace::PositiveY, st(0.5, -1.0)),
            ([0.5, -2.0, -1.0], CubeFace::NegativeY, st(0.5, 1.0)),
            ([0.5, -1.0, 2.0], CubeFace::PositiveZ, st(0.5, 1.0)),
            ([0.5, -1.0, -2.0], CubeFace::NegativeZ, st(-0.5, 1.0)),
        ];
        for (dir, face, (s, t)) in cases {
            assert_eq!(select_cube_face(dir), (face, s, t), "{dir:?}");
            // The inverse gives the same direction up to scale.
            let back = face.direction(s, t);
            assert_eq!(back.map(|c| c * 2.0), dir);
        }
        // Ties pick z, then y; a zero direction reads the +Z centre.
        assert_eq!(select_cube_face([1.0, 1.0, 1.0]).0, CubeFace::PositiveZ);
        assert_eq!(select_cube_face([1.0, -1.0, 0.5]).0, CubeFace::NegativeY);
        assert_eq!(select_cube_face([0.0; 3]), (CubeFace::PositiveZ, 0.5, 0.5));
    }

    #[test]
    fn cube_sampling_and_gradients() {
        // Six 1-layer faces of 4x4, face f holding f.
        let values: Vec<f32> = (0..6 * 16).map(|i| (i / 16) as f32).collect();
        let t = r32(4, 4, 6, TextureDimension::D2, &values);
        let v = view(&t, TextureViewDimension::Cube);
        for face in CubeFace::ALL {
            let dir = face.direction(0.3, 0.8);
            let got = at_level(&v, &Sampler::linear(AddressMode::Repeat), dir, 0.0)[0];
            assert_eq!(got, face as u32 as f32, "{face:?}");
        }
        // Face-coordinate gradients: on +Z at (0, 0, 1), s = (rx / rz + 1) / 2,
        // so ds/dx = drx / 2.
        let g = cube_gradient(CubeFace::PositiveZ, [0.0, 0.0, 1.0], [0.1, 0.0, 0.0]);
        assert!((g[0] - 0.05).abs() < 1e-7 && g[1] == 0.0, "{g:?}");
        // At (0.5, 0, 1) a change of rz alone: ds = -sc * drz / (2 rz^2) = -0.025.
        let g = cube_gradient(CubeFace::PositiveZ, [0.5, 0.0, 1.0], [0.0, 0.0, 0.1]);
        assert!((g[0] + 0.025).abs() < 1e-7, "{g:?}");
        // t on -X = (-ry / |rx| + 1) / 2: dt = -dry / (2 |rx|).
        let g = cube_gradient(CubeFace::NegativeX, [-2.0, 0.0, 0.0], [0.0, 0.4, 0.0]);
        assert!((g[1] + 0.1).abs() < 1e-7, "{g:?}");
    }

    #[test]
    fn cube_lod_uses_face_gradients() {
        // A 16x16 cube with 5 levels, level l holding l.
        let t = Texture::new(TextureDescriptor {
            mip_level_count: 5,
            ..TextureDescriptor::d2(TextureFormat::R32Float, 16, 16, 6)
        })
        .unwrap();
        for level in 0..5 {
            let [w, h, layers] = t.level_extent(level);
            for z in 0..layers {
                for y in 0..h {
                    for x in 0..w {
                        t.set_texel_f32(level, [x, y, z], [level as f32, 0.0, 0.0, 1.0]);
                    }
                }
            }
        }
        let v = view(&t, TextureViewDimension::Cube);
        // Looking down +Z, ds/dx = drx / 2: drx = 0.5 is 4 texels of 16,
        // lambda = 2.
        let lod = |ddx: [f32; 3]| LodInput::Gradient {
            ddx,
            ddy: [0.0; 3],
            bias: 0.0,
        };
        let dir = [0.0, 0.0, 1.0];
        assert_eq!(
            sample(&v, &Sampler::default(), &input(dir, lod([0.5, 0.0, 0.0])))[0],
            2.0
        );
        // The same direction change at twice the distance is half the
        // angle: ds/dx = drx / (2 |rz|) = 0.5 / 4, 2 texels, lambda 1.
        let far = [0.0, 0.0, 2.0];
        assert_eq!(
            sample(&v, &Sampler::default(), &input(far, lod([0.5, 0.0, 0.0])))[0],
            1.0
        );
        // On -X, t = (-ry / |rx| + 1) / 2: dry = 0.25 is 2 texels.
        let left = [-1.0, 0.0, 0.0];
        assert_eq!(
            sample(&v, &Sampler::default(), &input(left, lod([0.0, 0.25, 0.0])))[0],
            1.0
        );
    }

    #[test]
    fn cube_filtering_is_seamless() {
        // Faces of 4x4 texels, face f holding f.
        let values: Vec<f32> = (0..6 * 16).map(|i| (i / 16) as f32).collect();
        let t = r32(4, 4, 6, TextureDimension::D2, &values);
        let v = view(&t, TextureViewDimension::Cube);
        let s = Sampler::linear(AddressMode::ClampToBorder);
        // On +Z, s = 1 is the edge with +X (rx = rz). At u = 3.75 the
        // linear footprint is texel 3 (weight 0.75) and texel 4, which is
        // +X's texel at that edge (weight 0.25): 0.75 * 4 + 0.25 * 0.
        let dir = CubeFace::PositiveZ.direction(3.75 / 4.0, 0.5 / 4.0 + 0.25);
        assert_eq!(at_level(&v, &s, dir, 0.0)[0], 3.0);
        // On -Y, t = 0 is the edge with +Z (tc = -rz = -1 there): row -1
        // is +Z's texels, 0.25 * 4 + 0.75 * 3.
        let dir = CubeFace::NegativeY.direction(0.6, 0.25 / 4.0);
        assert_eq!(at_level(&v, &s, dir, 0.0)[0], 0.25 * 4.0 + 0.75 * 3.0);
        // The neighbour texel is the one on the shared edge: on a face
        // whose texels differ, +Z's column 3 meets +X's column 0.
        let values: Vec<f32> = (0..6 * 16)
            .map(|i| ((i / 16) * 100 + i % 16) as f32)
            .collect();
        let t = r32(4, 4, 6, TextureDimension::D2, &values);
        let v = view(&t, TextureViewDimension::Cube);
        // +Z row 1, u = 3.75: texel (3, 1) of +Z = 407 and, across the
        // edge, +X (sc = -rz, tc = -ry): its s = 0 column, the same row 1
        // = texel (0, 1) of +X = 4.
        let dir = CubeFace::PositiveZ.direction(3.75 / 4.0, 1.5 / 4.0);
        assert_eq!(at_level(&v, &s, dir, 0.0)[0], 0.75 * 407.0 + 0.25 * 4.0);
    }

    #[test]
    fn cube_arrays_pick_layer_times_six_plus_face() {
        let values: Vec<f32> = (0..12).map(|i| i as f32).collect();
        let t = r32(1, 1, 12, TextureDimension::D2, &values);
        let v = view(&t, TextureViewDimension::CubeArray);
        let mut i = input([0.0, -1.0, 0.0], LodInput::Level(0.0));
        i.array_index = 1;
        assert_eq!(sample(&v, &Sampler::default(), &i)[0], 6.0 + 3.0);
        i.array_index = 7;
        assert_eq!(sample(&v, &Sampler::default(), &i)[0], 6.0 + 3.0);
    }

    fn compare_sampler(function: CompareFunction, filter: FilterMode) -> Sampler {
        Sampler {
            compare: Some(function),
            mag_filter: filter,
            min_filter: filter,
            ..Sampler::default()
        }
    }

    /// `textureGather` of a 4x4 texture whose texel (x, y) holds 10y + x.
    fn gathered(address: AddressMode, coords: [f32; 2], offset: [i32; 3]) -> [f32; 4] {
        let values: Vec<f32> = (0..16).map(|i| (10 * (i / 4) + i % 4) as f32).collect();
        let t = r32(4, 4, 1, TextureDimension::D2, &values);
        let v = view(&t, TextureViewDimension::D2);
        let mut i = input([coords[0], coords[1], 0.0], LodInput::Level(0.0));
        i.gather = Some(0);
        i.offset = offset;
        gather(&v, &nearest(address), &i).map(f32::from_bits)
    }

    #[test]
    fn gather_returns_the_linear_footprint_in_webgpus_order() {
        // Between texels (0, 0) and (1, 1): (u0, v1), (u1, v1), (u1, v0), (u0, v0).
        let mid = 1.0 / 4.0;
        assert_eq!(
            gathered(AddressMode::ClampToEdge, [mid, mid], [0; 3]),
            [10.0, 11.0, 1.0, 0.0]
        );
        // Just past the middle of texel (1, 1): its footprint starts there.
        let past = 1.6 / 4.0;
        assert_eq!(
            gathered(AddressMode::ClampToEdge, [past, past], [0; 3]),
            [21.0, 22.0, 12.0, 11.0]
        );
        // Offsets move the footprint in texels (the sampler's filter does not matter).
        assert_eq!(
            gathered(AddressMode::ClampToEdge, [mid, mid], [1, 2, 0]),
            [31.0, 32.0, 22.0, 21.0]
        );
        // At the corner: clamped, or wrapped to the far side.
        assert_eq!(
            gathered(AddressMode::ClampToEdge, [0.0, 0.0], [0; 3]),
            [0.0; 4]
        );
        assert_eq!(
            gathered(AddressMode::Repeat, [0.0, 0.0], [0; 3]),
            [3.0, 0.0, 30.0, 33.0]
        );
    }

    #[test]
    fn gather_compare_and_integer_gathers_return_each_texel() {
        let depths = [0.1f32, 0.3, 0.5, 0.7];
        let bytes: Vec<u8> = depths.iter().flat_map(|d| d.to_le_bytes()).collect();
        let size = Extent3d {
            width: 2,
            height: 2,
            depth_or_array_layers: 1,
        };
        let t = Texture::from_bytes(
            TextureFormat::Depth32Float,
            size,
            TextureDimension::D2,
            &bytes,
        )
        .unwrap();
        let v = view(&t, TextureViewDimension::D2);
        let mut i = input([0.5, 0.5, 0.0], LodInput::Level(0.0));
        i.gather = Some(0);
        i.depth_ref = Some(0.4);
        // Texel order (0, 1) = 0.5, (1, 1) = 0.7, (1, 0) = 0.3, (0, 0) = 0.1.
        let passed = gather(
            &v,
            &compare_sampler(CompareFunction::Less, FilterMode::Nearest),
            &i,
        );
        assert_eq!(passed.map(f32::from_bits), [1.0, 1.0, 0.0, 0.0]);
        // Without a comparison: the depths.
        i.depth_ref = None;
        assert_eq!(
            gather(&v, &Sampler::default(), &i).map(f32::from_bits),
            [0.5, 0.7, 0.3, 0.1]
        );
        // Integer texels keep every bit.
        let words = [7u32, u32::MAX, 0x8000_0001, 42];
        let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
        let t = Texture::from_bytes(TextureFormat::R32Uint, size, TextureDimension::D2, &bytes)
            .unwrap();
        let v = view(&t, TextureViewDimension::D2);
        assert_eq!(
            gather(&v, &Sampler::default(), &i),
            [0x8000_0001, 42, u32::MAX, 7]
        );
    }

    #[test]
    fn every_compare_function() {
        let t = Texture::from_bytes(
            TextureFormat::Depth32Float,
            Extent3d {
                width: 1,
                height: 1,
                depth_or_array_layers: 1,
            },
            TextureDimension::D2,
            &0.25f32.to_le_bytes(),
        )
        .unwrap();
        let v = view(&t, TextureViewDimension::D2);
        let cases = [
            (CompareFunction::Never, [0.0, 0.0, 0.0]),
            (CompareFunction::Less, [1.0, 0.0, 0.0]),
            (CompareFunction::Equal, [0.0, 1.0, 0.0]),
            (CompareFunction::LessEqual, [1.0, 1.0, 0.0]),
            (CompareFunction::Greater, [0.0, 0.0, 1.0]),
            (CompareFunction::NotEqual, [1.0, 0.0, 1.0]),
            (CompareFunction::GreaterEqual, [0.0, 1.0, 1.0]),
            (CompareFunction::Always, [1.0, 1.0, 1.0]),
        ];
        for (function, expected) in cases {
            // References below, at and above the texel's 0.25.
            for (r, e) in [0.1f32, 0.25, 0.5].into_iter().zip(expected) {
                let mut i = input([0.5, 0.5, 0.0], LodInput::Level(0.0));
                i.depth_ref = Some(r);
                let got = sample(&v, &compare_sampler(function, FilterMode::Nearest), &i);
                assert_eq!(got, [e, 0.0, 0.0, 1.0], "{function:?} ref {r}");
            }
        }
    }

    #[test]
    fn pcf_averages_the_2x2_comparisons() {
        // Depths [0.2 0.6 / 0.4 0.8]: ref 0.5 with Less passes in column 1.
        let bytes: Vec<u8> = [0.2f32, 0.6, 0.4, 0.8]
            .iter()
            .flat_map(|d| d.to_le_bytes())
            .collect();
        let size = Extent3d {
            width: 2,
            height: 2,
            depth_or_array_layers: 1,
        };
        let t = Texture::from_bytes(
            TextureFormat::Depth32Float,
            size,
            TextureDimension::D2,
            &bytes,
        )
        .unwrap();
        let v = view(&t, TextureViewDimension::D2);
        let s = compare_sampler(CompareFunction::Less, FilterMode::Linear);
        let mut i = input([0.5, 0.5, 0.0], LodInput::Level(0.0));
        i.depth_ref = Some(0.5);
        // At the centre all four weigh 1/4: two pass.
        assert_eq!(sample(&v, &s, &i)[0], 0.5);
        // At u = 0.75, v = 1.0: column 1 weighs 0.25.
        i.coords = [0.375, 0.5, 0.0];
        assert_eq!(sample(&v, &s, &i)[0], 0.25);
        // Filtering the depths first would give 0.5 < 0.4 = false instead.
    }

    #[test]
    fn unorm_depth_references_are_clamped() {
        let size = Extent3d {
            width: 1,
            height: 1,
            depth_or_array_layers: 1,
        };
        let t = Texture::from_bytes(
            TextureFormat::Depth16Unorm,
            size,
            TextureDimension::D2,
            &[255, 255],
        )
        .unwrap();
        let v = view(&t, TextureViewDimension::D2);
        let mut i = input([0.5, 0.5, 0.0], LodInput::Level(0.0));
        i.depth_ref = Some(1.5);
        // 1.5 clamps to 1.0 <= 1.0.
        let s = compare_sampler(CompareFunction::LessEqual, FilterMode::Nearest);
        assert_eq!(sample(&v, &s, &i)[0], 1.0);
    }

    #[test]
    fn srgb_is_decoded_before_filtering() {
        let size = Extent3d {
            width: 2,
            height: 1,
            depth_or_array_layers: 1,
        };
        let bytes = [0, 0, 0, 0, 255, 188, 255, 255];
        let t = Texture::from_bytes(
            TextureFormat::Rgba8UnormSrgb,
            size,
            TextureDimension::D2,
            &bytes,
        )
        .unwrap();
        let v = view(&t, TextureViewDimension::D2);
        let got = at_level(
            &v,
            &Sampler::linear(AddressMode::ClampToEdge),
            [0.5, 0.5, 0.0],
            0.0,
        );
        // Halfway between linear 0 and linear 1 is 0.5 (not sRGB 127's 0.212).
        assert_eq!(got[0], 0.5);
        let c = 188.0f32 / 255.0;
        assert!((got[1] - 0.5 * ((c + 0.055) / 1.055).powf(2.4)).abs() < 1e-6);
        assert_eq!(got[3], 0.5);
    }

    #[test]
    fn array_layers_are_clamped() {
        let t = r32(1, 1, 3, TextureDimension::D2, &[1.0, 2.0, 3.0]);
        let v = view(&t, TextureViewDimension::D2Array);
        let s = Sampler::default();
        let layer = |v: &ViewRef, a: i64| {
            let mut i = input([0.5, 0.5, 0.0], LodInput::Level(0.0));
            i.array_index = a;
            sample(v, &s, &i)[0]
        };
        assert_eq!(
            [-1, 0, 1, 2, 5].map(|a| layer(&v, a)),
            [1.0, 1.0, 2.0, 3.0, 3.0]
        );
        let sub = ViewRef {
            base_layer: 1,
            layer_count: 2,
            ..v
        };
        assert_eq!([0, 1, 9].map(|a| layer(&sub, a)), [2.0, 3.0, 3.0]);
    }

    #[test]
    fn textures_3d_filter_in_three_axes() {
        // value = x + 2y + 4z on 2x2x2.
        let values: Vec<f32> = (0..8).map(|i| i as f32).collect();
        let t = r32(2, 2, 2, TextureDimension::D3, &values);
        let v = view(&t, TextureViewDimension::D3);
        assert_eq!(
            at_level(
                &v,
                &Sampler::linear(AddressMode::ClampToEdge),
                [0.5; 3],
                0.0
            )[0],
            3.5
        );
        assert_eq!(
            at_level(&v, &Sampler::default(), [0.75, 0.25, 0.75], 0.0)[0],
            5.0
        );
        // Clamp to border along w only: w = -0.25 is slice -1, a border texel.
        let s = Sampler {
            address_mode_w: AddressMode::ClampToBorder,
            ..Sampler::default()
        };
        assert_eq!(at_level(&v, &s, [0.75, 0.75, -0.25], 0.0), [0.0; 4]);
        assert_eq!(at_level(&v, &s, [0.75, 0.75, 0.25], 0.0)[0], 3.0);
    }

    #[test]
    fn non_finite_inputs_are_defined() {
        let t = r32(4, 1, 1, TextureDimension::D2, &[10.0, 20.0, 30.0, 40.0]);
        let v = view(&t, TextureViewDimension::D2);
        let s = nearest(AddressMode::ClampToEdge);
        // A NaN coordinate reads as texel coordinate 0.
        assert_eq!(at_level(&v, &s, [f32::NAN, 0.5, 0.0], 0.0)[0], 10.0);
        assert_eq!(at_level(&v, &s, [f32::INFINITY, 0.5, 0.0], 0.0)[0], 40.0);
        assert_eq!(
            at_level(&v, &s, [f32::NEG_INFINITY, 0.5, 0.0], 0.0)[0],
            10.0
        );
        // A NaN level is lod_min_clamp.
        let t = level_numbers();
        let v = view(&t, TextureViewDimension::D2);
        assert_eq!(
            at_level(&v, &Sampler::default(), [0.5; 3], f32::NAN)[0],
            0.0
        );
        assert_eq!(
            sample(
                &v,
                &Sampler::default(),
                &input([0.5; 3], grad(f32::NAN, 1.0, 0.0))
            )[0],
            0.0
        );
        assert_eq!(
            sample(
                &v,
                &Sampler::default(),
                &input([0.5; 3], grad(f32::INFINITY, 1.0, 0.0))
            )[0],
            4.0
        );
    }

    /// Any f32, weighted towards the special values.
    fn any_f32() -> impl Strategy<Value = f32> {
        prop_oneof![
            4 => -4.0f32..4.0,
            1 => proptest::num::f32::ANY,
            1 => Just(f32::NAN),
            1 => Just(f32::INFINITY),
            1 => Just(f32::NEG_INFINITY),
            1 => Just(0.0f32),
        ]
    }

    fn any_address() -> impl Strategy<Value = AddressMode> {
        prop_oneof![
            Just(AddressMode::ClampToEdge),
            Just(AddressMode::Repeat),
            Just(AddressMode::MirrorRepeat),
        ]
    }

    fn any_filter() -> impl Strategy<Value = FilterMode> {
        prop_oneof![Just(FilterMode::Nearest), Just(FilterMode::Linear)]
    }

    fn any_sampler() -> impl Strategy<Value = Sampler> {
        (
            [any_address(), any_address(), any_address()],
            any_filter(),
            any_filter(),
            any::<bool>(),
            1u16..=16,
            0.0f32..4.0,
            0.0f32..20.0,
        )
            .prop_map(|(modes, mag, min, mip_linear, aniso, lo, extra)| {
                let mipmap_filter = if mip_linear {
                    MipmapFilterMode::Linear
                } else {
                    MipmapFilterMode::Nearest
                };
                let all_linear =
                    mag == FilterMode::Linear && min == FilterMode::Linear && mip_linear;
                Sampler {
                    address_mode_u: modes[0],
                    address_mode_v: modes[1],
                    address_mode_w: modes[2],
                    mag_filter: mag,
                    min_filter: min,
                    mipmap_filter,
                    lod_min_clamp: lo,
                    lod_max_clamp: lo + extra,
                    max_anisotropy: if all_linear { aniso } else { 1 },
                    ..Sampler::default()
                }
            })
    }

    const COLOR: [f32; 4] = [0.3, -1.5, 7.25, 1.0];

    /// A constant-colour rgba32float texture with its full mip chain.
    fn constant(dimension: TextureDimension, layers: u32) -> Texture {
        let size = Extent3d {
            width: 8,
            height: 4,
            depth_or_array_layers: layers,
        };
        let bytes: Vec<u8> = (0..8 * 4 * layers)
            .flat_map(|_| COLOR)
            .flat_map(f32::to_le_bytes)
            .collect();
        let mut t =
            Texture::from_bytes(TextureFormat::Rgba32Float, size, dimension, &bytes).unwrap();
        t.generate_mips().unwrap();
        t
    }

    proptest! {
        #[test]
        fn constant_textures_sample_their_colour(
            coords in [any_f32(), any_f32(), any_f32()],
            ddx in [any_f32(), any_f32(), any_f32()],
            ddy in [any_f32(), any_f32(), any_f32()],
            bias in any_f32(),
            level in any_f32(),
            explicit in any::<bool>(),
            sampler in any_sampler(),
            array_index in any::<i64>(),
            offset in [-8i32..8, -8i32..8, -8i32..8],
            kind in 0usize..4,
        ) {
            let (texture, dimension) = match kind {
                0 => (constant(TextureDimension::D2, 1), TextureViewDimension::D2),
                1 => (constant(TextureDimension::D2, 3), TextureViewDimension::D2Array),
                2 => (constant(TextureDimension::D3, 4), TextureViewDimension::D3),
                _ => {
                    let size = Extent3d { width: 4, height: 4, depth_or_array_layers: 6 };
                    let bytes: Vec<u8> = (0..96).flat_map(|_| COLOR).flat_map(f32::to_le_bytes).collect();
                    let mut t = Texture::from_bytes(TextureFormat::Rgba32Float, size, TextureDimension::D2, &bytes).unwrap();
                    t.generate_mips().unwrap();
                    (t, TextureViewDimension::Cube)
                }
            };
            let v = view(&texture, dimension);
            let lod = if explicit { LodInput::Level(level) } else { LodInput::Gradient { ddx, ddy, bias } };
            let i = SampleInput { coords, array_index, lod, offset, depth_ref: None, gather: None };
            let got = sample(&v, &sampler, &i);
            for c in 0..4 {
                prop_assert!((got[c] - COLOR[c]).abs() <= 1e-5 * COLOR[c].abs().max(1.0), "{got:?}");
            }
        }

        #[test]
        fn border_of_the_same_colour_is_invisible(
            coords in [any_f32(), any_f32(), any_f32()],
            level in any_f32(),
        ) {
            let size = Extent3d { width: 4, height: 4, depth_or_array_layers: 1 };
            let t = Texture::from_bytes(TextureFormat::Rgba8Unorm, size, TextureDimension::D2, &[255; 64]).unwrap();
            let v = view(&t, TextureViewDimension::D2);
            let s = Sampler {
                border_color: SamplerBorderColor::OpaqueWhite,
                ..Sampler::linear(AddressMode::ClampToBorder)
            };
            let got = at_level(&v, &s, coords, level);
            prop_assert!(got.iter().all(|&c| (c - 1.0).abs() < 1e-6), "{got:?}");
        }
    }
}
