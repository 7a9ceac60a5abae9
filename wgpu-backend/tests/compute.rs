//! Compute programs written as users write them, against the plain wgpu
//! API, run on wgsim and on lavapipe in the same test; every read-back
//! buffer must be identical (the programs use only exactly rounded
//! operations: +, *, sqrt, integer and atomic arithmetic).

mod common;

use common::*;
use wgpu::util::DeviceExt;

const REDUCE: &str = r#"
struct Params { count: u32, scale: f32 }
@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> input: array<f32>;
@group(0) @binding(2) var<storage, read_write> output: array<f32>;
@group(0) @binding(3) var<storage, read_write> histogram: array<atomic<u32>, 16>;

var<workgroup> partial: array<f32, 64>;

@compute @workgroup_size(64)
fn main(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
    @builtin(workgroup_id) wg: vec3<u32>,
) {
    let i = gid.x;
    var v = 0.0;
    if i < params.count {
        v = input[i] * params.scale;
        output[i] = sqrt(abs(v));
        atomicAdd(&histogram[u32(abs(v)) % 16u], 1u);
    }
    partial[li] = v;
    workgroupBarrier();
    for (var s = 32u; s > 0u; s >>= 1u) {
        if li < s {
            partial[li] += partial[li + s];
        }
        workgroupBarrier();
    }
    if li == 0u {
        output[params.count + wg.x] = partial[0];
    }
}
"#;

/// A reduction with workgroup memory and barriers, a histogram of
/// atomics, a uniform and two storage buffers, through `layout: None`
/// and `get_bind_group_layout`, buffers from `create_buffer_init`.
fn reduce(gpu: &Gpu) -> (Vec<u8>, Vec<u8>) {
    let count = 1000u32;
    let input: Vec<f32> = (0..count).map(|i| (i as f32 - 500.0) * 0.25).collect();
    let device = &gpu.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("reduce.wgsl"),
        source: wgpu::ShaderSource::Wgsl(REDUCE.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("reduce"),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let mut params = bytes_of_u32(&[count]);
    params.extend_from_slice(&1.5f32.to_le_bytes());
    let params = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("params"),
        contents: &params,
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let input = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("input"),
        contents: &bytes_of_f32(&input),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let groups = count.div_ceil(64);
    let output = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("output"),
        size: 4 * u64::from(count + groups),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let histogram = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("histogram"),
        size: 64,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("reduce"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: params.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: input.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: output.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: histogram.as_entire_binding(),
            },
        ],
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups(groups, 1, 1);
    }
    gpu.queue.submit([encoder.finish()]);
    (read(gpu, &output), read(gpu, &histogram))
}

#[test]
fn a_reduction_with_workgroup_memory_and_atomics_gives_lavapipes_buffers() {
    // Per GPU: its name, the output and the histogram.
    type Buffers = (Vec<u8>, Vec<u8>);
    let results: Vec<(&str, Buffers)> = both().iter().map(|g| (g.name, reduce(g))).collect();
    let (_, (output, histogram)) = &results[0];
    // The values are right, not only the same on both sides.
    let out = floats(output);
    assert_eq!(out[0], (500.0f32 * 0.25 * 1.5).sqrt());
    let sum: f32 = out[1000..].iter().sum();
    let expected: f32 = (0..1000).map(|i| (i as f32 - 500.0) * 0.25 * 1.5).sum();
    assert!((sum - expected).abs() < 1.0, "{sum} vs {expected}");
    assert_eq!(words(histogram).iter().sum::<u32>(), 1000);
    for (name, (o, h)) in &results[1..] {
        assert_eq!(floats(o), out, "output: wgsim vs {name}");
        assert_eq!(words(h), words(histogram), "histogram: wgsim vs {name}");
    }
}

const SCALE: &str = r#"
@group(0) @binding(0) var<uniform> factor: vec4<u32>;
@group(0) @binding(1) var<storage, read_write> data: array<u32>;

