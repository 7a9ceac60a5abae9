//! The device and its queue: object creation (validated as WebGPU
//! validates it), submissions, and the callbacks `poll` runs.

use crate::command::{CommandBuffer, CommandEncoder};
use crate::error::{ErrorSink, Invalid};
use crate::resource::{self, BindGroup, BindGroupLayout, Buffer, ComputePipeline, PipelineLayout};
use crate::shader::ShaderModule;
use crate::shared::{Shared, DEVICES};
use crate::Options;
use std::future::ready;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use wgpu::custom::*;

#[derive(Debug)]
pub struct Device {
    pub(crate) shared: Arc<Shared>,
}

impl Device {
    pub(crate) fn new(options: Options, features: wgpu::Features, limits: wgpu::Limits) -> Device {
        let shared = Arc::new(Shared {
            options,
            features,
            limits,
            errors: ErrorSink::default(),
            pending: Mutex::new(Vec::new()),
            queued: AtomicU64::new(0),
            finished: Mutex::new(0),
            finished_changed: std::sync::Condvar::new(),
            late_errors: Mutex::new(Vec::new()),
            jobs: Mutex::new(None),
            lost: Mutex::new(None),
            destroyed: AtomicBool::new(false),
        });
        DEVICES
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(Arc::downgrade(&shared));
        Device { shared }
    }

    fn refuse<T: Invalid>(&self, call: &str, label: Option<&str>, what: &str) -> T {
        self.shared.errors.validation(format!(
            "{call}{}: {what} (not supported by wgsim-wgpu yet)",
            label.map(|l| format!(" `{l}`")).unwrap_or_default()
        ));
        T::invalid()
    }
}

impl DeviceInterface for Device {
    fn features(&self) -> wgpu::Features {
        self.shared.features
    }

    fn limits(&self) -> wgpu::Limits {
        self.shared.limits.clone()
    }

    fn adapter_info(&self) -> wgpu::AdapterInfo {
        crate::shared::info(self.shared.options.warp_size)
    }

    fn create_shader_module(
        &self,
        desc: wgpu::ShaderModuleDescriptor<'_>,
        _shader_bound_checks: wgpu::ShaderRuntimeChecks,
    ) -> DispatchShaderModule {
        DispatchShaderModule::custom(ShaderModule::new(&self.shared, desc))
    }

    unsafe fn create_shader_module_passthrough(
        &self,
        desc: &wgpu::ShaderModuleDescriptorPassthrough<'_>,
    ) -> DispatchShaderModule {
        let module: ShaderModule = self.refuse(
            "create_shader_module_passthrough",
            desc.label,
            "passthrough shaders (wgsim compiles WGSL)",
        );
        DispatchShaderModule::custom(module)
    }

    fn create_bind_group_layout(
        &self,
        desc: &wgpu::BindGroupLayoutDescriptor<'_>,
    ) -> DispatchBindGroupLayout {
        DispatchBindGroupLayout::custom(BindGroupLayout::new(&self.shared, desc))
    }

    fn create_bind_group(&self, desc: &wgpu::BindGroupDescriptor<'_>) -> DispatchBindGroup {
        DispatchBindGroup::custom(BindGroup::new(&self.shared, desc))
    }

    fn create_pipeline_layout(
        &self,
        desc: &wgpu::PipelineLayoutDescriptor<'_>,
    ) -> DispatchPipelineLayout {
        DispatchPipelineLayout::custom(PipelineLayout::new(&self.shared, desc))
    }

    fn create_render_pipeline(
        &self,
        desc: &wgpu::RenderPipelineDescriptor<'_>,
    ) -> DispatchRenderPipeline {
        DispatchRenderPipeline::custom(crate::render::RenderPipeline::new(&self.shared, desc))
    }

    fn create_mesh_pipeline(
        &self,
        desc: &wgpu::MeshPipelineDescriptor<'_>,
    ) -> DispatchRenderPipeline {
        let p: resource::RejectedRenderPipeline =
            self.refuse("create_mesh_pipeline", desc.label, "mesh shaders");
        DispatchRenderPipeline::custom(p)
    }

    fn create_compute_pipeline(
        &self,
        desc: &wgpu::ComputePipelineDescriptor<'_>,
    ) -> DispatchComputePipeline {
        DispatchComputePipeline::custom(ComputePipeline::new(&self.shared, desc))
    }

    unsafe fn create_pipeline_cache(
        &self,
        _desc: &wgpu::PipelineCacheDescriptor<'_>,
    ) -> DispatchPipelineCache {
        // A cache that keeps nothing is a valid cache.
        DispatchPipelineCache::custom(resource::PipelineCache)
    }

    fn create_buffer(&self, desc: &wgpu::BufferDescriptor<'_>) -> DispatchBuffer {
        DispatchBuffer::custom(Buffer::new(&self.shared, desc))
    }

    fn create_texture(&self, desc: &wgpu::TextureDescriptor<'_>) -> DispatchTexture {
        DispatchTexture::custom(crate::texture::Texture::new(&self.shared, desc))
    }

