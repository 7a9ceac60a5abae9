// Derivative built-ins: one deriv op per component; fwidth is
// |dpdx| + |dpdy| of the same variant; discard demotes to a helper.
fn edge(v: f32) -> f32 {
    return fwidthFine(v);
}

@fragment
fn main(@location(0) uv: vec2<f32>, @location(1) s: f32) -> @location(0) vec4<f32> {
    if (s < 0.0) {
        discard;
    }
    let a = dpdx(uv);
    let b = dpdxCoarse(s);
    let c = dpdxFine(s);
    let d = dpdy(s);
    let e = dpdyCoarse(uv);
    let f = dpdyFine(s);
    let g = fwidth(s);
    let h = fwidthCoarse(uv);
    return vec4<f32>(a.x + b + c, d + e.y + f, g + h.x, edge(s));
}
