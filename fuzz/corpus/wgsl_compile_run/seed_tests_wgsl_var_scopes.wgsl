// A `var` declared inside a loop is initialised again on every iteration,
// with a constant or with a run-time value; one declared in an inlined
// function starts fresh on every call.
//! buffer 0:0 size 64
//! expect 0:0 u32 1 1 1 5 6 7 1 1

@group(0) @binding(0) var<storage, read_write> out: array<u32, 16>;

fn counter() -> u32 {
    var c = 0u;
    c += 1u;
    return c;
}

@compute @workgroup_size(1)
fn main() {
    for (var i = 0u; i < 3u; i++) {
        var x = 0u;
        x += 1u;
        out[i] = x;
    }
    for (var i = 0u; i < 3u; i++) {
        var y = i + 4u;
        y += 1u;
        out[3u + i] = y;
    }
    out[6] = counter();
    out[7] = counter();
}
