// A normal-mapped plane: the normal comes from a height map (a noise
// texture, differenced in texture space) and is turned into world space by
// the TBN basis built from the mesh's tangent, bitangent and normal.

struct Object {
    mvp: mat4x4<f32>,
    model: mat4x4<f32>,
    normal: mat4x4<f32>,
    eye: vec3<f32>,
}

@group(0) @binding(0) var<uniform> object: Object;
@group(0) @binding(1) var height: texture_2d<f32>;
@group(0) @binding(2) var height_sampler: sampler;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec4<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) normal: vec3<f32>,
    @location(3) tangent: vec3<f32>,
    @location(4) bitangent: vec3<f32>,
}

@vertex
fn vs(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = object.mvp * vec4<f32>(v.position, 1.0);
    out.world = (object.model * vec4<f32>(v.position, 1.0)).xyz;
    out.uv = v.uv * 2.0;
    let n = normalize((object.normal * vec4<f32>(v.normal, 0.0)).xyz);
    let t = normalize((object.model * vec4<f32>(v.tangent.xyz, 0.0)).xyz);
    out.normal = n;
    out.tangent = t;
    out.bitangent = cross(n, t) * v.tangent.w;
    return out;
}

@fragment
fn fs(in: VertexOut) -> @location(0) vec4<f32> {
    let texel = 1.0 / vec2<f32>(textureDimensions(height, 0));
    let hl = textureSampleLevel(height, height_sampler, in.uv - vec2<f32>(texel.x, 0.0), 0.0).r;
    let hr = textureSampleLevel(height, height_sampler, in.uv + vec2<f32>(texel.x, 0.0), 0.0).r;
    let hd = textureSampleLevel(height, height_sampler, in.uv - vec2<f32>(0.0, texel.y), 0.0).r;
    let hu = textureSampleLevel(height, height_sampler, in.uv + vec2<f32>(0.0, texel.y), 0.0).r;
    let strength = 6.0;
    let local = normalize(vec3<f32>((hl - hr) * strength, (hd - hu) * strength, 1.0));
    let tbn = mat3x3<f32>(normalize(in.tangent), normalize(in.bitangent), normalize(in.normal));
    let n = normalize(tbn * local);
    let l = normalize(vec3<f32>(-0.6, 0.5, 0.3));
    let v = normalize(object.eye - in.world);
    let diffuse = max(dot(n, l), 0.0);
    let spec = pow(max(dot(n, normalize(l + v)), 0.0), 64.0);
    let base = vec3<f32>(0.7, 0.62, 0.5);
    return vec4<f32>(base * (0.08 + diffuse) + vec3<f32>(0.3 * spec), 1.0);
}
