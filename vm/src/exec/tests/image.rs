//! Texture instructions and the requests the texture unit sees.

use super::quad::{fl, quad_program};
use super::*;

/// One texture-unit call, copied out of its request.
#[derive(Clone, Debug, Default, PartialEq)]
struct Seen {
    call: &'static str,
    texture: u32,
    sampler: u32,
    mask: u64,
    coords: Vec<Vec<u32>>,
    signed: bool,
    array_index: Option<Vec<u32>>,
    depth_ref: Option<Vec<u32>>,
    level: Option<Vec<u32>>,
    ddx: Vec<Vec<u32>>,
    ddy: Vec<Vec<u32>>,
    bias: Option<Vec<u32>>,
    offset: [i32; 3],
    sample: Option<Vec<u32>>,
    value: Vec<Vec<u32>>,
    query: Option<Query>,
}

/// A texture unit that records its requests and answers
/// `out[c][l] = 1000 * (c + 1) + l`, queries with `[level + 8, 4, 2]`.
#[derive(Default)]
struct Recorder {
    seen: Mutex<Vec<Seen>>,
    fail: bool,
}

fn owned(s: &[&[u32]]) -> Vec<Vec<u32>> {
    s.iter()
        .filter(|c| !c.is_empty())
        .map(|c| c.to_vec())
        .collect()
}

fn fill(mask: u64, out: [&mut [u32]; 4]) {
    for (c, o) in out.into_iter().enumerate() {
        for (l, v) in o.iter_mut().enumerate() {
            if mask >> l & 1 != 0 {
                *v = 1000 * (c as u32 + 1) + l as u32;
            }
        }
    }
}

impl TextureUnit for Recorder {
    fn sample(&self, req: &SampleRequest, out: [&mut [u32]; 4]) -> Result<(), TextureError> {
        if self.fail {
            return Err(TextureError("texture 0 is not bound".into()));
        }
        let mut seen = Seen {
            call: "sample",
            texture: req.texture,
            sampler: req.sampler,
            mask: req.mask,
            coords: owned(&req.coords),
            signed: req.array_index_signed,
            array_index: req.array_index.map(<[u32]>::to_vec),
            depth_ref: req.depth_ref.map(<[u32]>::to_vec),
            offset: req.offset,
            ..Seen::default()
        };
        match req.lod {
            Lod::Level(l) => seen.level = Some(l.to_vec()),
            Lod::Gradient { ddx, ddy, bias } => {
                seen.ddx = owned(&ddx);
                seen.ddy = owned(&ddy);
                seen.bias = bias.map(<[u32]>::to_vec);
            }
        }
        self.seen.lock().unwrap().push(seen);
        fill(req.mask, out);
        Ok(())
    }
    fn load(&self, req: &LoadRequest, out: [&mut [u32]; 4]) -> Result<(), TextureError> {
        self.seen.lock().unwrap().push(Seen {
            call: "load",
            texture: req.texture,
            mask: req.mask,
            coords: owned(&req.coords),
            signed: req.coords_signed,
            array_index: req.array_index.map(<[u32]>::to_vec),
            level: req.level.map(<[u32]>::to_vec),
            sample: req.sample.map(<[u32]>::to_vec),
            ..Seen::default()
        });
        fill(req.mask, out);
        Ok(())
    }
    fn store(&self, req: &StoreRequest) -> Result<(), TextureError> {
        self.seen.lock().unwrap().push(Seen {
            call: "store",
            texture: req.texture,
            mask: req.mask,
            coords: owned(&req.coords),
            signed: req.coords_signed,
            array_index: req.array_index.map(<[u32]>::to_vec),
            value: owned(&req.value),
            ..Seen::default()
        });
        Ok(())
    }
    fn query(&self, texture: u32, query: Query) -> Result<[u32; 3], TextureError> {
        self.seen.lock().unwrap().push(Seen {
            call: "query",
            texture,
            query: Some(query),
            ..Seen::default()
        });
        Ok(match query {
            Query::Size { level } => [level + 8, 4, 2],
            _ => [5, 0, 0],
        })
    }
}

