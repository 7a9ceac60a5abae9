// A bare shader for fragment debugging, drawn into 8x8 pixels: one
// triangle over the pixels with x + y <= 6, so quads along the diagonal
// carry helper lanes (the shader takes a derivative). For pixel (x, y):
// acc = x / 8 after the loop (x iterations), row 0 discards, and x = 2
// normalizes vec3(0) (a NaN in the alpha channel).
struct V {
    @builtin(position) pos: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

@vertex
fn vs(@builtin(vertex_index) i: u32) -> V {
    var corners = array<vec2<f32>, 3>(vec2(-1.0, 1.0), vec2(0.9, 1.0), vec2(-1.0, -0.9));
    var out: V;
    let c = corners[i];
    out.pos = vec4<f32>(c, 0.5, 1.0);
    out.uv = c * 0.5 + vec2(0.5);
    return out;
}

@fragment
fn fs(v: V) -> @location(0) vec4<f32> {
    let p = v.pos.xy;
    let d = dpdx(p.x);
    var acc = 0.0;
    let n = u32(p.x);
    for (var i = 0u; i < n; i++) {
        acc += 0.125;
    }
    if (p.y < 1.0) {
        discard;
    }
    let dir = normalize(vec3<f32>(p.x - 2.5, 0.0, 0.0));
    let c = vec4<f32>(acc, d * 0.5, p.y / 8.0, 1.0 + dir.y);
    return c;
}
