//! Subgroups end to end: `wgsim compute SHADER --warp-size W --json` at
//! every subgroup width, each buffer compared with what warps of `W`
//! consecutive local invocation indices give, worked out here lane by lane
//! (a model of a GPU whose subgroup is that warp; the values WGSL leaves
//! indeterminate, a shuffle from past the warp, are wgsim's documented 0).

use std::process::{Command, Output};

const WORKGROUP: usize = 96;
const GROUPS: usize = 2;
const K: usize = 16;

fn wgsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wgsim"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run wgsim")
}

fn x_of(g: usize) -> u32 {
    (g as u32).wrapping_mul(2654435761) >> 24
}

/// A fold in lane order over the lanes of `warp` where `take` holds.
fn fold<T: Copy>(warp: &[u32], take: impl Fn(u32) -> bool, init: T, f: impl Fn(T, u32) -> T) -> T {
    warp.iter().copied().filter(|&x| take(x)).fold(init, f)
}

/// What a warp of `width` gives for each invocation's 16 words.
fn expected(width: usize) -> Vec<u32> {
    let mut out = vec![0u32; GROUPS * WORKGROUP * K];
    let subgroups = WORKGROUP.div_ceil(width) as u32;
    for wg in 0..GROUPS {
        for (sid, chunk) in (0..WORKGROUP).collect::<Vec<_>>().chunks(width).enumerate() {
            let xs: Vec<u32> = chunk.iter().map(|&li| x_of(wg * WORKGROUP + li)).collect();
            let sum = fold(&xs, |x| x % 3 != 0, 0u32, |a, x| a.wrapping_add(x));
            let ballot = xs
                .iter()
                .enumerate()
                .filter(|(_, &x)| x % 2 == 1)
                .fold(0u64, |m, (l, _)| m | 1 << l);
            let max = fold(&xs, |_| true, i32::MIN, |a, x| a.max(x as i32 - 100));
            let fsum = fold(&xs, |_| true, 0.0f32, |a, x| x as f32 * 0.37 + a);
            let first_even = xs.iter().copied().find(|x| x % 2 == 0).unwrap_or(0);
            let all = xs.iter().all(|&x| x < 200) as u32;
            let any = xs.contains(&7) as u32;
            for (lane, &li) in chunk.iter().enumerate() {
                let x = xs[lane];
                let read = |s: Option<usize>| s.and_then(|s| xs.get(s).copied()).unwrap_or(0);
                let o = &mut out[(wg * WORKGROUP + li) * K..][..K];
                o[0] = if !x.is_multiple_of(3) { sum } else { 0 };
                o[1] = xs[..lane].iter().fold(0u32, |a, &v| a.wrapping_add(v));
                o[2] = ballot as u32;
                o[3] = (ballot >> 32) as u32;
                o[4] = read(Some(lane ^ 3));
                o[5] = read(Some(lane + 5));
                o[6] = width as u32;
                o[7] = lane as u32;
                o[8] = sid as u32;
                o[9] = subgroups;
                o[10] = max as u32;
                o[11] = fsum.to_bits();
                o[12] = if x.is_multiple_of(2) { first_even } else { 0 };
                o[13] = all + 2 * any;
                o[14] = read(Some(lane ^ 1)) + (read(Some(lane / 4 * 4 + 3)) << 16);
                o[15] = (0..x & 3).fold(0u32, |t, k| {
                    let lanes = xs.iter().filter(|&&v| v & 3 > k).count() as u32;
                    t + (lanes << (8 * k))
                });
            }
        }
    }
    out
}

