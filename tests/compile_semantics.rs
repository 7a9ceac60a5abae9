//! End-to-end tests of the compiler's lowering: WGSL compute shaders are
//! compiled and run on the VM (at warp widths 1, 4 and 32, which must agree
//! bit for bit), and their buffers are checked against Rust evaluations of
//! the same WGSL semantics.
//!
//! Each test targets a part of the lowering that is easy to get wrong:
//! loads that share a variable's registers, inlined calls, switch cases,
//! nested dynamic indexing, matrix products, builtin expansions, loop
//! restructuring, memory layout and robust access, and the example shaders
//! in `shaders/compute/`.

use wgsim_compiler::{compile, CompileOptions, ShaderModule};
use wgsim_runtime::compute::{dispatch, Buffer, ComputeOptions};

/// Compile `source` and dispatch `groups` workgroups with `buffers` at warp
/// widths 1, 4 and 32; the buffers' words afterwards (the same at every width).
fn run(source: &str, groups: [u32; 3], buffers: &[Buffer]) -> Vec<Vec<u32>> {
    run_with(source, &CompileOptions::default(), groups, buffers)
}

fn run_with(
    source: &str,
    options: &CompileOptions,
    groups: [u32; 3],
    buffers: &[Buffer],
) -> Vec<Vec<u32>> {
    let module = ShaderModule::parse("test.wgsl", source).unwrap_or_else(|e| panic!("{e}"));
    let program = compile(&module, None, options).unwrap_or_else(|e| panic!("{e}"));
    let mut first: Option<Vec<Vec<u32>>> = None;
    for warp_size in [1, 4, 32] {
        let mut bufs = buffers.to_vec();
        let options = ComputeOptions {
            warp_size,
            ..ComputeOptions::default()
        };
        dispatch(&program, &mut bufs, groups, &options)
            .unwrap_or_else(|e| panic!("warp width {warp_size}: {e}"));
        let words: Vec<Vec<u32>> = bufs.iter().map(Buffer::words).collect();
        match &first {
            None => first = Some(words),
            Some(reference) => assert_eq!(
                reference, &words,
                "warp width {warp_size} differs from width 1"
            ),
        }
    }
    first.unwrap_or_default()
}

