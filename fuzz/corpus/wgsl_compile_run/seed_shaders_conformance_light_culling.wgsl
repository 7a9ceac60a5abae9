// Tiled light culling, as a forward+ renderer's compute pass: the screen
// (64x64 pixels) is cut into 8x8-pixel tiles, one workgroup per tile; its
// 64 invocations test the lights in parallel against the tile's rectangle,
// append the visible ones to a list in workgroup memory with an atomic
// counter, wait at a barrier, and the first invocation sorts the list (so
// the output does not depend on the order of the atomics) and writes the
// count and the list.

struct Light {
    // Screen position in pixels and radius.
    position: vec2<f32>,
    radius: f32,
    pad: f32,
}

const TILE: u32 = 8u;
const TILES_X: u32 = 8u;
const MAX_LIGHTS: u32 = 64u;

@group(0) @binding(0) var<storage, read> lights: array<Light>;
// Per tile: the count, then MAX_LIGHTS indices.
@group(0) @binding(1) var<storage, read_write> tiles: array<u32>;

var<workgroup> count: atomic<u32>;
var<workgroup> list: array<u32, MAX_LIGHTS>;
var<workgroup> nearest: atomic<u32>;

// Squared distance from `p` to the rectangle [lo, hi].
fn distance_squared(p: vec2<f32>, lo: vec2<f32>, hi: vec2<f32>) -> f32 {
    let d = p - clamp(p, lo, hi);
    return dot(d, d);
}

fn insertion_sort(n: u32) {
    for (var i = 1u; i < n; i++) {
        let key = list[i];
        var j = i;
        loop {
            if j == 0u || list[j - 1u] <= key {
                break;
            }
            list[j] = list[j - 1u];
            j--;
        }
        list[j] = key;
    }
}

@compute @workgroup_size(8, 8)
fn main(
    @builtin(workgroup_id) tile: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    if local == 0u {
        atomicStore(&count, 0u);
        atomicStore(&nearest, 0xffffffffu);
    }
    workgroupBarrier();
    let lo = vec2<f32>(tile.xy * TILE);
    let hi = lo + vec2<f32>(f32(TILE));
    let n = min(arrayLength(&lights), MAX_LIGHTS);
    for (var l = local; l < n; l += TILE * TILE) {
        let light = lights[l];
        // Integer radii and positions on a 1/16 grid keep the test exact.
        let r = floor(light.radius);
        let p = floor(light.position * 16.0) / 16.0;
        let d2 = distance_squared(p, lo, hi);
        if d2 <= r * r {
            let slot = atomicAdd(&count, 1u);
            list[slot] = l;
            atomicMin(&nearest, u32(d2));
        }
    }
    workgroupBarrier();
    let total = atomicLoad(&count);
    if local == 0u {
        insertion_sort(total);
    }
    workgroupBarrier();
    let base = (tile.y * TILES_X + tile.x) * (MAX_LIGHTS + 1u);
    if local == 0u {
        tiles[base] = total | (min(atomicLoad(&nearest), 0xffffu) << 16u);
    }
    if local < total {
        tiles[base + 1u + local] = list[local];
    }
}
