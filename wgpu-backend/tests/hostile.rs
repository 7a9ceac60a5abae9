//! Hostile use of the backend: every misuse is a validation error (caught
//! by an error scope) or a refused request, never a panic inside wgsim.

mod common;

use common::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use wgpu::util::DeviceExt;

fn storage(gpu: &Gpu, size: u64) -> wgpu::Buffer {
    gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("data"),
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

fn error_of(gpu: &Gpu, f: impl FnOnce()) -> String {
    validation_error(gpu, f).expect("a validation error")
}

#[test]
fn the_adapter_says_what_it_is_and_refuses_what_it_cannot_give() {
    let instance = wgsim_wgpu::instance();
    let adapter =
        pollster::block_on(instance.request_adapter(&Default::default())).expect("adapter");
    let info = adapter.get_info();
    assert!(
        info.name.contains("wgsim") && info.driver.contains("wgsim"),
        "{info:?}"
    );
    assert_eq!(info.device_type, wgpu::DeviceType::Cpu);
    // WebGPU's defaults, and 128 bytes of immediate data.
    assert_eq!(
        adapter.limits(),
        wgpu::Limits {
            max_immediate_size: 128,
            ..wgpu::Limits::default()
        }
    );
    let e = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_features: wgpu::Features::SHADER_F64,
        ..Default::default()
    }))
    .expect_err("refused");
    assert!(e.to_string().contains("SHADER_F64"), "{e}");
    let e = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_limits: wgpu::Limits {
            max_bind_groups: 64,
            ..Default::default()
        },
        ..Default::default()
    }))
    .expect_err("refused");
    assert!(e.to_string().contains("max_bind_groups"), "{e}");
    let e = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_features: wgpu::Features::IMMEDIATES,
        required_limits: wgpu::Limits {
            max_immediate_size: 256,
            ..Default::default()
        },
        ..Default::default()
    }))
    .expect_err("refused");
    assert!(e.to_string().contains("max_immediate_size"), "{e}");
}

#[test]
fn buffers_too_large_or_with_bad_usages_are_errors_not_allocations() {
    let gpu = wgsim();
    let huge = || {
        let _ = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("huge"),
            size: 1 << 40,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
    };
    assert!(error_of(&gpu, huge).contains("maxBufferSize"));
    let e = error_of(&gpu, || {
        let _ = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mixed"),
            size: 16,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
    });
    assert!(
        e.contains("MAP_READ may only be combined with COPY_DST"),
        "{e}"
    );
    // Zero-sized buffers are valid, and so is mapping one at creation.
    assert_eq!(
        validation_error(&gpu, || {
            let b = gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("empty"),
                size: 0,
                usage: wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: true,
            });
            b.unmap();
        }),
        None
    );
}

