//! Programs shaped like wgpu's own examples (written for this suite: a
//! flocking simulation in the manner of "boids", a textured cube in the
//! manner of "cube"), run on wgsim and on lavapipe in the same test and
//! compared buffer by buffer and pixel by pixel, then captured and
//! replayed through the scene runner.

mod common;

use common::*;
use wgpu::util::DeviceExt;

const SIZE: u32 = 96;
const PARTICLES: u32 = 192;
const FRAMES: u32 = 8;

const FLOCK: &str = r#"
struct Particle { pos: vec2<f32>, vel: vec2<f32> }
struct Rules { cohesion: f32, separation: f32, alignment: f32, dt: f32 }

@group(0) @binding(0) var<uniform> rules: Rules;
@group(0) @binding(1) var<storage, read> src: array<Particle>;
@group(0) @binding(2) var<storage, read_write> dst: array<Particle>;

@compute @workgroup_size(64)
fn step(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    let n = arrayLength(&src);
    if i >= n { return; }
    let me = src[i];
    var centre = vec2<f32>(0.0);
    var away = vec2<f32>(0.0);
    var heading = vec2<f32>(0.0);
    var near = 0u;
    for (var j = 0u; j < n; j++) {
        if j == i { continue; }
        let d = src[j].pos - me.pos;
        let dist = length(d);
        if dist < 0.2 {
            centre += src[j].pos;
            heading += src[j].vel;
            near++;
        }
        if dist < 0.05 {
            away -= d;
        }
    }
    var vel = me.vel;
    if near > 0u {
        vel += (centre / f32(near) - me.pos) * rules.cohesion + heading / f32(near) * rules.alignment;
    }
    vel += away * rules.separation;
    let speed = length(vel);
    if speed > 0.1 {
        vel = vel * (0.1 / speed);
    }
    var pos = me.pos + vel * rules.dt;
    // Wrap around the unit square's edges.
    pos = select(pos, pos - 2.0 * sign(pos), abs(pos) > vec2<f32>(1.0));
    dst[i] = Particle(pos, vel);
}

struct Out { @builtin(position) p: vec4<f32>, @location(0) color: vec4<f32> }

@vertex
fn vs(@location(0) pos: vec2<f32>, @location(1) vel: vec2<f32>, @location(2) corner: vec2<f32>) -> Out {
    let angle = -atan2(vel.x, vel.y);
    let c = cos(angle);
    let s = sin(angle);
    let p = vec2<f32>(corner.x * c - corner.y * s, corner.x * s + corner.y * c);
    let speed = clamp(length(vel) * 10.0, 0.0, 1.0);
    return Out(vec4<f32>(pos + p, 0.0, 1.0), vec4<f32>(speed, 0.5, 1.0 - speed, 1.0));
}

@fragment
fn fs(in: Out) -> @location(0) vec4<f32> {
    return in.color;
}
"#;

