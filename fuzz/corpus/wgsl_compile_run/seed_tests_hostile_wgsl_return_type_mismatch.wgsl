// expect: return_type_mismatch.wgsl:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
fn f() -> f32 {
    return 1u;
}
@compute @workgroup_size(1)
fn main() {
    out[0] = f();
}