@compute @workgroup_size(4)
fn scale(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x < arrayLength(&data) {
        data[id.x] = data[id.x] * factor.x + factor.y;
    }
}
"#;

/// An explicit layout with a dynamic uniform offset, an indirect dispatch
/// whose counts `write_buffer` wrote, `clear_buffer`, buffer-to-buffer
/// copies and a storage binding of part of a buffer.
fn scale(gpu: &Gpu) -> Vec<u8> {
    let device = &gpu.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("scale.wgsl"),
        source: wgpu::ShaderSource::Wgsl(SCALE.into()),
    });
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("scale"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(16),
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only: false },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
        ],
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("scale"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("scale"),
        layout: Some(&pipeline_layout),
        module: &module,
        entry_point: None,
        compilation_options: Default::default(),
        cache: None,
    });
    // Two factors, 256 bytes apart (the dynamic offset's alignment).
    let mut factors = vec![0u8; 512];
    factors[..8].copy_from_slice(&bytes_of_u32(&[3, 1]));
    factors[256..264].copy_from_slice(&bytes_of_u32(&[2, 5]));
    let factors = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("factors"),
        contents: &factors,
        usage: wgpu::BufferUsages::UNIFORM,
    });
    // 256 bytes of padding, then 40 words; the pass scales words 0..32.
    let data = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("data"),
        size: 256 + 160,
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let seq: Vec<u32> = (0..40).collect();
    gpu.queue.write_buffer(&data, 256, &bytes_of_u32(&seq));
    let args = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("args"),
        size: 16,
        usage: wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    gpu.queue.write_buffer(&args, 4, &bytes_of_u32(&[8, 1, 1]));
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("scale"),
        layout: &layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &factors,
                    offset: 0,
                    size: wgpu::BufferSize::new(16),
                }),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &data,
                    offset: 256,
                    size: wgpu::BufferSize::new(128),
                }),
            },
        ],
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        // x * 3 + 1 over 32 words (8 workgroups of 4), indirectly ...
        pass.set_bind_group(0, &bind_group, &[0]);
        pass.dispatch_workgroups_indirect(&args, 4);
        // ... then x * 2 + 5 over the first 8.
        pass.set_bind_group(0, &bind_group, &[256]);
        pass.dispatch_workgroups(2, 1, 1);
    }
    // Words 36..40 cleared, two words of another buffer copied over 34..36.
    let extra = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("extra"),
        contents: &bytes_of_u32(&[7, 100, 101, 9]),
        usage: wgpu::BufferUsages::COPY_SRC,
    });
    encoder.clear_buffer(&data, 256 + 144, Some(16));
    encoder.copy_buffer_to_buffer(&extra, 4, &data, 256 + 136, 8);
    gpu.queue.submit([encoder.finish()]);
    read(gpu, &data)
}

#[test]
fn dynamic_offsets_indirect_dispatches_copies_and_clears_give_lavapipes_buffer() {
    let results: Vec<(&str, Vec<u8>)> = both().iter().map(|g| (g.name, scale(g))).collect();
    let ours = words(&results[0].1[256..]);
    let expected: Vec<u32> = (0..40)
        .map(|x| match x {
            0..8 => (x * 3 + 1) * 2 + 5,
            8..32 => x * 3 + 1,
            32..34 => x,
            34 => 100,
            35 => 101,
            _ => 0,
        })
        .collect();
    assert_eq!(ours, expected);
    for (name, theirs) in &results[1..] {
        assert_eq!(words(theirs), words(&results[0].1), "wgsim vs {name}");
    }
}