#[test]
fn map_callbacks_run_exactly_once_from_poll_and_report_misuse() {
    let gpu = wgsim();
    let readable = gpu
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("readable"),
            contents: &bytes_of_u32(&[1, 2, 3, 4]),
            usage: wgpu::BufferUsages::MAP_READ,
        });
    let calls = Arc::new(AtomicUsize::new(0));
    let results = Arc::new(std::sync::Mutex::new(Vec::new()));
    let record = |calls: &Arc<AtomicUsize>, results: &Arc<std::sync::Mutex<Vec<bool>>>| {
        let (calls, results) = (calls.clone(), results.clone());
        move |r: Result<(), wgpu::BufferAsyncError>| {
            calls.fetch_add(1, Ordering::SeqCst);
            results.lock().unwrap().push(r.is_ok());
        }
    };
    readable
        .slice(..)
        .map_async(wgpu::MapMode::Read, record(&calls, &results));
    // Not from map_async itself.
    assert_eq!(calls.load(Ordering::SeqCst), 0);
    // Mapping again while the first is pending: refused.
    readable
        .slice(..)
        .map_async(wgpu::MapMode::Read, record(&calls, &results));
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .unwrap();
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .unwrap();
    assert_eq!(calls.load(Ordering::SeqCst), 2);
    let mut r = results.lock().unwrap().clone();
    r.sort();
    assert_eq!(r, vec![false, true]);
    let view = readable.slice(..).get_mapped_range().unwrap();
    assert_eq!(words(&view), vec![1, 2, 3, 4]);
    drop(view);
    readable.unmap();
    // Mapping for writing a buffer without MAP_WRITE: an error, and the
    // callback still runs, once, with the failure.
    let calls = Arc::new(AtomicUsize::new(0));
    let results = Arc::new(std::sync::Mutex::new(Vec::new()));
    let e = error_of(&gpu, || {
        readable
            .slice(..)
            .map_async(wgpu::MapMode::Write, record(&calls, &results));
    });
    assert!(e.contains("MAP_WRITE"), "{e}");
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .unwrap();
    assert_eq!(calls.load(Ordering::SeqCst), 1);
    assert_eq!(*results.lock().unwrap(), vec![false]);
    // The range of a refused mapping (wgpu's front end takes the buffer
    // for mapped): an error, and a view of zeros rather than a crash.
    let e = error_of(&gpu, || {
        let view = readable.slice(..).get_mapped_range().unwrap();
        assert_eq!(words(&view), vec![0; 4]);
    });
    assert!(e.contains("was refused"), "{e}");
    readable.unmap();
    // Reading an unmapped buffer's range: wgpu's error, nothing else.
    assert_eq!(
        validation_error(&gpu, || assert!(readable
            .slice(..)
            .get_mapped_range()
            .is_err())),
        None
    );
    // Unmapped while pending: the callback reports the failure.
    let calls = Arc::new(AtomicUsize::new(0));
    let results = Arc::new(std::sync::Mutex::new(Vec::new()));
    readable
        .slice(..)
        .map_async(wgpu::MapMode::Read, record(&calls, &results));
    readable.unmap();
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .unwrap();
    assert_eq!(*results.lock().unwrap(), vec![false]);
    // A mapped buffer dropped without unmapping.
    let mapped = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("dropped"),
        size: 64,
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: true,
    });
    drop(mapped);
}

const WRITE: &str = r#"
@group(0) @binding(0) var<storage, read_write> data: array<u32>;
@compute @workgroup_size(1) fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    data[id.x] = id.x + 1u;
}
"#;

fn pipeline(gpu: &Gpu) -> wgpu::ComputePipeline {
    let module = gpu
        .device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("write.wgsl"),
            source: wgpu::ShaderSource::Wgsl(WRITE.into()),
        });
    gpu.device
        .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("write"),
            layout: None,
            module: &module,
            entry_point: None,
            compilation_options: Default::default(),
            cache: None,
        })
}

#[test]
fn bindings_out_of_range_and_bad_dispatches_are_errors() {
    let gpu = wgsim();
    let p = pipeline(&gpu);
    let data = storage(&gpu, 64);
    let e = error_of(&gpu, || {
        let _ = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("past the end"),
            layout: &p.get_bind_group_layout(0),
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &data,
                    offset: 256,
                    size: wgpu::BufferSize::new(64),
                }),
            }],
        });
    });
    assert!(e.contains("binding 0") && e.contains("past the end"), "{e}");
    let e = error_of(&gpu, || {
        let _ = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("unknown binding"),
            layout: &p.get_bind_group_layout(0),
            entries: &[wgpu::BindGroupEntry {
                binding: 7,
                resource: data.as_entire_binding(),
            }],
        });
    });
    assert!(e.contains("binding 7 is not in the layout"), "{e}");
    let e = error_of(&gpu, || {
        let _ = p.get_bind_group_layout(3);
    });
    assert!(e.contains("get_bind_group_layout(3)"), "{e}");
    // A dispatch with no pipeline, and one over the limit.
    let e = error_of(&gpu, || {
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.dispatch_workgroups(1, 1, 1);
        }
        gpu.queue.submit([encoder.finish()]);
    });
    assert!(e.contains("no pipeline is set"), "{e}");
    let group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("data"),
        layout: &p.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: data.as_entire_binding(),
        }],
    });
    let e = error_of(&gpu, || {
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&p);
            pass.set_bind_group(0, &group, &[]);
            pass.dispatch_workgroups(70000, 1, 1);
        }
        gpu.queue.submit([encoder.finish()]);
    });
    assert!(e.contains("maxComputeWorkgroupsPerDimension"), "{e}");
}

