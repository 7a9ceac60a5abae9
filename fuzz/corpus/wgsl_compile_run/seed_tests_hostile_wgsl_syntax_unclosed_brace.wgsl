// expect: syntax_unclosed_brace.wgsl:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(1)
fn main() {
    out[0] = 1.0;