#[test]
fn an_error_scope_catches_the_validation_error_on_both() {
    for gpu in both() {
        let device = &gpu.device;
        let uniform_only = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("uniform-only"),
            size: 64,
            usage: wgpu::BufferUsages::UNIFORM,
            mapped_at_creation: false,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scale.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SCALE.into()),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("scale"),
            layout: None,
            module: &module,
            entry_point: Some("scale"),
            compilation_options: Default::default(),
            cache: None,
        });
        // A buffer without STORAGE bound as storage.
        let error = validation_error(&gpu, || {
            let _ = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("bad"),
                layout: &pipeline.get_bind_group_layout(0),
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: uniform_only.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: uniform_only.as_entire_binding(),
                    },
                ],
            });
        });
        let error = error.unwrap_or_else(|| panic!("{}: no error caught", gpu.name));
        assert!(
            error.to_lowercase().contains("usage"),
            "{}: {error}",
            gpu.name
        );
        // Nothing else is caught: the scope is clean afterwards.
        assert_eq!(validation_error(&gpu, || {}), None, "{}", gpu.name);
    }
}

/// The crate's example program (wgpu's "hello compute", one line changed).
#[allow(dead_code)]
#[path = "../examples/collatz.rs"]
mod collatz;

#[test]
fn the_example_program_counts_collatz_steps() {
    let cpu = |mut n: u32| {
        let mut i = 0;
        while n > 1 {
            if n.is_multiple_of(2) {
                n /= 2;
            } else if n >= 1431655765 {
                return u32::MAX;
            } else {
                n = 3 * n + 1;
            }
            i += 1;
        }
        i
    };
    let numbers: Vec<u32> = (0..300).chain([77031, 837799, u32::MAX]).collect();
    let steps = pollster::block_on(collatz::run(&numbers));
    let expected: Vec<u32> = numbers.iter().map(|&n| cpu(n)).collect();
    assert_eq!(steps, expected);
}

#[test]
fn results_are_the_same_at_every_warp_width_and_thread_count() {
    let reference = (reduce(&wgsim()), scale(&wgsim()));
    for (warp_size, threads) in [(1, 1), (4, 2), (8, 1), (64, 2)] {
        let gpu = wgsim_with(wgsim_wgpu::Options {
            warp_size,
            threads,
            ..Default::default()
        });
        assert_eq!(
            (reduce(&gpu), scale(&gpu)),
            reference,
            "warp size {warp_size}, {threads} threads"
        );
    }
}

#[test]
fn one_device_serves_several_threads_at_once() {
    let gpu = wgsim();
    let reference = scale(&gpu);
    // Four threads encode, submit, map and wait on the same device and
    // queue concurrently; each gets the single-threaded result.
    std::thread::scope(|s| {
        let runs: Vec<_> = (0..4)
            .map(|_| s.spawn(|| (0..3).map(|_| scale(&gpu)).collect::<Vec<_>>()))
            .collect();
        for r in runs {
            for bytes in r.join().expect("a thread panicked") {
                assert_eq!(bytes, reference);
            }
        }
    });
}

/// The compute programs, captured: replaying the submission that ran the
/// dispatches (through the scene runner, as `wgsim compute DIR/scene.toml`
/// runs it) leaves a buffer with exactly the bytes the program read back.
#[test]
fn captures_of_the_compute_programs_replay_to_their_buffers() {
    let ((output, histogram), replays) = captured("reduce", reduce);
    for (what, bytes) in [("output", &output), ("histogram", &histogram)] {
        let found = replays
            .iter()
            .filter(|r| r.works)
            .flat_map(|r| &r.buffers)
            .any(|(_, b)| b == bytes);
        assert!(found, "reduce: no replayed buffer holds the {what}");
    }
    let (data, replays) = captured("scale", scale);
    let found = replays
        .iter()
        .filter(|r| r.works)
        .flat_map(|r| &r.buffers)
        .any(|(_, b)| *b == data);
    assert!(found, "scale: no replayed buffer holds the data");
}

