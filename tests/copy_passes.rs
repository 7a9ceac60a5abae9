//! The scene keys a capture of a wgpu program needs: draws with their own
//! vertex and index buffers (`vertex-buffers`, `index-buffer`,
//! `base-vertex`, `first-instance`), their own viewport and scissor, buffer
//! ranges and texture views in `bind`, targets with initial contents,
//! `store = "discard"`, and copy passes between buffers, textures and
//! targets; with their mistakes reported at their line.

use wgsim_runtime::scene::{Scene, SceneOptions, TargetImage};

fn scratch(test: &str, files: &[(&str, &[u8])]) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("copy-passes")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, bytes) in files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    dir
}

fn load(test: &str, files: &[(&str, &[u8])]) -> Result<Scene, String> {
    let dir = scratch(test, files);
    Scene::load(&dir.join("scene.toml"), &SceneOptions::default()).map_err(|e| {
        e.to_string()
            .replace(&dir.join("scene.toml").display().to_string(), "scene.toml")
    })
}

fn color(out: &wgsim_runtime::scene::SceneOutput, name: &str) -> Vec<u8> {
    match &out.targets[name] {
        TargetImage::Color(c) => c.bytes().to_vec(),
        TargetImage::Depth(_) => panic!("{name} is a depth target"),
    }
}

const SHADER: &str = "
struct V { @builtin(position) pos: vec4<f32>, @location(0) tint: vec3<f32> }

@vertex fn vs(@location(0) p: vec3<f32>, @location(1) n: vec3<f32>,
              @location(4) offset: vec2<f32>) -> V {
    return V(vec4<f32>(p.xy * 0.5 + offset, 0.0, 1.0), abs(n) * 0.5 + vec3<f32>(p.xy * 0.25 + 0.5, 0.0));
}

@fragment fn fs(v: V) -> @location(0) vec4<f32> {
    return vec4<f32>(v.tint, 1.0);
}
";

/// A quad as an inline mesh, in the mesh's layout (position, normal, uv,
/// tangent: 48 bytes), and the same vertices as raw bytes.
fn quad() -> (String, Vec<u8>, Vec<u8>) {
    let positions = [
        [-1.0f32, -1.0, 0.0],
        [1.0, -1.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, 1.0, 0.0],
    ];
    let indices: [u16; 6] = [0, 1, 2, 0, 2, 3];
    let mesh = format!(
        "[meshes.quad]\nkind = \"inline\"\npositions = {positions:?}\nnormals = [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]\nindices = {indices:?}\n"
    );
    // Two junk vertices first: the draw's base-vertex skips them.
    let mut vertices = vec![0u8; 2 * 24];
    for p in positions {
        for c in p.iter().chain(&[0.0, 0.0, 1.0]) {
            vertices.extend_from_slice(&c.to_le_bytes());
        }
    }
    let index_bytes: Vec<u8> = indices.iter().flat_map(|i| i.to_le_bytes()).collect();
    (mesh, vertices, index_bytes)
}