fn slot(dim: ImageDim, arrayed: bool, class: ImageClass) -> TextureSlot {
    TextureSlot {
        binding: (0, 1),
        dim,
        arrayed,
        class,
        name: "t".into(),
        type_name: "texture".into(),
    }
}

const SAMPLED: ImageClass = ImageClass::Sampled {
    kind: crate::bytecode::ScalarKind::Float,
    multisampled: false,
};

/// A fragment program running `images` (one `Op::Image` each) over
/// `num_regs` registers with texture `slot` and one sampler.
fn image_program(images: Vec<ImageOp>, num_regs: u32, slot: TextureSlot) -> Program {
    let code = images
        .iter()
        .enumerate()
        .map(|(i, image)| {
            let (regs, nregs) = image.reg_window();
            Op::Image {
                index: i as u32,
                regs,
                nregs,
            }
        })
        .collect();
    let mut p = quad_program(code, num_regs, vec![]);
    p.uses_derivatives = images.iter().any(ImageOp::implicit_lod);
    p.image_ops = images;
    p.textures = vec![slot];
    p.samplers = vec![SamplerSlot {
        binding: (0, 2),
        comparison: false,
        name: "s".into(),
    }];
    p
}

fn lanes(v: &[f32]) -> Vec<u32> {
    v.iter().map(|&x| fl(x)).collect()
}

#[test]
fn implicit_lod_sampling_passes_quad_gradients_and_bias() {
    // u = 0.5 + 0.25 x, v = 0.25 + 0.125 y in quad 0 (helpers on its
    // right column) and 2u, 2v in quad 1: exact in f32.
    let (u, v, bias, dst) = (Reg(0), Reg(1), Reg(2), Reg(3));
    let sample = ImageOp::Sample {
        texture: 0,
        sampler: 0,
        dst,
        results: 4,
        coords: u,
        ncoords: 2,
        array_index: Some(Reg(7)),
        array_index_signed: true,
        depth_ref: None,
        lod: SampleLod::Implicit { bias: Some(bias) },
        offset: [1, -2, 0],
        gather: None,
    };
    let p = image_program(vec![sample], 8, slot(ImageDim::D2, true, SAMPLED));
    let unit = Recorder::default();
    let mut warp = Warp::new(&p, 8).unwrap();
    warp.start_with_helpers(0b0101_0101, 0b1010_1010);
    let us = [0.5, 0.75, 0.5, 0.75, 1.0, 1.5, 1.0, 1.5];
    let vs = [0.25, 0.25, 0.375, 0.375, 0.5, 0.5, 0.75, 0.75];
    for l in 0..8 {
        warp.reg_mut(u)[l] = fl(us[l]);
        warp.reg_mut(v)[l] = fl(vs[l]);
        warp.reg_mut(bias)[l] = fl(-1.0);
        warp.reg_mut(Reg(7))[l] = (l as i32 - 2) as u32;
    }
    let status = warp
        .run_with(&p, &[&[]], &unit, &ExecOptions::default())
        .unwrap();
    assert_eq!(status, Status::Done);
    let seen = unit.seen.lock().unwrap().clone();
    let [s] = &seen[..] else { panic!("{seen:?}") };
    assert_eq!(s.call, "sample");
    assert_eq!(s.mask, 0xff, "active and helper lanes are sampled");
    assert_eq!(s.coords, [lanes(&us), lanes(&vs)]);
    assert_eq!(
        s.ddx,
        [
            lanes(&[0.25, 0.25, 0.25, 0.25, 0.5, 0.5, 0.5, 0.5]),
            lanes(&[0.0; 8])
        ]
    );
    assert_eq!(
        s.ddy,
        [
            lanes(&[0.0; 8]),
            lanes(&[0.125, 0.125, 0.125, 0.125, 0.25, 0.25, 0.25, 0.25])
        ]
    );
    assert_eq!(s.bias, Some(lanes(&[-1.0; 8])));
    assert_eq!(s.offset, [1, -2, 0]);
    assert!(s.signed);
    assert_eq!(
        s.array_index,
        Some((0..8).map(|l| (l - 2) as u32).collect())
    );
    for c in 0..4 {
        let want: Vec<u32> = (0..8).map(|l| 1000 * (c + 1) + l).collect();
        assert_eq!(warp.reg(dst.offset(c)), want);
    }
}

