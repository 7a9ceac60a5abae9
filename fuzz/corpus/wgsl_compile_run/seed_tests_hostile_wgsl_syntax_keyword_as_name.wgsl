// expect: syntax_keyword_as_name.wgsl:5:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(1)
fn main() {
    let fn = 1.0;
}
