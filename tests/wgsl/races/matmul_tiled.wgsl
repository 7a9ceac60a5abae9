// C = A * B for 16x16 matrices in 4x4 tiles through workgroup memory.
// Correct: one barrier after loading a tile, one before overwriting it.
// The race tests delete the line marked `reuse barrier`.
@group(0) @binding(0) var<storage, read> a: array<f32, 256>;
@group(0) @binding(1) var<storage, read> b: array<f32, 256>;
@group(0) @binding(2) var<storage, read_write> c: array<f32, 256>;

var<workgroup> ta: array<array<f32, 4>, 4>;
var<workgroup> tb: array<array<f32, 4>, 4>;

@compute @workgroup_size(4, 4)
fn main(@builtin(local_invocation_id) l: vec3<u32>, @builtin(workgroup_id) wg: vec3<u32>) {
    let row = wg.y * 4u + l.y;
    let col = wg.x * 4u + l.x;
    var acc = 0.0;
    for (var t = 0u; t < 4u; t++) {
        ta[l.y][l.x] = a[row * 16u + t * 4u + l.x];
        tb[l.y][l.x] = b[(t * 4u + l.y) * 16u + col];
        workgroupBarrier();
        for (var k = 0u; k < 4u; k++) {
            acc += ta[l.y][k] * tb[k][l.x];
        }
        workgroupBarrier(); // reuse barrier
    }
    c[row * 16u + col] = acc;
}
