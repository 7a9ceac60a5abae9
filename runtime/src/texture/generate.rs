//! Textures made rather than uploaded: mip chains, PNG files, and
//! procedural checkers, value noise and sky cube maps.

use super::error::TextureError;
use super::filter::CubeFace;
use super::format::{sample_type, SampleType};
use super::memory::{Texture, TextureDescriptor};
use std::path::Path;
use wgpu_types::{Extent3d, TextureDimension, TextureFormat};

impl Texture {
    /// Fills the full mip chain (down to 1x1x1) from level 0 with a box
    /// filter: each texel of level `l + 1` is the average of the 2x2
    /// (2x2x2 for 3D) texels of level `l` it covers, indices clamped to
    /// the level for odd sizes. Averaging is in linear space (sRGB texels
    /// are decoded first and encoded back). Integer and multisampled
    /// textures are errors.
    pub fn generate_mips(&mut self) -> Result<(), TextureError> {
        if sample_type(self.format()) == SampleType::Uint {
            return Err(TextureError::new(format!(
                "cannot generate mips of the integer format {:?}",
                self.format()
            )));
        }
        if self.sample_count() > 1 {
            return Err(TextureError::new(
                "cannot generate mips of a multisampled texture",
            ));
        }
        let mut desc = self.desc;
        desc.mip_level_count = desc.size.max_mips(desc.dimension);
        let next = Texture::new(desc)?;
        next.write_level(0, &self.level_bytes(0));
        let is_3d = desc.dimension == TextureDimension::D3;
        for level in 1..desc.mip_level_count {
            let parent = next.level_extent(level - 1);
            let [w, h, d] = next.level_extent(level);
            for slice in 0..d {
                for y in 0..h {
                    for x in 0..w {
                        let zs: &[u32] = if is_3d { &[0, 1] } else { &[0] };
                        let mut sum = [0.0f32; 4];
                        let mut count = 0.0f32;
                        for &dz in zs {
                            for dy in 0..2 {
                                for dx in 0..2 {
                                    let px = (2 * x + dx).min(parent[0] - 1);
                                    let py = (2 * y + dy).min(parent[1] - 1);
                                    let pz = if is_3d {
                                        (2 * slice + dz).min(parent[2] - 1)
                                    } else {
                                        slice
                                    };
                                    let t = next.texel_f32(level - 1, [px, py, pz], 0);
                                    for c in 0..4 {
                                        sum[c] += t[c];
                                    }
                                    count += 1.0;
                                }
                            }
                        }
                        next.set_texel_f32(level, [x, y, slice], sum.map(|s| s / count));
                    }
                }
            }
        }
        *self = next;
        Ok(())
    }

    /// A texture whose levels are the bytes of the file at `path`, in
    /// order (each in the layout of [`Texture::level_bytes`]): `size` is
    /// `[width, height]` or `[width, height, layers or depth]`. The file's
    /// size is checked against the texture's before it is read.
    pub fn from_raw_file(
        path: impl AsRef<Path>,
        format: TextureFormat,
        size: &[u32],
        dimension: TextureDimension,
        mip_levels: u32,
    ) -> Result<Texture, TextureError> {
        let (width, height, depth) = match *size {
            [w, h] => (w, h, 1),
            [w, h, d] => (w, h, d),
            _ => {
                return Err(TextureError::new(format!(
                    "`size` is [width, height] or [width, height, layers], not {size:?}"
                )))
            }
        };
        let desc = TextureDescriptor {
            format,
            size: Extent3d {
                width,
                height,
                depth_or_array_layers: depth,
            },
            dimension,
            mip_level_count: mip_levels,
            sample_count: 1,
        };
        let path = path.as_ref();
        let texture = Texture::new(desc)?;
        let lens: Vec<usize> = (0..desc.mip_level_count)
            .map(|l| texture.level_byte_len(l))
            .collect();
        let expected: usize = lens.iter().sum();
        let cannot =
            |e: std::io::Error| TextureError::new(format!("cannot read {}: {e}", path.display()));
        let len = std::fs::metadata(path).map_err(cannot)?.len();
        if len != expected as u64 {
            let s = desc.size;
            return Err(TextureError::new(format!(
                "{} has {len} bytes; {} mip levels of {}x{}x{} {:?} texels need {expected}",
                path.display(),
                desc.mip_level_count,
                s.width,
                s.height,
                s.depth_or_array_layers,
                desc.format
            )));
        }
        let bytes = std::fs::read(path).map_err(cannot)?;
        let mut at = 0;
        for (level, n) in lens.iter().enumerate() {
            texture.set_level_bytes(level as u32, &bytes[at..at + n])?;
            at += n;
        }
        Ok(texture)
    }

