// expect: k
// args: compute --dispatch 1 --buffer 0:0:16 --override k=1e300
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
override k: u32 = 1u;
@compute @workgroup_size(1)
fn main() {
    out[0] = f32(k);
}
