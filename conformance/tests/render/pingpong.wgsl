// Ping-pong over frames (see pingpong.toml).

struct Frame { index: u32, time: f32 }
@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> prev: array<u32, 4>;
@group(0) @binding(2) var<storage, read_write> next: array<u32, 4>;
@group(0) @binding(3) var<storage, read_write> log: array<vec2<f32>, 8>;

// next = prev + 1; the frame's index and time are logged.
@compute @workgroup_size(4)
fn step(@builtin(local_invocation_index) i: u32) {
    next[i] = prev[i] + 1u;
    if i == 0u {
        log[frame.index % 8u] = vec2<f32>(f32(frame.index), frame.time);
    }
}

@group(0) @binding(4) var before: texture_2d<f32>;

@vertex fn vs(@builtin(vertex_index) v: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((v << 1u) & 2u), f32(v & 2u));
    return vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
}

// Feedback: each frame adds 1/255 to what the frame before left.
@fragment fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let was = textureLoad(before, vec2<i32>(p.xy), 0);
    return vec4<f32>(was.rgb + vec3<f32>(1.0 / 255.0), 1.0);
}