    /// A PNG file as an rgba8unorm (or, with `srgb`, rgba8unorm-srgb) 2D
    /// texture of one level. Errors name the file.
    pub fn from_image(path: impl AsRef<Path>, srgb: bool) -> Result<Texture, TextureError> {
        let path = path.as_ref();
        let name = path.display();
        let reader = image::ImageReader::open(path)
            .map_err(|e| TextureError::new(format!("cannot open texture image {name}: {e}")))?
            .with_guessed_format()
            .map_err(|e| TextureError::new(format!("cannot read texture image {name}: {e}")))?;
        let decoded = reader
            .decode()
            .map_err(|e| TextureError::new(format!("cannot decode texture image {name}: {e}")))?;
        let rgba = decoded.to_rgba8();
        let format = if srgb {
            TextureFormat::Rgba8UnormSrgb
        } else {
            TextureFormat::Rgba8Unorm
        };
        let size = Extent3d {
            width: rgba.width(),
            height: rgba.height(),
            depth_or_array_layers: 1,
        };
        Texture::from_bytes(format, size, TextureDimension::D2, rgba.as_raw())
            .map_err(|e| TextureError::new(format!("texture image {name}: {e}")))
    }

    /// An rgba8unorm checkerboard of `cells` x `cells` squares: cell
    /// `(cx, cy)` (`cx = x * cells / width`) is `color_a` when `cx + cy`
    /// is even, `color_b` otherwise.
    pub fn checker(
        size: [u32; 2],
        cells: u32,
        color_a: [f32; 4],
        color_b: [f32; 4],
    ) -> Result<Texture, TextureError> {
        if cells == 0 {
            return Err(TextureError::new(
                "a checker texture needs at least one cell",
            ));
        }
        let t = Texture::new(TextureDescriptor::d2(
            TextureFormat::Rgba8Unorm,
            size[0],
            size[1],
            1,
        ))?;
        for y in 0..size[1] {
            for x in 0..size[0] {
                let cx = u64::from(x) * u64::from(cells) / u64::from(size[0]);
                let cy = u64::from(y) * u64::from(cells) / u64::from(size[1]);
                let color = if (cx + cy) % 2 == 0 { color_a } else { color_b };
                t.set_texel_f32(0, [x, y, 0], color);
            }
        }
        Ok(t)
    }

    /// Deterministic fractal value noise as a grey rgba8unorm texture
    /// (alpha 1): octave `o` hashes a lattice of `4 * 2^o` cells across each
    /// axis (wrapping, so the texture tiles), interpolates the lattice
    /// values with smoothstep, and weighs it by `0.5^o`; the sum is
    /// divided by the total weight. `octaves` is 1 to 16. The same
    /// arguments give the same bytes on every run and machine.
    pub fn noise(size: [u32; 2], seed: u32, octaves: u32) -> Result<Texture, TextureError> {
        if !(1..=16).contains(&octaves) {
            return Err(TextureError::new(format!(
                "noise octaves {octaves} is outside 1..=16"
            )));
        }
        let t = Texture::new(TextureDescriptor::d2(
            TextureFormat::Rgba8Unorm,
            size[0],
            size[1],
            1,
        ))?;
        for y in 0..size[1] {
            for x in 0..size[0] {
                let u = (x as f32 + 0.5) / size[0] as f32;
                let v = (y as f32 + 0.5) / size[1] as f32;
                let g = fractal_noise(u, v, seed, octaves);
                t.set_texel_f32(0, [x, y, 0], [g, g, g, 1.0]);
            }
        }
        Ok(t)
    }

    /// A cube map (six layers, in [`CubeFace`] order) from six square 2D
    /// textures of one format and size; their level 0 is copied.
    pub fn cube_from_faces(faces: [&Texture; 6]) -> Result<Texture, TextureError> {
        let first = faces[0];
        let [w, h, _] = first.level_extent(0);
        for (i, face) in faces.iter().enumerate() {
            let ok = face.format() == first.format()
                && face.dimension() == TextureDimension::D2
                && face.level_extent(0) == [w, h, 1]
                && face.sample_count() == 1;
            if !ok || w != h {
                return Err(TextureError::new(format!(
                    "cube face {i} ({:?}) must be a square single-layer 2D texture like face 0 ({w}x{h} {:?})",
                    CubeFace::ALL[i],
                    first.format()
                )));
            }
        }
        let cube = Texture::new(TextureDescriptor::d2(first.format(), w, w, 6))?;
        let mut bytes = Vec::with_capacity(6 * first.level_byte_len(0));
        for face in faces {
            bytes.extend(face.level_bytes(0));
        }
        cube.write_level(0, &bytes);
        Ok(cube)
    }

