// Pipeline-overridable constants, by name and by @id, with and without defaults.
//! override gain=2.5
//! override 7=4
//! buffer 0:0 size 16
//! expect 0:0 f32 2.5 4 1.5 10

override gain: f32;
@id(7) override count: u32 = 1u;
override bias: f32 = 1.5;

@group(0) @binding(0) var<storage, read_write> out: array<f32, 4>;

@compute @workgroup_size(1)
fn main() {
    out[0] = gain;
    out[1] = f32(count);
    out[2] = bias;
    out[3] = gain * f32(count);
}
