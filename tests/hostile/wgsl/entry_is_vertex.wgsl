// expect: entry point `main` is a Vertex shader, not a compute shader
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@vertex
fn main() -> @builtin(position) vec4<f32> {
    return vec4<f32>(0.0);
}
