// expect: alias_cycle.wgsl:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
alias A = B;
alias B = A;
@compute @workgroup_size(1)
fn main() {
    out[0] = 1.0;
}
