// Values of every kind, printed in WGSL syntax.
@group(0) @binding(0) var<storage, read_write> out: array<f32>;

struct Light {
    position: vec3f,
    @align(16) intensity: f32,
    on: bool,
}

@compute @workgroup_size(1)
fn main() {
    var light = Light(vec3f(1.0, -0.0, 0.5), 2.0, true);
    var grid = array<vec2<i32>, 2>(vec2i(1, -2), vec2i(3, 4));
    let m = mat2x2f(1.0, 2.0, 3.0, 4.0);
    let big = 4294967295u;
    let inf = 1.0 / out[0];
    light.intensity = inf;
    out[0] = light.intensity + f32(grid[1].y) + m[1][0] + f32(big);
}
