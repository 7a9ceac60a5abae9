// f16: every operator, conversion and builtin call rounds its result to
// f16 (`quantize_to_f16`) except those exact on halves (min, abs, floor,
// comparisons, negation); loads and stores move 2 bytes; f16 stage inputs
// are rounded on entry; constants are f16 values.
enable f16;

struct Params {
    scale: f16,
    offset: vec3<f16>,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> out: array<vec2<f16>>;

@compute @workgroup_size(8)
fn cs(@builtin(local_invocation_index) i: u32) {
    let x = f16(i) * params.scale + 0.1h;
    let y = min(-x, params.offset.z);
    let s = sqrt(abs(x)) + f16(f32(y) * 0.5);
    out[i] = vec2<f16>(s, floor(y));
}

@fragment
fn fs(@location(0) c: vec2<f16>, @location(1) @interpolate(flat) k: f16) -> @location(0) vec4<f32> {
    let d = dot(c, vec2<f16>(k, 2.0h));
    return vec4<f32>(f32(d), f32(c.x > k), 0.0, 1.0);
}
