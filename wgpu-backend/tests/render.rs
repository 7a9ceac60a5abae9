//! Render programs written against the plain wgpu API, on wgsim and on
//! lavapipe in the same test: indexed and instanced draws with a depth
//! test and a uniform, indirect draws, MSAA with a resolve target, a
//! second pass sampling what the first rendered. Every pixel compared.

mod common;

use common::*;
use wgpu::util::DeviceExt;

const SIZE: u32 = 64;

fn target(
    gpu: &Gpu,
    label: &str,
    format: wgpu::TextureFormat,
    samples: u32,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: SIZE,
            height: SIZE,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: samples,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

const SCENE: &str = r#"
struct Globals { tint: vec4<f32>, offset: vec2<f32> }
@group(0) @binding(0) var<uniform> globals: Globals;

struct Out {
    @builtin(position) position: vec4<f32>,
    @location(0) color: vec3<f32>,
}

@vertex
fn vs(@location(0) pos: vec3<f32>, @location(1) color: vec3<f32>, @location(2) shift: vec2<f32>) -> Out {
    var out: Out;
    out.position = vec4<f32>(pos.xy + shift + globals.offset, pos.z, 1.0);
    out.color = color;
    return out;
}

@fragment
fn fs(in: Out) -> @location(0) vec4<f32> {
    return vec4<f32>(in.color * globals.tint.rgb, 1.0);
}
"#;

/// Two overlapping quads (indexed, u16), drawn twice as instances moved by
/// a per-instance attribute, with a depth test; then a triangle drawn
/// indirectly. Returns the colour target's pixels.
fn scene(gpu: &Gpu, samples: u32) -> Vec<u8> {
    let device = &gpu.device;
    use wgpu::TextureUsages as U;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("scene.wgsl"),
        source: wgpu::ShaderSource::Wgsl(SCENE.into()),
    });
    #[rustfmt::skip]
    let vertices: Vec<f32> = vec![
        // far quad, red-ish: x, y, z, r, g, b
        -0.8, -0.8, 0.6,  0.9, 0.2, 0.1,
         0.4, -0.8, 0.6,  0.9, 0.4, 0.1,
         0.4,  0.4, 0.6,  0.8, 0.2, 0.3,
        -0.8,  0.4, 0.6,  0.7, 0.1, 0.2,
        // near quad, blue-ish, overlapping
        -0.4, -0.4, 0.3,  0.1, 0.3, 0.9,
         0.8, -0.4, 0.3,  0.2, 0.5, 0.8,
         0.8,  0.8, 0.3,  0.1, 0.6, 0.7,
        -0.4,  0.8, 0.3,  0.3, 0.3, 0.9,
        // the indirect triangle, in front of everything
        -0.9,  0.9, 0.1,  0.2, 0.9, 0.2,
        -0.5,  0.9, 0.1,  0.2, 0.9, 0.4,
        -0.9,  0.5, 0.1,  0.4, 0.9, 0.2,
    ];
    let vertex_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("vertices"),
        contents: &bytes_of_f32(&vertices),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let indices: Vec<u16> = vec![0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7];
    let index_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("indices"),
        contents: &indices
            .iter()
            .flat_map(|i| i.to_le_bytes())
            .collect::<Vec<u8>>(),
        usage: wgpu::BufferUsages::INDEX,
    });
    let shifts = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("shifts"),
        contents: &bytes_of_f32(&[0.0, 0.0, 0.1, -0.15]),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let mut globals = bytes_of_f32(&[1.0, 0.8, 0.9, 1.0, 0.05, 0.0, 0.0, 0.0]);
    globals.truncate(32);
    let globals = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("globals"),
        contents: &globals,
        usage: wgpu::BufferUsages::UNIFORM,
    });
    // vertex_count, instance_count, first_vertex, first_instance
    let indirect = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("indirect"),
        contents: &bytes_of_u32(&[3, 1, 8, 0]),
        usage: wgpu::BufferUsages::INDIRECT,
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("scene"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[
                Some(wgpu::VertexBufferLayout {
                    array_stride: 24,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
                }),
                Some(wgpu::VertexBufferLayout {
                    array_stride: 8,
                    step_mode: wgpu::VertexStepMode::Instance,
                    attributes: &wgpu::vertex_attr_array![2 => Float32x2],
                }),
            ],
        },
        primitive: wgpu::PrimitiveState {
            cull_mode: Some(wgpu::Face::Back),
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: wgpu::TextureFormat::Depth32Float,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: samples,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::TextureFormat::Rgba8Unorm.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("globals"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: globals.as_entire_binding(),
        }],
    });
    let color = target(
        gpu,
        "color",
        wgpu::TextureFormat::Rgba8Unorm,
        samples,
        U::RENDER_ATTACHMENT | U::COPY_SRC,
    );
    let resolved = target(
        gpu,
        "resolved",
        wgpu::TextureFormat::Rgba8Unorm,
        1,
        U::RENDER_ATTACHMENT | U::COPY_SRC,
    );
    let depth = target(
        gpu,
        "depth",
        wgpu::TextureFormat::Depth32Float,
        samples,
        U::RENDER_ATTACHMENT,
    );
    let color_view = color.create_view(&Default::default());
    let resolved_view = resolved.create_view(&Default::default());
    let depth_view = depth.create_view(&Default::default());
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &color_view,
                depth_slice: None,
                resolve_target: (samples > 1).then_some(&resolved_view),
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: 0.05,
                        g: 0.05,
                        b: 0.1,
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.set_vertex_buffer(0, vertex_buffer.slice(..));
        pass.set_vertex_buffer(1, shifts.slice(..));
        pass.set_index_buffer(index_buffer.slice(..), wgpu::IndexFormat::Uint16);
        pass.draw_indexed(0..12, 0, 0..2);
        pass.draw_indirect(&indirect, 0);
    }
    gpu.queue.submit([encoder.finish()]);
    pixels(gpu, if samples > 1 { &resolved } else { &color })
}

#[test]
fn indexed_instanced_and_indirect_draws_with_depth_match_lavapipe() {
    let results: Vec<(&str, Vec<u8>)> = both().iter().map(|g| (g.name, scene(g, 1))).collect();
    let ours = &results[0].1;
    // The background, both quads and the triangle are all there.
    let distinct: std::collections::BTreeSet<&[u8]> = ours.chunks(4).collect();
    assert!(distinct.len() > 20, "{} colours", distinct.len());
    for (name, theirs) in &results[1..] {
        // Coverage is identical (8 sub-pixel bits, the top-left rule);
        // interpolated colours within 1 LSB (the conformance suite's
        // tolerance for untextured scenes, KNOWN_DIFFERENCES.md).
        let (max, _) = diff(ours, theirs);
        assert!(max <= 1, "wgsim vs {name}: max diff {max}");
    }
}

#[test]
fn msaa_with_a_resolve_target_matches_lavapipe() {
    let results: Vec<(&str, Vec<u8>)> = both().iter().map(|g| (g.name, scene(g, 4))).collect();
    let ours = &results[0].1;
    // Edges are resolved to in-between colours.
    let single = scene(&both()[0], 1);
    assert_ne!(ours, &single, "MSAA changed nothing");
    for (name, theirs) in &results[1..] {
        let (max, _) = diff(ours, theirs);
        assert!(max <= 1, "wgsim vs {name}: max diff {max}");
    }
}

const POST: &str = r#"
@group(0) @binding(0) var src: texture_2d<f32>;
@group(0) @binding(1) var smp: sampler;

struct Out { @builtin(position) p: vec4<f32>, @location(0) uv: vec2<f32> }

@vertex fn vs(@builtin(vertex_index) i: u32) -> Out {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return Out(vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0), uv);
}

