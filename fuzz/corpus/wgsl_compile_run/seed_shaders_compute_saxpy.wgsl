// y = a * x + y over a runtime-sized array: memory-bound, no divergence.
//
//   wgsim compute shaders/compute/saxpy.wgsl --dispatch 4 \
//       --buffer 0:0:4096 --buffer 0:1:4096 --uniform 0:2=a.bin

struct Params { a: f32 }

@group(0) @binding(0) var<storage, read> x: array<f32>;
@group(0) @binding(1) var<storage, read_write> y: array<f32>;
@group(0) @binding(2) var<uniform> params: Params;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if (i < arrayLength(&y)) {
        y[i] = params.a * x[i] + y[i];
    }
}
