// expect: const_cycle.wgsl:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
const a = b;
const b = a;
@compute @workgroup_size(1)
fn main() {
    out[0] = a;
}
