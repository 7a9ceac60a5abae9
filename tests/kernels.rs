//! The example kernels in `shaders/compute/` against independent Rust
//! models of the same math, so the benchmarks measure correct programs.

use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::compute::{dispatch, Buffer, ComputeOptions};
use wgsim_vm::bytecode::Program;

fn load(name: &str) -> Program {
    let path = format!("{}/shaders/compute/{name}.wgsl", env!("CARGO_MANIFEST_DIR"));
    let source = std::fs::read_to_string(&path).unwrap();
    let module = ShaderModule::parse(&path, &source).unwrap_or_else(|e| panic!("{e}"));
    compile(&module, None, &CompileOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

type V3 = [f64; 3];
fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn normalize(a: V3) -> V3 {
    scale(a, 1.0 / dot(a, a).sqrt())
}

/// `shaders/compute/blinn_phong.wgsl`, pixel (x, y), in f64.
fn blinn_phong_reference(x: u32, y: u32) -> [f64; 3] {
    let uv = [(x as f64 + 0.5) / 1024.0, (y as f64 + 0.5) / 1024.0];
    let p = [uv[0] * 2.0 - 1.0, uv[1] * 2.0 - 1.0, 0.0];
    let dx = (p[0] * 12.0).cos() * (p[1] * 9.0).sin();
    let dy = (p[0] * 7.0).sin() * (p[1] * 14.0).cos();
    let n = normalize([0.35 * dx, 0.35 * dy, 1.0]);
    let v = normalize(sub([0.0, 0.0, 3.0], p));
    let albedo = [0.8, 0.55, 0.35];
    let light = |pos: V3, color: V3| {
        let to_light = sub(pos, p);
        let d2 = dot(to_light, to_light);
        let l = scale(to_light, 1.0 / d2.sqrt());
        let h = normalize(add(l, v));
        let diffuse = dot(n, l).max(0.0);
        let specular = dot(n, h).max(0.0).powf(48.0);
        let att = 1.0 / (1.0 + 0.15 * d2);
        let c = add(scale(albedo, diffuse), [specular; 3]);
        [
            c[0] * color[0] * att,
            c[1] * color[1] * att,
            c[2] * color[2] * att,
        ]
    };
    let mut color = scale(albedo, 0.03);
    color = add(color, light([-0.6, 0.7, 1.2], [1.0, 0.95, 0.85]));
    add(color, light([0.9, -0.4, 0.8], [0.3, 0.4, 0.9]))
}

#[test]
fn blinn_phong_matches_an_f64_model_within_one_step_of_unorm8() {
    let program = load("blinn_phong");
    // 64 x 64 workgroups of 8 x 8: the top-left 512 x 512 pixels.
    let mut buffers = vec![Buffer::zeroed(0, 0, 4 * 1024 * 512)];
    dispatch(
        &program,
        &mut buffers,
        [64, 64, 1],
        &ComputeOptions::default(),
    )
    .unwrap();
    let words = buffers[0].words();
    let mut off_by_one = 0;
    for y in (0..512).step_by(7) {
        for x in (0..512).step_by(5) {
            let want = blinn_phong_reference(x, y);
            let got = words[(y * 1024 + x) as usize];
            for (c, &w) in want.iter().enumerate() {
                let exact = 255.0 * w.clamp(0.0, 1.0);
                let byte = (got >> (8 * c)) & 0xff;
                let diff = (byte as f64 - (exact + 0.5).floor()).abs();
                assert!(
                    diff <= 1.0,
                    "pixel ({x}, {y}) channel {c}: {byte} vs {exact:.3}"
                );
                off_by_one += (diff == 1.0) as u32;
            }
            assert_eq!(got >> 24, 255, "alpha at ({x}, {y})");
        }
    }
    // Rounding differences only where the exact value sits near a step.
    assert!(off_by_one < 60, "{off_by_one} channels off by one");
}

#[test]
fn mandelbrot_matches_a_scalar_model() {
    let program = load("mandelbrot");
    let mut buffers = vec![Buffer::zeroed(0, 0, 4 * 256 * 256)];
    dispatch(
        &program,
        &mut buffers,
        [32, 32, 1],
        &ComputeOptions::default(),
    )
    .unwrap();
    let words = buffers[0].words();
    for y in 0..256u32 {
        for x in 0..256u32 {
            // The same f32 operations in the same order as the shader.
            let c = [x as f32 / 256.0 * 3.0 - 2.2, y as f32 / 256.0 * 3.0 - 1.5];
            let (mut zx, mut zy, mut n) = (0.0f32, 0.0f32, 0u32);
            loop {
                let nx = zx * zx - zy * zy + c[0];
                let ny = 2.0 * zx * zy + c[1];
                (zx, zy) = (nx, ny);
                n += 1;
                if n >= 256 || zx * zx + zy * zy > 4.0 {
                    break;
                }
            }
            assert_eq!(words[(y * 256 + x) as usize], n, "pixel ({x}, {y})");
        }
    }
}

/// Execution never reads debug information: a kernel stripped of it still
/// verifies and writes the same words (what the debug-info benchmark
/// relies on).
#[test]
fn stripping_debug_information_changes_nothing_a_run_computes() {
    for (name, bindings) in [("mandelbrot", 1), ("blinn_phong", 1), ("histogram", 2)] {
        let program = load(name);
        let mut stripped = program.clone();
        stripped.strip_debug_info();
        assert!(stripped.debug.vars.is_empty(), "{name}");
        assert_ne!(program.debug, stripped.debug, "{name}: nothing stripped");
        stripped
            .verify()
            .unwrap_or_else(|e| panic!("{name}: {e:?}"));
        let run = |p: &Program| {
            let mut buffers: Vec<Buffer> = (0..bindings)
                .map(|b| Buffer::zeroed(0, b, 4 * 64 * 64))
                .collect();
            dispatch(p, &mut buffers, [2, 2, 1], &ComputeOptions::default()).unwrap();
            buffers.iter().map(Buffer::words).collect::<Vec<_>>()
        };
        assert_eq!(run(&program), run(&stripped), "{name}");
    }
}
