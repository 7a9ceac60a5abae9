// @builtin(primitive_index): each triangle of the sphere (and of its second
// instance, shifted right) coloured by its index in its instance.
enable primitive_index;

struct V {
    @builtin(position) p: vec4<f32>,
}

@vertex
fn vs(@location(0) p: vec3<f32>, @builtin(instance_index) i: u32) -> V {
    // Both instances cross a clip plane (near, then near and far): the
    // pieces clipping makes keep their triangle's index.
    return V(vec4<f32>(p.x * 0.45 + f32(i) * 0.9 - 0.45, p.y * 0.9, p.z * 0.75 + f32(i) * 0.5, 1.0));
}

@fragment
fn fs(@builtin(primitive_index) k: u32) -> @location(0) vec4<f32> {
    return vec4<f32>(f32(k & 15u) / 15.0, f32((k >> 4u) & 15u) / 15.0, f32(k >> 8u) / 4.0, 1.0);
}
