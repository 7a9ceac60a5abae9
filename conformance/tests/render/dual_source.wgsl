// Dual-source blending: the fragment's second colour (`@blend_src(1)`)
// is a per-channel coverage mask, `color + dst * (1 - mask)`, as subpixel
// text rendering uses it. Both colours come from the pixel's position
// (exact on both sides), so only the blending differs.
enable dual_source_blending;

@vertex
fn vs(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return vec4<f32>(position, 1.0);
}

struct Out {
    @location(0) @blend_src(0) color: vec4<f32>,
    @location(0) @blend_src(1) mask: vec4<f32>,
}

@fragment
fn fs(@builtin(position) p: vec4<f32>) -> Out {
    let mask = vec4<f32>(fract(p.x / 16.0), fract(p.y / 16.0), 0.5, fract((p.x + p.y) / 32.0));
    return Out(vec4<f32>(0.75, 0.5, 1.25, 1.0) * mask, mask);
}
