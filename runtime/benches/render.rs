//! Render pipeline costs: the synthetic scenes of `shaders/bench/` (the
//! `minimal` baseline and one scene per effect: depth, blending, 4x MSAA,
//! derivatives, discard, trilinear texture, and all of them) at 256x256 on
//! one thread, and the shipped `pbr` scene at 512x512.
//!
//! Run with `cargo bench -p wgsim-runtime --bench render`; criterion prints
//! each scene's time with a confidence interval and `thrpt` in elements
//! (= target pixels) per second. `wgsim bench render` gives the same
//! comparison as ratios, round-robin in one run.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::path::Path;
use std::time::Duration;
use wgsim_runtime::render::RenderOptions;
use wgsim_runtime::scene::{Scene, SceneOptions};

/// The synthetic scenes, baseline first.
const EFFECTS: [&str; 8] = [
    "minimal",
    "depth",
    "blend",
    "msaa4",
    "derivatives",
    "discard",
    "texture",
    "all",
];

/// Options for one thread (tiles shaded on the calling thread).
fn options(size: [u32; 2]) -> SceneOptions {
    SceneOptions {
        size: Some(size),
        render: RenderOptions {
            parallel: false,
            ..RenderOptions::default()
        },
        ..SceneOptions::default()
    }
}

fn load(dir: &str, name: &str, options: &SceneOptions) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shaders")
        .join(dir)
        .join(format!("{name}.toml"));
    Scene::load(&path, options).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn effects(c: &mut Criterion) {
    let size = [256, 256];
    let options = options(size);
    let mut group = c.benchmark_group("effects-256x256");
    group.throughput(Throughput::Elements(u64::from(size[0] * size[1])));
    group.sample_size(20);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(3));
    for name in EFFECTS {
        let scene = load("bench", name, &options);
        group.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| scene.render(&options).unwrap())
        });
    }
    group.finish();
}

fn shipped(c: &mut Criterion) {
    let size = [512, 512];
    let options = options(size);
    let mut group = c.benchmark_group("scenes-512x512");
    group.throughput(Throughput::Elements(u64::from(size[0] * size[1])));
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(4));
    let scene = load("scenes", "pbr", &options);
    group.bench_function(BenchmarkId::from_parameter("pbr"), |b| {
        b.iter(|| scene.render(&options).unwrap())
    });
    group.finish();
}

criterion_group!(benches, effects, shipped);
criterion_main!(benches);
