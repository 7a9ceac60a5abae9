//! The texture instruction ([`Op::Image`]): the VM gathers a whole warp's
//! operands into a request for the [`TextureUnit`] (computing implicit-LOD
//! gradients from the quads itself) and writes back the results of the
//! lanes of the exec mask.

use super::lanes::{Flow, Lanes, Run};
use super::observe::{Observer, TexelAccess};
use super::quad::quad_deriv;
use super::report::TrapKind;
#[cfg(doc)]
use crate::bytecode::Op;
use crate::bytecode::{DerivAxis, ImageOp, ImageQuery, Pc, Reg, SampleLod};
use crate::texture::{
    LoadRequest, Lod, Query, SampleRequest, StoreRequest, TextureError, TextureUnit,
};

impl<const W: usize> Lanes<W> {
    /// [`Op::Image`]: traps at this instruction if the texture unit
    /// refuses it.
    #[inline(always)]
    pub(super) fn image(&mut self, run: &mut Run<'_>, index: u32, _regs: Reg, _nregs: u32) -> Flow {
        let observer = run.observer.as_deref_mut();
        if let Err(e) = self.image_op(index, run.textures, observer, run.this) {
            run.pc = run.this;
            return Some(Err(self.trap(TrapKind::Texture(e), run.this)));
        }
        None
    }