@fragment fn fs(in: Out) -> @location(0) vec4<f32> {
    // Invert, and read the texel to the right (nearest, clamped).
    let c = textureSample(src, smp, in.uv + vec2<f32>(1.0 / 64.0, 0.0));
    return vec4<f32>(1.0 - c.rgb, 1.0);
}
"#;

/// The scene rendered into a texture, then a full-screen pass sampling it.
fn two_passes(gpu: &Gpu) -> Vec<u8> {
    let device = &gpu.device;
    use wgpu::TextureUsages as U;
    let first = scene(gpu, 1);
    let src = target(
        gpu,
        "src",
        wgpu::TextureFormat::Rgba8Unorm,
        1,
        U::TEXTURE_BINDING | U::COPY_DST,
    );
    gpu.queue.write_texture(
        src.as_image_copy(),
        &first,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(SIZE * 4),
            rows_per_image: None,
        },
        src.size(),
    );
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("post.wgsl"),
        source: wgpu::ShaderSource::Wgsl(POST.into()),
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("post"),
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
    let sampler = device.create_sampler(&Default::default());
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&src.create_view(&Default::default())),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Sampler(&sampler),
            },
        ],
    });
    let out = target(
        gpu,
        "out",
        wgpu::TextureFormat::Rgba8Unorm,
        1,
        U::RENDER_ATTACHMENT | U::COPY_SRC,
    );
    let view = out.create_view(&Default::default());
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("post"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.draw(0..3, 0..1);
    }
    gpu.queue.submit([encoder.finish()]);
    pixels(gpu, &out)
}

#[test]
fn a_second_pass_sampling_the_first_matches_lavapipe() {
    let results: Vec<(&str, Vec<u8>)> = both().iter().map(|g| (g.name, two_passes(g))).collect();
    let ours = &results[0].1;
    // The background (0.05, 0.05, 0.1), stored as 13, 13, 26, inverted.
    assert_eq!(&ours[..4], &[242, 242, 229, 255]);
    for (name, theirs) in &results[1..] {
        let (max, _) = diff(ours, theirs);
        assert!(max <= 1, "wgsim vs {name}: max diff {max}");
    }
}

const STENCIL: &str = r#"
@group(0) @binding(0) var<uniform> color: vec4<f32>;

@vertex fn vs(@location(0) p: vec2<f32>) -> @builtin(position) vec4<f32> {
    return vec4<f32>(p, 0.5, 1.0);
}

@fragment fn fs() -> @location(0) vec4<f32> {
    return color;
}
"#;

/// A triangle marks the stencil (replace with the reference 1), then a
/// full-screen quad is drawn where the stencil equals 1, through a
/// scissor; depth24plus-stencil8, blending with a constant.
fn stencil(gpu: &Gpu) -> Vec<u8> {
    let device = &gpu.device;
    use wgpu::TextureUsages as U;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("stencil.wgsl"),
        source: wgpu::ShaderSource::Wgsl(STENCIL.into()),
    });
    let make = |face: wgpu::StencilFaceState, blend: Option<wgpu::BlendState>| {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("stencil"),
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
            depth_stencil: Some(wgpu::DepthStencilState {
                format: wgpu::TextureFormat::Depth24PlusStencil8,
                depth_write_enabled: Some(false),
                depth_compare: Some(wgpu::CompareFunction::Always),
                stencil: wgpu::StencilState {
                    front: face,
                    back: face,
                    read_mask: 0xff,
                    write_mask: 0xff,
                },
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: None,
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: wgpu::TextureFormat::Rgba8Unorm,
                    blend,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    };
    let mark = make(
        wgpu::StencilFaceState {
            compare: wgpu::CompareFunction::Always,
            fail_op: wgpu::StencilOperation::Keep,
            depth_fail_op: wgpu::StencilOperation::Keep,
            pass_op: wgpu::StencilOperation::Replace,
        },
        None,
    );
    let fill = make(
        wgpu::StencilFaceState {
            compare: wgpu::CompareFunction::Equal,
            fail_op: wgpu::StencilOperation::Keep,
            depth_fail_op: wgpu::StencilOperation::Keep,
            pass_op: wgpu::StencilOperation::Keep,
        },
        Some(wgpu::BlendState {
            color: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::Constant,
                dst_factor: wgpu::BlendFactor::OneMinusConstant,
                operation: wgpu::BlendOperation::Add,
            },
            alpha: wgpu::BlendComponent::REPLACE,
        }),
    );
    let geometry = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("geometry"),
        contents: &bytes_of_f32(&[
            -0.7, -0.7, 0.7, -0.6, 0.0, 0.8, // the triangle
            -1.0, -1.0, 1.0, -1.0, 1.0, 1.0, -1.0, -1.0, 1.0, 1.0, -1.0, 1.0, // the quad
        ]),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let uniform = |c: [f32; 4]| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("colour"),
            contents: &bytes_of_f32(&c),
            usage: wgpu::BufferUsages::UNIFORM,
        })
    };
    let (white, orange) = (uniform([1.0, 1.0, 1.0, 1.0]), uniform([1.0, 0.5, 0.0, 1.0]));
    let group = |p: &wgpu::RenderPipeline, b: &wgpu::Buffer| {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &p.get_bind_group_layout(0),
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: b.as_entire_binding(),
            }],
        })
    };
    let (g_mark, g_fill) = (group(&mark, &white), group(&fill, &orange));
    let color = target(
        gpu,
        "color",
        wgpu::TextureFormat::Rgba8Unorm,
        1,
        U::RENDER_ATTACHMENT | U::COPY_SRC,
    );
    let ds = target(
        gpu,
        "ds",
        wgpu::TextureFormat::Depth24PlusStencil8,
        1,
        U::RENDER_ATTACHMENT,
    );
    let (cv, dv) = (
        color.create_view(&Default::default()),
        ds.create_view(&Default::default()),
    );
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("stencil"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &cv,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &dv,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(0),
                    store: wgpu::StoreOp::Store,
                }),
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_vertex_buffer(0, geometry.slice(..));
        pass.set_pipeline(&mark);
        pass.set_bind_group(0, &g_mark, &[]);
        pass.set_stencil_reference(1);
        pass.draw(0..3, 0..1);
        pass.set_pipeline(&fill);
        pass.set_bind_group(0, &g_fill, &[]);
        pass.set_blend_constant(wgpu::Color {
            r: 0.25,
            g: 0.25,
            b: 0.25,
            a: 1.0,
        });
        pass.set_scissor_rect(8, 0, 48, 64);
        pass.draw(3..9, 0..1);
    }
    gpu.queue.submit([encoder.finish()]);
    pixels(gpu, &color)
}

#[test]
fn stencil_scissor_and_blend_constants_match_lavapipe() {
    let results: Vec<(&str, Vec<u8>)> = both().iter().map(|g| (g.name, stencil(g))).collect();
    let ours = &results[0].1;
    // Inside the triangle and the scissor: orange blended over white by 1/4.
    let centre = ((32 * SIZE + 32) * 4) as usize;
    assert_eq!(&ours[centre..centre + 4], &[255, 223, 191, 255]);
    // Outside the triangle: black.
    assert_eq!(&ours[..4], &[0, 0, 0, 255]);
    for (name, theirs) in &results[1..] {
        let (max, _) = diff(ours, theirs);
        assert!(
            max <= 2,
            "wgsim vs {name}: max diff {max} (blending: 2 LSB, KNOWN_DIFFERENCES.md)"
        );
    }
}

