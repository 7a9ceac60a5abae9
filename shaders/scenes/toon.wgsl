// Cel shading: lighting quantised into three bands with a hard
// specular highlight and a rim, drawn with the surface's normal and its
// object's id into a second target (MRT); an edge pass then inks
// silhouettes (where the id changes) and creases (a Sobel filter over the
// normals).

struct Object {
    mvp: mat4x4<f32>,
    model: mat4x4<f32>,
    normal: mat4x4<f32>,
    // The base colour; its alpha is the object's id for the edge pass.
    color: vec4<f32>,
    eye: vec3<f32>,
}

@group(0) @binding(0) var<uniform> object: Object;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

@vertex
fn vs(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> Varyings {
    let world = object.model * vec4<f32>(position, 1.0);
    let n = (object.normal * vec4<f32>(normal, 0.0)).xyz;
    return Varyings(object.mvp * vec4<f32>(position, 1.0), world.xyz, n);
}

struct Shaded {
    @location(0) color: vec4<f32>,
    // The normal (in [0, 1]) and the object's id, for the edge pass.
    @location(1) geometry: vec4<f32>,
}

@fragment
fn fs(in: Varyings) -> Shaded {
    let n = normalize(in.normal);
    let to_light = normalize(vec3<f32>(0.5, 0.8, 0.4));
    let to_eye = normalize(object.eye - in.world);
    let lambert = dot(n, to_light);
    // Three bands of light.
    let band = select(select(0.35, 0.65, lambert > 0.05), 1.0, lambert > 0.55);
    let half_way = normalize(to_light + to_eye);
    let highlight = select(0.0, 0.6, dot(n, half_way) > 0.96);
    let rim = select(0.0, 0.25, 1.0 - dot(n, to_eye) > 0.72 && lambert > 0.0);
    let color = object.color.rgb * band + vec3<f32>(highlight + rim);
    return Shaded(vec4<f32>(color, 1.0), vec4<f32>(n * 0.5 + 0.5, object.color.a));
}

@group(0) @binding(1) var shaded: texture_2d<f32>;
@group(0) @binding(2) var geometry: texture_2d<f32>;

@vertex
fn vs_screen(@builtin(vertex_index) v: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((v << 1u) & 2u), f32(v & 2u));
    return vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
}

fn at(p: vec2<i32>, dx: i32, dy: i32) -> vec4<f32> {
    let size = vec2<i32>(textureDimensions(geometry));
    let q = clamp(p + vec2<i32>(dx, dy), vec2<i32>(0), size - 1);
    return textureLoad(geometry, q, 0);
}

@fragment
fn fs_edges(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<i32>(frag.xy);
    // Sobel over the normal (xyz) and the object id (w).
    let gx = at(p, 1, -1) + 2.0 * at(p, 1, 0) + at(p, 1, 1)
        - at(p, -1, -1) - 2.0 * at(p, -1, 0) - at(p, -1, 1);
    let gy = at(p, -1, 1) + 2.0 * at(p, 0, 1) + at(p, 1, 1)
        - at(p, -1, -1) - 2.0 * at(p, 0, -1) - at(p, 1, -1);
    let crease = length(gx.xyz) + length(gy.xyz);
    // Ids are exact: any difference is an object's edge.
    let silhouette = select(0.0, 1.0, abs(gx.w) + abs(gy.w) > 0.01);
    let ink = clamp(max(crease - 0.9, silhouette), 0.0, 1.0);
    let color = textureLoad(shaded, p, 0).rgb;
    return vec4<f32>(mix(color, vec3<f32>(0.06, 0.04, 0.05), ink), 1.0);
}