#[test]
fn a_draw_with_its_own_buffers_matches_the_same_mesh_and_copies_read_it_back() {
    let (mesh, vertices, indices) = quad();
    // Instance 0 is junk, so first-instance = 1 starts at the real offsets.
    let offsets: Vec<u8> = [9.0f32, 9.0, -0.4, 0.0, 0.4, 0.0]
        .iter()
        .flat_map(|f| f.to_le_bytes())
        .collect();
    let common = "size = [64, 32]\n[targets.color]\nformat = \"rgba8unorm\"\n[buffers.offsets]\nfile = \"offsets.bin\"\n";
    let by_mesh = format!(
        "{common}{mesh}
[[pass]]
color = [{{ target = \"color\", clear = [0, 0, 0, 1] }}]
[[pass.draw]]
shader = \"s.wgsl\"
mesh = \"quad\"
instances = 2
instance-buffer = {{ buffer = \"offsets\", stride = 8, attributes = [{{ location = 4, format = \"float32x2\" }}] }}
"
    );
    let own = format!(
        "{common}
[buffers.vertices]
file = \"vertices.bin\"
[buffers.indices]
file = \"indices.bin\"
[buffers.readback]
size = {}

[[pass]]
color = [{{ target = \"color\", clear = [0, 0, 0, 1] }}]
[[pass.draw]]
shader = \"s.wgsl\"
vertex-buffers = [
  {{ buffer = \"vertices\", stride = 24, attributes = [{{ location = 0, format = \"float32x3\" }}, {{ location = 1, format = \"float32x3\", offset = 12 }}] }},
  {{ buffer = \"offsets\", stride = 8, step-mode = \"instance\", attributes = [{{ location = 4, format = \"float32x2\" }}] }},
]
index-buffer = {{ buffer = \"indices\", format = \"uint16\" }}
base-vertex = 2
first-instance = 1
instances = 2

[[pass]]
kind = \"copy\"
[[pass.copy]]
from = {{ target = \"color\" }}
to = {{ buffer = \"readback\", bytes-per-row = 256 }}
size = [64, 32, 1]
",
        256 * 31 + 64 * 4
    );
    // The mesh's instance buffer has no junk instance: its own offsets.
    let mesh_offsets = &offsets[8..];
    let a = load(
        "by-mesh",
        &[
            ("scene.toml", by_mesh.as_bytes()),
            ("s.wgsl", SHADER.as_bytes()),
            ("offsets.bin", mesh_offsets),
        ],
    )
    .unwrap();
    let b = load(
        "own-buffers",
        &[
            ("scene.toml", own.as_bytes()),
            ("s.wgsl", SHADER.as_bytes()),
            ("offsets.bin", &offsets),
            ("vertices.bin", &vertices),
            ("indices.bin", &indices),
        ],
    )
    .unwrap();
    let options = SceneOptions::default();
    let (ra, rb) = (a.render(&options).unwrap(), b.render(&options).unwrap());
    let (ia, ib) = (color(&ra, "color"), color(&rb, "color"));
    assert_eq!(
        ia, ib,
        "the same pixels from a mesh and from the draw's own buffers"
    );
    let lit = ia.chunks(4).filter(|p| p[0] > 0).count();
    assert!(lit > 64 * 32 / 4, "two quads drawn ({lit} pixels)");
    // The copy pass read the target back with 256-byte rows.
    let readback = &rb.buffers["readback"];
    for y in 0..32 {
        assert_eq!(
            &readback[y * 256..y * 256 + 256],
            &ib[y * 256..y * 256 + 256],
            "row {y}"
        );
    }
}

#[test]
fn copies_move_bytes_between_buffers_textures_and_targets() {
    // A buffer's rows go into a texture; a compute pass reads a view of
    // one of its layers back into a buffer range; a clear zeros a range;
    // a target starts from a file, is loaded, drawn over in part, copied
    // to a second target, and discarded.
    let texels: Vec<u8> = (0..2 * 4 * 256u32).map(|i| (i % 251) as u8).collect();
    let shader = "
@group(0) @binding(0) var t: texture_2d<u32>;
@group(0) @binding(1) var<storage, read_write> out: array<u32>;
@compute @workgroup_size(4, 2)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    out[id.y * 4u + id.x] = textureLoad(t, id.xy, 0).x;
}
@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    return vec4<f32>(f32(i & 1u) * 4.0 - 1.0, f32(i >> 1u) * 4.0 - 1.0, 0.0, 1.0);
}
@fragment fn fs() -> @location(0) vec4<f32> { return vec4<f32>(1.0, 0.0, 0.0, 1.0); }
";
    let start: Vec<u8> = (0..8 * 8 * 4u32).map(|i| (i * 3 % 256) as u8).collect();
    let scene = "
[textures.layers]
kind = \"zeroed\"
size = [4, 2]
format = \"r32uint\"
layers = 2
[buffers.staging]
file = \"texels.bin\"
[buffers.out]
size = 768
fill = { kind = \"constant-u32\", value = 7 }
[targets.color]
format = \"rgba8unorm\"
size = [8, 8]
file = \"start.bin\"
[targets.copy]
format = \"rgba8unorm\"
size = [8, 8]

[[pass]]
kind = \"copy\"
[[pass.copy]]
from = { buffer = \"staging\", bytes-per-row = 256, rows-per-image = 4 }
to = { texture = \"layers\" }
size = [4, 2, 2]
[[pass.copy]]
to = { buffer = \"out\", offset = 512 }
size = 8

[[pass]]
kind = \"compute\"
shader = \"s.wgsl\"
dispatch = [1, 1, 1]
bind = { \"0:0\" = { texture = \"layers\", base-layer = 1, layers = 1, dimension = \"2d\" }, \"0:1\" = { buffer = \"out\", offset = 256, size = 32 } }

[[pass]]
color = [{ target = \"color\" }]
scissor = [0, 0, 8, 8]
[[pass.draw]]
shader = \"s.wgsl\"
scissor = [2, 2, 3, 3]

[[pass]]
kind = \"copy\"
[[pass.copy]]
from = { target = \"color\" }
to = { target = \"copy\" }
size = [8, 8, 1]

[[pass]]
color = [{ target = \"color\", store = \"discard\" }]
[[pass.draw]]
shader = \"s.wgsl\"
output = [\"copy\"]
";
    let scene = scene.replace("output = [\"copy\"]\n", "");
    let scene = format!("output = [\"copy\", \"color\"]\n{scene}");
    let s = load(
        "moves",
        &[
            ("scene.toml", scene.as_bytes()),
            ("s.wgsl", shader.as_bytes()),
            ("texels.bin", &texels),
            ("start.bin", &start),
        ],
    )
    .unwrap();
    let out = s.render(&SceneOptions::default()).unwrap();
    let words: Vec<u32> = out.buffers["out"]
        .chunks(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    // Layer 1 starts at row 4 of the staging buffer (rows-per-image 4).
    let texels = &texels;
    let layer1: Vec<u32> = (0..2)
        .flat_map(|y| {
            (0..4).map(move |x| {
                let at = (4 + y) * 256 + 4 * x;
                u32::from_le_bytes([texels[at], texels[at + 1], texels[at + 2], texels[at + 3]])
            })
        })
        .collect();
    assert_eq!(
        &words[64..72],
        &layer1[..],
        "the view's layer, into the range"
    );
    assert_eq!(&words[..64], &[7; 64][..], "before the range: untouched");
    assert_eq!(&words[72..128], &[7; 56][..], "after the range: untouched");
    assert_eq!(&words[128..130], &[0, 0], "cleared");
    assert_eq!(&words[130..], &[7; 62][..], "after the clear");
    // The copy: the file's texels, red inside the draw's scissor.
    let copy = color(&out, "copy");
    for y in 0..8 {
        for x in 0..8 {
            let at = (y * 8 + x) * 4;
            let inside = (2..5).contains(&x) && (2..5).contains(&y);
            let want: &[u8] = if inside {
                &[255, 0, 0, 255]
            } else {
                &start[at..at + 4]
            };
            assert_eq!(&copy[at..at + 4], want, "({x}, {y})");
        }
    }
    assert!(color(&out, "color").iter().all(|&b| b == 0), "discarded");
}

#[test]
fn clears_occlusion_queries_and_per_target_states() {
    // Two targets: `a` cleared to white, then a region of it zeroed by a
    // copy pass; `b` drawn with write mask "g" only. A query counts the
    // samples of the draw (all 8x8 pass: no depth).
    let shader = "
struct O { @location(0) a: vec4<f32>, @location(1) b: vec4<f32> }
@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    return vec4<f32>(f32(i & 1u) * 4.0 - 1.0, f32(i >> 1u) * 4.0 - 1.0, 0.0, 1.0);
}
@fragment fn fs() -> O { return O(vec4<f32>(0.0, 0.0, 1.0, 1.0), vec4<f32>(1.0)); }
";
    let scene = "
output = [\"a\", \"b\"]
[targets.a]
format = \"rgba8unorm\"
size = [8, 8]
[targets.b]
format = \"rgba8unorm\"
size = [8, 8]
[buffers.queries]
size = 16
fill = { kind = \"constant-u32\", value = 99 }

[[pass]]
color = [{ target = \"a\", clear = [1, 1, 1, 1] }, { target = \"b\", clear = [0, 0, 0, 0] }]
[[pass.draw]]
shader = \"s.wgsl\"
color-targets = [{ write-mask = \"\" }, { write-mask = \"g\" }]
occlusion-query = { buffer = \"queries\", offset = 8 }

[[pass]]
kind = \"copy\"
[[pass.copy]]
to = { target = \"a\", origin = [2, 2, 0] }
size = [4, 4, 1]
";
    let s = load(
        "clears",
        &[
            ("scene.toml", scene.as_bytes()),
            ("s.wgsl", shader.as_bytes()),
        ],
    )
    .unwrap();
    let out = s.render(&SceneOptions::default()).unwrap();
    let a = color(&out, "a");
    for y in 0..8 {
        for x in 0..8 {
            let at = (y * 8 + x) * 4;
            let inside = (2..6).contains(&x) && (2..6).contains(&y);
            let want: &[u8] = if inside { &[0; 4] } else { &[255; 4] };
            assert_eq!(
                &a[at..at + 4],
                want,
                "a ({x}, {y}): masked out, then cleared inside"
            );
        }
    }
    assert!(
        color(&out, "b").chunks(4).all(|p| p == [0, 255, 0, 0]),
        "b: green only"
    );
    let q = &out.buffers["queries"];
    assert_eq!(&q[..8], &[99, 0, 0, 0, 99, 0, 0, 0], "untouched");
    assert_eq!(
        u64::from_le_bytes(q[8..16].try_into().unwrap()),
        64,
        "64 samples passed"
    );
}

#[test]
fn the_new_keys_mistakes_are_errors_at_their_line() {
    let shader = "@vertex fn vs() -> @builtin(position) vec4<f32> { return vec4<f32>(0.0); }
@fragment fn fs() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }";
    let err = |test: &str, body: &str| {
        let scene = format!(
            "[buffers.a]\nsize = 1024\n[buffers.b]\nsize = 64\n[targets.color]\nformat = \"rgba8unorm\"\nsize = [16, 16]\n{body}"
        );
        match load(
            test,
            &[
                ("scene.toml", scene.as_bytes()),
                ("s.wgsl", shader.as_bytes()),
            ],
        ) {
            Ok(_) => panic!("{test}: loaded"),
            Err(e) => e,
        }
    };
    let copy = |c: &str| format!("[[pass]]\nkind = \"copy\"\n[[pass.copy]]\n{c}\n");
    let draw = |d: &str| {
        format!("[[pass]]\ncolor = [{{ target = \"color\" }}]\n[[pass.draw]]\nshader = \"s.wgsl\"\n{d}\n")
    };
    let cases = [
        (
            "rows",
            copy("from = { target = \"color\" }\nto = { buffer = \"a\", bytes-per-row = 64 }\nsize = [16, 16, 1]"),
            "scene.toml:10:1: pass 0: to: bytes-per-row 64: a multiple of 256, at least the 64 bytes of a row",
        ),
        (
            "short",
            copy("from = { target = \"color\" }\nto = { buffer = \"a\", bytes-per-row = 256 }\nsize = [16, 16, 1]"),
            "scene.toml:10:1: pass 0: to: the copy needs 3904 bytes from offset 0 of buffer `a` (1024 bytes)",
        ),
        (
            "same",
            copy("from = { buffer = \"a\" }\nto = { buffer = \"a\", offset = 512 }\nsize = 256"),
            "scene.toml:10:1: pass 0: buffer `a` is both the source and the destination of a copy",
        ),
        (
            "past",
            copy("from = { buffer = \"a\" }\nto = { buffer = \"b\", offset = 32 }\nsize = 64"),
            "scene.toml:10:1: pass 0: to: 64 bytes at offset 32 of buffer `b` (64 bytes): offset and size multiples of 4, inside the buffer",
        ),
        (
            "region",
            copy("from = { target = \"color\", origin = [8, 0, 0] }\nto = { target = \"color\" }\nsize = [16, 1, 1]"),
            "scene.toml:10:1: pass 0: from: [16, 1, 1] texels at [8, 0, 0] reach past mip 0 ([16, 16, 1])",
        ),
        (
            "copy-in-render",
            "[[pass]]\ncolor = [{ target = \"color\" }]\n[[pass.copy]]\nto = { buffer = \"a\" }\nsize = 4\n".to_string(),
            "scene.toml:10:1: pass 0: `[[pass.copy]]` belongs to a copy pass (kind = \"copy\")",
        ),
        (
            "vertex-and-mesh",
            format!("[meshes.m]\nkind = \"cube\"\n{}", draw("mesh = \"m\"\nvertex-buffers = [{ buffer = \"a\", stride = 12, attributes = [] }]")),
            "scene.toml:14:8: a draw with its own `vertex-buffers` or `index-buffer` has no `mesh`",
        ),
        (
            "index-offset",
            draw("index-buffer = { buffer = \"a\", format = \"uint32\", offset = 2 }"),
            "scene.toml:12:16: index-buffer: 1022 bytes at offset 2 of buffer `a` (1024 bytes): the offset a multiple of 4, the range inside the buffer",
        ),
        (
            "indices",
            draw("index-buffer = { buffer = \"b\", format = \"uint16\" }\nindices = 33"),
            "scene.toml:13:11: indices 0..33 reach past the 32 indices of index-buffer `b`",
        ),
        (
            "range",
            draw("bind = { \"0:0\" = { buffer = \"a\", offset = 100 } }"),
            "scene.toml:12:18: 924 bytes at offset 100 of buffer `a` (1024 bytes): a non-empty range inside the buffer, the offset a multiple of 256 and the size of 4",
        ),
        (
            "scissor",
            draw("scissor = [8, 8, 9, 1]"),
            "scene.toml:12:11: scissor: [8, 8, 9, 1] reaches beyond the 16x16 attachments",
        ),
        (
            "query",
            draw("occlusion-query = { buffer = \"b\", offset = 4 }"),
            "scene.toml:12:19: occlusion-query: 8 bytes at offset 4 of buffer `b` (64 bytes): the offset a multiple of 8, the range inside the buffer",
        ),
        (
            "color-targets",
            draw("color-targets = [{ write-mask = \"r\" }, {}]"),
            "scene.toml:12:18: color-targets: 2 entries for the pass's 1 colour attachments",
        ),
        (
            "clear-region",
            copy("to = { target = \"color\", origin = [0, 8, 0] }\nsize = [16, 9, 1]"),
            "scene.toml:10:1: pass 0: clear: [16, 9, 1] texels at [0, 8, 0] reach past mip 0 ([16, 16, 1])",
        ),
    ];
    for (test, body, want) in cases {
        assert_eq!(err(test, &body), want, "{test}");
    }
}

#[test]
fn wgsim_compute_prints_a_scenes_buffers() {
    let shader = "
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(4)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    out[id.x] = f32(id.x) * 0.5;
}
";
    let scene = "
[buffers.out]
size = 32
[buffers.copy]
size = 32

[[pass]]
kind = \"compute\"
shader = \"s.wgsl\"
dispatch = [2, 1, 1]
bind = { \"0:0\" = \"out\" }

[[pass]]
kind = \"copy\"
[[pass.copy]]
from = { buffer = \"out\", offset = 8 }
to = { buffer = \"copy\" }
size = 8
";
    let dir = scratch(
        "cli",
        &[
            ("scene.toml", scene.as_bytes()),
            ("s.wgsl", shader.as_bytes()),
        ],
    );
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_wgsim"))
            .arg("compute")
            .arg(dir.join("scene.toml"))
            .args(args)
            .output()
            .unwrap()
    };
    let out = run(&[]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("buffer `out`: array<f32> (32 bytes)"),
        "{text}"
    );
    assert!(text.contains("3.5"), "{text}");
    let json = run(&["--json"]);
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    let copy = v["buffers"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["name"] == "copy")
        .unwrap();
    let words: Vec<u64> = copy["u32"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_u64().unwrap())
        .collect();
    assert_eq!(
        words[..2],
        [u64::from(1.0f32.to_bits()), u64::from(1.5f32.to_bits())],
        "the copy of out[2..4]"
    );
    let refused = run(&["--dispatch", "1"]);
    assert!(!refused.status.success());
    assert!(
        String::from_utf8_lossy(&refused.stderr)
            .contains("--dispatch: a scene's passes give their own"),
        "{}",
        String::from_utf8_lossy(&refused.stderr)
    );
}

#[test]
fn a_buffer_layout_past_any_buffer_is_an_error_not_an_overflow() {
    let scene = "[buffers.a]\nsize = 1024\n[textures.t]\nkind = \"zeroed\"\nsize = [4, 4]\nformat = \"rgba8unorm\"\nlayers = 3\n[[pass]]\nkind = \"copy\"\n[[pass.copy]]\nfrom = { texture = \"t\" }\nto = { buffer = \"a\", bytes-per-row = 4294967040, rows-per-image = 4294967295 }\nsize = [4, 4, 3]\n";
    let err = load("overflow", &[("scene.toml", scene.as_bytes())])
        .err()
        .expect("refused");
    assert_eq!(
        err,
        "scene.toml:10:1: pass 0: to: the copy needs 18446744073709551615 bytes from offset 0 of buffer `a` (1024 bytes)"
    );
}
