//! Which invocation made an access: the checkers number invocations as
//! ordered pairs `(hi, lo)` of `u32` (cheap to keep in shadow state and to
//! compare), and a [`Numbering`] turns a pair back into the
//! [`Invocation`] a report names.
//!
//! - A compute dispatch: `(linear workgroup index, local invocation index)`.
//! - A render pass: a vertex invocation is `(draw << 16 | instance - first
//!   instance, vertex_index)`; a fragment invocation is `(1 << 31 |
//!   primitive, y << 18 | x << 5 | sample + 1)`, where `primitive` counts
//!   the rasterized primitives of the pass's draws in draw order and the
//!   sample is 0 without per-sample shading. Pixels fit 13 bits
//!   (`maxTextureDimension2D` is 8192) and samples 16; a pass with more
//!   draws, instances or primitives than the pairs hold is refused before
//!   it runs ([`RenderNumbering::begin_draw`]).
//!
//! The pair depends only on what the invocation is, never on the order in
//! which warps ran, so a checker that keeps the lowest pairs reports the
//! same invocations at every warp width and thread count.

use std::fmt;

/// An invocation, as a report names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Invocation {
    Compute {
        workgroup_id: [u32; 3],
        local_invocation_id: [u32; 3],
    },
    Vertex {
        /// The draw's index in its pass.
        draw: u32,
        vertex_index: u32,
        instance_index: u32,
    },
    Fragment {
        draw: u32,
        /// The index among the draw's rasterized primitives (after
        /// clipping and culling, all instances in order).
        primitive: u32,
        /// The pixel.
        position: [u32; 2],
        /// The sample, with per-sample shading.
        sample: Option<u32>,
    },
}

impl Invocation {
    /// The compute invocation's workgroup, if it is one.
    pub fn workgroup_id(&self) -> Option<[u32; 3]> {
        match *self {
            Invocation::Compute { workgroup_id, .. } => Some(workgroup_id),
            _ => None,
        }
    }

    /// Its fields for a JSON report (flattened into the access's object).
    pub fn json_fields(&self) -> serde_json::Map<String, serde_json::Value> {
        let value = match *self {
            Invocation::Compute {
                workgroup_id,
                local_invocation_id,
            } => serde_json::json!({
                "workgroup_id": workgroup_id,
                "local_invocation_id": local_invocation_id,
            }),
            Invocation::Vertex {
                draw,
                vertex_index,
                instance_index,
            } => serde_json::json!({
                "stage": "vertex",
                "draw": draw,
                "vertex_index": vertex_index,
                "instance_index": instance_index,
            }),
            Invocation::Fragment {
                draw,
                primitive,
                position,
                sample,
            } => serde_json::json!({
                "stage": "fragment",
                "draw": draw,
                "primitive": primitive,
                "position": position,
                "sample": sample,
            }),
        };
        match value {
            serde_json::Value::Object(map) => map,
            _ => unreachable!("an object"),
        }
    }
}

impl fmt::Display for Invocation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Invocation::Compute {
                workgroup_id: [wx, wy, wz],
                local_invocation_id: [lx, ly, lz],
            } => write!(f, "workgroup ({wx}, {wy}, {wz}) local ({lx}, {ly}, {lz})"),
            Invocation::Vertex {
                draw,
                vertex_index,
                instance_index,
            } => write!(
                f,
                "vertex {vertex_index} instance {instance_index} of draw {draw}"
            ),
            Invocation::Fragment {
                draw,
                primitive,
                position: [x, y],
                sample,
            } => {
                write!(f, "fragment ({x}, {y})")?;
                if let Some(s) = sample {
                    write!(f, " sample {s}")?;
                }
                write!(f, " of draw {draw} (rasterized primitive {primitive})")
            }
        }
    }
}

/// How a run's invocations are numbered.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Numbering {
    Dispatch {
        groups: [u32; 3],
        workgroup_size: [u32; 3],
    },
    RenderPass(RenderNumbering),
}

impl Numbering {
    /// The invocation numbered `(hi, lo)`.
    pub fn decode(&self, (hi, lo): (u32, u32)) -> Invocation {
        match self {
            Numbering::Dispatch {
                groups: [gx, gy, _],
                workgroup_size: [sx, sy, _],
            } => {
                let (gx, gy, sx, sy) = ((*gx).max(1), (*gy).max(1), (*sx).max(1), (*sy).max(1));
                Invocation::Compute {
                    workgroup_id: [hi % gx, (hi / gx) % gy, hi / (gx * gy)],
                    local_invocation_id: [lo % sx, (lo / sx) % sy, lo / (sx * sy)],
                }
            }
            Numbering::RenderPass(r) => r.decode((hi, lo)),
        }
    }
}

/// The draws of a render pass, as far as their invocations' numbers need.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RenderNumbering {
    draws: Vec<DrawNumbers>,
    /// Rasterized primitives numbered so far.
    primitives: u32,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct DrawNumbers {
    first_instance: u32,
    /// The pass-wide number of the draw's first rasterized primitive.
    first_primitive: u32,
}

const FRAGMENT: u32 = 1 << 31;
const MAX_DRAWS: usize = 1 << 15;
const MAX_INSTANCES: u32 = 1 << 16;

