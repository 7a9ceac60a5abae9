// A particle fountain: a compute pass launches 16384 particles, a second
// simulates each one's flight (gravity, drag, bounces on the floor) to
// its age and gathers the ones still on screen into an indirect draw,
// which draws each as a soft dot, brightest where dots overlap (max
// blending, so the image does not depend on the order the gather found
// them in).

const COUNT: u32 = 16384u;
const FLOOR: f32 = -0.8;

struct Particle {
    pos: vec2<f32>,
    vel: vec2<f32>,
}

struct Sim {
    // Seconds since the fountain started, and the simulation's time step.
    time: f32,
    dt: f32,
    gravity: f32,
    drag: f32,
}

// drawIndirect's arguments: the instance count is the number of particles
// the gather found on screen.
struct DrawArgs {
    vertex_count: u32,
    instance_count: atomic<u32>,
    first_vertex: u32,
    first_instance: u32,
}

@group(0) @binding(0) var<storage, read_write> particles: array<Particle, COUNT>;
@group(0) @binding(1) var<storage, read_write> args: DrawArgs;
@group(0) @binding(2) var<storage, read_write> visible: array<u32, COUNT>;
@group(0) @binding(3) var<uniform> sim: Sim;

// An integer hash (PCG's output function) and a uniform float in [0, 1)
// from it: the same on every device, no transcendental functions.
fn hash(x: u32) -> u32 {
    let state = x * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

fn rand(i: u32, k: u32) -> f32 {
    return f32(hash(i * 4u + k) >> 8u) / 16777216.0;
}

// Launch: every particle leaves the nozzle with its own velocity; the
// first invocation also resets the draw's arguments.
@compute @workgroup_size(64)
fn launch(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i == 0u {
        args.vertex_count = 6u;
        atomicStore(&args.instance_count, 0u);
        args.first_vertex = 0u;
        args.first_instance = 0u;
    }
    if i >= COUNT {
        return;
    }
    // A direction within about 20 degrees of straight up, and a speed.
    let slope = mix(-0.36, 0.36, rand(i, 0u));
    let dir = vec2<f32>(slope, 1.0) * inverseSqrt(1.0 + slope * slope);
    let vel = dir * mix(2.0, 2.45, rand(i, 1u));
    particles[i] = Particle(vec2<f32>(0.0, FLOOR + 0.02), vel);
}

// Simulate: each particle flies for its age (launch times are spread over
// a 1.6 s cycle) in steps of `sim.dt`; those on screen are gathered.
@compute @workgroup_size(64)
fn simulate(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= COUNT {
        return;
    }
    var p = particles[i];
    let age = fract(sim.time / 1.6 + rand(i, 2u)) * 1.6;
    let steps = u32(age / sim.dt);
    for (var k = 0u; k < steps; k++) {
        p.vel.y -= sim.gravity * sim.dt;
        p.vel *= 1.0 - sim.drag * sim.dt;
        p.pos += p.vel * sim.dt;
        if p.pos.y < FLOOR && p.vel.y < 0.0 {
            // A damped bounce with some sideways scatter.
            p.pos.y = FLOOR;
            p.vel.y = -p.vel.y * 0.45;
            p.vel.x *= 0.8;
        }
    }
    particles[i] = p;
    if all(abs(p.pos) < vec2<f32>(1.02)) {
        let slot = atomicAdd(&args.instance_count, 1u);
        visible[slot] = i;
    }
}

@group(0) @binding(4) var<storage, read> drawn: array<Particle, COUNT>;
@group(0) @binding(5) var<storage, read> gathered: array<u32, COUNT>;

struct Dot {
    @builtin(position) clip: vec4<f32>,
    // Position in the dot, in [-1, 1].
    @location(0) at: vec2<f32>,
    @location(1) color: vec3<f32>,
}

@vertex
fn vs(@builtin(vertex_index) v: u32, @builtin(instance_index) n: u32) -> Dot {
    let p = drawn[gathered[n]];
    let corners = array<vec2<f32>, 6>(
        vec2(-1.0, -1.0), vec2(1.0, -1.0), vec2(-1.0, 1.0),
        vec2(-1.0, 1.0), vec2(1.0, -1.0), vec2(1.0, 1.0),
    );
    let c = corners[v];
    // Fast particles are white-hot, slow ones cool to orange and red.
    let speed = clamp(length(p.vel) / 2.2, 0.0, 1.0);
    let color = mix(vec3(0.5, 0.06, 0.02), vec3(1.0, 0.9, 0.6), speed);
    return Dot(vec4(p.pos + c * 0.014, 0.0, 1.0), c, color);
}

@fragment
fn fs(d: Dot) -> @location(0) vec4<f32> {
    let r2 = dot(d.at, d.at);
    if r2 > 1.0 {
        discard;
    }
    return vec4(d.color * (1.0 - r2), 1.0);
}