    /// A generated rgba16float sky cube map of `size` x `size` faces for
    /// environment mapping (y is up): a gradient from a pale horizon to a
    /// deep blue zenith, a dark ground below the horizon, and a sun of
    /// radiance 50 in a 1 degree disc around `sun_direction` with a glow
    /// `pow(cos, 64)` around it.
    pub fn sky_cube(size: u32, sun_direction: [f32; 3]) -> Result<Texture, TextureError> {
        let sun = normalize(sun_direction);
        if sun.iter().any(|c| !c.is_finite()) {
            return Err(TextureError::new(format!(
                "sun direction {sun_direction:?} cannot be normalised"
            )));
        }
        let cube = Texture::new(TextureDescriptor::d2(
            TextureFormat::Rgba16Float,
            size,
            size,
            6,
        ))?;
        let cos_disc = 0.5f32.to_radians().cos();
        for face in CubeFace::ALL {
            for y in 0..size {
                for x in 0..size {
                    let s = (x as f32 + 0.5) / size as f32;
                    let t = (y as f32 + 0.5) / size as f32;
                    let dir = normalize(face.direction(s, t));
                    let up = dir[1];
                    let mut c = if up >= 0.0 {
                        let k = up.sqrt();
                        let horizon = [0.85, 0.9, 1.0];
                        let zenith = [0.15, 0.35, 0.8];
                        [0, 1, 2].map(|i| horizon[i] + (zenith[i] - horizon[i]) * k)
                    } else {
                        [0.25, 0.22, 0.2]
                    };
                    let cos = dir[0] * sun[0] + dir[1] * sun[1] + dir[2] * sun[2];
                    let glow = cos.max(0.0).powi(64);
                    for ch in &mut c {
                        *ch += glow;
                    }
                    if cos >= cos_disc {
                        c = [50.0, 48.0, 45.0];
                    }
                    cube.set_texel_f32(0, [x, y, face as u32], [c[0], c[1], c[2], 1.0]);
                }
            }
        }
        Ok(cube)
    }
}

/// `v / |v|`.
fn normalize(v: [f32; 3]) -> [f32; 3] {
    let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|c| c / len)
}

/// A 32-bit integer hash (the "lowbias32" finaliser) of a lattice point.
fn hash(x: u32, y: u32, octave: u32, seed: u32) -> u32 {
    let mut h = seed
        ^ x.wrapping_mul(0x8da6_b343)
        ^ y.wrapping_mul(0xd816_3841)
        ^ octave.wrapping_mul(0xcb1a_b31f);
    h ^= h >> 16;
    h = h.wrapping_mul(0x7feb_352d);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846c_a68b);
    h ^= h >> 16;
    h
}

/// The lattice value at a point, in `[0, 1)`.
fn lattice(x: u32, y: u32, octave: u32, seed: u32) -> f32 {
    (hash(x, y, octave, seed) >> 8) as f32 / (1u32 << 24) as f32
}

/// `3t^2 - 2t^3`.
fn smoothstep(t: f32) -> f32 {
    t * t * (3.0 - 2.0 * t)
}

/// Value noise of one octave at `(u, v)` in `[0, 1)`, over `cells` wrapping
/// lattice cells per axis.
fn value_noise(u: f32, v: f32, cells: u32, octave: u32, seed: u32) -> f32 {
    let (px, py) = (u * cells as f32, v * cells as f32);
    let (fx, fy) = (px.floor(), py.floor());
    let (tx, ty) = (smoothstep(px - fx), smoothstep(py - fy));
    let x0 = (fx as u32) % cells;
    let y0 = (fy as u32) % cells;
    let (x1, y1) = ((x0 + 1) % cells, (y0 + 1) % cells);
    let a = lattice(x0, y0, octave, seed);
    let b = lattice(x1, y0, octave, seed);
    let c = lattice(x0, y1, octave, seed);
    let d = lattice(x1, y1, octave, seed);
    let top = a + (b - a) * tx;
    let bottom = c + (d - c) * tx;
    top + (bottom - top) * ty
}

/// The octaves of value noise summed with weights `0.5^o`, normalised.
fn fractal_noise(u: f32, v: f32, seed: u32, octaves: u32) -> f32 {
    let mut sum = 0.0f32;
    let mut total = 0.0f32;
    let mut amplitude = 1.0f32;
    for o in 0..octaves {
        sum += amplitude * value_noise(u, v, 4 << o, o, seed);
        total += amplitude;
        amplitude *= 0.5;
    }
    sum / total
}