#[test]
fn render_misuse_is_a_validation_error() {
    let gpu = wgsim();
    use wgpu::TextureUsages as U;
    let color = target(
        &gpu,
        "color",
        wgpu::TextureFormat::Rgba8Unorm,
        1,
        U::RENDER_ATTACHMENT,
    );
    let small = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("small"),
        size: wgpu::Extent3d {
            width: 8,
            height: 8,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Depth32Float,
        usage: U::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let (cv, sv) = (
        color.create_view(&Default::default()),
        small.create_view(&Default::default()),
    );
    let pass_with = |depth: Option<&wgpu::TextureView>, f: &dyn Fn(&mut wgpu::RenderPass)| {
        validation_error(&gpu, || {
            let mut encoder = gpu.device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("bad"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &cv,
                        depth_slice: None,
                        resolve_target: None,
                        ops: Default::default(),
                    })],
                    depth_stencil_attachment: depth.map(|v| {
                        wgpu::RenderPassDepthStencilAttachment {
                            view: v,
                            depth_ops: None,
                            stencil_ops: None,
                        }
                    }),
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                f(&mut pass);
            }
            gpu.queue.submit([encoder.finish()]);
        })
        .unwrap_or_default()
    };
    let e = pass_with(Some(&sv), &|_| {});
    assert!(e.contains("attachments differ in size"), "{e}");
    let e = pass_with(None, &|p| p.draw(0..3, 0..1));
    assert!(e.contains("no pipeline is set"), "{e}");
    let e = pass_with(None, &|p| p.set_viewport(0.0, 0.0, 100.0, 10.0, 0.0, 1.0));
    assert!(e.contains("set_viewport"), "{e}");
    let e = pass_with(None, &|p| p.set_scissor_rect(60, 0, 10, 10));
    assert!(e.contains("set_scissor_rect"), "{e}");
    // A pipeline whose target format is not the pass's.
    let module = gpu
        .device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("stencil.wgsl"),
            source: wgpu::ShaderSource::Wgsl(STENCIL.into()),
        });
    let pipeline = gpu
        .device
        .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("r32"),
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
                targets: &[Some(wgpu::TextureFormat::R32Float.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
    let e = pass_with(None, &|p| {
        p.set_pipeline(&pipeline);
        p.draw(0..3, 0..1);
    });
    assert!(
        e.contains("writes targets") && e.contains("R32Float"),
        "{e}"
    );
}

/// The full-screen pass of `POST` drawn through a render bundle, with an
/// occlusion query around it and one around a draw the scissor hides.
fn bundled(gpu: &Gpu) -> (Vec<u8>, Vec<u64>) {
    let device = &gpu.device;
    use wgpu::TextureUsages as U;
    let src = target(
        gpu,
        "src",
        wgpu::TextureFormat::Rgba8Unorm,
        1,
        U::TEXTURE_BINDING | U::COPY_DST,
    );
    let texels: Vec<u8> = (0..SIZE * SIZE)
        .flat_map(|i| [(i % 251) as u8, (i / 64 * 4) as u8, 128, 255])
        .collect();
    gpu.queue.write_texture(
        src.as_image_copy(),
        &texels,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(SIZE * 4),
            rows_per_image: None,
        },
        src.size(),
    );
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("post.wgsl"),
        source: wgpu::ShaderSource::Wgsl(POST.into()),
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("post"),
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
    let sampler = device.create_sampler(&Default::default());
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&src.create_view(&Default::default())),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Sampler(&sampler),
            },
        ],
    });
    let mut bundle = device.create_render_bundle_encoder(&wgpu::RenderBundleEncoderDescriptor {
        label: Some("post"),
        color_formats: &[Some(wgpu::TextureFormat::Rgba8Unorm)],
        depth_stencil: None,
        sample_count: 1,
        multiview: None,
    });
    bundle.set_pipeline(&pipeline);
    bundle.set_bind_group(0, &group, &[]);
    bundle.draw(0..3, 0..1);
    let bundle = bundle.finish(&wgpu::RenderBundleDescriptor {
        label: Some("post"),
    });
    let queries = device.create_query_set(&wgpu::QuerySetDescriptor {
        label: Some("occlusion"),
        ty: wgpu::QueryType::Occlusion,
        count: 2,
    });
    let out = target(
        gpu,
        "out",
        wgpu::TextureFormat::Rgba8Unorm,
        1,
        U::RENDER_ATTACHMENT | U::COPY_SRC,
    );
    let view = out.create_view(&Default::default());
    let resolved = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("query results"),
        size: 16,
        usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("bundled"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                depth_slice: None,
                resolve_target: None,
                ops: Default::default(),
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: Some(&queries),
            multiview_mask: None,
        });
        // A quarter of the target, through the scissor.
        pass.set_scissor_rect(0, 0, 32, 32);
        pass.begin_occlusion_query(0);
        pass.execute_bundles([&bundle]);
        pass.end_occlusion_query();
        // Nothing passes an empty scissor.
        pass.set_scissor_rect(0, 0, 0, 0);
        pass.begin_occlusion_query(1);
        pass.execute_bundles([&bundle]);
        pass.end_occlusion_query();
    }
    encoder.resolve_query_set(&queries, 0..2, &resolved, 0);
    gpu.queue.submit([encoder.finish()]);
    let counts = read(gpu, &resolved)
        .chunks_exact(8)
        .map(|c| u64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    (pixels(gpu, &out), counts)
}

#[test]
fn render_bundles_and_occlusion_queries_match_lavapipe() {
    // Per GPU: the pixels and the two queries' counts.
    type Out = (Vec<u8>, Vec<u64>);
    let results: Vec<(&str, Out)> = both().iter().map(|g| (g.name, bundled(g))).collect();
    let (ours, counts) = &results[0].1;
    // The bundle drew the top-left quarter only; 32x32 samples passed.
    assert_eq!(counts, &vec![32 * 32, 0]);
    assert_eq!(&ours[((SIZE * 63 + 63) * 4) as usize..][..4], &[0, 0, 0, 0]);
    assert_ne!(&ours[..4], &[0, 0, 0, 0]);
    for (name, (theirs, their_counts)) in &results[1..] {
        let (max, _) = diff(ours, theirs);
        assert!(max <= 1, "wgsim vs {name}: max diff {max}");
        // WebGPU only promises zero or not; lavapipe counts exactly.
        assert_eq!(their_counts, counts, "occlusion counts: wgsim vs {name}");
    }
}

const DOWNSAMPLE: &str = r#"
@group(0) @binding(0) var src: texture_2d<f32>;
@group(0) @binding(1) var smp: sampler;

struct Out { @builtin(position) p: vec4<f32>, @location(0) uv: vec2<f32> }

@vertex fn vs(@builtin(vertex_index) i: u32) -> Out {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return Out(vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0), uv);
}

@fragment fn fs(in: Out) -> @location(0) vec4<f32> {
    return textureSample(src, smp, in.uv);
}
"#;

