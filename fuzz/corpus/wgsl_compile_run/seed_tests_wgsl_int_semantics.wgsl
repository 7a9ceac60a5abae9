// Integer operators at their edges: x / 0 == x, x % 0 == 0, i32::MIN / -1,
// wrapping arithmetic, shifts modulo 32.
//! buffer 0:0 i32 7 -7 -2147483648 -2147483648 5 -5 2147483647 100
//! buffer 0:1 i32 0 2 -1 0 -3 3 1 33
//! buffer 0:2 size 128
//! dispatch 1
//! expect 0:2 i32 7 -3 -2147483648 -2147483648 -1 -1 2147483647 3 0 -1 0 0 2 -2 0 1 7 -7 -2147483648 -2147483648 5 -5 2147483646 50 7 -28 0 -2147483648 2 -4 1073741822 50

@group(0) @binding(0) var<storage, read> a: array<i32, 8>;
@group(0) @binding(1) var<storage, read> b: array<i32, 8>;
@group(0) @binding(2) var<storage, read_write> out: array<i32, 32>;

@compute @workgroup_size(8)
fn main(@builtin(local_invocation_index) i: u32) {
    let x = a[i];
    let y = b[i];
    out[i] = x / y;
    out[8u + i] = x % y;
    // wrapping: MAX + 1 = MIN for lane 6; shifts by 33 are shifts by 1
    if (i == 6u) {
        out[16u + i] = x + y - 2;
    } else if (i == 7u) {
        out[16u + i] = x >> u32(y);
    } else {
        out[16u + i] = x;
    }
    out[24u + i] = select(x << u32(y & 31), (x >> 2u) * 2, i >= 4u);
}