#[test]
fn work_of_another_device_and_mapped_buffers_are_refused_at_submit() {
    let (a, b) = (wgsim(), wgsim());
    let encoder = a.device.create_command_encoder(&Default::default());
    let e = error_of(&b, || {
        b.queue.submit([encoder.finish()]);
    });
    assert!(e.contains("another device"), "{e}");
    // A buffer of device a in a bind group of device b.
    let p = pipeline(&b);
    let theirs = storage(&a, 64);
    let e = error_of(&b, || {
        let _ = b.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &p.get_bind_group_layout(0),
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: theirs.as_entire_binding(),
            }],
        });
    });
    assert!(e.contains("belongs to another device"), "{e}");
    // Using a buffer that is still mapped.
    let mapped = a.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("mapped"),
        size: 16,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: true,
    });
    let e = error_of(&a, || {
        let mut encoder = a.device.create_command_encoder(&Default::default());
        encoder.clear_buffer(&mapped, 0, None);
        a.queue.submit([encoder.finish()]);
    });
    assert!(e.contains("is mapped"), "{e}");
    let e = error_of(&a, || a.queue.write_buffer(&mapped, 0, &[0; 4]));
    assert!(e.contains("is mapped"), "{e}");
    mapped.unmap();
    let e = error_of(&a, || a.queue.write_buffer(&mapped, 2, &[0; 4]));
    assert!(e.contains("multiples of 4"), "{e}");
}

#[test]
fn shader_errors_are_reported_with_their_place() {
    let gpu = wgsim();
    let module = std::cell::Cell::new(None);
    let e = error_of(&gpu, || {
        module.set(Some(gpu.device.create_shader_module(
            wgpu::ShaderModuleDescriptor {
                label: Some("broken.wgsl"),
                source: wgpu::ShaderSource::Wgsl(
                    "@compute @workgroup_size(1)\nfn main() {\n    let x: u32 = 1.5;\n}\n".into(),
                ),
            },
        )));
    });
    assert!(e.contains("broken.wgsl"), "{e}");
    let module = module.take().unwrap();
    let info = pollster::block_on(module.get_compilation_info());
    let m = &info.messages[0];
    assert_eq!(m.message_type, wgpu::CompilationMessageType::Error);
    assert_eq!(m.location.unwrap().line_number, 3, "{m:?}");
    // A pipeline of the broken module is an error too, not a panic.
    let e = error_of(&gpu, || {
        let _ = gpu
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("broken"),
                layout: None,
                module: &module,
                entry_point: None,
                compilation_options: Default::default(),
                cache: None,
            });
    });
    assert!(e.contains("is invalid"), "{e}");
    // Override constants arrive with the pipeline.
    let overridden = gpu
        .device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("overridden.wgsl"),
            source: wgpu::ShaderSource::Wgsl(
                "override k: u32 = 1u;\n@group(0) @binding(0) var<storage, read_write> out: u32;\n\
             @compute @workgroup_size(1) fn main() { out = k * 10u; }\n"
                    .into(),
            ),
        });
    let p = gpu
        .device
        .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("k"),
            layout: None,
            module: &overridden,
            entry_point: Some("main"),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: &[("k", 7.0)],
                ..Default::default()
            },
            cache: None,
        });
    let out = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("out"),
        size: 4,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &p.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: out.as_entire_binding(),
        }],
    });
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&p);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups(1, 1, 1);
    }
    gpu.queue.submit([encoder.finish()]);
    assert_eq!(words(&read(&gpu, &out)), vec![70]);
}