/// wgpu's mipmap example in small: each level rendered from the one above
/// it by a render pass sampling it linearly.
fn mipmaps(gpu: &Gpu) -> Vec<Vec<u8>> {
    let device = &gpu.device;
    use wgpu::TextureUsages as U;
    let levels = 4;
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("mipped"),
        size: wgpu::Extent3d {
            width: SIZE,
            height: SIZE,
            depth_or_array_layers: 1,
        },
        mip_level_count: levels,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: U::TEXTURE_BINDING | U::RENDER_ATTACHMENT | U::COPY_DST | U::COPY_SRC,
        view_formats: &[],
    });
    // Level 0: 2x2 blocks of a value, so that each average is exact.
    let texels: Vec<u8> = (0..SIZE * SIZE)
        .flat_map(|i| {
            let (x, y) = (i % SIZE / 2, i / SIZE / 2);
            [(x * 8) as u8, (y * 8) as u8, ((x + y) * 4) as u8, 255]
        })
        .collect();
    gpu.queue.write_texture(
        texture.as_image_copy(),
        &texels,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(SIZE * 4),
            rows_per_image: None,
        },
        texture.size(),
    );
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("downsample.wgsl"),
        source: wgpu::ShaderSource::Wgsl(DOWNSAMPLE.into()),
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("downsample"),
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
    let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..Default::default()
    });
    let level = |l: u32| {
        texture.create_view(&wgpu::TextureViewDescriptor {
            base_mip_level: l,
            mip_level_count: Some(1),
            ..Default::default()
        })
    };
    let mut encoder = device.create_command_encoder(&Default::default());
    for l in 1..levels {
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&level(l - 1)),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&sampler),
                },
            ],
        });
        let target = level(l);
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("mip"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &target,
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
        pass.set_bind_group(0, &group, &[]);
        pass.draw(0..3, 0..1);
    }
    gpu.queue.submit([encoder.finish()]);
    (0..levels)
        .map(|l| {
            let w = SIZE >> l;
            let row = w * 4;
            let padded = row.next_multiple_of(256);
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("level"),
                size: u64::from(padded * w),
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let mut encoder = device.create_command_encoder(&Default::default());
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture: &texture,
                    mip_level: l,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer: &buffer,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(padded),
                        rows_per_image: None,
                    },
                },
                wgpu::Extent3d {
                    width: w,
                    height: w,
                    depth_or_array_layers: 1,
                },
            );
            gpu.queue.submit([encoder.finish()]);
            read(gpu, &buffer)
                .chunks(padded as usize)
                .flat_map(|r| r[..row as usize].to_vec())
                .collect()
        })
        .collect()
}

#[test]
fn mip_levels_rendered_from_each_other_match_lavapipe() {
    let results: Vec<(&str, Vec<Vec<u8>>)> = both().iter().map(|g| (g.name, mipmaps(g))).collect();
    let ours = &results[0].1;
    // Level 1 averages 2x2 blocks of one value: exactly level 0's blocks.
    assert_eq!(&ours[1][..8], &[0, 0, 0, 255, 8, 0, 4, 255]);
    for (name, theirs) in &results[1..] {
        for (l, (a, b)) in ours.iter().zip(theirs).enumerate() {
            let (max, _) = diff(a, b);
            // Bilinear filtering: llvmpipe's 8-bit fixed-point weights
            // (2 LSB, KNOWN_DIFFERENCES.md).
            assert!(max <= 2, "level {l}: wgsim vs {name}: max diff {max}");
        }
    }
}

const SHADOW: &str = r#"
@group(0) @binding(0) var shadow: texture_depth_2d;
@group(0) @binding(1) var cmp: sampler_comparison;

struct Out { @builtin(position) p: vec4<f32>, @location(0) uv: vec2<f32> }

// Depth pass: a triangle at depth 0.25 over the left half.
@vertex fn occluder(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let c = array<vec2<f32>, 3>(vec2<f32>(-1.0, -1.0), vec2<f32>(0.2, -1.0), vec2<f32>(-1.0, 1.0));
    return vec4<f32>(c[i], 0.25, 1.0);
}

@vertex fn vs(@builtin(vertex_index) i: u32) -> Out {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return Out(vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0), uv);
}

// Lit where the receiver (depth 0.5) is nearer than the shadow map's depth.
@fragment fn fs(in: Out) -> @location(0) vec4<f32> {
    let lit = textureSampleCompare(shadow, cmp, in.uv, 0.5);
    return vec4<f32>(vec3<f32>(0.2 + 0.8 * lit), 1.0);
}
"#;

/// A shadow map: a depth-only pass into depth32float, then a pass
/// sampling it with a comparison sampler (linear: PCF at the edge).
fn shadow_map(gpu: &Gpu) -> Vec<u8> {
    let device = &gpu.device;
    use wgpu::TextureUsages as U;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("shadow.wgsl"),
        source: wgpu::ShaderSource::Wgsl(SHADOW.into()),
    });
    let depth_only = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("occluder"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("occluder"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: wgpu::TextureFormat::Depth32Float,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: None,
        multiview_mask: None,
        cache: None,
    });
    let map = target(
        gpu,
        "shadow",
        wgpu::TextureFormat::Depth32Float,
        1,
        U::RENDER_ATTACHMENT | U::TEXTURE_BINDING,
    );
    let map_view = map.create_view(&Default::default());
    let lit = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("lit"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[],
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
    let cmp = device.create_sampler(&wgpu::SamplerDescriptor {
        compare: Some(wgpu::CompareFunction::LessEqual),
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..Default::default()
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &lit.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&map_view),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Sampler(&cmp),
            },
        ],
    });
    let out = target(
        gpu,
        "out",
        wgpu::TextureFormat::Rgba8Unorm,
        1,
        U::RENDER_ATTACHMENT | U::COPY_SRC,
    );
    let out_view = out.create_view(&Default::default());
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("depth"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &map_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&depth_only);
        pass.draw(0..3, 0..1);
    }
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("lit"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &out_view,
                depth_slice: None,
                resolve_target: None,
                ops: Default::default(),
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&lit);
        pass.set_bind_group(0, &group, &[]);
        pass.draw(0..3, 0..1);
    }
    gpu.queue.submit([encoder.finish()]);
    pixels(gpu, &out)
}

#[test]
fn a_shadow_map_sampled_with_a_comparison_sampler_matches_lavapipe() {
    let results: Vec<(&str, Vec<u8>)> = both().iter().map(|g| (g.name, shadow_map(g))).collect();
    let ours = &results[0].1;
    // Bottom left is in shadow (0.2), top right lit (1.0).
    let at = |x: u32, y: u32| ours[((y * SIZE + x) * 4) as usize];
    assert_eq!(at(2, 60), 51);
    assert_eq!(at(60, 2), 255);
    for (name, theirs) in &results[1..] {
        let (max, pixels) = diff(ours, theirs);
        // Linear comparison filtering at the shadow's edge: llvmpipe's
        // fixed-point weights (KNOWN_DIFFERENCES.md, sampling family).
        assert!(
            max <= 2,
            "wgsim vs {name}: max diff {max} on {pixels} pixels"
        );
    }
}

/// A triangle drawn indirectly with `first_instance` 1 (its colour from
/// the instance index), on a device with or without
/// `INDIRECT_FIRST_INSTANCE`.
/// One render pass labelled `label` into a fresh `SIZE`x`SIZE` rgba8unorm
/// target with `ops`, recorded by `record`, submitted; the target's pixels.
fn draw_into_target(
    gpu: &Gpu,
    label: &str,
    ops: wgpu::Operations<wgpu::Color>,
    record: impl FnOnce(&mut wgpu::RenderPass<'_>),
) -> Vec<u8> {
    let out = target(
        gpu,
        label,
        wgpu::TextureFormat::Rgba8Unorm,
        1,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    );
    let view = out.create_view(&Default::default());
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(label),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                depth_slice: None,
                resolve_target: None,
                ops,
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        record(&mut pass);
    }
    gpu.queue.submit([encoder.finish()]);
    pixels(gpu, &out)
}

/// A pipeline of `module`'s one vertex and one fragment entry point,
/// without vertex buffers, drawing into one rgba8unorm target.
fn plain_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    label: &str,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: None,
        vertex: wgpu::VertexState {
            module,
            entry_point: None,
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: None,
            compilation_options: Default::default(),
            targets: &[Some(wgpu::TextureFormat::Rgba8Unorm.into())],
        }),
        multiview_mask: None,
        cache: None,
    })
}

