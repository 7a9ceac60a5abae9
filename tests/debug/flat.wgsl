// One triangle over the whole target at depth `depth`, in colour
// (red, green, blue).
override depth: f32 = 0.5;
override red: f32 = 0.0;
override green: f32 = 0.0;
override blue: f32 = 0.0;

@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let x = f32(i & 1u) * 4.0 - 1.0;
    let y = f32(i >> 1u) * 4.0 - 1.0;
    return vec4<f32>(x, y, depth, 1.0);
}

@fragment
fn fs(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let c = vec4<f32>(red, green, blue, 1.0);
    return c;
}
