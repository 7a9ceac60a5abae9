// expect: render_endless_fragment.wgsl:10:
// args: render --size 8x8 -o {d}/out.png --max-steps 100000
@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let p = array(vec2(-1.0, -1.0), vec2(3.0, -1.0), vec2(-1.0, 3.0));
    return vec4<f32>(p[i], 0.0, 1.0);
}
@fragment
fn fs() -> @location(0) vec4<f32> {
    loop {}
    return vec4<f32>(1.0);
}