fn first_instance(gpu: &Gpu) -> Vec<u8> {
    let device = &gpu.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("instance.wgsl"),
        source: wgpu::ShaderSource::Wgsl(
            "struct O { @builtin(position) p: vec4<f32>, @location(0) @interpolate(flat) i: u32 }\n\
             @vertex fn vs(@builtin(vertex_index) v: u32, @builtin(instance_index) i: u32) -> O {\n\
                 let c = array<vec2<f32>, 3>(vec2<f32>(-1.0, -1.0), vec2<f32>(3.0, -1.0), vec2<f32>(-1.0, 3.0));\n\
                 return O(vec4<f32>(c[v], 0.0, 1.0), i);\n\
             }\n\
             @fragment fn fs(in: O) -> @location(0) vec4<f32> { return vec4<f32>(f32(in.i) * 0.5, 1.0, 0.0, 1.0); }\n"
                .into(),
        ),
    });
    let pipeline = plain_pipeline(device, &module, "instance");
    let args = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("args"),
        contents: &bytes_of_u32(&[3, 1, 0, 1]),
        usage: wgpu::BufferUsages::INDIRECT,
    });
    draw_into_target(gpu, "instance", Default::default(), |pass| {
        pass.set_pipeline(&pipeline);
        pass.draw_indirect(&args, 0);
    })
}

#[test]
fn an_indirect_first_instance_needs_its_feature_as_webgpu_says() {
    // Without the feature the draw is a no-op, on both.
    for gpu in both() {
        let p = first_instance(&gpu);
        assert!(
            p.iter().all(|&b| b == 0),
            "{}: drew without INDIRECT_FIRST_INSTANCE",
            gpu.name
        );
    }
    // With it (wgsim offers it), instance 1 is drawn.
    let instance = wgsim_wgpu::instance();
    let adapter = pollster::block_on(instance.request_adapter(&Default::default())).unwrap();
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_features: wgpu::Features::INDIRECT_FIRST_INSTANCE | wgpu::Features::CLEAR_TEXTURE,
        ..Default::default()
    }))
    .unwrap();
    let gpu = Gpu {
        name: "wgsim",
        device,
        queue,
    };
    let p = first_instance(&gpu);
    assert_eq!(&p[..4], &[128, 255, 0, 255]);
    // CLEAR_TEXTURE: clear the target again and read zeros.
    let t = target(
        &gpu,
        "cleared",
        wgpu::TextureFormat::Rgba8Unorm,
        1,
        wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC,
    );
    gpu.queue.write_texture(
        t.as_image_copy(),
        &vec![200; (SIZE * SIZE * 4) as usize],
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(SIZE * 4),
            rows_per_image: None,
        },
        t.size(),
    );
    assert!(pixels(&gpu, &t).iter().all(|&b| b == 200));
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    encoder.clear_texture(&t, &Default::default());
    gpu.queue.submit([encoder.finish()]);
    assert!(pixels(&gpu, &t).iter().all(|&b| b == 0));
}

#[test]
fn one_texture_as_two_attachments_is_an_error() {
    let gpu = wgsim();
    let t = target(
        &gpu,
        "twice",
        wgpu::TextureFormat::Rgba8Unorm,
        1,
        wgpu::TextureUsages::RENDER_ATTACHMENT,
    );
    let (a, b) = (
        t.create_view(&Default::default()),
        t.create_view(&Default::default()),
    );
    let e = validation_error(&gpu, || {
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        let attachment = |view| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: Default::default(),
            })
        };
        drop(encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("twice"),
            color_attachments: &[attachment(&a), attachment(&b)],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        }));
        gpu.queue.submit([encoder.finish()]);
    })
    .unwrap_or_default();
    assert!(e.contains("used by two attachments"), "{e}");
}

#[test]
fn sampling_a_texture_the_pass_draws_into_is_an_error() {
    let gpu = wgsim();
    use wgpu::TextureUsages as U;
    let t = target(
        &gpu,
        "feedback",
        wgpu::TextureFormat::Rgba8Unorm,
        1,
        U::RENDER_ATTACHMENT | U::TEXTURE_BINDING,
    );
    let module = gpu
        .device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("downsample.wgsl"),
            source: wgpu::ShaderSource::Wgsl(DOWNSAMPLE.into()),
        });
    let pipeline = gpu
        .device
        .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("feedback"),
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
    let view = t.create_view(&Default::default());
    let sampler = gpu.device.create_sampler(&Default::default());
    let group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&view),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Sampler(&sampler),
            },
        ],
    });
    let e = validation_error(&gpu, || {
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("feedback"),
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
            pass.set_bind_group(0, &group, &[]);
            pass.draw(0..3, 0..1);
        }
        gpu.queue.submit([encoder.finish()]);
    })
    .unwrap_or_default();
    assert!(
        e.contains("is an attachment of the pass and bound at @group(0) @binding(0)"),
        "{e}"
    );
}

/// Each depth slice of a 3D texture cleared by a pass of its own and drawn
/// into (`depth_slice`), then read back slice by slice.
fn slices(gpu: &Gpu) -> Vec<u8> {
    let device = &gpu.device;
    use wgpu::TextureUsages as U;
    let volume = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("volume"),
        size: wgpu::Extent3d {
            width: 16,
            height: 16,
            depth_or_array_layers: 4,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D3,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: U::RENDER_ATTACHMENT | U::COPY_SRC,
        view_formats: &[],
    });
    let view = volume.create_view(&Default::default());
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("stencil.wgsl"),
        source: wgpu::ShaderSource::Wgsl(STENCIL.into()),
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("slice"),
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
    let triangle = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("triangle"),
        contents: &bytes_of_f32(&[-1.0, -1.0, 1.0, -1.0, -1.0, 1.0]),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    for s in 0..4u32 {
        let color = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("colour"),
            contents: &bytes_of_f32(&[0.25 * s as f32, 1.0, 0.5, 1.0]),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: color.as_entire_binding(),
            }],
        });
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("slice"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                depth_slice: Some(s),
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: 0.0,
                        g: 0.0,
                        b: f64::from(s) / 4.0,
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.set_vertex_buffer(0, triangle.slice(..));
        pass.draw(0..3, 0..1);
    }
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("slices"),
        size: 256 * 16 * 4,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    encoder.copy_texture_to_buffer(
        volume.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(256),
                rows_per_image: Some(16),
            },
        },
        volume.size(),
    );
    gpu.queue.submit([encoder.finish()]);
    read(gpu, &buffer)
}

#[test]
fn depth_slices_of_a_3d_texture_are_attachments_as_on_lavapipe() {
    let results: Vec<(&str, Vec<u8>)> = both().iter().map(|g| (g.name, slices(g))).collect();
    let ours = &results[0].1;
    // Slice 2, top right (not covered): its clear colour; bottom left: drawn.
    let texel = |s: usize, x: usize, y: usize| &ours[s * 256 * 16 + y * 256 + x * 4..][..4];
    assert_eq!(texel(2, 15, 0), &[0, 0, 128, 255]);
    assert_eq!(texel(2, 0, 15), &[128, 255, 128, 255]);
    for (name, theirs) in &results[1..] {
        assert_eq!(theirs, ours, "wgsim vs {name}");
    }
}

const MS_RESOLVE: &str = r#"
@group(0) @binding(0) var ms: texture_multisampled_2d<f32>;

@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
}

// A resolve by hand: the mean of the four samples, and sample 3 alone.
@fragment fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let at = vec2<i32>(p.xy);
    var sum = vec4<f32>(0.0);
    for (var s = 0; s < 4; s++) {
        sum += textureLoad(ms, at, s);
    }
    return vec4<f32>(sum.rgb * 0.25, textureLoad(ms, at, 3).g);
}
"#;

