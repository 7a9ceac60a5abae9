// A workgroup larger than WebGPU's 256 invocations is refused before
// anything runs, with the limit named.
//! buffer 0:0 size 4
//! error `main`'s invocations per workgroup is 512, beyond WebGPU's maxComputeInvocationsPerWorkgroup of 256

@group(0) @binding(0) var<storage, read_write> out: array<u32>;

@compute @workgroup_size(16, 32)
fn main() {
    out[0] = 1u;
}
