// expect: no_entry_point.wgsl
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
fn helper() -> f32 {
    return 1.0;
}
