// expect: barrier_nonuniform.wgsl:6:
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(4)
fn main(@builtin(local_invocation_index) i: u32) {
    if i == 0u {
        workgroupBarrier();
    }
    out[i] = 1.0;
}
