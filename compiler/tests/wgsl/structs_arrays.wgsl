// Structs and arrays in registers: member access is free, dynamic indices are
// clamped (Restrict) and become load.idx / store.idx; nested dynamic indices
// are folded into one flat index.
struct Cell { weight: f32, taps: array<f32, 3> }

@group(0) @binding(0) var<storage, read_write> out: array<f32, 8>;

@compute @workgroup_size(4)
fn main(@builtin(local_invocation_index) li: u32) {
    var cells: array<Cell, 2>;
    for (var k = 0u; k < 2u; k++) {
        cells[k].weight = f32(k) + 1.0;
        cells[k].taps[li % 3u] = f32(li);
    }
    let pick = cells[li & 1u];
    let grid = array<vec2<f32>, 3>(vec2<f32>(1.0, 2.0), vec2<f32>(3.0, 4.0), vec2<f32>(f32(li), 6.0));
    out[li] = pick.weight * pick.taps[li % 3u] + grid[li].y + cells[li / 2u].taps[li];
}
