// A particle system's update pass, as a game engine would write it: the
// particles are a struct of arrays (positions, velocities, ages) in one
// storage buffer, the simulation parameters a uniform struct; each
// invocation integrates one particle over a few sub-steps with gravity,
// quadratic drag and a bouncing floor, and respawns it from a hash of its
// index when it gets too old.

struct Params {
    dt: f32,
    gravity: f32,
    drag: f32,
    max_age: f32,
}

const COUNT: u32 = 1024u;
const SUBSTEPS: u32 = 4u;

struct Particles {
    position: array<vec4<f32>, COUNT>,
    velocity: array<vec4<f32>, COUNT>,
    age: array<f32, COUNT>,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> particles: Particles;

// PCG-style integer hash (integers: bit-exact everywhere).
fn hash(seed: u32) -> u32 {
    var h = seed * 747796405u + 2891336453u;
    h = ((h >> ((h >> 28u) + 4u)) ^ h) * 277803737u;
    return (h >> 22u) ^ h;
}

fn unit_float(seed: u32) -> f32 {
    return f32(hash(seed) >> 8u) / 16777216.0;
}

fn spawn_velocity(i: u32) -> vec3<f32> {
    let angle = unit_float(i * 3u) * 6.2831853;
    let speed = 0.5 + unit_float(i * 3u + 1u);
    return vec3<f32>(cos(angle) * 0.3, 2.0 + speed, sin(angle) * 0.3);
}

fn acceleration(v: vec3<f32>) -> vec3<f32> {
    let speed = length(v);
    return vec3<f32>(0.0, params.gravity, 0.0) - params.drag * speed * v;
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= COUNT {
        return;
    }
    var p = particles.position[i].xyz;
    var v = particles.velocity[i].xyz;
    var age = particles.age[i];
    let h = params.dt / f32(SUBSTEPS);
    for (var s = 0u; s < SUBSTEPS; s++) {
        v += acceleration(v) * h;
        p += v * h;
        if p.y < 0.0 {
            p.y = -p.y * 0.5;
            v.y = -v.y * 0.6;
        }
    }
    age += params.dt;
    if age > params.max_age {
        p = vec3<f32>(0.0, 0.0, 0.0);
        v = spawn_velocity(i);
        age = 0.0;
    }
    particles.position[i] = vec4<f32>(p, 1.0);
    particles.velocity[i] = vec4<f32>(v, 0.0);
    particles.age[i] = age;
}
