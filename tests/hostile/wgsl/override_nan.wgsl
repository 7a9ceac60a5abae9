// expect: override `k` = NaN: an override's value must be finite
// args: compute --dispatch 1 --buffer 0:0:16 --override k=nan
// exit: clean
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
override k: f32 = 1.0;
@compute @workgroup_size(1)
fn main() {
    out[0] = k;
}
