// expect: --override k=abc: `abc` is not a number or bool
// args: compute --dispatch 1 --buffer 0:0:16 --override k=abc
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
override k: f32 = 1.0;
@compute @workgroup_size(1)
fn main() {
    out[0] = k;
}