    fn create_external_texture(
        &self,
        desc: &wgpu::ExternalTextureDescriptor<'_>,
        _planes: &[&wgpu::TextureView],
    ) -> DispatchExternalTexture {
        let t: resource::ExternalTexture =
            self.refuse("create_external_texture", desc.label, "external textures");
        DispatchExternalTexture::custom(t)
    }

    fn create_blas(
        &self,
        desc: &wgpu::CreateBlasDescriptor<'_>,
        _sizes: wgpu::BlasGeometrySizeDescriptors,
    ) -> (Option<u64>, DispatchBlas) {
        let b: resource::Blas = self.refuse("create_blas", desc.label, "acceleration structures");
        (None, DispatchBlas::custom(b))
    }

    fn create_tlas(&self, desc: &wgpu::CreateTlasDescriptor<'_>) -> DispatchTlas {
        let t: resource::Tlas = self.refuse("create_tlas", desc.label, "acceleration structures");
        DispatchTlas::custom(t)
    }

    fn create_sampler(&self, desc: &wgpu::SamplerDescriptor<'_>) -> DispatchSampler {
        DispatchSampler::custom(crate::texture::Sampler::new(&self.shared, desc))
    }

    fn create_query_set(&self, desc: &wgpu::QuerySetDescriptor<'_>) -> DispatchQuerySet {
        DispatchQuerySet::custom(crate::render::QuerySet::new(&self.shared, desc))
    }

    fn create_command_encoder(
        &self,
        desc: &wgpu::CommandEncoderDescriptor<'_>,
    ) -> DispatchCommandEncoder {
        DispatchCommandEncoder::custom(CommandEncoder::new(&self.shared, desc.label))
    }

    fn create_render_bundle_encoder(
        &self,
        desc: &wgpu::RenderBundleEncoderDescriptor<'_>,
    ) -> DispatchRenderBundleEncoder {
        DispatchRenderBundleEncoder::custom(crate::render::RenderBundleEncoder::new(
            &self.shared,
            desc,
        ))
    }

    fn set_device_lost_callback(&self, device_lost_callback: BoxDeviceLostCallback) {
        *self.shared.lost.lock().unwrap_or_else(|e| e.into_inner()) = Some(device_lost_callback);
    }

    fn on_uncaptured_error(&self, handler: Arc<dyn wgpu::UncapturedErrorHandler>) {
        self.shared.errors.set_handler(handler);
    }

    fn push_error_scope(&self, filter: wgpu::ErrorFilter) -> u32 {
        self.shared.errors.push(filter)
    }

    fn pop_error_scope(&self, index: u32) -> Pin<Box<dyn PopErrorScopeFuture>> {
        Box::pin(ready(self.shared.errors.pop(index)))
    }

    unsafe fn start_graphics_debugger_capture(&self) {}

    unsafe fn stop_graphics_debugger_capture(&self) {}

    fn poll(
        &self,
        poll_type: wgpu::wgt::PollType<u64>,
    ) -> Result<wgpu::PollStatus, wgpu::PollError> {
        let last = self.shared.queued.load(Ordering::Acquire);
        match poll_type {
            wgpu::wgt::PollType::Wait {
                submission_index: Some(i),
                ..
            } if i > last => return Err(wgpu::PollError::WrongSubmissionIndex(i, last)),
            wgpu::wgt::PollType::Wait {
                submission_index, ..
            } => self.shared.wait(submission_index.unwrap_or(last)),
            wgpu::wgt::PollType::Poll => {}
        }
        self.shared.run_pending();
        Ok(match poll_type {
            wgpu::wgt::PollType::Poll => wgpu::PollStatus::Poll,
            wgpu::wgt::PollType::Wait { .. } => wgpu::PollStatus::QueueEmpty,
        })
    }

    fn get_internal_counters(&self) -> wgpu::InternalCounters {
        wgpu::InternalCounters::default()
    }

    fn generate_allocator_report(&self) -> Option<wgpu::AllocatorReport> {
        None
    }

    fn destroy(&self) {
        if self.shared.destroyed.swap(true, Ordering::AcqRel) {
            return;
        }
        let lost = self
            .shared
            .lost
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take();
        if let Some(callback) = lost {
            callback(
                wgpu::DeviceLostReason::Destroyed,
                "the device was destroyed".into(),
            );
        }
    }
}

#[derive(Debug)]
pub struct Queue {
    shared: Arc<Shared>,
    /// Where its submissions are captured (`Options::capture`).
    capture: Option<Arc<crate::capture::Captures>>,
}

impl Queue {
    pub(crate) fn new(device: &Device) -> Queue {
        Queue {
            shared: device.shared.clone(),
            capture: device.shared.options.capture.as_ref().map(|dir| {
                let which = device.shared.options.capture_submissions.clone();
                Arc::new(crate::capture::Captures::new(dir, which))
            }),
        }
    }
}

/// The bytes of a `write_buffer_with`, written when it is dropped.
#[derive(Debug)]
pub struct StagingBuffer {
    data: Vec<u8>,
}

impl QueueWriteBufferInterface for StagingBuffer {
    fn len(&self) -> usize {
        self.data.len()
    }

