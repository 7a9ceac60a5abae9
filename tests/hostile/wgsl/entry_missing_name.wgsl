// expect: no entry point named `nope`
// args: compute --dispatch 1 --buffer 0:0:16 --entry nope
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(1)
fn main() {
    out[0] = 1.0;
}
