// Vertex displacement: a dense grid raised along its normal by a height
// texture read in the vertex shader (texel by texel with textureLoad: a
// vertex stands on a texel, so nothing is filtered), its normals from the
// texture's slopes (central differences), lit per fragment and coloured
// by altitude like terrain.

struct Object {
    mvp: mat4x4<f32>,
    model: mat4x4<f32>,
    eye: vec3<f32>,
    // World units of height per unit of the texture.
    amplitude: f32,
}

@group(0) @binding(0) var<uniform> object: Object;
@group(0) @binding(1) var height: texture_2d<f32>;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) altitude: f32,
}

// The height of texel `t` (clamped to the texture).
fn height_at(t: vec2<i32>) -> f32 {
    let last = vec2<i32>(textureDimensions(height)) - 1;
    return textureLoad(height, clamp(t, vec2<i32>(0), last), 0).r;
}

@vertex
fn vs(@location(0) position: vec3<f32>, @location(2) uv: vec2<f32>) -> Varyings {
    // The plane lies in xz (its normal +y) and spans the texture once:
    // the vertex at uv stands on texel uv * (size - 1).
    let size = vec2<f32>(textureDimensions(height));
    let t = vec2<i32>(round(uv * (size - 1.0)));
    let h = height_at(t);
    let p = position + vec3<f32>(0.0, h * object.amplitude, 0.0);
    let world = object.model * vec4<f32>(p, 1.0);
    // Slopes from central differences a texel either side, per world unit
    // (the plane is `span` world units across `size - 1` texels).
    let dx = height_at(t + vec2<i32>(1, 0)) - height_at(t - vec2<i32>(1, 0));
    let dz = height_at(t + vec2<i32>(0, 1)) - height_at(t - vec2<i32>(0, 1));
    let span = length(object.model[0].xyz);
    let per_world = (size - 1.0) / (2.0 * span) * object.amplitude;
    let n = normalize(vec3<f32>(-dx * per_world.x, 1.0, -dz * per_world.y));
    return Varyings(object.mvp * vec4<f32>(p, 1.0), world.xyz, n, h);
}

@fragment
fn fs(in: Varyings) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let to_sun = normalize(vec3<f32>(-0.5, 0.7, 0.3));
    let lambert = max(dot(n, to_sun), 0.0);
    // Water, grass, rock and snow by altitude; rock on steep slopes.
    let a = in.altitude;
    var color = mix(vec3<f32>(0.1, 0.25, 0.45), vec3<f32>(0.25, 0.5, 0.2), smoothstep(0.28, 0.34, a));
    color = mix(color, vec3<f32>(0.45, 0.4, 0.35), smoothstep(0.55, 0.65, a));
    color = mix(color, vec3<f32>(0.95, 0.95, 0.97), smoothstep(0.72, 0.78, a));
    color = mix(color, vec3<f32>(0.4, 0.36, 0.32), smoothstep(0.75, 0.6, n.y) * step(0.34, a));
    let sky = vec3<f32>(0.55, 0.7, 0.9);
    let lit = color * (vec3<f32>(1.35, 1.25, 1.1) * lambert + sky * 0.18);
    let fog = 1.0 - exp(-0.012 * dot(in.world - object.eye, in.world - object.eye));
    return vec4<f32>(mix(lit, sky, clamp(fog * 0.6, 0.0, 1.0)), 1.0);
}
