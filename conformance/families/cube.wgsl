// Conformance families: cube-map sampling. Directions sweep a square of
// [-1.5, 1.5]^2 at distance 1 along the axis chosen by `face` (0 to 5:
// +x, -x, +y, -y, +z, -z), so the image crosses face edges and corners.
// Along the square's diagonals two coordinates have the same magnitude
// at pixel centres (a tie in the face selection) unless `tie_offset`
// moves the sweep off them.

override face: u32 = 4u;
override level: f32 = -1.0;
override tie_offset: f32 = 0.0;

@group(0) @binding(0) var sky: texture_cube<f32>;
@group(0) @binding(1) var smp: sampler;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) st: vec2<f32>,
}

@vertex
fn vs(@location(0) position: vec3<f32>) -> Varyings {
    var out: Varyings;
    out.clip = vec4<f32>(position, 1.0);
    out.st = position.xy * 1.5 + vec2<f32>(0.0, tie_offset);
    return out;
}

fn direction(st: vec2<f32>) -> vec3<f32> {
    switch face {
        case 0u: { return vec3<f32>(1.0, st.y, -st.x); }
        case 1u: { return vec3<f32>(-1.0, st.y, st.x); }
        case 2u: { return vec3<f32>(st.x, 1.0, -st.y); }
        case 3u: { return vec3<f32>(st.x, -1.0, st.y); }
        case 4u: { return vec3<f32>(st.x, st.y, 1.0); }
        default: { return vec3<f32>(-st.x, st.y, -1.0); }
    }
}

@fragment
fn fs(in: Varyings) -> @location(0) vec4<f32> {
    let d = direction(in.st);
    if level < 0.0 {
        return textureSample(sky, smp, d);
    }
    return textureSampleLevel(sky, smp, d, level);
}