/// The submission directories a queue's capture wrote under `root`, sorted.
fn submissions(root: &std::path::Path) -> Vec<String> {
    let mut written: Vec<String> = std::fs::read_dir(root.join("capture-1"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    written.sort();
    written
}

/// `capture_submissions` (`WGSIM_CAPTURE_SUBMISSIONS`) picks which
/// submissions are written; the others run without a capture.
#[test]
fn only_the_chosen_submissions_are_captured() {
    let root = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("captures")
        .join("chosen");
    let _ = std::fs::remove_dir_all(&root);
    let gpu = wgsim_with(wgsim_wgpu::Options {
        capture: Some(root.clone()),
        capture_submissions: wgsim_wgpu::CaptureSubmissions::Numbered(2..=u64::MAX),
        ..wgsim_wgpu::Options::default()
    });
    let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("cleared"),
        size: 16,
        usage: wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    for _ in 0..4 {
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        encoder.clear_buffer(&buffer, 0, None);
        gpu.queue.submit([encoder.finish()]);
    }
    // A submission of nothing is not written (nothing would replay).
    let encoder = gpu.device.create_command_encoder(&Default::default());
    gpu.queue.submit([encoder.finish()]);
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .unwrap();
    let written = submissions(&root);
    assert_eq!(written, ["submit-0002", "submit-0003", "submit-0004"]);
}

/// A capture directory that cannot be made (here, a file is in the way)
/// costs the program nothing: its work runs and reads back as without.
#[test]
fn a_capture_that_cannot_be_written_leaves_the_program_running() {
    let file = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("not-a-directory");
    std::fs::write(&file, b"in the way").unwrap();
    let gpu = wgsim_with(wgsim_wgpu::Options {
        capture: Some(file.join("captures")),
        ..wgsim_wgpu::Options::default()
    });
    let with = scale(&gpu);
    assert_eq!(with, scale(&wgsim()));
    assert_eq!(
        std::fs::read(&file).unwrap(),
        b"in the way",
        "nothing replaced"
    );
}

/// `CaptureSubmissions::BetweenMarkers` (`WGSIM_CAPTURE_SUBMISSIONS=markers`):
/// from the submission with the begin marker to the one with the end
/// marker.
#[test]
fn captures_between_markers() {
    let root = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("captures")
        .join("markers");
    let _ = std::fs::remove_dir_all(&root);
    let gpu = wgsim_with(wgsim_wgpu::Options {
        capture: Some(root.clone()),
        capture_submissions: wgsim_wgpu::CaptureSubmissions::BetweenMarkers,
        ..wgsim_wgpu::Options::default()
    });
    let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("cleared"),
        size: 16,
        usage: wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    for k in 1..=5 {
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        match k {
            2 => encoder.insert_debug_marker("wgsim-capture-begin"),
            4 => encoder.insert_debug_marker("wgsim-capture-end"),
            _ => encoder.insert_debug_marker("frame"),
        }
        encoder.clear_buffer(&buffer, 0, None);
        gpu.queue.submit([encoder.finish()]);
    }
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .unwrap();
    let written = submissions(&root);
    assert_eq!(written, ["submit-0002", "submit-0003", "submit-0004"]);
}

const SUBGROUPS: &str = r#"
@group(0) @binding(0) var<storage, read> input: array<u32>;
@group(0) @binding(1) var<storage, read_write> sums: array<u32>;
@group(0) @binding(2) var<storage, read_write> compacted: array<u32>;
@group(0) @binding(3) var<storage, read_write> info: array<u32>;

var<workgroup> partial: array<u32, 64>;
var<workgroup> counts: array<u32, 64>;

@compute @workgroup_size(64)
fn main(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(subgroup_id) sid: u32,
    @builtin(num_subgroups) n: u32,
    @builtin(subgroup_invocation_id) lane: u32,
    @builtin(subgroup_size) size: u32,
) {
    let v = input[gid.x];
    // A workgroup sum: one subgroupAdd per subgroup, then the partials.
    let s = subgroupAdd(v);
    // Stream compaction of the odd values, in order: a ballot counts each
    // subgroup's, an exclusive scan places them within it.
    let keep = (v & 1u) == 1u;
    let votes = subgroupBallot(keep);
    let before = subgroupExclusiveAdd(select(0u, 1u, keep));
    if lane == 0u {
        partial[sid] = s;
        counts[sid] = countOneBits(votes.x) + countOneBits(votes.y);
    }
    workgroupBarrier();
    if li == 0u {
        var t = 0u;
        for (var k = 0u; k < n; k++) {
            t += partial[k];
        }
        sums[wg.x] = t;
    }
    var offset = 0u;
    for (var k = 0u; k < sid; k++) {
        offset += counts[k];
    }
    if keep {
        compacted[wg.x * 64u + offset + before] = v;
    }
    info[gid.x] = size * 10000u + sid * 100u + lane;
}
"#;

/// A two-level reduction and a stream compaction with subgroups, as a
/// program asks for them (the `SUBGROUP` feature, the adapter's subgroup
/// size); wgsim's warps of 8 are lavapipe's subgroups.
fn subgroups(gpu: &Gpu) -> Vec<Vec<u8>> {
    let input: Vec<u32> = (0..256u32)
        .map(|i| i.wrapping_mul(2654435761) >> 20)
        .collect();
    storage_kernel(
        gpu,
        "subgroups",
        SUBGROUPS,
        &bytes_of_u32(&input),
        &[("sums", 16), ("compacted", 1024), ("info", 1024)],
    )
}

/// `source`'s `main` over 4 workgroups, with `input` (read-only storage)
/// at binding 0 and zeroed storage buffers of `outputs` (label, size) at
/// bindings 1, 2, ...: the outputs' bytes afterwards.
fn storage_kernel(
    gpu: &Gpu,
    label: &str,
    source: &str,
    input: &[u8],
    outputs: &[(&str, u64)],
) -> Vec<Vec<u8>> {
    let device = &gpu.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let input = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("input"),
        contents: input,
        usage: wgpu::BufferUsages::STORAGE,
    });
    let outputs: Vec<wgpu::Buffer> = outputs
        .iter()
        .map(|&(label, size)| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        })
        .collect();
    let entries: Vec<wgpu::BindGroupEntry> = std::iter::once(&input)
        .chain(&outputs)
        .enumerate()
        .map(|(k, b)| wgpu::BindGroupEntry {
            binding: k as u32,
            resource: b.as_entire_binding(),
        })
        .collect();
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups(4, 1, 1);
    }
    gpu.queue.submit([encoder.finish()]);
    outputs.iter().map(|b| read(gpu, b)).collect()
}