/// The flock after `FRAMES` steps (two particle buffers trading places
/// each frame, one bind group per direction), drawn as instanced
/// triangles (per-instance particle attributes, per-vertex corners); the
/// particles and the pixels.
fn flock(gpu: &Gpu) -> (Vec<u8>, Vec<u8>) {
    let device = &gpu.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("flock.wgsl"),
        source: wgpu::ShaderSource::Wgsl(FLOCK.into()),
    });
    // A deterministic start: a spiral of particles.
    let start: Vec<f32> = (0..PARTICLES)
        .flat_map(|i| {
            let t = i as f32 / PARTICLES as f32;
            let (s, c) = (t * 19.0).sin_cos();
            [c * t * 0.9, s * t * 0.9, -s * 0.05, c * 0.05]
        })
        .collect();
    let usage =
        wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_SRC;
    let particles: Vec<wgpu::Buffer> = (0..2)
        .map(|k| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(&format!("particles {k}")),
                contents: &bytes_of_f32(&start),
                usage,
            })
        })
        .collect();
    let rules = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("rules"),
        contents: &bytes_of_f32(&[0.02, 0.05, 0.01, 0.5]),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let corners = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("corners"),
        contents: &bytes_of_f32(&[-0.02, -0.03, 0.02, -0.03, 0.0, 0.03]),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let step = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("step"),
        layout: None,
        module: &module,
        entry_point: Some("step"),
        compilation_options: Default::default(),
        cache: None,
    });
    let groups: Vec<wgpu::BindGroup> = (0..2)
        .map(|k| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(&format!("step {k}")),
                layout: &step.get_bind_group_layout(0),
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: rules.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: particles[k].as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: particles[1 - k].as_entire_binding(),
                    },
                ],
            })
        })
        .collect();
    let draw = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("draw"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[
                Some(wgpu::VertexBufferLayout {
                    array_stride: 16,
                    step_mode: wgpu::VertexStepMode::Instance,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x2],
                }),
                Some(wgpu::VertexBufferLayout {
                    array_stride: 8,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![2 => Float32x2],
                }),
            ],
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
    let target = color_target(gpu, "flock");
    let view = target.create_view(&Default::default());
    for frame in 0..FRAMES {
        let k = (frame % 2) as usize;
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&step);
            pass.set_bind_group(0, &groups[k], &[]);
            pass.dispatch_workgroups(PARTICLES.div_ceil(64), 1, 1);
        }
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("draw"),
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
            pass.set_pipeline(&draw);
            pass.set_vertex_buffer(0, particles[1 - k].slice(..));
            pass.set_vertex_buffer(1, corners.slice(..));
            pass.draw(0..3, 0..PARTICLES);
        }
        gpu.queue.submit([encoder.finish()]);
    }
    let last = &particles[(FRAMES % 2) as usize];
    (read(gpu, last), pixels(gpu, &target))
}

fn color_target(gpu: &Gpu, label: &str) -> wgpu::Texture {
    gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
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
    })
}

#[test]
fn a_flock_simulated_and_drawn_matches_lavapipe() {
    type Flock = (Vec<u8>, Vec<u8>);
    let results: Vec<(&str, Flock)> = both().iter().map(|g| (g.name, flock(g))).collect();
    let (particles, image) = &results[0].1;
    let ours = floats(particles);
    assert!(ours.iter().all(|v| v.is_finite()), "finite");
    assert_ne!(&ours[..4], &[0.0, 0.0, 0.0, 0.0]);
    let lit = image.chunks(4).filter(|p| p[..3] != [0, 0, 0]).count();
    assert!(lit > 200, "{lit} pixels drawn");
    for (name, (theirs, their_image)) in &results[1..] {
        // Eight steps of sums over neighbours, lengths and a division per
        // particle: each implementation rounds `length` its own way
        // (within WGSL's accuracy), so positions agree to 1e-5.
        let max = ours
            .iter()
            .zip(floats(theirs))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert!(
            max < 1e-5,
            "particles: wgsim vs {name}: max difference {max}"
        );
        // The same amount changes a triangle's edge pixel here and there.
        let (channel, differ) = diff(image, their_image);
        assert!(
            differ * 100 <= lit,
            "pixels: wgsim vs {name}: {differ} of {lit} lit pixels differ (max {channel})"
        );
    }
    // Captured, every frame's submission replays to the same particles,
    // and the last frame's to the same pixels.
    let ((cp, ci), replays) = captured("flock", flock);
    assert_eq!((&cp, &ci), (particles, image), "capturing changed nothing");
    let working: Vec<&Replay> = replays.iter().filter(|r| r.works).collect();
    assert_eq!(working.len(), FRAMES as usize, "one submission per frame");
    let last = working.last().unwrap();
    assert!(
        last.buffers.iter().any(|(_, b)| b == particles),
        "the last frame's particles"
    );
    assert!(
        last.targets.iter().any(|(_, t)| t == image),
        "the last frame's pixels"
    );
}