/// A triangle drawn into a 4x multisampled texture, then read sample by
/// sample through `texture_multisampled_2d`.
fn multisampled_read(gpu: &Gpu) -> Vec<u8> {
    let device = &gpu.device;
    use wgpu::TextureUsages as U;
    let ms = target(
        gpu,
        "ms",
        wgpu::TextureFormat::Rgba8Unorm,
        4,
        U::RENDER_ATTACHMENT | U::TEXTURE_BINDING,
    );
    let ms_view = ms.create_view(&Default::default());
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("stencil.wgsl"),
        source: wgpu::ShaderSource::Wgsl(STENCIL.into()),
    });
    let draw = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("triangle"),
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
        multisample: wgpu::MultisampleState {
            count: 4,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: None,
            compilation_options: Default::default(),
            targets: &[Some(wgpu::TextureFormat::Rgba8Unorm.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    let triangle = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("triangle"),
        contents: &bytes_of_f32(&[-0.9, -0.8, 0.85, -0.3, -0.2, 0.9]),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let color = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("colour"),
        contents: &bytes_of_f32(&[1.0, 0.6, 0.2, 1.0]),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let draw_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &draw.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: color.as_entire_binding(),
        }],
    });
    let resolve_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("ms_resolve.wgsl"),
        source: wgpu::ShaderSource::Wgsl(MS_RESOLVE.into()),
    });
    let resolve = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("resolve"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &resolve_module,
            entry_point: None,
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &resolve_module,
            entry_point: None,
            compilation_options: Default::default(),
            targets: &[Some(wgpu::TextureFormat::Rgba8Unorm.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    let resolve_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &resolve.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: wgpu::BindingResource::TextureView(&ms_view),
        }],
    });
    let out = target(
        gpu,
        "out",
        wgpu::TextureFormat::Rgba8Unorm,
        1,
        U::RENDER_ATTACHMENT | U::COPY_SRC,
    );
    let out_view = out.create_view(&Default::default());
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("ms"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &ms_view,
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
        pass.set_pipeline(&draw);
        pass.set_bind_group(0, &draw_group, &[]);
        pass.set_vertex_buffer(0, triangle.slice(..));
        pass.draw(0..3, 0..1);
    }
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("resolve by hand"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &out_view,
                depth_slice: None,
                resolve_target: None,
                ops: Default::default(),
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&resolve);
        pass.set_bind_group(0, &resolve_group, &[]);
        pass.draw(0..3, 0..1);
    }
    gpu.queue.submit([encoder.finish()]);
    pixels(gpu, &out)
}

#[test]
fn multisampled_textures_are_read_sample_by_sample_as_on_lavapipe() {
    let results: Vec<(&str, Vec<u8>)> = both()
        .iter()
        .map(|g| (g.name, multisampled_read(g)))
        .collect();
    let ours = &results[0].1;
    // Edge pixels have partial coverage: means strictly between 0 and 1.
    assert!(
        ours.chunks(4).any(|p| p[0] > 0 && p[0] < 255),
        "no partly covered pixel"
    );
    for (name, theirs) in &results[1..] {
        let (max, _) = diff(ours, theirs);
        assert!(max <= 1, "wgsim vs {name}: max diff {max}");
    }
}

/// The programs above, captured: the replay of the submission that drew
/// (through the scene runner, as `wgsim render DIR/scene.toml` runs it)
/// has a target with exactly the pixels the program read back, and the
/// replay of the read-back copy fills the read-back buffer with them.
#[test]
fn captures_of_the_render_programs_replay_to_their_pixels() {
    type Program = fn(&Gpu) -> Vec<u8>;
    let programs: [(&str, Program); 5] = [
        ("indexed-instanced-indirect", |g| scene(g, 1)),
        ("msaa-resolve", |g| scene(g, 4)),
        ("two-passes", two_passes),
        ("stencil-scissor-blend", stencil),
        ("shadow-map", shadow_map),
    ];
    for (name, program) in programs {
        let (pixels, replays) = captured(name, program);
        let drawn = replays
            .iter()
            .filter(|r| r.works)
            .flat_map(|r| &r.targets)
            .any(|(_, t)| *t == pixels);
        assert!(
            drawn,
            "{name}: no replayed target has the program's pixels (captures: {:?})",
            replays.iter().map(|r| &r.dir).collect::<Vec<_>>()
        );
        let row = (SIZE * 4) as usize;
        let padded = row.next_multiple_of(256);
        let read_back = replays.iter().flat_map(|r| &r.buffers).any(|(_, b)| {
            b.len() == padded * SIZE as usize
                && (0..SIZE as usize)
                    .all(|y| b[y * padded..y * padded + row] == pixels[y * row..(y + 1) * row])
        });
        assert!(read_back, "{name}: the read-back copy did not replay");
    }
}

/// Mip generation by render passes, captured: each level rendered into is
/// a target of the capture, and the replay of the submission that drew
/// them has every level's pixels exactly.
#[test]
fn a_capture_of_mip_generation_replays_every_level() {
    let (levels, replays) = captured("mipmaps", mipmaps);
    assert_eq!(levels, mipmaps(&wgsim()), "capturing changed nothing");
    let drawing: Vec<&Replay> = replays.iter().filter(|r| r.works).collect();
    assert_eq!(drawing.len(), 1, "one submission draws the levels");
    for (l, level) in levels.iter().enumerate().skip(1) {
        let found = drawing[0]
            .targets
            .iter()
            .find(|(name, _)| name.ends_with(&format!("-m{l}-l0")));
        let (name, pixels) = found.unwrap_or_else(|| panic!("no target for level {l}"));
        assert_eq!(pixels, level, "level {l} (target `{name}`)");
    }
}

/// Render bundles and occlusion queries, captured: the bundle's draws are
/// the pass's draws, each query a `u64` of a buffer the draws count into;
/// the replay has the pixels, and the resolved counts in the buffer the
/// program resolved them into.
#[test]
fn a_capture_of_bundles_and_occlusion_queries_replays_pixels_and_counts() {
    let ((pixels, counts), replays) = captured("bundles-queries", bundled);
    assert_eq!(counts, vec![32 * 32, 0]);
    let working: Vec<&Replay> = replays.iter().filter(|r| r.works).collect();
    let drawn = working
        .iter()
        .flat_map(|r| &r.targets)
        .any(|(_, t)| *t == pixels);
    assert!(drawn, "no replayed target has the pixels");
    let wanted: Vec<u8> = counts.iter().flat_map(|c| c.to_le_bytes()).collect();
    let resolved = working
        .iter()
        .flat_map(|r| &r.buffers)
        .any(|(name, b)| !name.starts_with('q') && b.windows(16).any(|w| w == wanted));
    assert!(resolved, "no replayed buffer holds the resolved counts");
}

/// An indirect draw from instance 1 on a device with
/// `INDIRECT_FIRST_INSTANCE`, captured: the scene says the feature, and
/// the replay draws the instance as the program did.
#[test]
fn a_capture_keeps_the_indirect_first_instance_feature() {
    let (pixels, replays) = captured_with(
        "first-instance",
        wgpu::Features::INDIRECT_FIRST_INSTANCE,
        first_instance,
    );
    assert_eq!(&pixels[..4], &[128, 255, 0, 255]);
    let drawn = replays
        .iter()
        .filter(|r| r.works)
        .flat_map(|r| &r.targets)
        .any(|(_, t)| *t == pixels);
    assert!(drawn, "the replay did not draw instance 1");
}

const MRT: &str = r#"
struct Out { @location(0) a: vec4<f32>, @location(1) b: vec4<f32> }

@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let c = array<vec2<f32>, 3>(vec2<f32>(-1.0, -1.0), vec2<f32>(3.0, -1.0), vec2<f32>(-1.0, 3.0));
    return vec4<f32>(c[i], 0.0, 1.0);
}

@fragment fn fs(@builtin(position) p: vec4<f32>) -> Out {
    let g = p.x / 64.0;
    return Out(vec4<f32>(g, 0.25, 1.0 - g, 0.5), vec4<f32>(0.75, g, 0.5, 1.0));
}
"#;

