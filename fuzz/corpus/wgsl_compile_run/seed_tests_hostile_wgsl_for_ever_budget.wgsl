// expect: for_ever_budget.wgsl:7:
// expect: budget
// args: compute --dispatch 1 --buffer 0:0:16 --budget 100000
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(1)
fn main() {
    for (;;) {
        out[0] = out[0] + 1.0;
    }
}
