// User functions with pointer parameters into function and private space,
// structs and arrays in registers with dynamic indexing, and `let`/`const`.
//! dispatch 1
//! buffer 0:0 size 64
//! expect 0:0 i32 3 1 10 1 3 6 5 3 12 30 4

const SCALE: i32 = 3;
var<private> counter: i32 = 1;

struct Pair { a: i32, b: i32 }

fn swap(p: ptr<function, Pair>) {
    let t = (*p).a;
    (*p).a = (*p).b;
    (*p).b = t;
}

fn bump(c: ptr<private, i32>, by: i32) -> i32 {
    *c += by;
    return *c;
}

fn pick(values: array<i32, 4>, i: u32) -> i32 {
    return values[i];
}

@group(0) @binding(0) var<storage, read_write> out: array<i32>;

@compute @workgroup_size(4)
fn main(@builtin(local_invocation_index) li: u32) {
    var p = Pair(1, 3);
    swap(&p);
    var arr = array<i32, 4>(10, 20, 30, 40);
    arr[li] = i32(li) * SCALE;
    if (li == 0u) {
        out[0] = p.a;
        out[1] = p.b;
        out[2] = pick(arr, 1u) - 10;   // arr[1] = 20 for lane 0
        out[3] = counter;
        out[4] = bump(&counter, 2);
        out[5] = bump(&counter, 3);
        var m = mat2x2<f32>(1.0, 2.0, 3.0, 4.0);
        let col = m[li + 1u];
        out[6] = i32(col.x + col.y) - 2;
        out[7] = i32(arr[3u - li] / 10 - 1);
    }
    if (li == 3u) {
        out[8] = arr[li] + 3;        // 9 + 3
        out[9] = pick(arr, 2u);       // 30 for lane 3
        out[10] = arrayLen();
    }
}

fn arrayLen() -> i32 {
    let a = array<f32, 4>(1.0, 2.0, 3.0, 4.0);
    var n = 0;
    for (var i = 0; i < 4; i++) { if (a[i] > 0.5) { n++; } }
    return n;
}