/// Two colour targets with their own states: the first blended
/// additively over its clear colour, the second writing red only.
fn mrt(gpu: &Gpu) -> (Vec<u8>, Vec<u8>) {
    use wgpu::TextureUsages as U;
    let device = &gpu.device;
    let usage = U::RENDER_ATTACHMENT | U::COPY_SRC;
    let a = target(gpu, "a", wgpu::TextureFormat::Rgba8Unorm, 1, usage);
    let b = target(gpu, "b", wgpu::TextureFormat::Rgba8Unorm, 1, usage);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("mrt.wgsl"),
        source: wgpu::ShaderSource::Wgsl(MRT.into()),
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("mrt"),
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
            targets: &[
                Some(wgpu::ColorTargetState {
                    format: wgpu::TextureFormat::Rgba8Unorm,
                    blend: Some(wgpu::BlendState {
                        color: wgpu::BlendComponent {
                            src_factor: wgpu::BlendFactor::SrcAlpha,
                            dst_factor: wgpu::BlendFactor::One,
                            operation: wgpu::BlendOperation::Add,
                        },
                        alpha: wgpu::BlendComponent::REPLACE,
                    }),
                    write_mask: wgpu::ColorWrites::ALL,
                }),
                Some(wgpu::ColorTargetState {
                    format: wgpu::TextureFormat::Rgba8Unorm,
                    blend: None,
                    write_mask: wgpu::ColorWrites::RED,
                }),
            ],
        }),
        multiview_mask: None,
        cache: None,
    });
    let (va, vb) = (
        a.create_view(&Default::default()),
        b.create_view(&Default::default()),
    );
    // Clear values whose 8-bit conversions are not halfway cases.
    let clear = wgpu::Color {
        r: 0.0,
        g: 0.2,
        b: 0.4,
        a: 1.0,
    };
    let attachment = |view| {
        Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(clear),
                store: wgpu::StoreOp::Store,
            },
        })
    };
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("mrt"),
            color_attachments: &[attachment(&va), attachment(&vb)],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.draw(0..3, 0..1);
    }
    gpu.queue.submit([encoder.finish()]);
    (pixels(gpu, &a), pixels(gpu, &b))
}

#[test]
fn colour_targets_with_their_own_blend_and_write_mask_match_lavapipe_and_replay() {
    type Targets = (Vec<u8>, Vec<u8>);
    let results: Vec<(&str, Targets)> = both().iter().map(|g| (g.name, mrt(g))).collect();
    let (a, b) = &results[0].1;
    // Target b kept its clear green and blue (0.2, 0.4), red written.
    assert_eq!(&b[..4], &[191, 51, 102, 255]);
    for (name, (ta, tb)) in &results[1..] {
        let (max, _) = diff(a, ta);
        assert!(max <= 2, "target a: wgsim vs {name}: max diff {max}");
        let (max, n) = diff(b, tb);
        assert_eq!(max, 0, "target b: wgsim vs {name}: {n} pixels differ");
    }
    let ((ca, cb), replays) = captured("mrt", mrt);
    let targets: Vec<&Vec<u8>> = replays
        .iter()
        .filter(|r| r.works)
        .flat_map(|r| r.targets.iter().map(|(_, t)| t))
        .collect();
    assert!(targets.iter().any(|t| **t == ca), "target a did not replay");
    assert!(targets.iter().any(|t| **t == cb), "target b did not replay");
}

/// `wgsim conform` on captures: every captured submission of the render
/// programs, run again on lavapipe from the capture alone (uploads of
/// the targets' and textures' contents, copy passes), matches wgsim
/// within the tolerances the programs themselves are held to (2 LSB: the
/// blended ones), and every buffer a copy wrote is bit-identical.
#[test]
fn captures_run_on_lavapipe_through_the_conformance_runner() {
    if wgsim_conformance::lavapipe_or_skip().is_none() {
        return;
    }
    type Program = fn(&Gpu) -> Vec<u8>;
    let programs: [(&str, Program); 4] = [
        ("conform-indexed", |g| scene(g, 1)),
        ("conform-msaa", |g| scene(g, 4)),
        ("conform-two-passes", two_passes),
        ("conform-mipmaps", |g| mipmaps(g).concat()),
    ];
    for (name, program) in programs {
        let (_, replays) = captured(name, program);
        let (mut targets, mut buffers) = (0, 0);
        for r in &replays {
            let results = wgsim_conformance::scenes::run_scene(&r.dir.join("scene.toml"), None)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            targets += results.targets.len();
            buffers += results.buffers.len();
            for (target, _, c) in &results.targets {
                let max = c.max_diff.iter().copied().fold(0.0, f64::max);
                assert!(
                    max <= 2.0,
                    "{name} {}: target `{target}` differs by {max}",
                    r.dir.display()
                );
            }
            for (buffer, c) in &results.buffers {
                assert!(
                    c.is_match(),
                    "{name} {}: buffer `{buffer}`: {:?}",
                    r.dir.display(),
                    c.first
                );
            }
        }
        assert!(
            targets > 0 && buffers > 0,
            "{name}: {targets} targets and {buffers} buffers compared"
        );
    }
}

/// Two draws with their own immediate data (a colour and an offset), one
/// of them from a render bundle that sets its own.
fn immediates(gpu: &Gpu) -> Vec<u8> {
    let device = &gpu.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("immediates.wgsl"),
        source: wgpu::ShaderSource::Wgsl(
            "struct P { color: vec4<f32>, shift: vec2<f32> }\n\
             var<immediate> p: P;\n\
             @vertex fn vs(@builtin(vertex_index) v: u32) -> @builtin(position) vec4<f32> {\n\
                 let c = array<vec2<f32>, 3>(vec2<f32>(-0.5, -0.5), vec2<f32>(0.5, -0.5), vec2<f32>(-0.5, 0.5));\n\
                 return vec4<f32>(c[v] + p.shift, 0.0, 1.0);\n\
             }\n\
             @fragment fn fs() -> @location(0) vec4<f32> { return p.color; }\n"
                .into(),
        ),
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: None,
        bind_group_layouts: &[],
        immediate_size: 32,
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("immediates"),
        layout: Some(&layout),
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
    let data =
        |c: [f32; 4], s: [f32; 2]| bytes_of_f32(&[c[0], c[1], c[2], c[3], s[0], s[1], 0.0, 0.0]);
    let mut bundle = device.create_render_bundle_encoder(&wgpu::RenderBundleEncoderDescriptor {
        label: None,
        color_formats: &[Some(wgpu::TextureFormat::Rgba8Unorm)],
        depth_stencil: None,
        sample_count: 1,
        multiview: None,
    });
    bundle.set_pipeline(&pipeline);
    bundle.set_immediates(0, &data([0.0, 0.0, 1.0, 1.0], [0.4, -0.4]));
    bundle.draw(0..3, 0..1);
    let bundle = bundle.finish(&Default::default());
    draw_into_target(gpu, "immediates", Default::default(), |pass| {
        pass.set_pipeline(&pipeline);
        pass.set_immediates(0, &data([1.0, 0.0, 0.0, 1.0], [-0.4, 0.4]));
        pass.draw(0..3, 0..1);
        // Only the colour's green changes; the shift stays.
        pass.set_immediates(4, &bytes_of_f32(&[1.0]));
        pass.draw(0..3, 0..1);
        pass.execute_bundles([&bundle]);
    })
}

#[test]
fn draws_and_bundles_with_immediate_data_match_lavapipe() {
    let instance = wgsim_wgpu::instance();
    let adapter = pollster::block_on(instance.request_adapter(&Default::default())).unwrap();
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_features: wgpu::Features::IMMEDIATES,
        required_limits: wgpu::Limits {
            max_immediate_size: 32,
            ..Default::default()
        },
        ..Default::default()
    }))
    .unwrap();
    let ours = immediates(&Gpu {
        name: "wgsim",
        device,
        queue,
    });
    // The pass's triangle is yellow (the second draw), the bundle's blue.
    let px = |x: u32, y: u32| &ours[((y * SIZE + x) * 4) as usize..][..4];
    assert_eq!(px(12, 20), [255, 255, 0, 255]);
    assert_eq!(px(40, 44), [0, 0, 255, 255]);
    for gpu in both().into_iter().skip(1) {
        let theirs = immediates(&gpu);
        let (max, over) = diff(&ours, &theirs);
        assert_eq!((max, over), (0, 0), "wgsim vs {}", gpu.name);
    }
}

