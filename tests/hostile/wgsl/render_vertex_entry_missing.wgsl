// expect: --vertex-entry nope: no @vertex entry point of that name
// args: render --size 8x8 -o {d}/out.png --vertex-entry nope
@vertex
fn vs() -> @builtin(position) vec4<f32> {
    return vec4<f32>(0.0);
}
@fragment
fn fs() -> @location(0) vec4<f32> {
    return vec4<f32>(1.0);
}