#[cfg(test)]
mod tests {
    use super::super::format::texel_size;
    use super::*;

    #[test]
    fn mips_of_a_4x4_pattern() {
        // r8unorm 4x4: rows 0..4 of values; level 1 averages 2x2 blocks.
        let texels: [u8; 16] = [
            0, 40, 80, 120, 20, 60, 100, 140, 200, 200, 0, 0, 100, 100, 0, 4,
        ];
        let size = Extent3d {
            width: 4,
            height: 4,
            depth_or_array_layers: 1,
        };
        let mut t =
            Texture::from_bytes(TextureFormat::R8Unorm, size, TextureDimension::D2, &texels)
                .unwrap();
        t.generate_mips().unwrap();
        assert_eq!(t.mip_level_count(), 3);
        // (0+40+20+60)/4 = 30, (80+120+100+140)/4 = 110, (200*2+100*2)/4 = 150, 4/4 = 1.
        assert_eq!(t.level_bytes(1), vec![30, 110, 150, 1]);
        // (30+110+150+1)/4 = 72.75 -> 73 (decoded from unorm bytes).
        assert_eq!(t.level_bytes(2), vec![73]);
        assert_eq!(t.level_bytes(0), texels.to_vec());
    }

    #[test]
    fn odd_sizes_clamp_and_3d_averages_eight() {
        // 3x1 r32float: level 1 is 1x1 = average of texels 0 and 1 (x = 0, 1).
        let bytes: Vec<u8> = [1.0f32, 3.0, 100.0]
            .iter()
            .flat_map(|f| f.to_le_bytes())
            .collect();
        let size = Extent3d {
            width: 3,
            height: 1,
            depth_or_array_layers: 1,
        };
        let mut t =
            Texture::from_bytes(TextureFormat::R32Float, size, TextureDimension::D2, &bytes)
                .unwrap();
        t.generate_mips().unwrap();
        assert_eq!(t.level_bytes(1), 2.0f32.to_le_bytes().to_vec());
        // 2x2x2 3D of 0..8: level 1 is the mean 3.5.
        let bytes: Vec<u8> = (0..8).flat_map(|i| (i as f32).to_le_bytes()).collect();
        let size = Extent3d {
            width: 2,
            height: 2,
            depth_or_array_layers: 2,
        };
        let mut t =
            Texture::from_bytes(TextureFormat::R32Float, size, TextureDimension::D3, &bytes)
                .unwrap();
        t.generate_mips().unwrap();
        assert_eq!(t.level_bytes(1), 3.5f32.to_le_bytes().to_vec());
    }

    #[test]
    fn srgb_mips_average_in_linear_space() {
        // Black and white sRGB texels average to linear 0.5 = sRGB 188.
        let size = Extent3d {
            width: 2,
            height: 1,
            depth_or_array_layers: 1,
        };
        let bytes = [0, 0, 0, 255, 255, 255, 255, 255];
        let mut t = Texture::from_bytes(
            TextureFormat::Rgba8UnormSrgb,
            size,
            TextureDimension::D2,
            &bytes,
        )
        .unwrap();
        t.generate_mips().unwrap();
        // linear_to_srgb(0.5) = 1.055 * 0.5^(1/2.4) - 0.055 = 0.7354 -> 187.5 -> 188.
        assert_eq!(t.level_bytes(1), vec![188, 188, 188, 255]);
    }

    #[test]
    fn integer_mips_are_errors() {
        let mut t = Texture::new(TextureDescriptor::d2(TextureFormat::R32Uint, 2, 2, 1)).unwrap();
        assert!(t.generate_mips().unwrap_err().0.contains("R32Uint"));
    }

    #[test]
    fn noise_is_deterministic_and_seeded() {
        let a = Texture::noise([32, 16], 7, 4).unwrap().level_bytes(0);
        let b = Texture::noise([32, 16], 7, 4).unwrap().level_bytes(0);
        let c = Texture::noise([32, 16], 8, 4).unwrap().level_bytes(0);
        assert_eq!(a, b);
        assert_ne!(a, c);
        // Grey with opaque alpha, and not constant.
        assert!(a
            .chunks(4)
            .all(|p| p[0] == p[1] && p[1] == p[2] && p[3] == 255));
        assert!(a.chunks(4).any(|p| p[0] != a[0]));
        assert!(Texture::noise([4, 4], 0, 0).is_err());
    }

