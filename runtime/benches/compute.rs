//! Compute throughput: invocations per second of a few kernels from
//! `shaders/compute/`, per warp width, on one and two threads.
//!
//! Run with `cargo bench -p wgsim-runtime --bench compute`; criterion prints
//! `thrpt` in elements (= invocations) per second.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::time::Duration;
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::compute::{dispatch, Buffer, ComputeOptions};
use wgsim_vm::bytecode::Program;

struct Kernel {
    name: &'static str,
    groups: [u32; 3],
    buffers: Vec<Buffer>,
}

fn load(name: &str) -> Program {
    let path = format!(
        "{}/../shaders/compute/{name}.wgsl",
        env!("CARGO_MANIFEST_DIR")
    );
    let source = std::fs::read_to_string(&path).expect("kernel source");
    let module = ShaderModule::parse(&path, &source).unwrap_or_else(|e| panic!("{e}"));
    compile(&module, None, &CompileOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn kernels() -> Vec<Kernel> {
    let n = 1 << 20;
    vec![
        Kernel {
            name: "blinn_phong",
            groups: [128, 128, 1],
            buffers: vec![Buffer::zeroed(0, 0, 4 * n)],
        },
        Kernel {
            name: "mandelbrot",
            groups: [32, 32, 1],
            buffers: vec![Buffer::zeroed(0, 0, 4 * 256 * 256)],
        },
        Kernel {
            name: "saxpy",
            groups: [(n / 256) as u32, 1, 1],
            buffers: vec![
                Buffer::from_u32(0, 0, &vec![1.5f32.to_bits(); n]),
                Buffer::from_u32(0, 1, &vec![0.25f32.to_bits(); n]),
                Buffer::from_u32(0, 2, &[2.0f32.to_bits(), 0, 0, 0]),
            ],
        },
    ]
}

fn throughput(c: &mut Criterion) {
    for kernel in kernels() {
        let program = load(kernel.name);
        let [x, y, z] = kernel.groups;
        let [sx, sy, sz] = program.workgroup_size;
        let invocations = (x * y * z * sx * sy * sz) as u64;
        let mut group = c.benchmark_group(kernel.name);
        group.throughput(Throughput::Elements(invocations));
        group.sample_size(10);
        group.warm_up_time(Duration::from_millis(500));
        group.measurement_time(Duration::from_secs(4));
        let configs = [(1usize, 1usize), (8, 1), (32, 1), (64, 1), (32, 2), (64, 2)];
        for (warp_size, threads) in configs {
            let options = ComputeOptions {
                warp_size,
                threads,
                ..ComputeOptions::default()
            };
            let mut buffers = kernel.buffers.clone();
            let id = BenchmarkId::new(format!("threads{threads}/warp"), warp_size);
            group.bench_function(id, |b| {
                b.iter(|| dispatch(&program, &mut buffers, kernel.groups, &options).unwrap())
            });
        }
        group.finish();
    }
}

/// What the run limits cost on the same work: no budget and nothing to
/// watch, the default instruction budget, and the budget with a stop
/// request watched at every loop iteration (never made), as `wgsim
/// compute` runs (its Ctrl-C handler and `--timeout` watch one).
fn limits(c: &mut Criterion) {
    // Mandelbrot's inner loop: one `LoopEnd` check every few instructions.
    let kernel = kernels()
        .into_iter()
        .find(|k| k.name == "mandelbrot")
        .expect("the mandelbrot kernel");
    let program = load(kernel.name);
    let mut group = c.benchmark_group(format!("limits/{}", kernel.name));
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(4));
    let stop = std::sync::Arc::new(wgsim_vm::exec::Stop::new());
    let variants = [
        ("none", 0, None),
        ("budget", wgsim_vm::exec::DEFAULT_BUDGET, None),
        ("budget+stop", wgsim_vm::exec::DEFAULT_BUDGET, Some(stop)),
    ];
    for (name, budget, stop) in variants {
        let options = ComputeOptions {
            warp_size: 32,
            threads: 1,
            budget,
            stop,
            ..ComputeOptions::default()
        };
        let mut buffers = kernel.buffers.clone();
        group.bench_function(name, |b| {
            b.iter(|| dispatch(&program, &mut buffers, kernel.groups, &options).unwrap())
        });
    }
    group.finish();
}

/// What `--check races` and `--check bounds` cost when on, against the
/// same dispatch without checks, in one run: every kernel that touches
/// memory (prefix sum: workgroup memory and barriers; saxpy: storage;
/// mandelbrot: one store per invocation).
fn checks(c: &mut Criterion) {
    use wgsim_runtime::check::Checks;
    let prefix = Kernel {
        name: "prefix_sum",
        groups: [64, 1, 1],
        buffers: vec![
            Buffer::from_u32(0, 0, &(0..64 * 256).collect::<Vec<u32>>()),
            Buffer::zeroed(0, 1, 4 * 64 * 256),
            Buffer::zeroed(0, 2, 4 * 64),
        ],
    };
    let small_saxpy = Kernel {
        name: "saxpy",
        groups: [256, 1, 1],
        buffers: vec![
            Buffer::from_u32(0, 0, &vec![1.5f32.to_bits(); 65536]),
            Buffer::from_u32(0, 1, &vec![0.25f32.to_bits(); 65536]),
            Buffer::from_u32(0, 2, &[2.0f32.to_bits(), 0, 0, 0]),
        ],
    };
    let mandelbrot = kernels()
        .into_iter()
        .find(|k| k.name == "mandelbrot")
        .expect("the mandelbrot kernel");
    for kernel in [prefix, small_saxpy, mandelbrot] {
        let path = format!(
            "{}/../shaders/compute/{}.wgsl",
            env!("CARGO_MANIFEST_DIR"),
            kernel.name
        );
        let source = std::fs::read_to_string(&path).expect("kernel source");
        let module = ShaderModule::parse(&path, &source).unwrap_or_else(|e| panic!("{e}"));
        let bounds_options = CompileOptions {
            check_bounds: true,
            ..CompileOptions::default()
        };
        let plain = compile(&module, None, &CompileOptions::default()).unwrap();
        let with_bounds = compile(&module, None, &bounds_options).unwrap();
        let mut group = c.benchmark_group(format!("checks/{}", kernel.name));
        group.sample_size(10);
        group.warm_up_time(Duration::from_millis(500));
        group.measurement_time(Duration::from_secs(3));
        let variants = [
            ("off", &plain, Checks::default()),
            (
                "races",
                &plain,
                Checks {
                    races: true,
                    bounds: false,
                },
            ),
            (
                "bounds",
                &with_bounds,
                Checks {
                    races: false,
                    bounds: true,
                },
            ),
        ];
        for (name, program, checks) in variants {
            let options = ComputeOptions {
                warp_size: 32,
                threads: 1,
                checks,
                ..ComputeOptions::default()
            };
            let mut buffers = kernel.buffers.clone();
            group.bench_function(name, |b| {
                b.iter(|| dispatch(program, &mut buffers, kernel.groups, &options).unwrap())
            });
        }
        group.finish();
    }
}

criterion_group!(benches, throughput, limits, checks);
criterion_main!(benches);
