// expect: storage_write_readonly.wgsl:6:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@group(0) @binding(1) var<storage, read> ro: array<f32>;
@compute @workgroup_size(1)
fn main() {
    ro[0] = 1.0;
    out[0] = 1.0;
}