    #[test]
    fn noise_lattice_values_are_the_hash() {
        // At a lattice point of octave 0 (u = 0 texel centre offsets aside),
        // one octave interpolates the four corner hashes; at exactly a
        // lattice point the value is the corner's.
        let v = value_noise(0.25, 0.5, 4, 0, 3);
        assert_eq!(v, lattice(1, 2, 0, 3));
    }

    #[test]
    fn checker_cells() {
        let t = Texture::checker([4, 4], 2, [1.0, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0, 1.0]).unwrap();
        let b = t.level_bytes(0);
        let px = |x: usize, y: usize| &b[(y * 4 + x) * 4..(y * 4 + x) * 4 + 4];
        assert_eq!(px(0, 0), [255, 0, 0, 255]);
        assert_eq!(px(1, 1), [255, 0, 0, 255]);
        assert_eq!(px(2, 0), [0, 0, 255, 255]);
        assert_eq!(px(0, 3), [0, 0, 255, 255]);
        assert_eq!(px(3, 3), [255, 0, 0, 255]);
        assert!(Texture::checker([4, 4], 0, [0.0; 4], [0.0; 4]).is_err());
    }

    #[test]
    fn cube_from_faces_stacks_layers() {
        let faces: Vec<Texture> = (0..6)
            .map(|i| {
                let size = Extent3d {
                    width: 1,
                    height: 1,
                    depth_or_array_layers: 1,
                };
                Texture::from_bytes(
                    TextureFormat::R8Unorm,
                    size,
                    TextureDimension::D2,
                    &[i as u8 * 10],
                )
                .unwrap()
            })
            .collect();
        let refs = [
            &faces[0], &faces[1], &faces[2], &faces[3], &faces[4], &faces[5],
        ];
        let cube = Texture::cube_from_faces(refs).unwrap();
        assert_eq!(cube.array_layer_count(), 6);
        assert_eq!(cube.level_bytes(0), vec![0, 10, 20, 30, 40, 50]);
        let wide = Texture::new(TextureDescriptor::d2(TextureFormat::R8Unorm, 2, 1, 1)).unwrap();
        let refs = [&faces[0], &faces[1], &wide, &faces[3], &faces[4], &faces[5]];
        assert!(Texture::cube_from_faces(refs)
            .unwrap_err()
            .0
            .contains("face 2"));
    }

    #[test]
    fn sky_has_a_sun_and_a_blue_zenith() {
        // 15 texels: texel 7's centre is the face's centre.
        let sky = Texture::sky_cube(15, [0.0, 0.0, 1.0]).unwrap();
        // The centre of +Z looks at the sun.
        let sun = sky.texel_f32(0, [7, 7, CubeFace::PositiveZ as u32], 0);
        assert!(sun[0] > 40.0, "{sun:?}");
        // The centre of +Y looks up: bluer than red.
        let up = sky.texel_f32(0, [7, 7, CubeFace::PositiveY as u32], 0);
        assert!(up[2] > up[0] && up[0] < 1.0, "{up:?}");
        // -Y is ground.
        let down = sky.texel_f32(0, [7, 7, CubeFace::NegativeY as u32], 0);
        assert!(down[2] < 0.3, "{down:?}");
        assert_eq!(texel_size(sky.format()), 8);
    }

    #[test]
    fn png_round_trip() {
        let path =
            std::env::temp_dir().join(format!("wgsim-texture-test-{}.png", std::process::id()));
        let pixels = vec![10u8, 20, 30, 255, 200, 100, 0, 128];
        image::RgbaImage::from_raw(2, 1, pixels.clone())
            .unwrap()
            .save_with_format(&path, image::ImageFormat::Png)
            .unwrap();
        let t = Texture::from_image(&path, true).unwrap();
        let linear = Texture::from_image(&path, false).unwrap();
        let _ = std::fs::remove_file(&path);
        assert_eq!(t.format(), TextureFormat::Rgba8UnormSrgb);
        assert_eq!(linear.format(), TextureFormat::Rgba8Unorm);
        assert_eq!(t.level_extent(0), [2, 1, 1]);
        assert_eq!(t.level_bytes(0), pixels);
        // Not a PNG: the error names the file.
        let bad =
            std::env::temp_dir().join(format!("wgsim-texture-test-{}.txt", std::process::id()));
        std::fs::write(&bad, b"not an image").unwrap();
        let e = Texture::from_image(&bad, false).unwrap_err();
        let _ = std::fs::remove_file(&bad);
        assert!(e.0.contains(&bad.display().to_string()), "{e}");
    }

    #[test]
    fn missing_image_names_the_file() {
        let e = Texture::from_image(Path::new("no/such/albedo.png"), true).unwrap_err();
        assert!(e.0.contains("no/such/albedo.png"), "{e}");
    }
}