#[test]
fn a_subgroup_program_gives_lavapipes_buffers() {
    let options = wgsim_wgpu::Options {
        warp_size: 8,
        ..Default::default()
    };
    let mut gpus = vec![wgsim_with_features(options, wgpu::Features::SUBGROUP)];
    gpus.extend(both().into_iter().skip(1));
    let mut results = Vec::new();
    for gpu in &gpus {
        let info = gpu.device.adapter_info();
        assert!(
            gpu.device.features().contains(wgpu::Features::SUBGROUP),
            "{}",
            gpu.name
        );
        assert_eq!(info.subgroup_min_size, 8, "{}", gpu.name);
        results.push(subgroups(gpu));
    }
    let input: Vec<u32> = (0..256u32)
        .map(|i| i.wrapping_mul(2654435761) >> 20)
        .collect();
    let ours = &results[0];
    // The values are right, not only the same on both sides.
    for wg in 0..4 {
        let chunk = &input[wg * 64..][..64];
        assert_eq!(words(&ours[0])[wg], chunk.iter().sum::<u32>());
        let odd: Vec<u32> = chunk.iter().copied().filter(|v| v & 1 == 1).collect();
        assert_eq!(&words(&ours[1])[wg * 64..][..odd.len()], &odd[..]);
    }
    assert_eq!(
        words(&ours[2])[9],
        80000 + 100 + 1,
        "size 8, subgroup 1, lane 1"
    );
    for (gpu, theirs) in gpus.iter().zip(&results).skip(1) {
        for (k, name) in ["sums", "compacted", "info"].iter().enumerate() {
            assert_eq!(
                words(&theirs[k]),
                words(&ours[k]),
                "{name}: wgsim vs {}",
                gpu.name
            );
        }
    }
}