const CUBE: &str = r#"
struct Camera { mvp: mat4x4<f32> }
@group(0) @binding(0) var<uniform> camera: Camera;
@group(0) @binding(1) var tex: texture_2d<f32>;
@group(0) @binding(2) var smp: sampler;

struct Out { @builtin(position) p: vec4<f32>, @location(0) uv: vec2<f32>, @location(1) shade: f32 }

@vertex
fn vs(@location(0) pos: vec3<f32>, @location(1) uv: vec2<f32>, @location(2) normal: vec3<f32>) -> Out {
    let light = normalize(vec3<f32>(0.4, 0.7, 0.6));
    return Out(camera.mvp * vec4<f32>(pos, 1.0), uv, 0.3 + 0.7 * max(dot(normal, light), 0.0));
}

@fragment
fn fs(in: Out) -> @location(0) vec4<f32> {
    return vec4<f32>(textureSample(tex, smp, in.uv).rgb * in.shade, 1.0);
}
"#;

/// A cube: 24 vertices (position, uv, normal) and 36 `u16` indices.
fn cube_mesh() -> (Vec<f32>, Vec<u16>) {
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]),
        ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        ([0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
    ];
    let mut vertices = Vec::new();
    let mut indices = Vec::new();
    for (f, (n, u, v)) in faces.iter().enumerate() {
        for (du, dv) in [(-1.0f32, -1.0f32), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            for k in 0..3 {
                vertices.push(n[k] + u[k] * du + v[k] * dv);
            }
            vertices.extend([(du + 1.0) * 0.5, (1.0 - dv) * 0.5]);
            vertices.extend(n);
        }
        let b = (f * 4) as u16;
        indices.extend([b, b + 1, b + 2, b, b + 2, b + 3]);
    }
    (vertices, indices)
}

/// A column-major perspective-times-view-times-rotation matrix.
fn mvp() -> [f32; 16] {
    let proj = glam_like::perspective(0.9, 1.0, 0.5, 20.0);
    let view = glam_like::translate(0.0, 0.0, -5.0);
    let spin = glam_like::rotate_xy(0.6, 0.8);
    glam_like::mul(&proj, &glam_like::mul(&view, &spin))
}

/// The few matrix helpers the cube needs (column-major 4x4).
mod glam_like {
    pub fn mul(a: &[f32; 16], b: &[f32; 16]) -> [f32; 16] {
        let mut out = [0.0; 16];
        for c in 0..4 {
            for r in 0..4 {
                out[c * 4 + r] = (0..4).map(|k| a[k * 4 + r] * b[c * 4 + k]).sum();
            }
        }
        out
    }
    pub fn perspective(fov_y: f32, aspect: f32, near: f32, far: f32) -> [f32; 16] {
        let f = 1.0 / (fov_y / 2.0).tan();
        let mut m = [0.0; 16];
        m[0] = f / aspect;
        m[5] = f;
        m[10] = far / (near - far);
        m[11] = -1.0;
        m[14] = near * far / (near - far);
        m
    }
    pub fn translate(x: f32, y: f32, z: f32) -> [f32; 16] {
        let mut m = [0.0; 16];
        m[0] = 1.0;
        m[5] = 1.0;
        m[10] = 1.0;
        m[15] = 1.0;
        m[12] = x;
        m[13] = y;
        m[14] = z;
        m
    }
    /// A rotation about x by `a`, then about y by `b`.
    pub fn rotate_xy(a: f32, b: f32) -> [f32; 16] {
        let (sa, ca) = a.sin_cos();
        let (sb, cb) = b.sin_cos();
        let rx = [
            1.0, 0.0, 0.0, 0.0, 0.0, ca, sa, 0.0, 0.0, -sa, ca, 0.0, 0.0, 0.0, 0.0, 1.0,
        ];
        let ry = [
            cb, 0.0, -sb, 0.0, 0.0, 1.0, 0.0, 0.0, sb, 0.0, cb, 0.0, 0.0, 0.0, 0.0, 1.0,
        ];
        mul(&ry, &rx)
    }
}

