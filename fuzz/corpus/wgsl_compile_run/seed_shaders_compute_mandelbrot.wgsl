// Escape-time Mandelbrot set: a loop whose trip count differs from lane to
// lane, so warps diverge (see `--stats`: SIMD efficiency and the `break if`).
//
//   wgsim compute shaders/compute/mandelbrot.wgsl --dispatch 32,32 \
//       --buffer 0:0:262144 --stats

const SIZE: u32 = 256u;
const MAX_ITER: u32 = 256u;

@group(0) @binding(0) var<storage, read_write> iterations: array<u32>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let c = vec2<f32>(
        f32(id.x) / f32(SIZE) * 3.0 - 2.2,
        f32(id.y) / f32(SIZE) * 3.0 - 1.5,
    );
    var z = vec2<f32>(0.0);
    var n = 0u;
    loop {
        z = vec2<f32>(z.x * z.x - z.y * z.y, 2.0 * z.x * z.y) + c;
        n += 1u;
        continuing {
            break if n >= MAX_ITER || dot(z, z) > 4.0;
        }
    }
    iterations[id.y * SIZE + id.x] = n;
}
