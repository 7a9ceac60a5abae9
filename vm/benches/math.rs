//! Throughput of `wgsim_vm::math` in the interpreter's lane loop
//! (`for l in 0..W { d[l] = f(a[l]) }`, W = 32), against the same loop
//! calling std's (libm) `f32` functions.
//!
//! Run with `cargo bench -p wgsim-vm --bench math`; criterion prints `thrpt`
//! in elements (lanes) per second. The `ours::*` and `libm::*` kernels are
//! `#[inline(never)]` so they can be inspected with
//! `objdump -d --no-show-raw-insn target/release/deps/math-* | less`:
//! `ours::*` should be straight-line packed code (`vmulps`/`mulps`,
//! `vdivps`, `vblendvps`...) with no `call`, `libm::*` calls `sinf` etc.
//! once per lane.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::f32::consts::PI;
use std::hint::black_box;
use std::time::Duration;
use wgsim_vm::math;

const W: usize = 32;

/// Defines `ours::$id` and `libm::$id`: one warp-wide lane loop each.
macro_rules! kernels {
    ($($id:ident: $ours:expr, $libm:expr, [$lo:expr, $hi:expr];)*) => {
        mod ours {
            use super::*;
            $(
                #[inline(never)]
                pub fn $id(a: &[f32; W], b: &[f32; W], d: &mut [f32; W]) {
                    let f = $ours;
                    for ((d, &a), &b) in d.iter_mut().zip(a).zip(b) {
                        *d = f(a, b);
                    }
                }
            )*
        }
        mod libm {
            use super::*;
            $(
                #[inline(never)]
                pub fn $id(a: &[f32; W], b: &[f32; W], d: &mut [f32; W]) {
                    let f = $libm;
                    for ((d, &a), &b) in d.iter_mut().zip(a).zip(b) {
                        *d = f(a, b);
                    }
                }
            )*
        }
        type Kernel = fn(&[f32; W], &[f32; W], &mut [f32; W]);
        const KERNELS: &[(&str, Kernel, Kernel, f32, f32)] =
            &[$((stringify!($id), ours::$id, libm::$id, $lo, $hi)),*];
    };
}

kernels! {
    sin: |x, _| math::sin(x), |x: f32, _| x.sin(), [-PI, PI];
    cos: |x, _| math::cos(x), |x: f32, _| x.cos(), [-PI, PI];
    sin_1e4: |x, _| math::sin(x), |x: f32, _| x.sin(), [-1.0e4, 1.0e4];
    tan: |x, _| math::tan(x), |x: f32, _| x.tan(), [-1.5, 1.5];
    asin: |x, _| math::asin(x), |x: f32, _| x.asin(), [-1.0, 1.0];
    atan: |x, _| math::atan(x), |x: f32, _| x.atan(), [-10.0, 10.0];
    atan2: |y, x| math::atan2(y, x), |y: f32, x| y.atan2(x), [-10.0, 10.0];
    exp: |x, _| math::exp(x), |x: f32, _| x.exp(), [-80.0, 80.0];
    exp2: |x, _| math::exp2(x), |x: f32, _| x.exp2(), [-100.0, 100.0];
    log: |x, _| math::log(x), |x: f32, _| x.ln(), [0.01, 1000.0];
    log2: |x, _| math::log2(x), |x: f32, _| x.log2(), [0.01, 1000.0];
    pow: |x: f32, y: f32| math::pow(x.abs(), y), |x: f32, y| x.abs().powf(y), [-4.0, 4.0];
    tanh: |x, _| math::tanh(x), |x: f32, _| x.tanh(), [-5.0, 5.0];
    asinh: |x, _| math::asinh(x), |x: f32, _| x.asinh(), [-100.0, 100.0];
    floor: |x, _| math::floor(x), |x: f32, _| x.floor(), [-100.0, 100.0];
    round: |x, _| math::round(x), |x: f32, _| x.round_ties_even(), [-100.0, 100.0];
    inverse_sqrt: |x, _| math::inverse_sqrt(x), |x: f32, _| 1.0 / x.sqrt(), [0.01, 100.0];
}

fn lanes(lo: f32, hi: f32, phase: f32) -> [f32; W] {
    core::array::from_fn(|i| lo + (hi - lo) * ((i as f32 * 0.618_034 + phase) % 1.0))
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("math_lanes32");
    g.throughput(Throughput::Elements(W as u64));
    g.warm_up_time(Duration::from_millis(300));
    g.measurement_time(Duration::from_millis(800));
    g.sample_size(30);
    for &(name, ours, libm, lo, hi) in KERNELS {
        let a = lanes(lo, hi, 0.1);
        let b = lanes(lo, hi, 0.7);
        let mut d = [0.0f32; W];
        for (who, k) in [("wgsim", ours), ("libm", libm)] {
            g.bench_with_input(BenchmarkId::new(name, who), &(), |bch, _| {
                bch.iter(|| {
                    k(black_box(&a), black_box(&b), &mut d);
                    black_box(&d);
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
