// expect: loop_endless_budget.wgsl:6:
// args: compute --dispatch 1 --buffer 0:0:16 --budget 100000
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(1)
fn main() {
    loop {}
}
