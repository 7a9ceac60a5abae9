// A compute shader with a fixed-size storage struct (400 bytes) at 0:1
// and a uniform at 0:2, for the cases on buffer sizes and kinds.
struct Fixed {
    values: array<f32, 100>,
}

@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@group(0) @binding(1) var<storage, read_write> fixed: Fixed;
@group(0) @binding(2) var<uniform> u: vec4<f32>;

@compute @workgroup_size(1)
fn main() {
    out[0] = fixed.values[99] + u.x;
}
