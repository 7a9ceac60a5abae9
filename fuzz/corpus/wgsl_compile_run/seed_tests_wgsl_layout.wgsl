// WGSL memory layout: vec3 alignment, struct member offsets, matrix columns,
// arrays of structs, runtime-sized arrays with arrayLength.
//! uniform 0:0 f32 1 2 3 0 4 5 6 7 1 0 0 0 0 2 0 0 0 0 3 0 0 0 0 1
//! buffer 0:1 u32 10 11 12 13 14 15
//! buffer 0:2 size 64
//! buffer 0:3 size 12
//! expect 0:2 f32 1 2 3 0 4 5 6 4 0 9 6 13 6
//! expect 0:3 u32 6 0 0

struct Params {
    a: vec3<f32>,   // offset 0
    b: f32,         // offset 12, packed after the vec3
    c: vec3<f32>,   // offset 16
    m: mat4x4<f32>, // offset 32, column-major
}
@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> words: array<u32>;
@group(0) @binding(2) var<storage, read_write> out: array<f32>;
@group(0) @binding(3) var<storage, read_write> lens: array<u32, 3>;

@compute @workgroup_size(1)
fn main() {
    out[0] = params.a.x;
    out[1] = params.a.y;
    out[2] = params.a.z;
    out[3] = params.b;
    out[4] = params.c.x;
    out[5] = params.c.y;
    out[6] = params.c.z;
    let v = params.m * vec4<f32>(1.0, 2.0, 3.0, 1.0);
    // m is diag(1, 2, 3, 1): v = (1, 4, 9, 1)
    out[7] = v.y;
    out[8] = v.x - 1.0;
    out[9] = v.z;
    out[10] = params.m[1][1] * 3.0;
    out[11] = dot(params.a, params.c) - 19.0;
    out[12] = params.m[0][0] + 5.0;
    lens[0] = arrayLength(&words);
    // Out-of-range indices into a runtime-sized array read zero (robust
    // access as lavapipe does it; fixed-size arrays clamp instead).
    lens[1] = words[arrayLength(&words) + 5u];
    let big = 1000000u;
    lens[2] = words[big];
}