#[test]
fn explicit_level_grad_and_compare_sampling() {
    let depth = ImageClass::Depth {
        multisampled: false,
    };
    let (x, y, z, lvl, dref, dst) = (Reg(0), Reg(1), Reg(2), Reg(3), Reg(4), Reg(5));
    let (gx, gy) = (Reg(6), Reg(9));
    let images = vec![
        ImageOp::Sample {
            texture: 0,
            sampler: 0,
            dst,
            results: 1,
            coords: x,
            ncoords: 3,
            array_index: None,
            array_index_signed: false,
            depth_ref: Some(dref),
            lod: SampleLod::Level(lvl),
            offset: [0; 3],
            gather: None,
        },
        ImageOp::Sample {
            texture: 0,
            sampler: 0,
            dst: Reg(12),
            results: 1,
            coords: x,
            ncoords: 3,
            array_index: None,
            array_index_signed: false,
            depth_ref: None,
            lod: SampleLod::Gradient { ddx: gx, ddy: gy },
            offset: [0; 3],
            gather: None,
        },
    ];
    let p = image_program(images, 13, slot(ImageDim::Cube, false, depth));
    assert!(!p.uses_derivatives);
    let unit = Recorder::default();
    let mut warp = Warp::new(&p, 4).unwrap();
    warp.start(0b0110);
    for l in 0..4 {
        for (k, r) in [x, y, z].into_iter().enumerate() {
            warp.reg_mut(r)[l] = fl((10 * k + l) as f32);
        }
        warp.reg_mut(lvl)[l] = fl(2.5);
        warp.reg_mut(dref)[l] = fl(0.5);
        for k in 0..3 {
            warp.reg_mut(gx.offset(k))[l] = fl(k as f32);
            warp.reg_mut(gy.offset(k))[l] = fl(-(k as f32));
        }
        warp.reg_mut(dst)[l] = 77;
        warp.reg_mut(Reg(12))[l] = 77;
    }
    warp.run_with(&p, &[&[]], &unit, &ExecOptions::default())
        .unwrap();
    let seen = unit.seen.lock().unwrap().clone();
    let [a, b] = &seen[..] else {
        panic!("{seen:?}")
    };
    assert_eq!(a.mask, 0b0110);
    assert_eq!(a.coords.len(), 3);
    assert_eq!(a.coords[2], lanes(&[20.0, 21.0, 22.0, 23.0]));
    assert_eq!(a.level, Some(lanes(&[2.5; 4])));
    assert_eq!(a.depth_ref, Some(lanes(&[0.5; 4])));
    assert!(a.ddx.is_empty() && a.bias.is_none());
    assert_eq!(
        b.ddx,
        [lanes(&[0.0; 4]), lanes(&[1.0; 4]), lanes(&[2.0; 4])]
    );
    assert_eq!(
        b.ddy,
        [lanes(&[-0.0; 4]), lanes(&[-1.0; 4]), lanes(&[-2.0; 4])]
    );
    assert!(b.level.is_none() && b.depth_ref.is_none());
    // One result register each; lanes outside the mask are untouched.
    assert_eq!(warp.reg(dst), [77, 1001, 1002, 77]);
    assert_eq!(warp.reg(Reg(12)), [77, 1001, 1002, 77]);
}

