//! Packing and unpacking.

use super::*;

#[test]
fn packing_round_trips() {
    let v = [0.5f32, -1.0, 1.0, 0.25].map(f32::to_bits);
    let packed = pack(Pack::Snorm4x8, v);
    assert_eq!(packed & 0xff, 64); // floor(0.5 + 127 * 0.5) = 64
    assert_eq!((packed >> 8) & 0xff, 0x81); // -127
    let back = unpack(Pack::Snorm4x8, packed).map(f32::from_bits);
    assert_eq!(back[1], -1.0);
    assert_eq!(back[2], 1.0);
    let u = pack(Pack::Unorm4x8, [1.0f32, 0.0, 2.0, -1.0].map(f32::to_bits));
    assert_eq!(u, 0x00ff_00ff); // 2.0 clamps to 1.0, -1.0 to 0.0
    let h = pack(Pack::Float2x16, [1.0f32, -2.0, 0.0, 0.0].map(f32::to_bits));
    assert_eq!(h, 0xc000_3c00);
    assert_eq!(unpack(Pack::Float2x16, h)[1], (-2.0f32).to_bits());
    assert_eq!(
        pack(Pack::I4x8Clamp, [300, -300i32 as u32, 5, -5i32 as u32]),
        0xfb05_807f
    );
    assert_eq!(unpack(Pack::I4x8, 0xfb05_807f)[3], -5i32 as u32);
}

/// The vectorised colour packing agrees with the reference `pack`.
#[test]
fn pack_op_matches_reference() {
    let values = [
        0.0f32,
        1.0,
        -1.0,
        0.5,
        0.499,
        0.25,
        2.0,
        f32::NAN,
        -0.7,
        0.998,
    ];
    for func in [
        Pack::Unorm4x8,
        Pack::Snorm4x8,
        Pack::Unorm2x16,
        Pack::Float2x16,
    ] {
        let code = vec![Op::Pack {
            f: func,
            dst: Reg(5),
            src: Reg(1),
        }];
        for (i, &x) in values.iter().enumerate() {
            let v = [
                x,
                values[(i + 1) % 10],
                values[(i + 3) % 10],
                values[(i + 7) % 10],
            ];
            let consts = (0..4)
                .map(|k| (Reg(1 + k), v[k as usize].to_bits()))
                .collect();
            let p = program(code.clone(), 6, consts);
            let got = run_all(&p, &[0, 0, 0], Reg(5), &mut vec![]).0;
            assert_eq!(got, [pack(func, v.map(f32::to_bits)); 3], "{func:?} {v:?}");
        }
    }
}
