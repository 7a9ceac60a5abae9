// expect: override `k` = 1e300: does not fit in its type u32 (0 to 4294967295)
// args: compute --dispatch 1 --buffer 0:0:16 --override k=1e300
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
override k: u32 = 1u;
@compute @workgroup_size(1)
fn main() {
    out[0] = f32(k);
}