#[test]
fn load_store_and_query_requests() {
    let storage = ImageClass::Storage {
        format: crate::texture::StorageFormat::Rgba32Uint,
        read: true,
        write: true,
    };
    let (cx, cy, layer, dst, value, size, levels) =
        (Reg(0), Reg(1), Reg(2), Reg(3), Reg(7), Reg(11), Reg(14));
    let lvl = Reg(15);
    let images = vec![
        ImageOp::Load {
            texture: 0,
            dst,
            results: 4,
            coords: cx,
            ncoords: 2,
            coords_signed: true,
            array_index: Some(layer),
            level: None,
            sample: None,
        },
        ImageOp::Store {
            texture: 0,
            coords: cx,
            ncoords: 2,
            coords_signed: true,
            array_index: Some(layer),
            value,
        },
        ImageOp::Query {
            texture: 0,
            dst: size,
            results: 2,
            query: ImageQuery::Size { level: Some(lvl) },
        },
        ImageOp::Query {
            texture: 0,
            dst: levels,
            results: 1,
            query: ImageQuery::NumLevels,
        },
    ];
    let p = image_program(images, 16, slot(ImageDim::D2, true, storage));
    let unit = Recorder::default();
    let mut warp = Warp::new(&p, 4).unwrap();
    warp.start_with_helpers(0b0011, 0b0100);
    for l in 0..4u32 {
        warp.reg_mut(cx)[l as usize] = l;
        warp.reg_mut(cy)[l as usize] = 10 + l;
        warp.reg_mut(layer)[l as usize] = 3;
        for k in 0..4 {
            warp.reg_mut(value.offset(k))[l as usize] = 100 * k + l;
        }
        // Levels 0, 1, 0 for lanes 0..3 (lane 3 is idle).
        warp.reg_mut(lvl)[l as usize] = l % 2;
    }
    warp.run_with(&p, &[&[]], &unit, &ExecOptions::default())
        .unwrap();
    let seen = unit.seen.lock().unwrap().clone();
    let [load, store, q0, q1, q2] = &seen[..] else {
        panic!("{seen:?}")
    };
    assert_eq!((load.call, load.mask), ("load", 0b0111));
    assert_eq!(load.coords, [vec![0, 1, 2, 3], vec![10, 11, 12, 13]]);
    assert!(load.signed);
    assert_eq!(load.array_index, Some(vec![3; 4]));
    assert!(load.level.is_none() && load.sample.is_none());
    assert_eq!(warp.reg(dst.offset(2))[..3], [3000, 3001, 3002]);
    // The helper lane (2) does not store.
    assert_eq!((store.call, store.mask), ("store", 0b0011));
    assert_eq!(store.value[3], [300, 301, 302, 303]);
    // One size query per distinct level; then the level count.
    assert_eq!(q0.query, Some(Query::Size { level: 0 }));
    assert_eq!(q1.query, Some(Query::Size { level: 1 }));
    assert_eq!(q2.query, Some(Query::NumLevels));
    assert_eq!(warp.reg(size)[..3], [8, 9, 8]);
    assert_eq!(warp.reg(size.offset(1))[..3], [4, 4, 4]);
    assert_eq!(warp.reg(levels), [5; 4]);
}

#[test]
fn texture_errors_trap_at_their_instruction() {
    let sample = ImageOp::Sample {
        texture: 0,
        sampler: 0,
        dst: Reg(2),
        results: 4,
        coords: Reg(0),
        ncoords: 2,
        array_index: None,
        array_index_signed: false,
        depth_ref: None,
        lod: SampleLod::Level(Reg(0)),
        offset: [0; 3],
        gather: None,
    };
    let mut p = image_program(vec![sample], 6, slot(ImageDim::D2, false, SAMPLED));
    p.code.insert(
        0,
        Op::Mov {
            dst: Reg(1),
            src: Reg(0),
        },
    );
    p.debug.locs.push(SourceLoc::default());
    let unit = Recorder {
        fail: true,
        ..Recorder::default()
    };
    let mut warp = Warp::new(&p, 4).unwrap();
    warp.start(0xf);
    let trap = warp
        .run_with(&p, &[&[]], &unit, &ExecOptions::default())
        .unwrap_err();
    assert_eq!(trap.pc, 1);
    assert_eq!(
        trap.kind,
        TrapKind::Texture(TextureError("texture 0 is not bound".into()))
    );
    // `run` has no texture unit at all.
    let mut warp = Warp::new(&p, 4).unwrap();
    warp.start(0xf);
    let trap = warp.run(&p, &[&[]], &ExecOptions::default()).unwrap_err();
    assert!(matches!(trap.kind, TrapKind::Texture(_)), "{trap}");
    // Verification checks image ops against the texture slots.
    let mut bad = p.clone();
    bad.textures.clear();
    assert!(bad.verify().is_err());
    let mut bad = p.clone();
    bad.image_ops.clear();
    assert!(bad.verify().is_err());
    let mut bad = p;
    bad.code[1] = Op::Image {
        index: 0,
        regs: Reg(2),
        nregs: 1,
    };
    assert!(bad.verify().is_err(), "operands outside the window");
}
