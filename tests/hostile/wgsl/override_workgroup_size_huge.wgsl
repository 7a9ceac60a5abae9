// expect: Workgroup size is out of range
// args: compute --dispatch 1 --buffer 0:0:16 --override n=4000000000
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
override n: u32 = 1u;
@compute @workgroup_size(n)
fn main() {
    out[0] = 1.0;
}
