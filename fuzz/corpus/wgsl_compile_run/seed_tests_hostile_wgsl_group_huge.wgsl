// expect: @group(4000000000)
// args: compute --dispatch 1 --buffer 0:0:16
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@group(4000000000) @binding(0) var<storage, read_write> a: array<f32>;
@compute @workgroup_size(1)
fn main() {
    a[0] = 1.0;
    out[0] = 1.0;
}
