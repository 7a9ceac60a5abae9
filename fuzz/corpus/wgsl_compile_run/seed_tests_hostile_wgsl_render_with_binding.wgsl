// expect: render_with_binding.wgsl
// args: render --size 8x8 -o {d}/out.png
@group(0) @binding(0) var<uniform> u: vec4<f32>;
@vertex
fn vs() -> @builtin(position) vec4<f32> {
    return u;
}
@fragment
fn fs() -> @location(0) vec4<f32> {
    return vec4<f32>(1.0);
}
