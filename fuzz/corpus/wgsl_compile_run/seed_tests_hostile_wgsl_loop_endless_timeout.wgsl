// expect: loop_endless_timeout.wgsl:
// expect: --timeout
// args: compute --dispatch 1 --buffer 0:0:16 --timeout 1
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(1)
fn main() {
    loop {
        out[0] = out[0] + 1.0;
    }
}
