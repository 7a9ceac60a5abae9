// Function calls are inlined between call_begin/call_end (one function id
// per naga function); pointer parameters are compile-time places; a return
// inside the callee moves the value and skips to call_end.
struct Acc { total: f32, count: u32 }

fn add(acc: ptr<function, Acc>, x: f32) {
    (*acc).total += x;
    (*acc).count += 1u;
}

fn clamped_sqrt(x: f32) -> f32 {
    if (x <= 0.0) {
        return 0.0;
    }
    return sqrt(x);
}

var<private> calls: u32;

fn mean(a: Acc) -> f32 {
    calls += 1u;
    return a.total / f32(max(a.count, 1u));
}

@group(0) @binding(0) var<storage, read_write> out: array<f32>;

@compute @workgroup_size(4)
fn main(@builtin(local_invocation_index) li: u32) {
    var acc = Acc(0.0, 0u);
    add(&acc, f32(li));
    add(&acc, clamped_sqrt(f32(li) - 1.0));
    out[li] = mean(acc) + f32(calls);
}
