// expect: while_true_budget.wgsl:8:
// expect: budget
// args: compute --dispatch 1 --buffer 0:0:16 --budget 100000
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(4)
fn main() {
    var i = 0u;
    while true {
        i = i + 1u;
    }
    out[0] = f32(i);
}
