// `enable f16;`: half-precision arithmetic rounded after every operation
// (ties to even, overflow to infinity, subnormals kept), conversions, and
// 2-byte storage layouts (a struct with f16 members, vec3<f16> and
// mat2x3<f16> with their alignments, an array<f16> written by neighbouring
// invocations, workgroup memory of halves).
//! dispatch 1
//! buffer 0:0 f16 1 2 7 0.5 -3.75 65504 0.00006103515625 0.000000059604644775390625
//! buffer 0:1 size 64
//! buffer 0:2 size 48
//! buffer 0:3 size 32
//! buffer 0:4 size 40
//! uniform 0:5 f16 3 0 0.5 0.25
//! expect 0:1 f16 1 1.0009765625 inf 0.0000152587890625 0 0.00000011920928955078125 0.333251953125 1.4140625 -2048 inf 1 -2 65504 2 4 8 -7.5 0.25 5.5 0 70 1.75 0 0
//! expect 0:4 u32 0x4700 0 0x40003c00 0x4700 0x40003c00 0x4700 0x4d004900 0x5460 0xdeadbeef 0
//! expect 0:2 u32 0xffffffff 65504 1 0 4294967293 0 1 0
//! expect 0:3 f16 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15

enable f16;

struct Mixed {
    a: f16,
    b: vec3<f16>,
    m: mat2x3<f16>,
    c: u32,
}

@group(0) @binding(0) var<storage, read> input: array<f16>;
@group(0) @binding(1) var<storage, read_write> out: array<f16>;
@group(0) @binding(2) var<storage, read_write> ints: array<u32>;
@group(0) @binding(3) var<storage, read_write> lanes: array<f16>;

@group(0) @binding(4) var<storage, read_write> mixed: Mixed;

struct Uniforms {
    s: f16,
    // At byte 4: a vec2<f16> is 4-aligned.
    v: vec2<f16>,
}

@group(0) @binding(5) var<uniform> u: Uniforms;

var<workgroup> shared_halves: array<f16, 16>;

@compute @workgroup_size(16)
fn main(@builtin(local_invocation_index) i: u32) {
    // Neighbouring invocations write the two halves of one word.
    shared_halves[15u - i] = f16(15u - i);
    workgroupBarrier();
    lanes[i] = shared_halves[i];
    if i != 0u {
        return;
    }
    let one = input[0];
    let two = input[1];
    let seven = input[2];
    let half_ = input[3];
    let min_normal = input[6];
    let min_subnormal = input[7];
    // 1 + 2^-11 is a tie between 1 and 1 + 2^-10: to even.
    out[0] = one + min_normal * 0.5h * 4096.0h * 0.0625h * 0.0625h;
    // 1 + 3 * 2^-12 rounds up to 1 + 2^-10.
    out[1] = one + 3.0h * min_normal * 4.0h;
    // 65504 * 2 overflows to infinity.
    out[2] = input[5] * two;
    // 2^-14 / 4 = 2^-16: a subnormal, exact.
    out[3] = min_normal / 4.0h;
    // 2^-24 / 2 is a tie between 0 and 2^-24: to even (0).
    out[4] = min_subnormal * half_;
    // 1.5 * 2^-24 is a tie between 2^-24 and 2^-23: to even (2^-23).
    out[5] = min_subnormal * 1.5h;
    out[6] = one / 3.0h;
    out[7] = sqrt(two);
    // Conversions: i32 -2049 is a tie, to even (-2048); u32 70000 overflows.
    out[8] = f16(i32(-2049) + i32(i));
    out[9] = f16(70000u + i);
    out[10] = f16(1.0001 + f32(i));
    out[11] = f16(-2.0) * one;
    out[12] = f16(f32(input[5]));
    // Vectors and a dot product.
    let v = vec4<f16>(one, two, 4.0h * one, seven + one);
    let w = v * two;
    out[13] = w.x;
    out[14] = w.y;
    out[15] = w.z;
    out[16] = input[4] * two;
    out[17] = half_ * half_;
    out[18] = dot(v, vec4<f16>(half_)) - 2.0h;
    out[19] = select(1.0h, 0.0h, one > half_);
    var m: Mixed;
    m.a = seven;
    m.b = vec3<f16>(one, two, seven);
    m.m = mat2x3<f16>(m.b, m.b * 10.0h);
    out[20] = m.m[1].z;
    out[21] = u.s * u.v.x + u.v.y;
    // The layout: a at 0, b at 8 (vec3 is 8-aligned), m's columns at 16
    // and 24, c at 32.
    mixed.a = m.a;
    mixed.b = m.b;
    mixed.m = m.m;
    mixed.c = 0xdeadbeefu;
    // Back to integers.
    ints[0] = u32(i32(input[4] - 0.25h) * -1 + -5);
    ints[1] = u32(input[5]);
    ints[2] = u32(bool(min_subnormal));
    ints[3] = u32(f16(0.0) > min_subnormal);
    ints[4] = bitcast<u32>(i32(input[4]));
    ints[5] = u32(-half_);
    ints[6] = u32(half_ + half_);
    ints[7] = 0u;
}
