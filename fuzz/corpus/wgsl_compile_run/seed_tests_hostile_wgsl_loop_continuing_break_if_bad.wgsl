// expect: loop_continuing_break_if_bad.wgsl:9:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(1)
fn main() {
    var i = 0;
    loop {
        i++;
        continuing {
            break if 1.0;
        }
    }
    out[0] = f32(i);
}
