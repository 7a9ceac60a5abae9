// expect: switch_duplicate_case.wgsl:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(1)
fn main() {
    switch 1 {
        case 1: { out[0] = 1.0; }
        case 1: { out[0] = 2.0; }
        default: {}
    }
}