/// The textured, lit cube: an indexed draw (`u16`), a uniform matrix, a
/// checker texture from `write_texture` sampled nearest, depth24plus.
fn cube(gpu: &Gpu) -> Vec<u8> {
    let device = &gpu.device;
    let (vertices, indices) = cube_mesh();
    let vb = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("cube vertices"),
        contents: &bytes_of_f32(&vertices),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let index_bytes: Vec<u8> = indices.iter().flat_map(|i| i.to_le_bytes()).collect();
    let ib = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("cube indices"),
        contents: &index_bytes,
        usage: wgpu::BufferUsages::INDEX,
    });
    let camera = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("camera"),
        contents: &bytes_of_f32(&mvp()),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let texels: Vec<u8> = (0..16 * 16)
        .flat_map(|i| {
            let (x, y) = (i % 16, i / 16);
            if (x / 4 + y / 4) % 2 == 0 {
                [230, 200, 90, 255]
            } else {
                [40, 70, 160, 255]
            }
        })
        .collect();
    let texture = device.create_texture_with_data(
        &gpu.queue,
        &wgpu::TextureDescriptor {
            label: Some("checker"),
            size: wgpu::Extent3d {
                width: 16,
                height: 16,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        &texels,
    );
    let sampler = device.create_sampler(&Default::default());
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("cube.wgsl"),
        source: wgpu::ShaderSource::Wgsl(CUBE.into()),
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("cube"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: 32,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x2, 2 => Float32x3],
            })],
        },
        primitive: wgpu::PrimitiveState {
            cull_mode: Some(wgpu::Face::Back),
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: wgpu::TextureFormat::Depth24Plus,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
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
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("cube"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: camera.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::TextureView(
                    &texture.create_view(&Default::default()),
                ),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::Sampler(&sampler),
            },
        ],
    });
    let target = color_target(gpu, "cube");
    let depth = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("depth"),
        size: target.size(),
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Depth24Plus,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let (view, depth_view) = (
        target.create_view(&Default::default()),
        depth.create_view(&Default::default()),
    );
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("cube"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth_view,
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
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.set_vertex_buffer(0, vb.slice(..));
        pass.set_index_buffer(ib.slice(..), wgpu::IndexFormat::Uint16);
        pass.draw_indexed(0..indices.len() as u32, 0, 0..1);
    }
    gpu.queue.submit([encoder.finish()]);
    pixels(gpu, &target)
}

#[test]
fn a_textured_cube_matches_lavapipe_and_replays() {
    let results: Vec<(&str, Vec<u8>)> = both().iter().map(|g| (g.name, cube(g))).collect();
    let ours = &results[0].1;
    let lit = ours.chunks(4).filter(|p| p[..3] != [0, 0, 0]).count();
    assert!(lit > (SIZE * SIZE / 8) as usize, "{lit} pixels of cube");
    // Both checker colours, lit differently on the three visible faces.
    let colours: std::collections::BTreeSet<&[u8]> = ours.chunks(4).collect();
    assert!(colours.len() >= 6, "{} colours", colours.len());
    for (name, theirs) in &results[1..] {
        // Coverage identical; the shade interpolated within 1 LSB (the
        // conformance suite's tolerance for untextured interpolation;
        // nearest sampling picks the same texels).
        let (max, differ) = diff(ours, theirs);
        assert!(
            max <= 1,
            "wgsim vs {name}: max diff {max} on {differ} pixels"
        );
    }
    let (captured_pixels, replays) = captured("cube", cube);
    assert_eq!(&captured_pixels, ours);
    let drawn = replays
        .iter()
        .filter(|r| r.works)
        .flat_map(|r| &r.targets)
        .any(|(_, t)| t == ours);
    assert!(drawn, "the cube did not replay");
}