    /// [`Op::Image`]: gather the operands of `image_ops[index]` for the
    /// whole warp into a request, hand it to the texture unit and write the
    /// results of the lanes of the exec mask.
    /// An observer sees the texels of loads and stores first.
    #[inline(never)]
    fn image_op<'o>(
        &mut self,
        index: u32,
        textures: &dyn TextureUnit,
        observer: Option<&mut (dyn Observer + 'o)>,
        pc: Pc,
    ) -> Result<(), TextureError> {
        let Some(&image) = self.image_ops.get(index as usize) else {
            return Err(TextureError(format!("image op {index} not declared")));
        };
        let mask = self.state.exec;
        if mask == 0 {
            return Ok(());
        }
        match image {
            ImageOp::Sample {
                texture,
                sampler,
                dst,
                results,
                coords,
                ncoords,
                array_index,
                array_index_signed,
                depth_ref,
                lod,
                offset,
                gather,
            } => {
                let regs = &self.regs;
                let n = ncoords as usize;
                let comp = |first: Reg| first_slices(&regs[first.idx()..], n);
                // Implicit LOD: coarse quad differences of the coordinates.
                let mut grads = [[0u32; W]; 6];
                if let SampleLod::Implicit { .. } = lod {
                    for k in 0..n {
                        let v = &regs[coords.idx() + k];
                        grads[k] = quad_deriv::<W>(v, DerivAxis::X, false);
                        grads[3 + k] = quad_deriv::<W>(v, DerivAxis::Y, false);
                    }
                }
                let (gx, gy) = grads.split_at(3);
                let lod = match lod {
                    SampleLod::Implicit { bias } => Lod::Gradient {
                        ddx: first_slices(gx, n),
                        ddy: first_slices(gy, n),
                        bias: bias.map(|b| &regs[b.idx()][..]),
                    },
                    SampleLod::Level(r) => Lod::Level(&regs[r.idx()][..]),
                    SampleLod::Gradient { ddx, ddy } => Lod::Gradient {
                        ddx: comp(ddx),
                        ddy: comp(ddy),
                        bias: None,
                    },
                };
                let req = SampleRequest {
                    texture,
                    sampler,
                    mask,
                    coords: comp(coords),
                    array_index: array_index.map(|r| &regs[r.idx()][..]),
                    array_index_signed,
                    depth_ref: depth_ref.map(|r| &regs[r.idx()][..]),
                    lod,
                    offset,
                    gather,
                };
                let mut out = self.results(dst, results);
                {
                    let [a, b, c, d] = &mut out;
                    textures.sample(&req, [&mut a[..], &mut b[..], &mut c[..], &mut d[..]])?;
                }
                self.write_results(dst, results, &out, mask);
            }
            ImageOp::Load {
                texture,
                dst,
                results,
                coords,
                ncoords,
                coords_signed,
                array_index,
                level,
                sample,
            } => {
                let regs = &self.regs;
                let c = first_slices(&regs[coords.idx()..], ncoords as usize);
                let req = LoadRequest {
                    texture,
                    mask,
                    coords: c,
                    coords_signed,
                    array_index: array_index.map(|r| &regs[r.idx()][..]),
                    level: level.map(|r| &regs[r.idx()][..]),
                    sample: sample.map(|r| &regs[r.idx()][..]),
                };
                let helpers = self.state.helpers;
                if let Some(o) = observer.filter(|_| mask & !helpers != 0) {
                    let texels = LoadRequest {
                        mask: mask & !helpers,
                        ..req
                    };
                    let access = TexelAccess {
                        image: index,
                        pc,
                        write: false,
                        texels,
                    };
                    o.texels(&access, textures);
                }
                let mut out = self.results(dst, results);
                {
                    let [a, b, c, d] = &mut out;
                    textures.load(&req, [&mut a[..], &mut b[..], &mut c[..], &mut d[..]])?;
                }
                self.write_results(dst, results, &out, mask);
            }
            ImageOp::Store {
                texture,
                coords,
                ncoords,
                coords_signed,
                array_index,
                value,
            } => {
                // Helper lanes never write.
                let mask = mask & !self.state.helpers;
                if mask == 0 {
                    return Ok(());
                }
                let regs = &self.regs;
                let c = first_slices(&regs[coords.idx()..], ncoords as usize);
                let v = |k: usize| &regs[value.idx() + k][..];
                let req = StoreRequest {
                    texture,
                    mask,
                    coords: c,
                    coords_signed,
                    array_index: array_index.map(|r| &regs[r.idx()][..]),
                    value: [v(0), v(1), v(2), v(3)],
                };
                if let Some(o) = observer {
                    let texels = LoadRequest {
                        texture,
                        mask,
                        coords: c,
                        coords_signed,
                        array_index: req.array_index,
                        level: None,
                        sample: None,
                    };
                    let access = TexelAccess {
                        image: index,
                        pc,
                        write: true,
                        texels,
                    };
                    o.texels(&access, textures);
                }
                textures.store(&req)?;
            }
            ImageOp::Query {
                texture,
                dst,
                results,
                query,
            } => {
                let n = (results as usize).min(3);
                match query {
                    ImageQuery::Size { level: Some(level) } => {
                        // The level may differ per lane: one query per
                        // distinct level.
                        let levels = self.regs[level.idx()];
                        let mut seen: Vec<(u32, [u32; 3])> = Vec::new();
                        for l in (0..W).filter(|&l| mask >> l & 1 != 0) {
                            let lv = levels[l];
                            let size = match seen.iter().find(|(k, _)| *k == lv) {
                                Some(&(_, size)) => size,
                                None => {
                                    let size =
                                        textures.query(texture, Query::Size { level: lv })?;
                                    seen.push((lv, size));
                                    size
                                }
                            };
                            for (k, &v) in size.iter().enumerate().take(n) {
                                self.regs[dst.idx() + k][l] = v;
                            }
                        }
                    }
                    _ => {
                        let q = match query {
                            ImageQuery::Size { .. } => Query::Size { level: 0 },
                            ImageQuery::NumLevels => Query::NumLevels,
                            ImageQuery::NumLayers => Query::NumLayers,
                            ImageQuery::NumSamples => Query::NumSamples,
                        };
                        let value = textures.query(texture, q)?;
                        for (k, &v) in value.iter().enumerate().take(n) {
                            self.regs[dst.idx() + k] = [v; W];
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// The current values of up to four result registers from `dst`
    /// (the texture unit leaves lanes outside the mask untouched).
    fn results(&self, dst: Reg, results: u32) -> [[u32; W]; 4] {
        let mut out = [[0u32; W]; 4];
        for (k, o) in out.iter_mut().enumerate().take(results as usize) {
            *o = self.regs[dst.idx() + k];
        }
        out
    }

    /// Write `results` registers from `dst`, lanes of `mask` only.
    fn write_results(&mut self, dst: Reg, results: u32, out: &[[u32; W]; 4], mask: u64) {
        for (k, o) in out.iter().enumerate().take(results as usize) {
            let d = &mut self.regs[dst.idx() + k];
            for l in (0..W).filter(|&l| mask >> l & 1 != 0) {
                d[l] = o[l];
            }
        }
    }
}

/// The first `n` (at most 3) of `regs` as lane slices, the rest empty.
fn first_slices<const W: usize>(regs: &[[u32; W]], n: usize) -> [&[u32]; 3] {
    let mut c: [&[u32]; 3] = [&[]; 3];
    for (slot, r) in c.iter_mut().zip(regs).take(n) {
        *slot = &r[..];
    }
    c
}
