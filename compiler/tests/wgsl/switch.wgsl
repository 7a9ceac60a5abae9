// Switch: case conditions are computed before SwitchBegin; `case 2, 3` is one
// Case (IEq | IEq); `default` in the middle is "no other value matched"; a
// `break` inside a case skips to the next Case.
@group(0) @binding(0) var<storage, read_write> out: array<i32>;

@compute @workgroup_size(8)
fn main(@builtin(local_invocation_index) li: u32) {
    var r = 0;
    switch (i32(li)) {
        case 0: {
            r = 10;
        }
        case 2, 3: {
            r = 20;
            if (li == 3u) {
                break;
            }
            r += 1;
        }
        case 5, default: {
            r = 30;
        }
        case 6: {
            r = 40;
        }
    }
    out[li] = r;
}