const IMMEDIATES: &str = r#"
var<immediate> p: vec4<u32>;
@group(0) @binding(0) var<storage, read_write> out: array<u32>;

@compute @workgroup_size(32)
fn main(@builtin(local_invocation_index) i: u32) {
    out[p.z + i] = i * p.x + p.y + p.w;
}
"#;

/// Two dispatches of one pass with immediate data, the second after a
/// `set_immediates` of part of it (the rest is kept).
fn immediates(gpu: &Gpu) -> Vec<u8> {
    let device = &gpu.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("immediates.wgsl"),
        source: wgpu::ShaderSource::Wgsl(IMMEDIATES.into()),
    });
    let group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: None,
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: false },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: None,
        bind_group_layouts: &[Some(&group_layout)],
        immediate_size: 16,
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("immediates"),
        layout: Some(&layout),
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let out = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("out"),
        size: 256,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &group_layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: out.as_entire_binding(),
        }],
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.set_immediates(0, &bytes_of_u32(&[3, 5, 0, 0]));
        pass.dispatch_workgroups(1, 1, 1);
        pass.set_immediates(8, &bytes_of_u32(&[32, 100]));
        pass.dispatch_workgroups(1, 1, 1);
    }
    gpu.queue.submit([encoder.finish()]);
    read(gpu, &out)
}

#[test]
fn immediate_data_gives_lavapipes_buffer_and_replays() {
    let limits = wgpu::Limits {
        max_immediate_size: 16,
        ..Default::default()
    };
    let instance = wgsim_wgpu::instance();
    let adapter =
        pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
            .unwrap();
    assert!(adapter.features().contains(wgpu::Features::IMMEDIATES));
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_features: wgpu::Features::IMMEDIATES,
        required_limits: limits,
        ..Default::default()
    }))
    .unwrap();
    let mut gpus = vec![Gpu {
        name: "wgsim",
        device,
        queue,
    }];
    gpus.extend(both().into_iter().skip(1));
    let ours = immediates(&gpus[0]);
    let want: Vec<u32> = (0..32)
        .map(|i| i * 3 + 5)
        .chain((0..32).map(|i| i * 3 + 5 + 100))
        .collect();
    assert_eq!(words(&ours), want);
    for gpu in &gpus[1..] {
        assert_eq!(words(&immediates(gpu)), want, "{}", gpu.name);
    }
    let (data, replays) = captured_with("immediates", wgpu::Features::IMMEDIATES, immediates);
    assert_eq!(data, ours);
    let found = replays
        .iter()
        .flat_map(|r| &r.buffers)
        .any(|(_, b)| *b == data);
    assert!(found, "no replayed buffer holds the data");
    // Without the feature, set_immediates is a validation error.
    let plain = wgsim();
    let err = validation_error(&plain, || {
        let mut encoder = plain.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_immediates(0, &[0; 4]);
        }
        plain.queue.submit([encoder.finish()]);
    });
    assert!(
        err.is_some_and(|e| e.contains("IMMEDIATES")),
        "no error without the feature"
    );
}

const HALVES: &str = r#"
enable f16;

struct Particle {
    pos: vec3<f16>,
    mass: f16,
}

@group(0) @binding(0) var<storage, read> input: array<f16>;
@group(0) @binding(1) var<storage, read_write> out: array<f16>;
@group(0) @binding(2) var<storage, read_write> particles: array<Particle>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    let x = input[i];
    // Rounding after each operation: sums of a small and a large value,
    // products that overflow or become subnormal, a division, and
    // conversions through i32 (kept in range, and off the i2f(f2i(x))
    // pattern llvmpipe folds into a truncation, which makes -0.0 of
    // i32(-0.5)).
    out[4u * i] = x + 1024.0h;
    out[4u * i + 1u] = x * x * x;
    out[4u * i + 2u] = x / 7.0h;
    out[4u * i + 3u] = f16(i32(clamp(x, -300.0h, 300.0h) * 100.0h) + 1);
    var p: Particle;
    p.pos = vec3<f16>(x, -x, x * 0.5h);
    // (Not `fma`: wgsim fuses it, rounding once; llvmpipe rounds the
    // product to f16 first. WGSL allows both.)
    p.mass = x * 3.0h + 0.25h;
    particles[i] = p;
}
"#;