    unsafe fn write_slice(&mut self) -> wgpu::WriteOnly<'_, [u8]> {
        wgpu::WriteOnly::from(&mut self.data[..])
    }
}

impl QueueInterface for Queue {
    fn write_buffer(&self, buffer: &DispatchBuffer, offset: wgpu::BufferAddress, data: &[u8]) {
        let Some(b) = resource::buffer_of(&self.shared, "write_buffer", buffer) else {
            return;
        };
        let checked = b.check_write("write_buffer", offset, data.len() as u64);
        if self.shared.errors.check(checked).is_some() {
            let data = data.to_vec();
            self.shared.enqueue(Box::new(move |_| {
                b.write(offset, &data);
                Ok(())
            }));
        }
    }

    fn create_staging_buffer(&self, size: wgpu::BufferSize) -> Option<DispatchQueueWriteBuffer> {
        let size = size.get();
        let max = self.shared.limits.max_buffer_size;
        if size > max {
            self.shared.errors.validation(format!(
                "write_buffer_with: {size} bytes, beyond maxBufferSize of {max}"
            ));
            return None;
        }
        Some(DispatchQueueWriteBuffer::custom(StagingBuffer {
            data: vec![0; size as usize],
        }))
    }

    fn validate_write_buffer(
        &self,
        buffer: &DispatchBuffer,
        offset: wgpu::BufferAddress,
        size: wgpu::BufferSize,
    ) -> Option<()> {
        let b = resource::buffer_of(&self.shared, "write_buffer_with", buffer)?;
        let checked = b.check_write("write_buffer_with", offset, size.get());
        self.shared.errors.check(checked)
    }

    fn write_staging_buffer(
        &self,
        buffer: &DispatchBuffer,
        offset: wgpu::BufferAddress,
        staging_buffer: &DispatchQueueWriteBuffer,
    ) {
        let Some(staging) = staging_buffer.as_custom::<StagingBuffer>() else {
            return;
        };
        let Some(b) = resource::buffer_of(&self.shared, "write_buffer_with", buffer) else {
            return;
        };
        let checked = b.check_write("write_buffer_with", offset, staging.data.len() as u64);
        if self.shared.errors.check(checked).is_some() {
            let data = staging.data.clone();
            self.shared.enqueue(Box::new(move |_| {
                b.write(offset, &data);
                Ok(())
            }));
        }
    }

    fn write_texture(
        &self,
        texture: wgpu::TexelCopyTextureInfo<'_>,
        data: &[u8],
        data_layout: wgpu::TexelCopyBufferLayout,
        size: wgpu::Extent3d,
    ) {
        use crate::texture::{Linear, TextureCopy};
        let call = "write_texture";
        let checked = TextureCopy::check(call, &texture, size, wgpu::TextureUsages::COPY_DST)
            .and_then(|t| {
                let linear =
                    Linear::check(call, data_layout, size, t.block, data.len() as u64, false)?;
                let mut packed =
                    Vec::with_capacity((linear.row * linear.rows * linear.images) as usize);
                for r in linear.row_ranges() {
                    packed.extend_from_slice(&data[r.start as usize..r.end as usize]);
                }
                Ok((t, packed))
            });
        if let Some((t, packed)) = self.shared.errors.check(checked) {
            self.shared.enqueue(Box::new(move |_| {
                t.texture
                    .write_region(t.mip_level, t.origin, size, &packed)
                    .map_err(|e| format!("write_texture: {e}"))
            }));
        }
    }

    fn submit(&self, command_buffers: &mut dyn Iterator<Item = DispatchCommandBuffer>) -> u64 {
        // Drain the iterator first, whatever happens (the interface says so).
        let buffers: Vec<DispatchCommandBuffer> = command_buffers.collect();
        let mut work = Vec::new();
        for cb in &buffers {
            match cb.as_custom::<CommandBuffer>() {
                Some(cb) => work.extend(cb.take_checked(&self.shared)),
                None => self
                    .shared
                    .errors
                    .validation("submit: a command buffer of another backend".into()),
            }
        }
        let capture = self.capture.clone();
        let index = self.shared.enqueue(Box::new(move |device| {
            // Before it runs: the contents it starts from.
            if let Some(c) = &capture {
                c.write(&work, device.features);
            }
            let mut first = Ok(());
            for w in work {
                if let Err(e) = w.run(device) {
                    first = first.and(Err(e));
                }
            }
            first
        }));
        self.shared.run_pending();
        index
    }

    fn get_timestamp_period(&self) -> f32 {
        1.0
    }

    fn on_submitted_work_done(&self, callback: BoxSubmittedWorkDoneCallback) {
        self.shared.defer(callback);
    }

    fn compact_blas(&self, _blas: &DispatchBlas) -> (Option<u64>, DispatchBlas) {
        self.shared.errors.validation(
            "compact_blas: acceleration structures (not supported by wgsim-wgpu yet)".into(),
        );
        (None, DispatchBlas::custom(resource::Blas::invalid()))
    }

    fn present(&self, _detail: &DispatchSurfaceOutputDetail) {
        self.shared
            .errors
            .validation("present: surfaces (wgsim-wgpu renders offscreen)".into());
    }
}
