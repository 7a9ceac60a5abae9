// Racy everywhere: every invocation writes every word of a big buffer.
// The checker must stay bounded (reports capped, shadow state bounded).
@group(0) @binding(0) var<storage, read_write> big: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    for (var i = 0u; i < arrayLength(&big); i += 1u) {
        big[(i + gid.x) % arrayLength(&big)] = gid.x;
    }
}
