//! The two GPUs every test program runs on: wgsim through this crate, and
//! wgpu on lavapipe (when the machine has it).

#![allow(dead_code)]

/// A device and its queue, and which GPU they are.
pub struct Gpu {
    pub name: &'static str,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
}

/// wgsim's device: the one line a program changes is the instance.
pub fn wgsim() -> Gpu {
    wgsim_with(wgsim_wgpu::Options::default())
}

/// wgsim's device with `options` (warp width, threads).
pub fn wgsim_with(options: wgsim_wgpu::Options) -> Gpu {
    wgsim_with_features(options, wgpu::Features::empty())
}

/// wgsim's device with `options` and `features`.
pub fn wgsim_with_features(options: wgsim_wgpu::Options, features: wgpu::Features) -> Gpu {
    let instance = wgsim_wgpu::instance_with(options);
    let adapter =
        pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
            .expect("wgsim's adapter");
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_features: features,
        ..Default::default()
    }))
    .expect("wgsim's device");
    Gpu {
        name: "wgsim",
        device,
        queue,
    }
}

/// wgsim, then lavapipe when there is one (`WGSIM_REQUIRE_LAVAPIPE=1`
/// makes its absence a failure).
pub fn both() -> Vec<Gpu> {
    let mut gpus = vec![wgsim()];
    if let Some(lp) = wgsim_conformance::lavapipe_or_skip() {
        gpus.push(Gpu {
            name: "lavapipe",
            device: lp.device().clone(),
            queue: lp.queue().clone(),
        });
    }
    gpus
}

/// Read `buffer` back the way programs do: copy into a MAP_READ buffer,
/// map it, wait.
pub fn read(gpu: &Gpu, buffer: &wgpu::Buffer) -> Vec<u8> {
    let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("staging"),
        size: buffer.size(),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, buffer.size());
    gpu.queue.submit([encoder.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    staging
        .slice(..)
        .map_async(wgpu::MapMode::Read, move |r| tx.send(r).unwrap());
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .expect("poll");
    rx.recv().unwrap().expect("mapping the staging buffer");
    let bytes = staging
        .slice(..)
        .get_mapped_range()
        .expect("the mapped range")
        .to_vec();
    staging.unmap();
    bytes
}

pub fn words(bytes: &[u8]) -> Vec<u32> {
    bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

pub fn floats(bytes: &[u8]) -> Vec<f32> {
    words(bytes).into_iter().map(f32::from_bits).collect()
}

pub fn bytes_of_f32(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

pub fn bytes_of_u32(v: &[u32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Run `f` inside a validation error scope: the error it caught.
pub fn validation_error(gpu: &Gpu, f: impl FnOnce()) -> Option<String> {
    let scope = gpu.device.push_error_scope(wgpu::ErrorFilter::Validation);
    f();
    pollster::block_on(scope.pop()).map(|e| e.to_string())
}

/// What one captured submission replays to through the scene runner (as
/// `wgsim render` and `wgsim compute` run it): its targets' bytes and its
/// buffers' bytes by name, and whether it ran a draw or a dispatch.
pub struct Replay {
    pub dir: std::path::PathBuf,
    pub targets: Vec<(String, Vec<u8>)>,
    pub buffers: Vec<(String, Vec<u8>)>,
    pub works: bool,
}

/// Run `program` on wgsim with captures into a fresh directory, then
/// replay every submission it made, in order.
pub fn captured<T>(test: &str, program: impl FnOnce(&Gpu) -> T) -> (T, Vec<Replay>) {
    captured_with(test, wgpu::Features::empty(), program)
}

/// [`captured`] on a device with `features`.
pub fn captured_with<T>(
    test: &str,
    features: wgpu::Features,
    program: impl FnOnce(&Gpu) -> T,
) -> (T, Vec<Replay>) {
    let root = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("captures")
        .join(test);
    let _ = std::fs::remove_dir_all(&root);
    let instance = wgsim_wgpu::instance_with(wgsim_wgpu::Options {
        capture: Some(root.clone()),
        ..wgsim_wgpu::Options::default()
    });
    let adapter =
        pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
            .expect("wgsim's adapter");
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_features: features,
        ..Default::default()
    }))
    .expect("wgsim's device");
    let gpu = Gpu {
        name: "wgsim",
        device,
        queue,
    };
    let result = program(&gpu);
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .unwrap();
    drop(gpu);
    let dir = root.join("capture-1");
    let mut subs: Vec<std::path::PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    subs.sort();
    let options = wgsim_runtime::scene::SceneOptions::default();
    let replays = subs
        .into_iter()
        .map(|d| {
            let scene = wgsim_runtime::scene::Scene::load(&d.join("scene.toml"), &options)
                .unwrap_or_else(|e| panic!("{e}"));
            let out = scene
                .render(&options)
                .unwrap_or_else(|e| panic!("{}: {e}", d.display()));
            let works = !scene.computes.is_empty() || scene.passes.iter().any(|p| !p.is_empty());
            Replay {
                dir: d,
                targets: out
                    .targets
                    .iter()
                    .filter_map(|(k, t)| match t {
                        wgsim_runtime::scene::TargetImage::Color(c) => {
                            Some((k.clone(), c.bytes().to_vec()))
                        }
                        wgsim_runtime::scene::TargetImage::Depth(_) => None,
                    })
                    .collect(),
                buffers: out.buffers.into_iter().collect(),
                works,
            }
        })
        .collect();
    (result, replays)
}

/// A 4-byte-texel (rgba8) texture's level 0 read back the way programs
/// do: copied into a buffer with 256-byte rows, the padding dropped.
pub fn pixels(gpu: &Gpu, t: &wgpu::Texture) -> Vec<u8> {
    let (w, h) = (t.width(), t.height());
    let row = w * 4;
    let padded = row.next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from(padded * h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        t.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    gpu.queue.submit([encoder.finish()]);
    read(gpu, &buffer)
        .chunks(padded as usize)
        .flat_map(|r| r[..row as usize].to_vec())
        .collect()
}

/// The largest channel difference between two images and the pixels that
/// differ at all.
pub fn diff(a: &[u8], b: &[u8]) -> (u8, usize) {
    let max = a
        .iter()
        .zip(b)
        .map(|(x, y)| x.abs_diff(*y))
        .max()
        .unwrap_or(0);
    let pixels = a.chunks(4).zip(b.chunks(4)).filter(|(x, y)| x != y).count();
    (max, pixels)
}