/// The `HALVES` kernel over 256 halves of every magnitude (its three
/// output buffers).
fn halves(gpu: &Gpu) -> Vec<Vec<u8>> {
    // Halves from tiny subnormals to 65504, both signs, and NaN/inf.
    let input: Vec<u8> = (0..256u32)
        .flat_map(|i| ((i.wrapping_mul(2654435761) >> 16) as u16).to_le_bytes())
        .collect();
    storage_kernel(
        gpu,
        "halves",
        HALVES,
        &input,
        &[("out", 256 * 4 * 2), ("particles", 256 * 8)],
    )
}

#[test]
fn an_f16_program_gives_lavapipes_halves_and_needs_its_feature() {
    let mut gpus = vec![wgsim_with_features(
        wgsim_wgpu::Options::default(),
        wgpu::Features::SHADER_F16,
    )];
    gpus.extend(both().into_iter().skip(1));
    let results: Vec<Vec<Vec<u8>>> = gpus.iter().map(halves).collect();
    let ours = &results[0];
    let half = |bytes: &[u8], k: usize| half::f16::from_le_bytes([bytes[2 * k], bytes[2 * k + 1]]);
    // The values are right: x + 1024 rounded once from the exact sum.
    for i in 0..256usize {
        let x = half::f16::from_bits(((i as u32).wrapping_mul(2654435761) >> 16) as u16).to_f32();
        let want = half::f16::from_f64(f64::from(x) + 1024.0);
        let got = half(&ours[0], 4 * i);
        assert!(
            got == want || (got.is_nan() && want.is_nan()),
            "x = {x}: x + 1024 is {got}, not {want}"
        );
        // The particle's layout: pos at 0 (three halves), mass at 6.
        let pos_y = half(&ours[1], 4 * i + 1);
        assert!(
            pos_y.to_f32() == -x || x.is_nan(),
            "particle {i}: pos.y {pos_y}"
        );
    }
    // Bit for bit, but for NaNs' payloads: WGSL leaves them open, and
    // llvmpipe quiets a signalling NaN it negates (its f16 -> f32
    // conversion does) where wgsim flips the sign bit only. Copies keep
    // the bits on both.
    let same =
        |a: half::f16, b: half::f16| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
    for (gpu, theirs) in gpus.iter().zip(&results).skip(1) {
        for (k, name) in ["out", "particles"].iter().enumerate() {
            assert_eq!(theirs[k].len(), ours[k].len());
            for h in 0..ours[k].len() / 2 {
                let (a, b) = (half(&ours[k], h), half(&theirs[k], h));
                assert!(
                    same(a, b),
                    "{name} half {h}: wgsim {a:?}, {} {b:?}",
                    gpu.name
                );
            }
        }
    }
    // A copy keeps a NaN's payload: pos.x = x.
    for i in 0..256usize {
        let x = ((i as u32).wrapping_mul(2654435761) >> 16) as u16;
        assert_eq!(half(&ours[1], 4 * i).to_bits(), x, "particle {i}: pos.x");
    }
    // Without the feature the module is a validation error.
    let gpu = wgsim();
    let error = validation_error(&gpu, || {
        let _ = gpu
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("halves.wgsl"),
                source: wgpu::ShaderSource::Wgsl(HALVES.into()),
            });
    });
    let error = error.expect("f16 without SHADER_F16 is refused");
    assert!(error.contains("SHADER_F16"), "{error}");
}
