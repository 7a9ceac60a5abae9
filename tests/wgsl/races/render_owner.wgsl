// Fragments of one or two draws record which draw shaded each pixel of a
// 16x16 target, and count themselves with an atomic. Each draw is a quad
// (two triangles sharing a diagonal) over columns x0..x1.

override x0: f32 = 0.0;
override x1: f32 = 16.0;
override draw_id: u32 = 1u;

@group(0) @binding(0) var<storage, read_write> owner: array<u32, 256>;
@group(0) @binding(1) var<storage, read_write> shaded: atomic<u32>;
@group(0) @binding(2) var<storage, read> owner_seen: array<u32, 256>;

fn corner(i: u32) -> vec2f {
    // Two triangles: (0, 1, 2) and (2, 1, 3) of the quad's corners.
    let order = array<u32, 6>(0u, 1u, 2u, 2u, 1u, 3u);
    let c = order[i];
    let x = select(x0, x1, (c & 1u) == 1u);
    let y = select(0.0, 16.0, (c & 2u) == 2u);
    return vec2f(x / 8.0 - 1.0, 1.0 - y / 8.0);
}

@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4f {
    return vec4f(corner(i), 0.0, 1.0);
}

// The same quad, reading what the fragments of the pass write.
@vertex
fn vs_reading(@builtin(vertex_index) i: u32) -> @builtin(position) vec4f {
    let seen = f32(owner_seen[0] & 0u);
    return vec4f(corner(i) + vec2f(seen), 0.0, 1.0);
}

@fragment
fn fs(@builtin(position) p: vec4f) -> @location(0) vec4f {
    let i = u32(p.y) * 16u + u32(p.x);
    owner[i] = draw_id;
    atomicAdd(&shaded, 1u);
    return vec4f(1.0);
}

// Reads outside a local table for x >= 4 (robust access clamps them).
@fragment
fn fs_table(@builtin(position) p: vec4f) -> @location(0) vec4f {
    var table = array<f32, 4>(0.1, 0.2, 0.3, 0.4);
    let v = table[u32(p.x)];
    return vec4f(v, v, v, 1.0);
}
