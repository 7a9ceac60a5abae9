//! The backend's own cost: the same frame drawn through a wgpu program on
//! wgsim-wgpu and directly by the runtime (`render::draw_bare`, what
//! `wgsim render SHADER.wgsl` runs), one thread each, 512x512 rgba8unorm:
//! a flat full-screen quad (`shaders/render/fullscreen.wgsl`, the worst
//! case for the backend's share) and a fragment-bound Blinn-Phong frame.
//!
//! Run with `cargo bench -p wgsim-wgpu --bench overhead`; the overhead is
//! the backend's median over the runtime's, from the same run.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::time::Duration;
use wgsim_runtime::render::attachment::ColorAttachment;
use wgsim_runtime::render::RenderOptions;

const SIZE: u32 = 512;

const PHONG: &str = r#"
struct Out { @builtin(position) p: vec4<f32>, @location(0) uv: vec2<f32> }

@vertex fn vs(@builtin(vertex_index) i: u32) -> Out {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return Out(vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.5, 1.0), uv);
}

@fragment fn fs(in: Out) -> @location(0) vec4<f32> {
    // A bumped sphere-ish normal, two lights, Blinn-Phong.
    let p = in.uv * 2.0 - 1.0;
    let bump = 0.05 * vec2<f32>(sin(p.x * 40.0), cos(p.y * 40.0));
    let n = normalize(vec3<f32>(p + bump, 1.0));
    let v = vec3<f32>(0.0, 0.0, 1.0);
    var c = vec3<f32>(0.02);
    let lights = array<vec3<f32>, 2>(normalize(vec3<f32>(0.5, 0.7, 1.0)), normalize(vec3<f32>(-0.6, 0.2, 0.8)));
    let colors = array<vec3<f32>, 2>(vec3<f32>(1.0, 0.9, 0.8), vec3<f32>(0.3, 0.4, 0.9));
    for (var k = 0; k < 2; k++) {
        let l = lights[k];
        let h = normalize(l + v);
        c += colors[k] * (max(dot(n, l), 0.0) * vec3<f32>(0.6, 0.5, 0.4) + pow(max(dot(n, h), 0.0), 48.0));
    }
    return vec4<f32>(c, 1.0);
}
"#;

/// The two workloads: name, WGSL, vertex count.
fn workloads() -> Vec<(&'static str, String, u32)> {
    let flat = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shaders/render/fullscreen.wgsl"
    ))
    .expect("fullscreen.wgsl");
    vec![("flat", flat, 6), ("phong", PHONG.to_string(), 3)]
}

/// A wgpu program's frame on wgsim-wgpu: everything but the per-frame
/// encoding made once.
struct Program {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipeline: wgpu::RenderPipeline,
    view: wgpu::TextureView,
    vertices: u32,
}

impl Program {
    fn new(source: &str, vertices: u32) -> Program {
        let instance = wgsim_wgpu::instance_with(wgsim_wgpu::Options {
            threads: 1,
            ..Default::default()
        });
        let adapter = pollster::block_on(instance.request_adapter(&Default::default())).unwrap();
        let (device, queue) =
            pollster::block_on(adapter.request_device(&Default::default())).unwrap();
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("bench.wgsl"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("bench"),
            layout: None,
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: None,
                compilation_options: Default::default(),
                buffers: &[],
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
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("target"),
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
        let view = texture.create_view(&Default::default());
        Program {
            device,
            queue,
            pipeline,
            view,
            vertices,
        }
    }

    fn frame(&self) {
        let mut encoder = self.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("frame"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &self.view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.draw(0..self.vertices, 0..1);
        }
        self.queue.submit([encoder.finish()]);
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .unwrap();
    }
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("frame_512");
    group.sample_size(20);
    group.measurement_time(Duration::from_secs(8));
    for (name, source, vertices) in workloads() {
        let module = wgsim_compiler::ShaderModule::parse("bench.wgsl", &source).unwrap();
        let options = wgsim_compiler::CompileOptions::default();
        let vs = wgsim_compiler::compile(&module, Some("vs"), &options).unwrap();
        let fs = wgsim_compiler::compile(&module, Some("fs"), &options).unwrap();
        let render = RenderOptions {
            parallel: false,
            ..RenderOptions::default()
        };
        let mut target =
            ColorAttachment::new(wgpu::TextureFormat::Rgba8Unorm, SIZE, SIZE, 1).unwrap();
        group.bench_function(BenchmarkId::new("runtime", name), |b| {
            b.iter(|| {
                target.clear([0.0; 4]);
                wgsim_runtime::render::draw_bare(&vs, &fs, vertices, &mut target, &render).unwrap()
            })
        });
        let program = Program::new(&source, vertices);
        group.bench_function(BenchmarkId::new("wgpu-backend", name), |b| {
            b.iter(|| program.frame())
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
