// expect: render_no_fragment.wgsl
// expect: @fragment
// args: render --size 8x8 -o {d}/out.png
@vertex
fn vs() -> @builtin(position) vec4<f32> {
    return vec4<f32>(0.0);
}
