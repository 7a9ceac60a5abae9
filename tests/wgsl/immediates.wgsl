// Immediate data (`var<immediate>`, push constants): a struct read from
// byte 0 of the dispatch's immediates, with naga's layout (the vec4 at
// offset 16), scaling the first `count` elements of a buffer.
//! immediates f32 2.5 0 0 0 1 2 3 4 3 0 0 0
//! buffer 0:0 f32 1 2 3 4
//! expect 0:0 f32 3.5 7 10.5 4

struct Params {
    scale: f32,
    offset: vec4<f32>,
    count: f32,
}

var<immediate> params: Params;

@group(0) @binding(0) var<storage, read_write> data: array<f32>;

@compute @workgroup_size(4)
fn main(@builtin(local_invocation_index) i: u32) {
    if f32(i) < params.count {
        data[i] = data[i] * params.scale + params.offset[i];
    }
}