/// A triangle blended with its second colour (`src + dst * (1 - src1)`)
/// over the clear colour.
fn dual_source(gpu: &Gpu) -> Vec<u8> {
    let device = &gpu.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("dual.wgsl"),
        source: wgpu::ShaderSource::Wgsl(
            "enable dual_source_blending;\n\
             struct O { @location(0) @blend_src(0) c: vec4<f32>, @location(0) @blend_src(1) m: vec4<f32> }\n\
             @vertex fn vs(@builtin(vertex_index) v: u32) -> @builtin(position) vec4<f32> {\n\
                 let c = array<vec2<f32>, 3>(vec2<f32>(-1.0, -1.0), vec2<f32>(3.0, -1.0), vec2<f32>(-1.0, 3.0));\n\
                 return vec4<f32>(c[v], 0.0, 1.0);\n\
             }\n\
             @fragment fn fs(@builtin(position) p: vec4<f32>) -> O {\n\
                 let m = vec4<f32>(fract(p.x / 8.0), fract(p.y / 8.0), 0.5, 0.25);\n\
                 return O(vec4<f32>(0.25, 0.5, 0.125, 1.0) * m, m);\n\
             }\n"
                .into(),
        ),
    });
    let blend = wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::One,
        dst_factor: wgpu::BlendFactor::OneMinusSrc1,
        operation: wgpu::BlendOperation::Add,
    };
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("dual"),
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
            targets: &[Some(wgpu::ColorTargetState {
                format: wgpu::TextureFormat::Rgba8Unorm,
                blend: Some(wgpu::BlendState {
                    color: blend,
                    alpha: blend,
                }),
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    });
    draw_into_target(
        gpu,
        "dual",
        wgpu::Operations {
            load: wgpu::LoadOp::Clear(wgpu::Color {
                r: 0.5,
                g: 0.25,
                b: 1.0,
                a: 1.0,
            }),
            store: wgpu::StoreOp::Store,
        },
        |pass| {
            pass.set_pipeline(&pipeline);
            pass.draw(0..3, 0..1);
        },
    )
}

#[test]
fn dual_source_blending_matches_lavapipe_and_needs_its_feature() {
    let plain = wgsim();
    let err = validation_error(&plain, || {
        dual_source(&plain);
    });
    assert!(
        err.is_some_and(|e| e.contains("DUAL_SOURCE_BLENDING")),
        "no error without the feature"
    );
    let instance = wgsim_wgpu::instance();
    let adapter = pollster::block_on(instance.request_adapter(&Default::default())).unwrap();
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_features: wgpu::Features::DUAL_SOURCE_BLENDING,
        ..Default::default()
    }))
    .unwrap();
    let ours = dual_source(&Gpu {
        name: "wgsim",
        device,
        queue,
    });
    // Pixel (0, 0): m = (1/16, 1/16, 0.5, 0.25), so
    // 0.25/16 + 0.5 * 15/16, 0.5/16 + 0.25 * 15/16, 0.0625 + 0.5, 0.25 + 0.75.
    assert_eq!(&ours[..4], &[124, 68, 143, 255]);
    for gpu in both().into_iter().skip(1) {
        let theirs = dual_source(&gpu);
        let (max, _) = diff(&ours, &theirs);
        assert!(max <= 1, "wgsim vs {}: {max}", gpu.name);
    }
}

const CLIP_DISTANCES: &str = "enable clip_distances;
struct O { @builtin(position) p: vec4<f32>, @builtin(clip_distances) d: array<f32, 3>, @location(0) c: vec2<f32> }
@vertex fn vs(@builtin(vertex_index) v: u32) -> O {
    let c = array<vec2<f32>, 3>(vec2<f32>(-1.0, -1.0), vec2<f32>(3.0, -1.0), vec2<f32>(-1.0, 3.0));
    let p = c[v];
    // A disc-like region: three planes, one of them a curve sampled at
    // the vertices (so clipped linearly).
    var d: array<f32, 3>;
    d[0] = p.x + 0.4;
    d[1] = 0.6 - p.y;
    d[2] = 1.5 - p.x - p.y * 0.5;
    return O(vec4<f32>(p, 0.5, 1.0), d, p);
}
@fragment fn fs(@location(0) c: vec2<f32>) -> @location(0) vec4<f32> { return vec4<f32>(c * 0.5 + 0.5, 1.0, 1.0); }
";

/// A full-screen triangle cut by three clip distances.
fn clip_distances(gpu: &Gpu) -> Vec<u8> {
    let device = &gpu.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("clip.wgsl"),
        source: wgpu::ShaderSource::Wgsl(CLIP_DISTANCES.into()),
    });
    let pipeline = plain_pipeline(device, &module, "clip");
    draw_into_target(gpu, "clip", Default::default(), |pass| {
        pass.set_pipeline(&pipeline);
        pass.draw(0..3, 0..1);
    })
}

#[test]
fn clip_distances_match_lavapipe_and_need_their_feature() {
    let plain = wgsim();
    let err = validation_error(&plain, || {
        let _ = plain
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("clip.wgsl"),
                source: wgpu::ShaderSource::Wgsl(CLIP_DISTANCES.into()),
            });
    });
    assert!(
        err.as_ref().is_some_and(|e| e.contains("CLIP_DISTANCES")),
        "no feature error: {err:?}"
    );
    let ours = clip_distances(&wgsim_with_features(
        Default::default(),
        wgpu::Features::CLIP_DISTANCES,
    ));
    // Covered only where every distance is >= 0 at the pixel centre
    // (the distances are linear in the pixel here: w = 1).
    let n = SIZE as usize;
    for y in 0..n {
        for x in 0..n {
            let (nx, ny) = (
                (x as f32 + 0.5) / n as f32 * 2.0 - 1.0,
                1.0 - (y as f32 + 0.5) / n as f32 * 2.0,
            );
            let inside = nx + 0.4 > 0.0 && 0.6 - ny > 0.0 && 1.5 - nx - ny * 0.5 > 0.0;
            let outside = nx + 0.4 < 0.0 || 0.6 - ny < 0.0 || 1.5 - nx - ny * 0.5 < 0.0;
            let lit = ours[(y * n + x) * 4 + 3] != 0;
            // (A centre exactly on a plane may go either way.)
            if inside || outside {
                assert_eq!(lit, inside, "({x}, {y})");
            }
        }
    }
    for gpu in both().into_iter().skip(1) {
        assert_eq!(clip_distances(&gpu), ours, "wgsim vs {}", gpu.name);
    }
}

#[test]
fn a_colour_output_that_does_not_suit_its_target_is_a_pipeline_error() {
    let gpu = wgsim();
    let module = gpu
        .device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("uint.wgsl"),
            source: wgpu::ShaderSource::Wgsl(
                "@vertex fn vs() -> @builtin(position) vec4<f32> { return vec4<f32>(0.0); }\n\
             @fragment fn fs() -> @location(0) vec4<u32> { return vec4<u32>(1u); }\n"
                    .into(),
            ),
        });
    let err = validation_error(&gpu, || {
        let _ = plain_pipeline(&gpu.device, &module, "uint");
    });
    assert!(
        err.as_ref()
            .is_some_and(|e| e.contains("takes f32 or f16 values") && e.contains("is u32")),
        "{err:?}"
    );
}