fn shader(name: &str) -> String {
    let path = format!("{}/shaders/compute/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn f32s(words: &[u32]) -> Vec<f32> {
    words.iter().map(|&w| f32::from_bits(w)).collect()
}

fn close(a: f32, b: f32, tolerance: f32) -> bool {
    (a - b).abs() <= tolerance * (1.0 + b.abs()) || (a.is_nan() && b.is_nan())
}

/// A deterministic pseudo-random word sequence (xorshift).
fn noise(n: usize, mut seed: u32) -> Vec<u32> {
    (0..n)
        .map(|_| {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            seed
        })
        .collect()
}

#[test]
fn loads_keep_their_value_across_later_stores() {
    // Loads of `var`s share the variable's registers only when no store can
    // intervene before their last use; each case here has such a store.
    let source = r#"
        @group(0) @binding(0) var<storage, read_write> out: array<u32>;
        var<private> counter: u32 = 10u;

        fn read_counter() -> u32 { return counter; }
        fn bump(p: ptr<private, u32>) { *p += 1u; }
        fn peek(x: u32) -> u32 { counter = 100u; return x; }
        fn swap(a: ptr<function, u32>, b: ptr<function, u32>) {
            let t = *a;
            *a = *b;
            *b = t;
        }

        @compute @workgroup_size(4)
        fn main(@builtin(local_invocation_index) li: u32) {
            let o = li * 8u;
            var x = li;
            let old = x;
            x = 5u;
            out[o] = old * 10u + x;

            var v = vec2<u32>(li, li + 10u);
            v = v.yx;
            out[o + 1u] = v.x * 100u + v.y;

            var y = li;
            let a = y;
            var acc = 0u;
            for (var i = 0u; i < 3u; i++) {
                acc += a;
                y += 1u;
            }
            out[o + 2u] = acc * 100u + y;

            let c = read_counter();
            bump(&counter);
            out[o + 3u] = c * 1000u + counter;

            let before = counter;
            let r = peek(before);
            out[o + 4u] = r + counter * 1000u;

            var arr = array<u32, 2>(li, 7u);
            swap(&arr[0], &arr[1]);
            out[o + 5u] = arr[0] * 100u + arr[1];

            let snapshot = arr;
            arr[1] = 99u;
            out[o + 6u] = snapshot[1] * 1000u + arr[1];

            var m = array<u32, 4>(1u, 2u, 3u, 4u);
            let e = m[li % 4u];
            m[li % 4u] = 50u;
            out[o + 7u] = e * 1000u + m[li % 4u];
        }
    "#;
    let out = run(source, [1, 1, 1], &[Buffer::zeroed(0, 0, 4 * 32)]);
    for li in 0..4u32 {
        let got = &out[0][(li * 8) as usize..(li * 8 + 8) as usize];
        let expected = [
            li * 10 + 5,
            (li + 10) * 100 + li,
            3 * li * 100 + li + 3,
            10 * 1000 + 11,
            11 + 100 * 1000,
            7 * 100 + li,
            li * 1000 + 99,
            (li % 4 + 1) * 1000 + 50,
        ];
        assert_eq!(got, expected, "lane {li}");
    }
}

#[test]
fn switch_selects_one_case_per_lane() {
    let source = r#"
        @group(0) @binding(0) var<storage, read_write> out: array<i32>;

        @compute @workgroup_size(16)
        fn main(@builtin(local_invocation_index) li: u32) {
            var r = 0;
            let x = i32(li) - 4;
            switch (x) {
                case 0: { r = 10; }
                case 2, 3: {
                    r = 20;
                    if (li == 7u) { break; }
                    r += 1;
                }
                case -1, default: { r = 30 + x; }
                case 6: { r = 40; }
                case 9, 11: {
                    for (var i = 0; i < 3; i++) {
                        if (i == 1) { continue; }
                        r += i;
                    }
                }
            }
            out[li] = r;
        }
    "#;
    let out = run(source, [1, 1, 1], &[Buffer::zeroed(0, 0, 4 * 16)]);
    for li in 0..16i32 {
        let x = li - 4;
        let expected = match x {
            0 => 10,
            2 | 3 if li == 7 => 20,
            2 | 3 => 21,
            6 => 40,
            9 | 11 => 2,
            _ => 30 + x,
        };
        assert_eq!(out[0][li as usize] as i32, expected, "lane {li}");
    }
}

#[test]
fn nested_dynamic_indices_are_clamped_and_folded() {
    // Indices past the end clamp to the last element (Restrict), in
    // registers (var arrays, array values) and for nested indices.
    let source = r#"
        struct Cell { w: u32, taps: array<u32, 3> }
        @group(0) @binding(0) var<storage, read_write> out: array<u32>;

        @compute @workgroup_size(8)
        fn main(@builtin(local_invocation_index) li: u32) {
            var cells: array<Cell, 2>;
            for (var k = 0u; k < 2u; k++) {
                for (var t = 0u; t < 3u; t++) {
                    cells[k].taps[t] = k * 10u + t;
                }
                cells[k].w = k + 100u;
            }
            // Out-of-range: li up to 7 against lengths 2 and 3.
            cells[li].taps[li] += 1000u * li;
            let values = array<u32, 3>(li, li * 2u, li * 3u);
            let i = li / 2u;
            out[li * 3u] = cells[i].taps[li];
            out[li * 3u + 1u] = cells[li].w;
            out[li * 3u + 2u] = values[li];
        }
    "#;
    let out = run(source, [1, 1, 1], &[Buffer::zeroed(0, 0, 4 * 24)]);
    for li in 0..8u32 {
        let mut taps = [[0u32; 3]; 2];
        for (k, row) in taps.iter_mut().enumerate() {
            for (t, tap) in row.iter_mut().enumerate() {
                *tap = k as u32 * 10 + t as u32;
            }
        }
        taps[li.min(1) as usize][li.min(2) as usize] += 1000 * li;
        let values = [li, li * 2, li * 3];
        let expected = [
            taps[(li / 2).min(1) as usize][li.min(2) as usize],
            li.min(1) + 100,
            values[li.min(2) as usize],
        ];
        assert_eq!(
            &out[0][(li * 3) as usize..(li * 3 + 3) as usize],
            expected,
            "lane {li}"
        );
    }
}

#[test]
fn matrix_products_are_unfused_sums_in_index_order() {
    let source = r#"
        @group(0) @binding(0) var<storage, read> m_in: array<mat3x3<f32>, 2>;
        @group(0) @binding(1) var<storage, read> v_in: vec3<f32>;
        @group(0) @binding(2) var<storage, read_write> out: array<f32, 32>;

        @compute @workgroup_size(1)
        fn main() {
            let a = m_in[0];
            let b = m_in[1];
            let v = v_in;
            let mv = a * v;
            let vm = v * a;
            let ab = a * b;
            let t = transpose(a);
            for (var i = 0u; i < 3u; i++) {
                out[i] = mv[i];
                out[3u + i] = vm[i];
                out[6u + i] = ab[i].x;
                out[9u + i] = ab[i].y;
                out[12u + i] = ab[i].z;
                out[15u + i] = t[i][0];
            }
            out[18] = determinant(a);
            let s = a * 2.0 + b - a;
            out[19] = s[2][1];
        }
    "#;
    // Column-major with 16-byte column stride (vec3 padded to 4 words).
    let a = [[1.5f32, -2.0, 0.25], [3.0, 0.5, -1.0], [2.0, 4.0, -0.75]];
    let b = [[0.1f32, 0.2, 0.3], [-1.0, 2.5, 0.0], [7.0, -3.0, 1.25]];
    let v = [0.5f32, -1.5, 2.0];
    let mut m_words = Vec::new();
    for m in [a, b] {
        for col in m {
            m_words.extend(col.iter().map(|x| x.to_bits()));
            m_words.push(0);
        }
    }
    let v_words: Vec<u32> = v.iter().map(|x| x.to_bits()).chain([0]).collect();
    let out = run(
        source,
        [1, 1, 1],
        &[
            Buffer::from_u32(0, 0, &m_words),
            Buffer::from_u32(0, 1, &v_words),
            Buffer::zeroed(0, 2, 4 * 32),
        ],
    );
    let got = f32s(&out[2]);
    let dot3 = |x: [f32; 3], y: [f32; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    let row = |m: [[f32; 3]; 3], r: usize| [m[0][r], m[1][r], m[2][r]];
    for i in 0..3 {
        assert_eq!(
            got[i].to_bits(),
            dot3(row(a, i), v).to_bits(),
            "m * v [{i}]"
        );
        assert_eq!(got[3 + i].to_bits(), dot3(v, a[i]).to_bits(), "v * m [{i}]");
        for r in 0..3 {
            let ab = dot3(row(a, r), b[i]);
            assert_eq!(
                got[6 + 3 * r + i].to_bits(),
                ab.to_bits(),
                "a * b [{i}][{r}]"
            );
        }
        assert_eq!(got[15 + i], a[0][i], "transpose [{i}][0]");
    }
    let det = a[0][0] * (a[1][1] * a[2][2] - a[2][1] * a[1][2])
        - a[1][0] * (a[0][1] * a[2][2] - a[2][1] * a[0][2])
        + a[2][0] * (a[0][1] * a[1][2] - a[1][1] * a[0][2]);
    assert!(
        close(got[18], det, 1e-6),
        "determinant {} vs {det}",
        got[18]
    );
    assert_eq!(
        got[19].to_bits(),
        (a[2][1] * 2.0 + b[2][1] - a[2][1]).to_bits()
    );
}

#[test]
fn builtins_follow_the_wgsl_formulas() {
    let source = r#"
        @group(0) @binding(0) var<storage, read> xs: array<f32>;
        @group(0) @binding(1) var<storage, read_write> out: array<f32>;
        @group(0) @binding(2) var<storage, read_write> bits: array<u32>;

        @compute @workgroup_size(8)
        fn main(@builtin(local_invocation_index) li: u32) {
            let x = xs[li];
            let o = li * 16u;
            let v = vec3<f32>(x, 1.0 - x, 0.5);
            let n = normalize(vec3<f32>(0.3, -1.0, 0.2));
            out[o] = clamp(x, -0.5, 0.75);
            out[o + 1u] = mix(2.0, -4.0, x);
            out[o + 2u] = smoothstep(-1.0, 1.5, x);
            out[o + 3u] = step(0.25, x) + sign(x) * 10.0;
            out[o + 4u] = fract(x * 3.0);
            let m = modf(x * 5.0);
            out[o + 5u] = m.fract * 100.0 + m.whole;
            let f = frexp(x * 7.0);
            out[o + 6u] = f.fract + f32(f.exp) * 10.0;
            out[o + 7u] = ldexp(x, i32(li) - 3);
            out[o + 8u] = reflect(v, n).y;
            out[o + 9u] = refract(normalize(v), n, 0.9 + x).x;
            out[o + 10u] = faceForward(v, n, vec3<f32>(x, 0.0, 0.0)).z;
            out[o + 11u] = length(v) + distance(v, n);
            out[o + 12u] = dot(v, n) + cross(v, n).x;
            out[o + 13u] = unpack4x8snorm(pack4x8snorm(vec4<f32>(x, -x, 0.5, 2.0))).y;
            out[o + 14u] = fma(x, 3.0, -1.0) + saturate(x * 2.0);
            out[o + 15u] = f32(i32(x * 1e9)) + f32(u32(x * 1e3));

            let u = bitcast<u32>(x) ^ (li * 0x9e3779b9u);
            let i = bitcast<i32>(u);
            let b = li * 8u;
            bits[b] = countOneBits(u) + countLeadingZeros(u) * 100u + countTrailingZeros(u) * 10000u;
            bits[b + 1u] = reverseBits(u);
            bits[b + 2u] = firstLeadingBit(u) + u32(firstLeadingBit(i)) * 100u + firstTrailingBit(u) * 10000u;
            bits[b + 3u] = extractBits(u, li, 5u) + u32(extractBits(i, 3u, li + 2u));
            bits[b + 4u] = insertBits(u, li * 3u, li * 2u, 6u);
            bits[b + 5u] = u32(dot4I8Packed(u, 0x01ff7f80u)) ^ dot4U8Packed(u, 0x04030201u);
            bits[b + 6u] = pack2x16float(vec2<f32>(x, -2.5)) ^ pack4x8unorm(vec4<f32>(x, 0.2, 0.9, 1.5));
            bits[b + 7u] = u32(abs(i) % 1000) + u32(sign(i) + 1) * 1000u + u32(max(i, -5) == i);
        }
    "#;
    let xs = [0.37f32, -0.81, 0.05, 1.3, -0.02, 0.66, -1.9, 0.999];
    let out = run(
        source,
        [1, 1, 1],
        &[
            Buffer::from_u32(0, 0, &xs.map(f32::to_bits)),
            Buffer::zeroed(0, 1, 4 * 16 * 8),
            Buffer::zeroed(0, 2, 4 * 8 * 8),
        ],
    );
    let got = f32s(&out[1]);
    let norm = |v: [f32; 3]| {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / l, v[1] / l, v[2] / l]
    };
    let dot = |a: [f32; 3], b: [f32; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let n = norm([0.3, -1.0, 0.2]);
    for (li, &x) in xs.iter().enumerate() {
        let g = &got[li * 16..li * 16 + 16];
        let v = [x, 1.0 - x, 0.5];
        let t = ((x + 1.0) / 2.5).clamp(0.0, 1.0);
        let sign = if x > 0.0 {
            1.0
        } else if x < 0.0 {
            -1.0
        } else {
            0.0
        };
        let whole = (x * 5.0).trunc();
        let (fr, ex) = {
            let y = x * 7.0;
            let e = if y == 0.0 {
                0
            } else {
                y.abs().log2().floor() as i32 + 1
            };
            (y / 2f32.powi(e), e)
        };
        let d = dot(n, v);
        let reflect_y = v[1] - 2.0 * d * n[1];
        let refract_x = {
            let i = norm(v);
            let eta = 0.9 + x;
            let d = dot(n, i);
            let k = 1.0 - eta * eta * (1.0 - d * d);
            if k < 0.0 {
                0.0
            } else {
                eta * i[0] - (eta * d + k.sqrt()) * n[0]
            }
        };
        let face_z = if dot(n, [x, 0.0, 0.0]) < 0.0 {
            v[2]
        } else {
            -v[2]
        };
        let len = dot(v, v).sqrt();
        let dist = {
            let w = [v[0] - n[0], v[1] - n[1], v[2] - n[2]];
            dot(w, w).sqrt()
        };
        let cross_x = v[1] * n[2] - v[2] * n[1];
        let snorm = (((-x).clamp(-1.0, 1.0) * 127.0).round() / 127.0).max(-1.0);
        let expected = [
            x.clamp(-0.5, 0.75),
            2.0 * (1.0 - x) + -4.0 * x,
            t * t * (3.0 - 2.0 * t),
            if x >= 0.25 { 1.0 } else { 0.0 } + sign * 10.0,
            (x * 3.0) - (x * 3.0).floor(),
            ((x * 5.0) - whole) * 100.0 + whole,
            fr + ex as f32 * 10.0,
            x * 2f32.powi(li as i32 - 3),
            reflect_y,
            refract_x,
            face_z,
            len + dist,
            dot(v, n) + cross_x,
            snorm,
            x.mul_add(3.0, -1.0) + (x * 2.0).clamp(0.0, 1.0),
            ((x * 1e9) as i32) as f32 + ((x * 1e3) as u32) as f32,
        ];
        for (k, (&a, &b)) in g.iter().zip(&expected).enumerate() {
            assert!(close(a, b, 1e-5), "lane {li} x={x} result {k}: {a} vs {b}");
        }
        // Formulas without transcendental functions are bit-exact.
        for k in [1, 2, 3, 5, 7, 14] {
            assert_eq!(
                g[k].to_bits(),
                expected[k].to_bits(),
                "lane {li} result {k}"
            );
        }
    }
    for (li, &x) in xs.iter().enumerate() {
        let li = li as u32;
        let u = x.to_bits() ^ li.wrapping_mul(0x9e37_79b9);
        let i = u as i32;
        let g = &out[2][(li * 8) as usize..(li * 8 + 8) as usize];
        let flb_s = {
            let y = if i < 0 { !u } else { u };
            if y == 0 {
                -1i32
            } else {
                31 - y.leading_zeros() as i32
            }
        };
        let flb_u = if u == 0 {
            u32::MAX
        } else {
            31 - u.leading_zeros()
        };
        let ftb = if u == 0 { u32::MAX } else { u.trailing_zeros() };
        let extract_u = (u >> li) & 0x1f;
        let extract_s = {
            let c = (li + 2).min(29);
            ((i << (32 - 3 - c)) >> (32 - c)) as u32
        };
        let insert = {
            let (o, c) = (li * 2, 6);
            let mask = ((1u32 << c) - 1) << o;
            (u & !mask) | ((li * 3) << o & mask)
        };
        let dot4 = {
            let a = u.to_le_bytes();
            let sb = 0x01ff_7f80u32.to_le_bytes();
            let ub = 0x0403_0201u32.to_le_bytes();
            let si: i32 = (0..4).map(|k| a[k] as i8 as i32 * sb[k] as i8 as i32).sum();
            let us: u32 = (0..4).map(|k| a[k] as u32 * ub[k] as u32).sum();
            (si as u32) ^ us
        };
        let half = |v: f32| half_bits(v) as u32;
        let unorm = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u32;
        let packs = (half(x) | half(-2.5) << 16)
            ^ (unorm(x) | unorm(0.2) << 8 | unorm(0.9) << 16 | unorm(1.5) << 24);
        let sign = (i.signum() + 1) as u32;
        let expected = [
            u.count_ones() + u.leading_zeros() * 100 + u.trailing_zeros() * 10000,
            u.reverse_bits(),
            flb_u
                .wrapping_add((flb_s as u32).wrapping_mul(100))
                .wrapping_add(ftb.wrapping_mul(10000)),
            extract_u.wrapping_add(extract_s),
            insert,
            dot4,
            packs,
            (i.wrapping_abs() % 1000) as u32 + sign * 1000 + (i.max(-5) == i) as u32,
        ];
        assert_eq!(g, expected, "lane {li} bits");
    }
}

/// f32 -> f16 bits, round to nearest even (normal range only, enough here).
fn half_bits(v: f32) -> u16 {
    let b = v.to_bits();
    let sign = ((b >> 16) & 0x8000) as u16;
    let exp = ((b >> 23) & 0xff) as i32 - 127 + 15;
    let mant = b & 0x7f_ffff;
    if v == 0.0 {
        return sign;
    }
    let mut h = ((exp as u32) << 10) | (mant >> 13);
    let rest = mant & 0x1fff;
    if rest > 0x1000 || (rest == 0x1000 && h & 1 == 1) {
        h += 1;
    }
    sign | h as u16
}

#[test]
fn early_exits_in_loops_and_calls() {
    // break/continue in nested loops, returns from inside loops of inlined
    // functions, and the `if c { exit } rest` restructuring.
    let source = r#"
        @group(0) @binding(0) var<storage, read_write> out: array<u32>;

        fn first_multiple(start: u32, divisor: u32) -> u32 {
            var k = start;
            loop {
                if (k % divisor == 0u) { return k; }
                k += 1u;
                if (k > 1000u) { break; }
            }
            return 9999u;
        }

        fn collatz_steps(x: u32) -> u32 {
            var n = x;
            var steps = 0u;
            while (n != 1u) {
                if (n == 0u) { return 0u; }
                n = select(n / 2u, 3u * n + 1u, n % 2u == 1u);
                steps++;
            }
            return steps;
        }

        @compute @workgroup_size(16)
        fn main(@builtin(local_invocation_index) li: u32) {
            var pairs = 0u;
            for (var i = 0u; i < li; i++) {
                if (i == 3u) { continue; }
                for (var j = 0u; j < 10u; j++) {
                    if (j >= i) { break; }
                    if ((i + j) % 3u == 0u) { continue; }
                    pairs += 1u;
                }
            }
            if (li == 15u) {
                out[li * 3u] = 123u;
                return;
            }
            out[li * 3u] = pairs;
            out[li * 3u + 1u] = first_multiple(li * 7u + 1u, li + 2u);
            out[li * 3u + 2u] = collatz_steps(li);
        }
    "#;
    let out = run(source, [1, 1, 1], &[Buffer::zeroed(0, 0, 4 * 48)]);
    for li in 0..16u32 {
        let g = &out[0][(li * 3) as usize..(li * 3 + 3) as usize];
        if li == 15 {
            assert_eq!(g, [123, 0, 0]);
            continue;
        }
        let mut pairs = 0;
        for i in 0..li {
            if i == 3 {
                continue;
            }
            for j in 0..10 {
                if j >= i {
                    break;
                }
                if (i + j) % 3 == 0 {
                    continue;
                }
                pairs += 1;
            }
        }
        let of = li + 2;
        let first = (li * 7 + 1..).find(|k| k % of == 0).unwrap_or(9999);
        let mut n = li;
        let mut steps = 0;
        while n != 1 {
            if n == 0 {
                steps = 0;
                break;
            }
            n = if n % 2 == 1 { 3 * n + 1 } else { n / 2 };
            steps += 1;
        }
        assert_eq!(g, [pairs, first, steps], "lane {li}");
    }
}

#[test]
fn memory_layout_and_runtime_array_robust_access() {
    // Struct member offsets (vec3 alignment 16, matrix column stride) and a
    // runtime-sized array whose out-of-range accesses read zero and skip
    // the write (as lavapipe does); arrayLength of the bound buffer.
    let source = r#"
        struct Item { pos: vec3<f32>, id: u32, m: mat2x2<f32> }
        struct Buf { count: u32, items: array<Item> }
        @group(0) @binding(0) var<storage, read_write> buf: Buf;
        @group(0) @binding(1) var<storage, read_write> out: array<u32>;

        @compute @workgroup_size(4)
        fn main(@builtin(local_invocation_index) li: u32) {
            let n = arrayLength(&buf.items);
            buf.items[li].id = li + 100u;
            buf.items[li].pos = vec3<f32>(f32(li), 2.0, 3.0);
            buf.items[li].m[1] = vec2<f32>(5.0, f32(li));
            if (li == 0u) {
                buf.count = n;
            }
            // Lane 3 is past the end: its writes are skipped, its reads are 0.
            out[li] = u32(buf.items[li].pos.x) * 1000u + buf.items[li].id;
        }
    "#;
    // count @0, items @16, stride 32: pos @0, id @12, m @16 (columns @16, @24).
    let items = 3;
    let out = run(
        source,
        [1, 1, 1],
        &[
            Buffer::zeroed(0, 0, 16 + 32 * items),
            Buffer::zeroed(0, 1, 16),
        ],
    );
    let buf = &out[0];
    assert_eq!(buf[0], items as u32, "arrayLength");
    for k in 0..items {
        let w = |off: usize| buf[(16 + 32 * k + off) / 4];
        let li = k as u32;
        assert_eq!(w(12), li + 100, "item {k} id");
        assert_eq!(
            [w(0), w(4), w(8)],
            [li as f32, 2.0, 3.0].map(f32::to_bits),
            "item {k} pos"
        );
        assert_eq!(
            [w(16), w(20), w(24), w(28)],
            [0.0, 0.0, 5.0, li as f32].map(f32::to_bits),
            "item {k} m"
        );
    }
    assert_eq!(out[1], [100, 1101, 2102, 0]);
}

#[test]
fn overrides_are_substituted() {
    let source = r#"
        @id(7) override scale: f32 = 2.0;
        override offset: u32;
        override enabled: bool = true;
        @group(0) @binding(0) var<storage, read_write> out: array<u32>;

        @compute @workgroup_size(2)
        fn main(@builtin(local_invocation_index) li: u32) {
            out[li] = u32(f32(li + offset) * scale) + select(0u, 1000u, enabled);
        }
    "#;
    let mut options = CompileOptions::default();
    options.overrides.insert("7".into(), 3.0);
    options.overrides.insert("offset".into(), 5.0);
    let out = run_with(source, &options, [1, 1, 1], &[Buffer::zeroed(0, 0, 8)]);
    assert_eq!(out[0], [1015, 1018]);
}

#[test]
fn prefix_sum_shader_scans_each_block() {
    let n = 1000;
    let input: Vec<u32> = noise(n, 7).into_iter().map(|w| w % 1000).collect();
    let out = run(
        &shader("prefix_sum.wgsl"),
        [4, 1, 1],
        &[
            Buffer::from_u32(0, 0, &input),
            Buffer::zeroed(0, 1, 4 * n),
            Buffer::zeroed(0, 2, 4 * 4),
        ],
    );
    for block in 0..4 {
        let mut sum = 0u32;
        for k in 0..256 {
            let i = block * 256 + k;
            sum += input.get(i).copied().unwrap_or(0);
            if i < n {
                assert_eq!(out[1][i], sum, "element {i}");
            }
        }
        assert_eq!(out[2][block], sum, "total of block {block}");
    }
}

#[test]
fn histogram_shader_counts_every_byte() {
    let data = noise(3000, 99);
    let out = run(
        &shader("histogram.wgsl"),
        [3, 1, 1],
        &[Buffer::from_u32(0, 0, &data), Buffer::zeroed(0, 1, 1024)],
    );
    let mut expected = [0u32; 256];
    for w in &data {
        for b in w.to_le_bytes() {
            expected[b as usize] += 1;
        }
    }
    assert_eq!(out[1], expected);
    assert_eq!(out[1].iter().sum::<u32>(), 4 * 3000);
}

#[test]
fn mandelbrot_shader_iterates_like_rust() {
    // 8x8 workgroups of 8x8: the top-left 64x64 pixels of the 256x256 image.
    let out = run(
        &shader("mandelbrot.wgsl"),
        [8, 8, 1],
        &[Buffer::zeroed(0, 0, 4 * 256 * 256)],
    );
    for y in 0..64u32 {
        for x in 0..64u32 {
            let c = (x as f32 / 256.0 * 3.0 - 2.2, y as f32 / 256.0 * 3.0 - 1.5);
            let (mut zx, mut zy, mut n) = (0.0f32, 0.0f32, 0u32);
            loop {
                let nx = zx * zx - zy * zy;
                let ny = 2.0 * zx * zy;
                zx = nx + c.0;
                zy = ny + c.1;
                n += 1;
                if n >= 256 || zx * zx + zy * zy > 4.0 {
                    break;
                }
            }
            assert_eq!(out[0][(y * 256 + x) as usize], n, "pixel ({x}, {y})");
        }
    }
}

#[test]
fn blinn_phong_shader_lights_like_rust() {
    // 4x4 workgroups of 8x8: the top-left 32x32 pixels.
    let out = run(
        &shader("blinn_phong.wgsl"),
        [4, 4, 1],
        &[Buffer::zeroed(0, 0, 4 * 1024 * 1024)],
    );
    type V = [f32; 3];
    let sub = |a: V, b: V| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let add = |a: V, b: V| [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
    let scale = |a: V, s: f32| [a[0] * s, a[1] * s, a[2] * s];
    let mul = |a: V, b: V| [a[0] * b[0], a[1] * b[1], a[2] * b[2]];
    let dot = |a: V, b: V| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let normalize = |a: V| scale(a, 1.0 / dot(a, a).sqrt());
    let light = |pos: V, color: V, p: V, n: V, v: V, albedo: V| {
        let to_light = sub(pos, p);
        let d2 = dot(to_light, to_light);
        let l = scale(to_light, 1.0 / d2.sqrt());
        let h = normalize(add(l, v));
        let diffuse = dot(n, l).max(0.0);
        let specular = dot(n, h).max(0.0).powf(48.0);
        let attenuation = 1.0 / (1.0 + 0.15 * d2);
        scale(
            mul(add(scale(albedo, diffuse), [specular; 3]), color),
            attenuation,
        )
    };
    for y in 0..32u32 {
        for x in 0..32u32 {
            let uv = [(x as f32 + 0.5) / 1024.0, (y as f32 + 0.5) / 1024.0];
            let p = [uv[0] * 2.0 - 1.0, uv[1] * 2.0 - 1.0, 0.0];
            let dx = (p[0] * 12.0).cos() * (p[1] * 9.0).sin();
            let dy = (p[0] * 7.0).sin() * (p[1] * 14.0).cos();
            let n = normalize([0.35 * dx, 0.35 * dy, 1.0]);
            let v = normalize(sub([0.0, 0.0, 3.0], p));
            let albedo = [0.8, 0.55, 0.35];
            let mut color = scale(albedo, 0.03);
            color = add(
                color,
                light([-0.6, 0.7, 1.2], [1.0, 0.95, 0.85], p, n, v, albedo),
            );
            color = add(
                color,
                light([0.9, -0.4, 0.8], [0.3, 0.4, 0.9], p, n, v, albedo),
            );
            let got = out[0][(y * 1024 + x) as usize].to_le_bytes();
            for c in 0..3 {
                let expected = (color[c].clamp(0.0, 1.0) * 255.0).round();
                assert!(
                    (got[c] as f32 - expected).abs() <= 1.0,
                    "pixel ({x}, {y}) channel {c}: {} vs {expected}",
                    got[c]
                );
            }
            assert_eq!(got[3], 255);
        }
    }
}

#[test]
fn assorted_language_features() {
    // Nested structs and matrices in storage, var arrays of matrices with
    // two dynamic indices, private bool arrays, vector select, integer dot,
    // functions returning structs, atomics on storage and workgroup arrays,
    // arrayLength through a `let` pointer, a default-only switch, and dead
    // code after `return`.
    let source = r#"
        struct Inner { v: array<vec2<f32>, 2>, flag: u32 }
        struct Outer { a: Inner, m: mat2x2<f32> }
        @group(0) @binding(0) var<storage, read> u: Outer;
        @group(0) @binding(1) var<storage, read_write> out: array<u32>;
        @group(0) @binding(2) var<storage, read_write> counters: array<atomic<i32>, 5>;
        var<workgroup> wg_bits: array<atomic<u32>, 8>;
        var<workgroup> shared_v: u32;
        var<private> flags: array<bool, 3>;

        fn make(i: u32) -> Inner {
            var r: Inner;
            r.v[i % 2u] = vec2<f32>(f32(i), 2.0);
            r.flag = i;
            return r;
        }
        fn eq3(a: vec3<i32>, b: vec3<i32>) -> bool { return all(a == b); }

        @compute @workgroup_size(8)
        fn main(@builtin(local_invocation_index) li: u32) {
            const K = 3u;
            var mats: array<mat3x3<f32>, 2>;
            mats[li % 2u][li % 3u][(li + 1u) % 3u] = f32(li);
            let col = mats[li % 2u][li % 3u];
            flags[li % 3u] = true;
            let x = u.a.v[li % 2u].y + u.m[1][0];
            let s = select(vec2<u32>(1u, 2u), vec2<u32>(3u, 4u), vec2<bool>(li > 2u, li < 5u));
            let d = dot(vec3<i32>(1, 2, 3), vec3<i32>(i32(li), -1, 2));
            let e = eq3(vec3<i32>(d), vec3<i32>(d, d, d));
            let inner = make(li);
            atomicAdd(&counters[0], i32(li));
            atomicMin(&counters[1], -i32(li));
            atomicMax(&counters[2], i32(li));
            atomicSub(&counters[3], i32(li));
            let old = atomicExchange(&counters[4], i32(li) + 100);
            atomicOr(&wg_bits[li], 1u << li);
            if (li == 0u) {
                shared_v = shared_v + 1u;
            }
            workgroupBarrier();
            let p = &out;
            let n = arrayLength(p);
            var t = 0u;
            switch (li) {
                default: { t = K; }
            }
            loop {
                t += 1u;
                continuing { break if t > 5u; }
            }
            out[li] = u32(col.x + col.y + col.z) + u32(flags[li % 3u]) + u32(x) + s.x + u32(d) + u32(e)
                + inner.flag + n + t + atomicLoad(&wg_bits[li]) + u32(old) + shared_v;
            return;
            out[0] = 5u;
        }
    "#;
    // Inner: v @0 (stride 8), flag @16, size 24; Outer: a @0, m @24 (columns @24, @32).
    let mut outer = vec![0u32; 10];
    outer[1] = 10f32.to_bits();
    outer[3] = 20f32.to_bits();
    outer[8] = 5f32.to_bits();
    let out = run(
        source,
        [1, 1, 1],
        &[
            Buffer::from_u32(0, 0, &outer),
            Buffer::zeroed(0, 1, 32),
            Buffer::zeroed(0, 2, 20),
        ],
    );
    for li in 0..8u32 {
        let x = if li % 2 == 0 { 15 } else { 25 };
        let sx = if li > 2 { 3 } else { 1 };
        let old = if li == 0 { 0 } else { 99 + li };
        let expected = li + 1 + x + sx + (li + 4) + 1 + li + 8 + 6 + (1 << li) + old + 1;
        assert_eq!(out[1][li as usize], expected, "lane {li}");
    }
    let counters: Vec<i32> = out[2].iter().map(|&w| w as i32).collect();
    assert_eq!(counters, [28, -7, 7, -28, 107]);
}

#[test]
fn short_circuit_operators_per_lane() {
    // `&&` and `||` become `And` / `Or` of their operands (the right one is
    // pure, so evaluating it everywhere is safe); every combination of
    // operands in one warp, right operands with side effects left alone.
    let src = r#"
        @group(0) @binding(0) var<storage, read_write> out: array<u32, 16>;
        var<private> calls: u32 = 0u;
        fn bump(x: bool) -> bool { calls += 1u; return x; }
        @compute @workgroup_size(16)
        fn main(@builtin(local_invocation_index) i: u32) {
            let a = (i & 1u) != 0u;
            let b = (i & 2u) != 0u;
            var bits = 0u;
            if (a || b) { bits |= 1u; }
            if (a && b) { bits |= 2u; }
            if (!a || b) { bits |= 4u; }
            if (a && !b) { bits |= 8u; }
            if (i < 8u && (a || bump(b))) { bits |= 16u; }
            out[i] = bits | (calls << 8u);
        }
    "#;
    let out = run(src, [1, 1, 1], &[Buffer::zeroed(0, 0, 64)]);
    let want: Vec<u32> = (0..16u32)
        .map(|i| {
            let (a, b) = (i & 1 != 0, i & 2 != 0);
            let calls = u32::from(i < 8 && !a);
            let cond = i < 8 && (a || b);
            u32::from(a || b)
                | u32::from(a && b) << 1
                | u32::from(!a || b) << 2
                | u32::from(a && !b) << 3
                | u32::from(cond) << 4
                | calls << 8
        })
        .collect();
    assert_eq!(out[0], want);
}

#[test]
fn stores_after_early_exits_keep_the_other_lanes_values() {
    // After `if c { ...; return }` the lanes not running the rest have left
    // `f`, so `v = 2u` may write every lane, but `*p` is the caller's `x`,
    // which they still read. `v = 3u` runs (lowered inside the then-branch)
    // before the lanes of the else-branch read `v`: it must leave them alone.
    let src = r#"
        @group(0) @binding(0) var<storage, read_write> out: array<u32, 12>;
        fn f(i: u32, p: ptr<function, u32>) -> u32 {
            var v = 1u;
            if (i % 3u == 0u) { *p = 50u; return v; }
            v = 2u;
            *p += 1000u;
            if (i % 2u == 0u) {} else { *p += v; return 10u; }
            v = 3u;
            return v;
        }
        @compute @workgroup_size(12)
        fn main(@builtin(local_invocation_index) i: u32) {
            var x = 7u;
            let r = f(i, &x);
            out[i] = r * 1000u + x;
        }
    "#;
    let out = run(src, [1, 1, 1], &[Buffer::zeroed(0, 0, 48)]);
    let want: Vec<u32> = (0..12u32)
        .map(|i| match (i % 3, i % 2) {
            (0, _) => 1050,
            (_, 1) => 11_009,
            _ => 4007,
        })
        .collect();
    assert_eq!(out[0], want);
}
