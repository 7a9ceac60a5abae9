// expect: enable_unknown.wgsl:3:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
enable wgsim_magic;
@compute @workgroup_size(1)
fn main() {
    out[0] = 1.0;
}