fn run(width: usize) -> Vec<u32> {
    let size = (GROUPS * WORKGROUP * K * 4).to_string();
    let o = wgsim(&[
        "compute",
        "tests/subgroups/warps.wgsl",
        "--dispatch",
        &GROUPS.to_string(),
        "--buffer",
        &format!("0:0:{size}"),
        "--warp-size",
        &width.to_string(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    doc["buffers"][0]["u32"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as u32)
        .collect()
}

#[test]
fn subgroups_are_warps_of_consecutive_local_indices_at_every_width() {
    const NAMES: [&str; K] = [
        "subgroupAdd under divergence",
        "subgroupExclusiveAdd",
        "ballot.x",
        "ballot.y",
        "subgroupShuffleXor",
        "subgroupShuffleDown",
        "subgroup_size",
        "subgroup_invocation_id",
        "subgroup_id",
        "num_subgroups",
        "subgroupMax (i32)",
        "subgroupAdd (f32)",
        "subgroupBroadcastFirst in a branch",
        "subgroupAll / subgroupAny",
        "quadSwapX / quadBroadcast",
        "subgroupAdd in a loop",
    ];
    for width in [4, 8, 16, 32, 64] {
        let (got, want) = (run(width), expected(width));
        assert_eq!(got.len(), want.len());
        let wrong: Vec<String> = (0..got.len())
            .filter(|&i| got[i] != want[i])
            .take(8)
            .map(|i| {
                format!(
                    "invocation {} {}: got {:#x}, expected {:#x}",
                    i / K,
                    NAMES[i % K],
                    got[i],
                    want[i]
                )
            })
            .collect();
        assert!(wrong.is_empty(), "warp size {width}:\n{}", wrong.join("\n"));
    }
    // The results really depend on the width (not one answer for all).
    assert_ne!(expected(4), expected(64));
}

#[test]
fn subgroups_refuse_warps_narrower_than_four_lanes() {
    for width in ["1", "2"] {
        let o = wgsim(&[
            "compute",
            "tests/subgroups/warps.wgsl",
            "--dispatch",
            "1",
            "--buffer",
            "0:0:6144",
            "--warp-size",
            width,
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success());
        assert!(
            err.contains("subgroup") && err.contains(&format!("not {width}")),
            "{err}"
        );
    }
}

/// A fragment shader's subgroup is its warp of 2x2 quads, helper lanes
/// included: on a triangle whose diagonal edge cuts quads, every covered
/// pixel still reads its quad neighbours (`quadSwapX/Y` of the position
/// differ by one pixel), its lane's place in the quad matches its pixel,
/// `subgroup_size` is the warp width, and the lanes a ballot counts are
/// whole quads.
#[test]
fn fragment_subgroups_are_warps_of_quads_with_their_helper_lanes() {
    use wgsim_runtime::scene::{Scene, SceneOptions, TargetImage};
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("subgroups-fragment");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let shader = "
enable subgroups;
@vertex fn vs(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> {
    return vec4<f32>(p, 1.0);
}
@fragment fn fs(@builtin(position) p: vec4<f32>,
                @builtin(subgroup_invocation_id) lane: u32,
                @builtin(subgroup_size) size: u32) -> @location(0) vec4<f32> {
    let dx = abs(quadSwapX(p.x) - p.x);
    let dy = abs(quadSwapY(p.y) - p.y);
    let votes = countOneBits(subgroupBallot(true));
    let lanes = votes.x + votes.y;
    return vec4<f32>(dx + 10.0 * dy, f32(lane % 4u), f32(size), f32(lanes % 4u));
}
";
    // A triangle over the lower-left half of a 10x10 target: the diagonal
    // cuts quads, whose uncovered pixels become helpers.
    let scene = "size = [10, 10]
[targets.color]
format = \"rgba32float\"
[meshes.tri]
kind = \"inline\"
positions = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [-1.0, 1.0, 0.0]]
[[pass]]
color = [{ target = \"color\", clear = [-1, -1, -1, -1] }]
[[pass.draw]]
shader = \"s.wgsl\"
mesh = \"tri\"
";
    std::fs::write(dir.join("scene.toml"), scene).unwrap();
    std::fs::write(dir.join("s.wgsl"), shader).unwrap();
    for width in [4, 8, 16, 32, 64] {
        let mut options = SceneOptions::default();
        options.render.warp_size = width;
        let s = Scene::load(&dir.join("scene.toml"), &options).unwrap();
        let out = s.render(&options).unwrap();
        let TargetImage::Color(c) = &out.targets["color"] else {
            panic!("not a colour target");
        };
        let mut covered = 0;
        for y in 0..10 {
            for x in 0..10 {
                let v = c.decode_texel(x, y, 0).unwrap();
                if v[0] == -1.0 {
                    continue;
                }
                covered += 1;
                let at = format!("width {width} pixel ({x}, {y}): {v:?}");
                assert_eq!(v[0], 11.0, "quad neighbours one pixel away: {at}");
                assert_eq!(v[1], ((x & 1) + 2 * (y & 1)) as f32, "TL, TR, BL, BR: {at}");
                assert_eq!(v[2], width as f32, "{at}");
                assert_eq!(v[3], 0.0, "whole quads vote: {at}");
            }
        }
        // The diagonal (x + y = 9) and below: 55 pixels, more or less its
        // edge pixels by the top-left rule.
        assert!((45..=55).contains(&covered), "{covered} pixels covered");
    }
}