#[test]
fn uncaptured_errors_reach_the_handler_and_refused_features_say_so() {
    let gpu = wgsim();
    let seen = Arc::new(std::sync::Mutex::new(Vec::new()));
    let s = seen.clone();
    gpu.device
        .on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            s.lock().unwrap().push(e.to_string());
        }));
    let _ = gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
        label: Some("q"),
        ty: wgpu::QueryType::Timestamp,
        count: 4,
    });
    // A texture too large.
    let _ = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("t"),
        size: wgpu::Extent3d {
            width: 1 << 20,
            height: 4,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    let seen = seen.lock().unwrap();
    assert_eq!(seen.len(), 2, "{seen:?}");
    assert!(
        seen[0].contains("create_query_set `q`")
            && seen[0].contains("feature wgsim does not offer"),
        "{seen:?}"
    );
    assert!(
        seen[1].contains("create_texture `t`") && seen[1].contains("maxTextureDimension2D"),
        "{seen:?}"
    );
}

#[test]
fn the_queue_runs_in_order_and_reports_late_errors_on_the_callers_thread() {
    let gpu = wgsim();
    // Work-done callbacks wait for the work before them and run from poll.
    let done = Arc::new(AtomicUsize::new(0));
    let d = done.clone();
    let data = storage(&gpu, 64);
    gpu.queue.write_buffer(&data, 0, &bytes_of_u32(&[7; 16]));
    gpu.queue.on_submitted_work_done(move || {
        d.fetch_add(1, Ordering::SeqCst);
    });
    let index = gpu.queue.submit([]);
    gpu.device
        .poll(wgpu::PollType::Wait {
            submission_index: Some(index),
            timeout: None,
        })
        .unwrap();
    assert_eq!(done.load(Ordering::SeqCst), 1);
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .unwrap();
    assert_eq!(done.load(Ordering::SeqCst), 1, "called exactly once");
    // A draw reading past its vertex buffer fails when it runs (on the
    // queue's thread); the error reaches the scope open on this thread
    // when it polls.
    let module = gpu.device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("v.wgsl"),
        source: wgpu::ShaderSource::Wgsl(
            "@vertex fn vs(@location(0) p: vec2<f32>) -> @builtin(position) vec4<f32> { return vec4<f32>(p, 0.0, 1.0); }\n\
             @fragment fn fs() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }\n"
                .into(),
        ),
    });
    let pipeline = gpu
        .device
        .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("v"),
            layout: None,
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: None,
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: 8,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x2],
                })],
            },
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: None,
                compilation_options: Default::default(),
                targets: &[Some(wgpu::TextureFormat::Rgba8Unorm.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
    let vertices = gpu
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("three vertices"),
            contents: &bytes_of_f32(&[0.0; 6]),
            usage: wgpu::BufferUsages::VERTEX,
        });
    let color = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("c"),
        size: wgpu::Extent3d {
            width: 4,
            height: 4,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let view = color.create_view(&Default::default());
    let e = error_of(&gpu, || {
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("past the end"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: Default::default(),
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&pipeline);
            pass.set_vertex_buffer(0, vertices.slice(..));
            pass.draw(0..300, 0..1);
        }
        gpu.queue.submit([encoder.finish()]);
        gpu.device
            .poll(wgpu::PollType::wait_indefinitely())
            .unwrap();
    });
    assert!(e.contains("draw 0 with render pipeline `v`"), "{e}");
}

#[test]
fn a_destroyed_texture_in_a_submission_is_an_error() {
    let gpu = wgsim();
    let t = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("gone"),
        size: wgpu::Extent3d {
            width: 4,
            height: 4,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let b = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("out"),
        size: 256 * 4,
        usage: wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        t.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &b,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(256),
                rows_per_image: None,
            },
        },
        t.size(),
    );
    t.destroy();
    let e = error_of(&gpu, || {
        gpu.queue.submit([encoder.finish()]);
    });
    assert!(e.contains("texture `gone` was destroyed"), "{e}");
}

#[test]
fn a_huge_render_target_array_is_refused_before_it_is_allocated() {
    let gpu = wgsim();
    // rg8unorm is drawn into, not sampled: 256 layers of 8192x8192 would be
    // 32 GiB of attachment images.
    let e = error_of(&gpu, || {
        let _ = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("huge"),
            size: wgpu::Extent3d {
                width: 8192,
                height: 8192,
                depth_or_array_layers: 256,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rg8Unorm,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
    });
    assert!(e.contains("beyond wgsim's limit"), "{e}");
}
