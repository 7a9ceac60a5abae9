// expect: Entry point main
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(1)
fn main(@builtin(position) p: vec4<f32>) {
    out[0] = p.x;
}
