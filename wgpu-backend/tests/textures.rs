//! Textures written as users write them: `write_texture` with padded
//! rows, views of mip levels and layers, sampled with samplers and written
//! as storage textures by compute shaders, copied to buffers with 256-byte
//! rows and between textures; on wgsim and lavapipe, every byte compared.

mod common;

use common::*;

fn texture(
    gpu: &Gpu,
    label: &str,
    size: [u32; 3],
    levels: u32,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: size[2],
        },
        mip_level_count: levels,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// Read a 2D texture's level back through a buffer with 256-byte rows.
pub fn read_texture(gpu: &Gpu, t: &wgpu::Texture, level: u32, layer: u32, texel: u32) -> Vec<u8> {
    let w = (t.width() >> level).max(1);
    let h = (t.height() >> level).max(1);
    let row = w * texel;
    let padded = row.next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from(padded * h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: t,
            mip_level: level,
            origin: wgpu::Origin3d {
                x: 0,
                y: 0,
                z: layer,
            },
            aspect: wgpu::TextureAspect::All,
        },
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
    let bytes = read(gpu, &buffer);
    bytes
        .chunks(padded as usize)
        .flat_map(|r| r[..row as usize].to_vec())
        .collect()
}

const FILTER: &str = r#"
@group(0) @binding(0) var src: texture_2d_array<f32>;
@group(0) @binding(1) var smp: sampler;
@group(0) @binding(2) var dst: texture_storage_2d<rgba8unorm, write>;

@compute @workgroup_size(4, 4)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(dst);
    if any(id.xy >= size) {
        return;
    }
    // Texel centres of the 8x8 output map to texel corners of the 16x16
    // source: bilinear filtering averages four texels exactly (weights 1/2).
    let uv = (vec2<f32>(id.xy) * 2.0 + 1.0) / 16.0;
    let a = textureSampleLevel(src, smp, uv, 1, 0.0);
    let b = textureLoad(src, vec2<i32>(id.xy) * 2, 0, 0);
    textureStore(dst, id.xy, vec4<f32>(a.rgb, b.a));
}
"#;

/// Upload two layers with padded rows, filter layer 1 with a linear
/// sampler, load layer 0, store into a storage texture; read it back, and
/// copy it into level 1 of another texture and read that back.
fn filter(gpu: &Gpu) -> (Vec<u8>, Vec<u8>) {
    let device = &gpu.device;
    use wgpu::TextureUsages as U;
    let src = texture(
        gpu,
        "src",
        [16, 16, 2],
        1,
        wgpu::TextureFormat::Rgba8Unorm,
        U::TEXTURE_BINDING | U::COPY_DST,
    );
    // Layer 0: a gradient in alpha; layer 1: a pattern of 0/64/128/192
    // whose four-texel averages are whole bytes (so that llvmpipe's 8-bit
    // fixed-point filtering, see KNOWN_DIFFERENCES.md, gives them exactly).
    let mut data = vec![0u8; 100 * 16 * 2];
    for layer in 0..2usize {
        for y in 0..16usize {
            for x in 0..16usize {
                let at = layer * 100 * 16 + y * 100 + x * 4;
                let v = if layer == 0 {
                    [0, 0, 0, (x * 16 + y) as u8]
                } else {
                    let c = [0u8, 64, 128, 192][(x + 2 * y) % 4];
                    [c, 255 - c, (x * 8) as u8, 255]
                };
                data[at..at + 4].copy_from_slice(&v);
            }
        }
    }
    gpu.queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture: &src,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        &data,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(100),
            rows_per_image: Some(16),
        },
        wgpu::Extent3d {
            width: 16,
            height: 16,
            depth_or_array_layers: 2,
        },
    );
    let dst = texture(
        gpu,
        "dst",
        [8, 8, 1],
        1,
        wgpu::TextureFormat::Rgba8Unorm,
        U::STORAGE_BINDING | U::COPY_SRC,
    );
    let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("linear"),
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..Default::default()
    });
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("filter.wgsl"),
        source: wgpu::ShaderSource::Wgsl(FILTER.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("filter"),
        layout: None,
        module: &module,
        entry_point: None,
        compilation_options: Default::default(),
        cache: None,
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("filter"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&src.create_view(
                    &wgpu::TextureViewDescriptor {
                        dimension: Some(wgpu::TextureViewDimension::D2Array),
                        ..Default::default()
                    },
                )),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Sampler(&sampler),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::TextureView(&dst.create_view(&Default::default())),
            },
        ],
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups(2, 2, 1);
    }
    // dst into level 1 of a 16x16 texture.
    let mipped = texture(
        gpu,
        "mipped",
        [16, 16, 1],
        2,
        wgpu::TextureFormat::Rgba8Unorm,
        U::COPY_DST | U::COPY_SRC,
    );
    encoder.copy_texture_to_texture(
        wgpu::TexelCopyTextureInfo {
            texture: &dst,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyTextureInfo {
            texture: &mipped,
            mip_level: 1,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::Extent3d {
            width: 8,
            height: 8,
            depth_or_array_layers: 1,
        },
    );
    gpu.queue.submit([encoder.finish()]);
    (
        read_texture(gpu, &dst, 0, 0, 4),
        read_texture(gpu, &mipped, 1, 0, 4),
    )
}

#[test]
fn sampled_and_storage_textures_and_copies_give_lavapipes_texels() {
    // Per GPU: the storage texture and the copied level.
    type Texels = (Vec<u8>, Vec<u8>);
    let results: Vec<(&str, Texels)> = both().iter().map(|g| (g.name, filter(g))).collect();
    let (ours, copied) = &results[0].1;
    assert_eq!(ours, copied, "the copy to level 1");
    // Texel (1, 0): layer 0 at (2, 0) has alpha 32; layer 1's four texels
    // around (3, 1) average to an exact byte.
    assert_eq!(ours[4 + 3], 32);
    assert!(ours.chunks(4).any(|t| t[0] != 0), "{ours:?}");
    for (name, (theirs, theirs_copied)) in &results[1..] {
        assert_eq!(theirs, ours, "storage texture: wgsim vs {name}");
        assert_eq!(theirs_copied, copied, "copied level: wgsim vs {name}");
    }
}