impl RenderNumbering {
    /// A draw of `instances` starts; its number, or why the pass has too
    /// many draws or instances to number.
    pub fn begin_draw(&mut self, instances: std::ops::Range<u32>) -> Result<u32, String> {
        if self.draws.len() >= MAX_DRAWS {
            return Err(format!(
                "a pass of more than {MAX_DRAWS} draws is too many to check"
            ));
        }
        if instances.len() as u64 > u64::from(MAX_INSTANCES) {
            return Err(format!(
                "a draw of {} instances is too many to check (at most {MAX_INSTANCES})",
                instances.len()
            ));
        }
        self.draws.push(DrawNumbers {
            first_instance: instances.start,
            first_primitive: self.primitives,
        });
        Ok(self.draws.len() as u32 - 1)
    }

    /// The current draw rasterizes `count` primitives; or why the pass
    /// has too many to number.
    pub fn primitives(&mut self, count: usize) -> Result<(), String> {
        match u32::try_from(count)
            .ok()
            .and_then(|c| self.primitives.checked_add(c))
            .filter(|&n| n < FRAGMENT)
        {
            Some(n) => {
                self.primitives = n;
                Ok(())
            }
            None => Err(format!(
                "a pass of more than {FRAGMENT} rasterized primitives is too many to check"
            )),
        }
    }

    /// The number of vertex `vertex_index`, instance `instance` of the
    /// current draw.
    pub fn vertex(&self, vertex_index: u32, instance: u32) -> (u32, u32) {
        let draw = self.draws.len().saturating_sub(1);
        let first = self.draws.get(draw).map_or(0, |d| d.first_instance);
        (
            (draw as u32) << 16 | instance.wrapping_sub(first) & (MAX_INSTANCES - 1),
            vertex_index,
        )
    }

    /// The number of the fragment at pixel `(x, y)` (`sample`: with
    /// per-sample shading) of the current draw's rasterized primitive
    /// `primitive`.
    pub fn fragment(&self, primitive: u32, [x, y]: [u32; 2], sample: Option<u32>) -> (u32, u32) {
        let first = self.draws.last().map_or(0, |d| d.first_primitive);
        let sample = sample.map_or(0, |s| (s & 15) + 1);
        (
            FRAGMENT | (first + primitive),
            (y & 0x1fff) << 18 | (x & 0x1fff) << 5 | sample,
        )
    }

    fn decode(&self, (hi, lo): (u32, u32)) -> Invocation {
        if hi & FRAGMENT == 0 {
            let draw = hi >> 16;
            let first = self
                .draws
                .get(draw as usize)
                .map_or(0, |d| d.first_instance);
            return Invocation::Vertex {
                draw,
                vertex_index: lo,
                instance_index: first.wrapping_add(hi & (MAX_INSTANCES - 1)),
            };
        }
        let primitive = hi & !FRAGMENT;
        let draw = self
            .draws
            .partition_point(|d| d.first_primitive <= primitive)
            .saturating_sub(1);
        let first = self.draws.get(draw).map_or(0, |d| d.first_primitive);
        Invocation::Fragment {
            draw: draw as u32,
            primitive: primitive - first,
            position: [(lo >> 5) & 0x1fff, lo >> 18],
            sample: (lo & 31).checked_sub(1),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn render_numbers_decode_to_their_invocations() {
        let mut n = RenderNumbering::default();
        assert_eq!(n.begin_draw(5..7), Ok(0));
        n.primitives(10).unwrap();
        let v = n.vertex(41, 6);
        let f = n.fragment(9, [8191, 17], None);
        assert_eq!(n.begin_draw(0..1), Ok(1));
        // A draw whose primitives were all culled.
        n.primitives(0).unwrap();
        assert_eq!(n.begin_draw(0..1), Ok(2));
        n.primitives(3).unwrap();
        let g = n.fragment(2, [3, 8191], Some(15));
        let numbering = Numbering::RenderPass(n);
        assert_eq!(
            numbering.decode(v),
            Invocation::Vertex {
                draw: 0,
                vertex_index: 41,
                instance_index: 6
            }
        );
        assert_eq!(
            numbering.decode(f),
            Invocation::Fragment {
                draw: 0,
                primitive: 9,
                position: [8191, 17],
                sample: None
            }
        );
        assert_eq!(
            numbering.decode(g),
            Invocation::Fragment {
                draw: 2,
                primitive: 2,
                position: [3, 8191],
                sample: Some(15)
            }
        );
        assert_eq!(
            numbering.decode(g).to_string(),
            "fragment (3, 8191) sample 15 of draw 2 (rasterized primitive 2)"
        );
    }

    #[test]
    fn passes_too_big_to_number_are_refused() {
        let mut n = RenderNumbering::default();
        assert!(n
            .begin_draw(0..70_000)
            .unwrap_err()
            .contains("70000 instances"));
        n.begin_draw(0..1).unwrap();
        assert!(n.primitives(usize::MAX).is_err());
        n.primitives((FRAGMENT - 1) as usize).unwrap();
        assert!(n.primitives(1).is_err());
    }

    #[test]
    fn dispatch_numbers_decode_to_workgroup_and_local_ids() {
        let n = Numbering::Dispatch {
            groups: [2, 3, 4],
            workgroup_size: [8, 2, 1],
        };
        assert_eq!(
            n.decode((2 * 3 + 2 + 1, 8 + 5)),
            Invocation::Compute {
                workgroup_id: [1, 1, 1],
                local_invocation_id: [5, 1, 0]
            }
        );
    }
}
