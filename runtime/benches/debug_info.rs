//! Debug information costs nothing when no debugger is attached.
//!
//! The compiler keeps, beside the bytecode, each instruction's source
//! location and the map from WGSL variables to registers; the debugger
//! reads them, the VM never does. This benchmark runs the same programs
//! with their debug information and stripped of it
//! ([`Program::strip_debug_info`]), side by side in one run: compute
//! kernels (invocations per second) and a fragment-heavy bare render.
//! The two medians of each pair should agree within the machine's noise.
//!
//! Run with `cargo bench -p wgsim-runtime --bench debug_info`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::time::Duration;
use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::compute::{dispatch, Buffer, ComputeOptions};
use wgsim_runtime::render::attachment::ColorAttachment;
use wgsim_runtime::render::{draw_bare, RenderOptions};
use wgsim_vm::bytecode::Program;

/// The entry point `entry` (or the only one) of `shaders/DIR/NAME.wgsl`.
fn load(path: &str, entry: Option<&str>) -> Program {
    let path = format!("{}/../shaders/{path}", env!("CARGO_MANIFEST_DIR"));
    let source = std::fs::read_to_string(&path).expect("shader source");
    let module = ShaderModule::parse(&path, &source).unwrap_or_else(|e| panic!("{e}"));
    compile(&module, entry, &CompileOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// `program` and a copy without debug information.
fn with_and_without(program: Program) -> [(&'static str, Program); 2] {
    let mut stripped = program.clone();
    stripped.strip_debug_info();
    assert_ne!(program.debug, stripped.debug, "nothing was stripped");
    [("with-debug-info", program), ("stripped", stripped)]
}

fn compute(c: &mut Criterion) {
    let kernels = [
        ("mandelbrot", [32u32, 32, 1], 4 * 256 * 256),
        ("blinn_phong", [64, 64, 1], 4 * (1 << 18)),
    ];
    for (name, groups, bytes) in kernels {
        let program = load(&format!("compute/{name}.wgsl"), None);
        let [x, y, z] = groups;
        let [sx, sy, sz] = program.workgroup_size;
        let mut group = c.benchmark_group(format!("debug-info/{name}"));
        group.throughput(Throughput::Elements((x * y * z * sx * sy * sz) as u64));
        group.sample_size(10);
        group.warm_up_time(Duration::from_millis(500));
        group.measurement_time(Duration::from_secs(3));
        let options = ComputeOptions::default();
        for (label, program) in with_and_without(program) {
            let mut buffers = vec![Buffer::zeroed(0, 0, bytes)];
            group.bench_function(label, |b| {
                b.iter(|| dispatch(&program, &mut buffers, groups, &options).unwrap())
            });
        }
        group.finish();
    }
}

fn render(c: &mut Criterion) {
    let path = "render/dissolve.wgsl";
    let vertex = with_and_without(load(path, Some("vs")));
    let fragment = with_and_without(load(path, Some("fs")));
    let mut group = c.benchmark_group("debug-info/render-dissolve-512");
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(3));
    let options = RenderOptions {
        parallel: false,
        ..RenderOptions::default()
    };
    for ((label, vs), (_, fs)) in vertex.iter().zip(&fragment) {
        group.bench_function(*label, |b| {
            b.iter(|| {
                let mut target =
                    ColorAttachment::new(wgpu_types::TextureFormat::Rgba8Unorm, 512, 512, 1)
                        .unwrap();
                draw_bare(vs, fs, 3, &mut target, &options).unwrap()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, compute, render);
criterion_main!(benches);
