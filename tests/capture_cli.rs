//! A wgpu program on wgsim, captured (`WGSIM_CAPTURE`'s option), then
//! replayed through the command line a user types: `wgsim render` writes
//! the program's pixels to a PNG, `wgsim compute --json` prints its
//! buffer, `wgsim debug --pixel` stops in the fragment that wrote a
//! pixel, `wgsim check` compiles the captured WGSL.

use std::path::{Path, PathBuf};
use std::process::Command;
use wgpu::util::DeviceExt;
use wgsim_wgpu::wgpu;

const SIZE: u32 = 32;

const SHADER: &str = "
@group(0) @binding(0) var<storage, read_write> squares: array<u32>;

@compute @workgroup_size(8)
fn square(@builtin(global_invocation_id) id: vec3<u32>) {
    squares[id.x] = squares[id.x] * squares[id.x] + 1u;
}

struct V { @builtin(position) p: vec4<f32>, @location(0) c: vec3<f32> }

@vertex
fn vs(@location(0) pos: vec2<f32>, @location(1) color: vec3<f32>) -> V {
    return V(vec4<f32>(pos, 0.0, 1.0), color);
}

@fragment
fn fs(v: V) -> @location(0) vec4<f32> {
    let shade = v.c * 0.75 + vec3<f32>(0.25);
    return vec4<f32>(shade, 1.0);
}
";

/// The program: a dispatch squaring 16 numbers, then a triangle with
/// per-vertex colours into a 32x32 target, each read back. Its results
/// and the capture directory.
fn program(root: &Path) -> (Vec<u8>, Vec<u8>) {
    let instance = wgsim_wgpu::instance_with(wgsim_wgpu::Options {
        capture: Some(root.to_path_buf()),
        ..wgsim_wgpu::Options::default()
    });
    let adapter = pollster::block_on(instance.request_adapter(&Default::default())).unwrap();
    let (device, queue) = pollster::block_on(adapter.request_device(&Default::default())).unwrap();
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("program.wgsl"),
        source: wgpu::ShaderSource::Wgsl(SHADER.into()),
    });
    let numbers: Vec<u8> = (0..16u32).flat_map(|i| i.to_le_bytes()).collect();
    let squares = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("squares"),
        contents: &numbers,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
    });
    let compute = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("square"),
        layout: None,
        module: &module,
        entry_point: Some("square"),
        compilation_options: Default::default(),
        cache: None,
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &compute.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: squares.as_entire_binding(),
        }],
    });
    let vertices: Vec<u8> = [
        [-0.9f32, -0.9, 1.0, 0.0, 0.0],
        [0.9, -0.7, 0.0, 1.0, 0.0],
        [-0.2, 0.9, 0.0, 0.0, 1.0],
    ]
    .iter()
    .flatten()
    .flat_map(|f| f.to_le_bytes())
    .collect();
    let vb = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("triangle"),
        contents: &vertices,
        usage: wgpu::BufferUsages::VERTEX,
    });
    let render = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("triangle"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: 20,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x3],
            })],
        },
        primitive: Default::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::TextureFormat::Rgba8Unorm.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    let target = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("color"),
        size: wgpu::Extent3d {
            width: SIZE,
            height: SIZE,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = target.create_view(&Default::default());
    let padded = (SIZE * 4).next_multiple_of(256);
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from(padded * SIZE) + 64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&compute);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups(2, 1, 1);
    }
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("triangle"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&render);
        pass.set_vertex_buffer(0, vb.slice(..));
        pass.draw(0..3, 0..1);
    }
    encoder.copy_texture_to_buffer(
        target.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &readback,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: None,
            },
        },
        target.size(),
    );
    encoder.copy_buffer_to_buffer(&squares, 0, &readback, u64::from(padded * SIZE), 64);
    queue.submit([encoder.finish()]);
    let slice = readback.slice(..);
    slice.map_async(wgpu::MapMode::Read, |r| r.unwrap());
    device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let bytes = slice.get_mapped_range().unwrap().to_vec();
    let row = (SIZE * 4) as usize;
    let pixels: Vec<u8> = bytes[..(padded * SIZE) as usize]
        .chunks(padded as usize)
        .flat_map(|r| r[..row].to_vec())
        .collect();
    (pixels, bytes[(padded * SIZE) as usize..].to_vec())
}

fn wgsim(args: &[&str], dir: &Path) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_wgsim"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_captured_program_replays_through_the_command_line() {
    let root = Path::new(env!("CARGO_TARGET_TMPDIR")).join("capture-cli");
    let _ = std::fs::remove_dir_all(&root);
    let (pixels, squares) = program(&root);
    let capture: PathBuf = root.join("capture-1").join("submit-0001");
    assert!(
        capture.join("scene.toml").is_file(),
        "{}",
        capture.display()
    );

    // wgsim render: the program's pixels, in a PNG.
    let (ok, _, err) = wgsim(&["render", "scene.toml", "-o", "replay.png"], &capture);
    assert!(ok, "{err}");
    let png = image::open(capture.join("replay.png")).unwrap().to_rgba8();
    assert_eq!(png.dimensions(), (SIZE, SIZE));
    assert!(
        png.as_raw() == &pixels,
        "the replayed PNG differs from the program's pixels"
    );
    assert!(
        pixels.chunks(4).any(|p| p[0] > 100),
        "the triangle is there"
    );

    // wgsim compute: the squared numbers (and the read-back copy of them).
    let (ok, out, err) = wgsim(&["compute", "scene.toml", "--json"], &capture);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let buffers = v["buffers"].as_array().unwrap();
    let squares_words: Vec<u64> = squares
        .chunks(4)
        .map(|c| u64::from(u32::from_le_bytes([c[0], c[1], c[2], c[3]])))
        .collect();
    assert_eq!(squares_words[..4], [1, 2, 5, 10], "the program squared");
    let found = buffers.iter().any(|b| {
        b["name"].as_str().unwrap().contains("squares")
            && b["u32"]
                .as_array()
                .unwrap()
                .iter()
                .map(|w| w.as_u64().unwrap())
                .collect::<Vec<_>>()
                == squares_words
    });
    assert!(
        found,
        "no replayed buffer `squares` holds the program's numbers: {out}"
    );

    // wgsim debug: the fragment behind a pixel inside the triangle.
    let commands = capture.join("commands.txt");
    std::fs::write(&commands, "locals\ncontinue\n").unwrap();
    let (ok, out, err) = wgsim(
        &[
            "debug",
            "scene.toml",
            "--pixel",
            "10,20",
            "--commands",
            "commands.txt",
        ],
        &capture,
    );
    assert!(ok, "{err}");
    let text = format!("{out}{err}");
    assert!(text.contains("debugging `fs`"), "{text}");
    assert!(text.contains("pixel 10,20"), "{text}");

    // wgsim check: the captured WGSL compiles, every entry point.
    let shaders = capture.join("shaders");
    let file = std::fs::read_dir(&shaders)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let (ok, out, _) = wgsim(&["check", file.to_str().unwrap()], &capture);
    assert!(ok, "{out}");
    assert!(out.contains("3 entry points in 1 files: 3 ok"), "{out}");
}
