// Builtins not covered elsewhere, through WGSL end to end: the
// transcendental functions (within 4 ULP of the exact value, far inside
// WGSL's bounds), quantizeToF16, the 16-bit and 8-bit packings, any, and
// bitcast. Inputs come from a buffer so that naga cannot fold them.
//! buffer 0:0 f32 0.37 1.7 -0.8 0
//! buffer 0:1 size 128
//! buffer 0:2 size 64
//! expect 0:1 f32 ~1.1917872428894043 ~0.37900903820991516 ~0.35437992215156555 ~2.708392381668091 ~1.123231053352356 ~-0.7326682806015015 ~0.3884231150150299 ~2.645632028579712 ~2.828315496444702 ~-0.664036750793457 ~0.3878631591796875 ~5.473947525024414 ~0.5743491649627686 ~0.5306282639503479 ~0.7655347585678101 ~21.199438095092773 ~0.02967059798538685 0.3701171875 1.0 -1.0 1.0 ~0.5000076293945312 -2.0 ~0.501960813999176
//! expect 0:2 u32 2577018716 4294926008 2133654789 2167145221 2155871493 2180973317 4294840471 154775 1 0 1071225242 1071225242

@group(0) @binding(0) var<storage, read> inputs: array<f32, 4>;
@group(0) @binding(1) var<storage, read_write> f: array<f32, 32>;
@group(0) @binding(2) var<storage, read_write> u: array<u32, 16>;

@compute @workgroup_size(1)
fn main() {
    let a = inputs[0];
    let b = inputs[1];
    let c = inputs[2];
    let zu = bitcast<u32>(inputs[3]);
    let zi = bitcast<i32>(zu);
    f[0] = acos(a);
    f[1] = asin(a);
    f[2] = atan(a);
    f[3] = atan2(a, c);
    f[4] = acosh(b);
    f[5] = asinh(c);
    f[6] = atanh(a);
    f[7] = sinh(b);
    f[8] = cosh(b);
    f[9] = tanh(c);
    f[10] = tan(a);
    f[11] = exp(b);
    f[12] = exp2(c);
    f[13] = log(b);
    f[14] = log2(b);
    f[15] = degrees(a);
    f[16] = radians(b);
    f[17] = quantizeToF16(a);
    f[18] = unpack4x8unorm(0x00ff8040u + zu).z;
    f[19] = unpack2x16snorm(0x80017fffu + zu).y;
    f[20] = unpack2x16snorm(0x80017fffu + zu).x;
    f[21] = unpack2x16unorm(0xffff8000u + zu).x;
    f[22] = unpack2x16float(0xc0003c00u + zu).y;
    f[23] = unpack4x8unorm(0x00ff8040u + zu).y;
    u[0] = pack2x16snorm(vec2<f32>(a, c));
    u[1] = pack2x16unorm(vec2<f32>(a, b));
    u[2] = pack4xI8(vec4<i32>(5, -3, 300, -129) + vec4<i32>(zi));
    u[3] = pack4xU8(vec4<u32>(5u, 3u, 300u, 129u) + vec4<u32>(zu));
    u[4] = pack4xI8Clamp(vec4<i32>(5, -3, 300, -129) + vec4<i32>(zi));
    u[5] = pack4xU8Clamp(vec4<u32>(5u, 3u, 300u, 129u) + vec4<u32>(zu));
    let ui = unpack4xI8(0x80ff7f05u + zu);
    u[6] = bitcast<u32>(ui.x + ui.y * 10 + ui.z * 100 + ui.w * 1000);
    let uu = unpack4xU8(0x80ff7f05u + zu);
    u[7] = uu.x + uu.y * 10u + uu.z * 100u + uu.w * 1000u;
    u[8] = select(0u, 1u, any(vec3<bool>(a > 1.0, b > 1.0, c > 1.0)));
    u[9] = select(0u, 1u, any(vec2<bool>(a > 1.0, c > 1.0)));
    u[10] = bitcast<u32>(b);
    u[11] = bitcast<u32>(vec2<f32>(a, b)).y;
}
