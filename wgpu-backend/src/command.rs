//! Command encoding and execution: an encoder records commands (copies,
//! clears, compute passes), validating each as it is recorded; a command
//! buffer runs them in order when it is submitted.

use crate::render::{
    check_attachments, ColorTarget, DepthTarget, DrawKind, QuerySet, QuerySetShared, Recorder,
    RenderBundle, RenderPassCommands, Targets,
};
use crate::resource::{
    buffer_of, BoundBuffer, BufferShared, ComputePipeline, ComputeShared, GroupShared,
};
use crate::shared::Shared;
use crate::texture::{Linear, TextureCopy};
use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use wgpu::custom::*;
use wgsim_vm::exec::Memory;

/// One dispatch, with everything it reads resolved.
#[derive(Debug)]
pub(crate) struct Dispatch {
    pub(crate) pipeline: Arc<ComputeShared>,
    /// Per bind group index: the group and its dynamic offsets.
    pub(crate) groups: Vec<Option<(Arc<GroupShared>, Vec<u32>)>>,
    pub(crate) size: DispatchSize,
    /// The pass's immediate data when it was recorded (`set_immediates`).
    pub(crate) immediates: Vec<u8>,
}

#[derive(Debug)]
pub(crate) enum DispatchSize {
    Direct([u32; 3]),
    /// Three `u32`s at `offset` (checked to be inside the buffer).
    Indirect {
        buffer: Arc<BufferShared>,
        offset: u64,
    },
}

/// A recorded command.
#[derive(Debug)]
pub(crate) enum Command {
    CopyBuffer {
        source: Arc<BufferShared>,
        source_offset: u64,
        destination: Arc<BufferShared>,
        destination_offset: u64,
        size: u64,
    },
    ClearBuffer {
        buffer: Arc<BufferShared>,
        range: Range<u64>,
    },
    Dispatch(Dispatch),
    BufferToTexture {
        buffer: Arc<BufferShared>,
        linear: Linear,
        texture: TextureCopy,
        extent: wgpu::Extent3d,
    },
    TextureToBuffer {
        texture: TextureCopy,
        buffer: Arc<BufferShared>,
        linear: Linear,
        extent: wgpu::Extent3d,
    },
    TextureToTexture {
        source: TextureCopy,
        destination: TextureCopy,
        extent: wgpu::Extent3d,
    },
    Render(RenderPassCommands),
    /// Zeros into levels and layers of a texture.
    ClearTexture {
        texture: Arc<crate::texture::TextureShared>,
        levels: Range<u32>,
        layers: Range<u32>,
    },
    /// `insert_debug_marker` on the encoder (captures start and stop at
    /// [`crate::capture::BEGIN`] and [`crate::capture::END`]).
    Marker(String),
    /// Occlusion query results, as `u64`s, into a buffer.
    ResolveQueries {
        set: Arc<QuerySetShared>,
        queries: Range<u32>,
        buffer: Arc<BufferShared>,
        offset: u64,
    },
}

impl Command {
    /// The buffers it uses (which must be unmapped when it runs).
    pub(crate) fn buffers(&self) -> Vec<&Arc<BufferShared>> {
        match self {
            Command::CopyBuffer {
                source,
                destination,
                ..
            } => vec![source, destination],
            Command::ClearBuffer { buffer, .. }
            | Command::BufferToTexture { buffer, .. }
            | Command::TextureToBuffer { buffer, .. } => vec![buffer],
            Command::TextureToTexture { .. } => Vec::new(),
            Command::Render(r) => r.buffers(),
            Command::ClearTexture { .. } | Command::Marker(_) => Vec::new(),
            Command::ResolveQueries { buffer, .. } => vec![buffer],
            Command::Dispatch(d) => {
                let mut v: Vec<&Arc<BufferShared>> = d
                    .groups
                    .iter()
                    .flatten()
                    .flat_map(|(g, _)| g.buffers.values().map(|b| &b.buffer))
                    .collect();
                if let DispatchSize::Indirect { buffer, .. } = &d.size {
                    v.push(buffer);
                }
                v
            }
        }
    }

    /// The textures it uses (which must not be destroyed when it runs).
    pub(crate) fn textures(&self) -> Vec<&Arc<crate::texture::TextureShared>> {
        match self {
            Command::CopyBuffer { .. }
            | Command::ClearBuffer { .. }
            | Command::Marker(_)
            | Command::ResolveQueries { .. } => Vec::new(),
            Command::ClearTexture { texture, .. } => vec![texture],
            Command::BufferToTexture { texture, .. } | Command::TextureToBuffer { texture, .. } => {
                vec![&texture.texture]
            }
            Command::TextureToTexture {
                source,
                destination,
                ..
            } => vec![&source.texture, &destination.texture],
            Command::Dispatch(d) => group_textures(&d.groups),
            Command::Render(r) => {
                let mut v: Vec<&Arc<crate::texture::TextureShared>> = r
                    .colors
                    .iter()
                    .flatten()
                    .flat_map(|c| {
                        std::iter::once(&c.view.texture).chain(c.resolve.iter().map(|v| &v.texture))
                    })
                    .chain(r.depth.iter().map(|d| &d.view.texture))
                    .collect();
                for d in &r.draws {
                    v.extend(group_textures(&d.groups));
                }
                v
            }
        }
    }
}

/// The textures bound in `groups`.
fn group_textures(
    groups: &[Option<(Arc<GroupShared>, Vec<u32>)>],
) -> Vec<&Arc<crate::texture::TextureShared>> {
    groups
        .iter()
        .flatten()
        .flat_map(|(g, _)| g.textures.values().map(|v| &v.texture))
        .collect()
}

/// What an encoder and its passes share: the commands so far, whether an
/// error made it invalid, and how many passes are open.
#[derive(Debug, Default)]
struct Recording {
    commands: Vec<Command>,
    invalid: bool,
}

#[derive(Debug)]
pub struct CommandEncoder {
    device: Arc<Shared>,
    label: String,
    recording: Arc<Mutex<Recording>>,
    open_passes: Arc<AtomicUsize>,
}

impl CommandEncoder {
    pub(crate) fn new(device: &Arc<Shared>, label: Option<&str>) -> CommandEncoder {
        CommandEncoder {
            device: device.clone(),
            label: label.unwrap_or_default().to_string(),
            recording: Arc::default(),
            open_passes: Arc::default(),
        }
    }

    fn record(&self, checked: Result<Command, String>) {
        let mut r = self.recording.lock().unwrap_or_else(|e| e.into_inner());
        match checked {
            Ok(c) => r.commands.push(c),
            Err(e) => {
                r.invalid = true;
                drop(r);
                self.device.errors.validation(e);
            }
        }
    }

    /// A validation error of `call`, which also makes the encoder invalid.
    fn fail(&self, message: String) {
        self.record(Err(message));
    }

    fn buffer(&self, call: &str, b: &DispatchBuffer) -> Result<Arc<BufferShared>, String> {
        let buffer = buffer_of(&self.device, call, b)
            .ok_or_else(|| format!("{call}: a buffer of another backend"))?;
        if !buffer.valid {
            return Err(format!("{call}: {} is invalid", buffer.name()));
        }
        Ok(buffer)
    }

    fn check_copy(
        &self,
        source: &DispatchBuffer,
        source_offset: u64,
        destination: &DispatchBuffer,
        destination_offset: u64,
        copy_size: Option<u64>,
    ) -> Result<Command, String> {
        let call = "copy_buffer_to_buffer";
        let source = self.buffer(call, source)?;
        let destination = self.buffer(call, destination)?;
        let size = copy_size.unwrap_or(source.size.saturating_sub(source_offset));
        if !source.usage.contains(wgpu::BufferUsages::COPY_SRC) {
            return Err(format!(
                "{call}: {} lacks the usage COPY_SRC",
                source.name()
            ));
        }
        if !destination.usage.contains(wgpu::BufferUsages::COPY_DST) {
            return Err(format!(
                "{call}: {} lacks the usage COPY_DST",
                destination.name()
            ));
        }
        if !source_offset.is_multiple_of(4)
            || !destination_offset.is_multiple_of(4)
            || !size.is_multiple_of(4)
        {
            return Err(format!(
                "{call}: offsets ({source_offset}, {destination_offset}) and size {size} must be multiples of 4"
            ));
        }
        for (b, offset, what) in [
            (&source, source_offset, "source"),
            (&destination, destination_offset, "destination"),
        ] {
            if offset.checked_add(size).is_none_or(|end| end > b.size) {
                return Err(format!(
                    "{call}: {size} bytes at {what} offset {offset} run past the end of {} ({} bytes)",
                    b.name(),
                    b.size
                ));
            }
        }
        if Arc::ptr_eq(&source, &destination) {
            return Err(format!(
                "{call}: {} is both the source and the destination",
                source.name()
            ));
        }
        Ok(Command::CopyBuffer {
            source,
            source_offset,
            destination,
            destination_offset,
            size,
        })
    }

    fn check_clear(
        &self,
        buffer: &DispatchBuffer,
        offset: u64,
        size: Option<u64>,
    ) -> Result<Command, String> {
        let call = "clear_buffer";
        let buffer = self.buffer(call, buffer)?;
        if !buffer.usage.contains(wgpu::BufferUsages::COPY_DST) {
            return Err(format!(
                "{call}: {} lacks the usage COPY_DST",
                buffer.name()
            ));
        }
        let size = size.unwrap_or(buffer.size.saturating_sub(offset));
        if !offset.is_multiple_of(4) || !size.is_multiple_of(4) {
            return Err(format!(
                "{call}: offset {offset} and size {size} must be multiples of 4"
            ));
        }
        match offset.checked_add(size) {
            Some(end) if end <= buffer.size => Ok(Command::ClearBuffer {
                buffer,
                range: offset..end,
            }),
            _ => Err(format!(
                "{call}: {size} bytes at offset {offset} run past the end of {} ({} bytes)",
                buffer.name(),
                buffer.size
            )),
        }
    }

    fn copy_buffer(
        &self,
        call: &str,
        buffer: &wgpu::Buffer,
        usage: wgpu::BufferUsages,
    ) -> Result<Arc<BufferShared>, String> {
        let Some(b) = buffer.as_custom::<crate::resource::Buffer>() else {
            return Err(format!("{call}: a buffer of another backend"));
        };
        let b = b.shared.clone();
        if !b.valid {
            return Err(format!("{call}: {} is invalid", b.name()));
        }
        if !b.usage.contains(usage) {
            return Err(format!("{call}: {} lacks the usage {usage:?}", b.name()));
        }
        Ok(b)
    }

    fn refuse(&self, call: &str, what: &str) {
        self.fail(format!("{call}: {what} (not supported by wgsim-wgpu yet)"));
    }
}

impl CommandEncoderInterface for CommandEncoder {
    fn copy_buffer_to_buffer(
        &self,
        source: &DispatchBuffer,
        source_offset: wgpu::BufferAddress,
        destination: &DispatchBuffer,
        destination_offset: wgpu::BufferAddress,
        copy_size: Option<wgpu::BufferAddress>,
    ) {
        self.record(self.check_copy(
            source,
            source_offset,
            destination,
            destination_offset,
            copy_size,
        ));
    }

    fn copy_buffer_to_texture(
        &self,
        source: wgpu::TexelCopyBufferInfo<'_>,
        destination: wgpu::TexelCopyTextureInfo<'_>,
        copy_size: wgpu::Extent3d,
    ) {
        let call = "copy_buffer_to_texture";
        let checked = (|| {
            let texture =
                TextureCopy::check(call, &destination, copy_size, wgpu::TextureUsages::COPY_DST)?;
            let buffer = self.copy_buffer(call, source.buffer, wgpu::BufferUsages::COPY_SRC)?;
            let linear = Linear::check(
                call,
                source.layout,
                copy_size,
                texture.block,
                buffer.size,
                true,
            )?;
            Ok(Command::BufferToTexture {
                buffer,
                linear,
                texture,
                extent: copy_size,
            })
        })();
        self.record(checked);
    }

    fn copy_texture_to_buffer(
        &self,
        source: wgpu::TexelCopyTextureInfo<'_>,
        destination: wgpu::TexelCopyBufferInfo<'_>,
        copy_size: wgpu::Extent3d,
    ) {
        let call = "copy_texture_to_buffer";
        let checked = (|| {
            let texture =
                TextureCopy::check(call, &source, copy_size, wgpu::TextureUsages::COPY_SRC)?;
            let buffer =
                self.copy_buffer(call, destination.buffer, wgpu::BufferUsages::COPY_DST)?;
            let linear = Linear::check(
                call,
                destination.layout,
                copy_size,
                texture.block,
                buffer.size,
                true,
            )?;
            Ok(Command::TextureToBuffer {
                texture,
                buffer,
                linear,
                extent: copy_size,
            })
        })();
        self.record(checked);
    }

    fn copy_texture_to_texture(
        &self,
        source: wgpu::TexelCopyTextureInfo<'_>,
        destination: wgpu::TexelCopyTextureInfo<'_>,
        copy_size: wgpu::Extent3d,
    ) {
        let call = "copy_texture_to_texture";
        let checked = (|| {
            let source =
                TextureCopy::check(call, &source, copy_size, wgpu::TextureUsages::COPY_SRC)?;
            let destination =
                TextureCopy::check(call, &destination, copy_size, wgpu::TextureUsages::COPY_DST)?;
            let (a, b) = (&source.texture, &destination.texture);
            if a.format.remove_srgb_suffix() != b.format.remove_srgb_suffix() {
                return Err(format!(
                    "{call}: {:?} and {:?} are not copy-compatible",
                    a.format, b.format
                ));
            }
            if Arc::ptr_eq(a, b)
                && source.mip_level == destination.mip_level
                && source.origin.z < destination.origin.z + copy_size.depth_or_array_layers
                && destination.origin.z < source.origin.z + copy_size.depth_or_array_layers
            {
                return Err(format!(
                    "{call}: the source and destination subresources of {} overlap",
                    a.name()
                ));
            }
            Ok(Command::TextureToTexture {
                source,
                destination,
                extent: copy_size,
            })
        })();
        self.record(checked);
    }

    fn begin_compute_pass(&self, desc: &wgpu::ComputePassDescriptor<'_>) -> DispatchComputePass {
        if desc.timestamp_writes.is_some() {
            self.refuse("begin_compute_pass", "timestamp writes");
        }
        self.open_passes.fetch_add(1, Ordering::AcqRel);
        DispatchComputePass::custom(ComputePass {
            device: self.device.clone(),
            label: desc.label.unwrap_or_default().to_string(),
            recording: self.recording.clone(),
            open_passes: self.open_passes.clone(),
            commands: Vec::new(),
            pipeline: None,
            groups: Vec::new(),
            immediates: Vec::new(),
            invalid: false,
        })
    }

    fn begin_render_pass(&self, desc: &wgpu::RenderPassDescriptor<'_>) -> DispatchRenderPass {
        let mut pass = RenderPass {
            label: desc.label.unwrap_or_default().to_string(),
            recording: self.recording.clone(),
            open_passes: self.open_passes.clone(),
            colors: Vec::new(),
            depth: None,
            recorder: Recorder::new(&self.device, Targets::default()),
            occlusion_set: None,
            queries: Vec::new(),
            invalid: false,
        };
        self.open_passes.fetch_add(1, Ordering::AcqRel);
        if let Some(set) = desc.occlusion_query_set {
            match set.as_custom::<QuerySet>() {
                Some(q) if q.shared.valid => pass.occlusion_set = Some(q.shared.clone()),
                _ => pass.fail("begin_render_pass: the occlusion query set is invalid".into()),
            }
        }
        if desc.timestamp_writes.is_some() {
            pass.fail(
                "begin_render_pass: timestamp writes (not supported by wgsim-wgpu yet)".into(),
            );
        } else if desc.multiview_mask.is_some() {
            pass.fail("begin_render_pass: multiview (not supported)".into());
        } else {
            match check_attachments(desc, self.device.limits.max_color_attachments) {
                Ok((colors, depth, targets)) => {
                    pass.colors = colors;
                    pass.depth = depth;
                    pass.recorder.targets = targets;
                }
                Err(e) => pass.fail(format!("begin_render_pass: {e}")),
            }
        }
        DispatchRenderPass::custom(pass)
    }

    fn finish(&mut self) -> DispatchCommandBuffer {
        let mut r = std::mem::take(&mut *self.recording.lock().unwrap_or_else(|e| e.into_inner()));
        if self.open_passes.load(Ordering::Acquire) > 0 {
            self.device.errors.validation(format!(
                "finish of {}: a pass of it is still open (drop the pass first)",
                encoder_name(&self.label)
            ));
            r.invalid = true;
        }
        DispatchCommandBuffer::custom(CommandBuffer {
            device: self.device.clone(),
            label: self.label.clone(),
            commands: Mutex::new(Some(r.commands)),
            invalid: r.invalid,
        })
    }

    fn clear_texture(&self, texture: &DispatchTexture, range: &wgpu::ImageSubresourceRange) {
        let call = "clear_texture";
        let checked = (|| {
            if !self.device.features.contains(wgpu::Features::CLEAR_TEXTURE) {
                return Err(format!("{call}: needs the CLEAR_TEXTURE feature"));
            }
            let t = texture
                .as_custom::<crate::texture::Texture>()
                .ok_or_else(|| format!("{call}: a texture of another backend"))?
                .shared
                .clone();
            t.check_usable(call)?;
            if !t.usage.contains(wgpu::TextureUsages::COPY_DST) {
                return Err(format!("{call}: {} lacks the usage COPY_DST", t.name()));
            }
            if range.aspect != wgpu::TextureAspect::All {
                return Err(format!("{call}: clearing one aspect is not supported"));
            }
            let levels = range
                .mip_level_count
                .unwrap_or(t.mip_level_count.saturating_sub(range.base_mip_level));
            let layers = range
                .array_layer_count
                .unwrap_or(t.layers().saturating_sub(range.base_array_layer));
            let fits = |base: u32, n: u32, max: u32| base.checked_add(n).is_some_and(|e| e <= max);
            if !fits(range.base_mip_level, levels, t.mip_level_count)
                || !fits(range.base_array_layer, layers, t.layers())
            {
                return Err(format!("{call}: the range is outside {}", t.name()));
            }
            Ok(Command::ClearTexture {
                texture: t,
                levels: range.base_mip_level..range.base_mip_level + levels,
                layers: range.base_array_layer..range.base_array_layer + layers,
            })
        })();
        self.record(checked);
    }

    fn clear_buffer(
        &self,
        buffer: &DispatchBuffer,
        offset: wgpu::BufferAddress,
        size: Option<wgpu::BufferAddress>,
    ) {
        self.record(self.check_clear(buffer, offset, size));
    }

    fn insert_debug_marker(&self, label: &str) {
        // Kept for captures between markers; running it does nothing.
        self.record(Ok(Command::Marker(label.to_string())));
    }

    fn push_debug_group(&self, _label: &str) {}

    fn pop_debug_group(&self) {}

    fn write_timestamp(&self, _query_set: &DispatchQuerySet, _query_index: u32) {
        self.refuse("write_timestamp", "query sets");
    }

    fn resolve_query_set(
        &self,
        query_set: &DispatchQuerySet,
        first_query: u32,
        query_count: u32,
        destination: &DispatchBuffer,
        destination_offset: wgpu::BufferAddress,
    ) {
        let call = "resolve_query_set";
        let checked = (|| {
            let set = query_set
                .as_custom::<QuerySet>()
                .filter(|q| q.shared.valid)
                .ok_or_else(|| format!("{call}: the query set is invalid"))?
                .shared
                .clone();
            let end = first_query
                .checked_add(query_count)
                .filter(|&e| e <= set.count)
                .ok_or_else(|| {
                    format!(
                        "{call}: queries {first_query}..{} of a set of {}",
                        first_query.saturating_add(query_count),
                        set.count
                    )
                })?;
            let buffer = self.buffer(call, destination)?;
            if !buffer.usage.contains(wgpu::BufferUsages::QUERY_RESOLVE) {
                return Err(format!(
                    "{call}: {} lacks the usage QUERY_RESOLVE",
                    buffer.name()
                ));
            }
            let bytes = 8 * u64::from(query_count);
            if !destination_offset.is_multiple_of(wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT)
                || destination_offset
                    .checked_add(bytes)
                    .is_none_or(|e| e > buffer.size)
            {
                return Err(format!(
                    "{call}: {bytes} bytes at offset {destination_offset} (a multiple of {}) do not fit {}",
                    wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT,
                    buffer.name()
                ));
            }
            Ok(Command::ResolveQueries {
                set,
                queries: first_query..end,
                buffer,
                offset: destination_offset,
            })
        })();
        self.record(checked);
    }

    fn mark_acceleration_structures_built<'a>(
        &self,
        _blas: &mut dyn Iterator<Item = &'a wgpu::Blas>,
        _tlas: &mut dyn Iterator<Item = &'a wgpu::Tlas>,
    ) {
        self.refuse(
            "mark_acceleration_structures_built",
            "acceleration structures",
        );
    }

    fn build_acceleration_structures<'a>(
        &self,
        _blas: &mut dyn Iterator<Item = &'a wgpu::BlasBuildEntry<'a>>,
        _tlas: &mut dyn Iterator<Item = &'a wgpu::Tlas>,
    ) {
        self.refuse("build_acceleration_structures", "acceleration structures");
    }

    fn transition_resources<'a>(
        &mut self,
        _buffer_transitions: &mut dyn Iterator<
            Item = wgpu::wgt::BufferTransition<&'a DispatchBuffer>,
        >,
        _texture_transitions: &mut dyn Iterator<
            Item = wgpu::wgt::TextureTransition<&'a DispatchTexture>,
        >,
    ) {
        // Nothing to transition: memory is memory.
    }
}

fn encoder_name(label: &str) -> String {
    if label.is_empty() {
        "the command encoder".into()
    } else {
        format!("command encoder `{label}`")
    }
}

/// A compute pass: its commands, validated as they are recorded, reach
/// the encoder when the pass is dropped.
#[derive(Debug)]
pub struct ComputePass {
    device: Arc<Shared>,
    label: String,
    recording: Arc<Mutex<Recording>>,
    open_passes: Arc<AtomicUsize>,
    commands: Vec<Command>,
    pipeline: Option<Arc<ComputeShared>>,
    groups: Vec<Option<(Arc<GroupShared>, Vec<u32>)>>,
    /// The immediate data set so far (`set_immediates`), from byte 0.
    immediates: Vec<u8>,
    invalid: bool,
}

impl ComputePass {
    fn fail(&mut self, message: String) {
        self.invalid = true;
        let pass = if self.label.is_empty() {
            "compute pass".to_string()
        } else {
            format!("compute pass `{}`", self.label)
        };
        self.device.errors.validation(format!("{pass}: {message}"));
    }

    /// The bind groups the pipeline needs, checked against its layout.
    fn check_state(&self, call: &str) -> Result<Dispatch, String> {
        let Some(pipeline) = &self.pipeline else {
            return Err(format!("{call}: no pipeline is set"));
        };
        if pipeline.program.is_none() {
            return Err(format!("{call}: the pipeline is invalid"));
        }
        crate::resource::check_groups(call, &pipeline.groups, &self.groups)?;
        Ok(Dispatch {
            pipeline: pipeline.clone(),
            groups: self.groups.clone(),
            size: DispatchSize::Direct([0; 3]),
            immediates: self.immediates.clone(),
        })
    }
}

impl ComputePassInterface for ComputePass {
    fn set_pipeline(&mut self, pipeline: &DispatchComputePipeline) {
        match pipeline.as_custom::<ComputePipeline>() {
            Some(p) => self.pipeline = Some(p.shared.clone()),
            None => self.fail("set_pipeline: a pipeline of another backend".into()),
        }
    }

    fn set_bind_group(
        &mut self,
        index: u32,
        bind_group: Option<&DispatchBindGroup>,
        offsets: &[wgpu::DynamicOffset],
    ) {
        let set = crate::resource::set_bind_group(
            &self.device,
            &mut self.groups,
            index,
            bind_group,
            offsets,
        );
        if let Err(e) = set {
            self.fail(e);
        }
    }

    fn set_immediates(&mut self, offset: u32, data: &[u8]) {
        let max = crate::resource::immediate_limit(&self.device);
        match crate::resource::set_immediates(&mut self.immediates, offset, data, max) {
            Ok(()) => {}
            Err(e) => self.fail(e),
        }
    }

    fn insert_debug_marker(&mut self, _label: &str) {}

    fn push_debug_group(&mut self, _group_label: &str) {}

    fn pop_debug_group(&mut self) {}

    fn write_timestamp(&mut self, _query_set: &DispatchQuerySet, _query_index: u32) {
        self.fail("write_timestamp: query sets (not supported by wgsim-wgpu yet)".into());
    }

    fn begin_pipeline_statistics_query(
        &mut self,
        _query_set: &DispatchQuerySet,
        _query_index: u32,
    ) {
        self.fail(
            "begin_pipeline_statistics_query: query sets (not supported by wgsim-wgpu yet)".into(),
        );
    }

    fn end_pipeline_statistics_query(&mut self) {
        self.fail(
            "end_pipeline_statistics_query: query sets (not supported by wgsim-wgpu yet)".into(),
        );
    }

    fn dispatch_workgroups(&mut self, x: u32, y: u32, z: u32) {
        let max = self.device.limits.max_compute_workgroups_per_dimension;
        let checked = self.check_state("dispatch_workgroups").and_then(|mut d| {
            if [x, y, z].iter().any(|&n| n > max) {
                return Err(format!(
                    "dispatch_workgroups({x}, {y}, {z}): beyond maxComputeWorkgroupsPerDimension of {max}"
                ));
            }
            d.size = DispatchSize::Direct([x, y, z]);
            Ok(d)
        });
        match checked {
            Ok(d) => self.commands.push(Command::Dispatch(d)),
            Err(e) => self.fail(e),
        }
    }

    fn dispatch_workgroups_indirect(
        &mut self,
        indirect_buffer: &DispatchBuffer,
        indirect_offset: u64,
    ) {
        let call = "dispatch_workgroups_indirect";
        let checked = self.check_state(call).and_then(|mut d| {
            let buffer = buffer_of(&self.device, call, indirect_buffer)
                .ok_or_else(|| format!("{call}: a buffer of another backend"))?;
            if !buffer.valid {
                return Err(format!("{call}: {} is invalid", buffer.name()));
            }
            if !buffer.usage.contains(wgpu::BufferUsages::INDIRECT) {
                return Err(format!("{call}: {} lacks the usage INDIRECT", buffer.name()));
            }
            if !indirect_offset.is_multiple_of(4) || indirect_offset.checked_add(12).is_none_or(|e| e > buffer.size) {
                return Err(format!(
                    "{call}: offset {indirect_offset} must be a multiple of 4 with 12 bytes after it in {} ({} bytes)",
                    buffer.name(),
                    buffer.size
                ));
            }
            d.size = DispatchSize::Indirect {
                buffer,
                offset: indirect_offset,
            };
            Ok(d)
        });
        match checked {
            Ok(d) => self.commands.push(Command::Dispatch(d)),
            Err(e) => self.fail(e),
        }
    }

    fn transition_resources<'a>(
        &mut self,
        _buffer_transitions: &mut dyn Iterator<
            Item = wgpu::wgt::BufferTransition<&'a DispatchBuffer>,
        >,
        _texture_transitions: &mut dyn Iterator<
            Item = wgpu::wgt::TextureTransition<&'a DispatchTextureView>,
        >,
    ) {
    }
}

impl Drop for ComputePass {
    fn drop(&mut self) {
        let mut r = self.recording.lock().unwrap_or_else(|e| e.into_inner());
        r.commands.append(&mut self.commands);
        r.invalid |= self.invalid;
        drop(r);
        self.open_passes.fetch_sub(1, Ordering::AcqRel);
    }
}

/// A finished encoder's commands, run once when submitted.
#[derive(Debug)]
pub struct CommandBuffer {
    device: Arc<Shared>,
    label: String,
    commands: Mutex<Option<Vec<Command>>>,
    invalid: bool,
}

impl CommandBufferInterface for CommandBuffer {}

impl CommandBuffer {
    /// Take the commands for a submission after WebGPU's checks (errors
    /// go to `device`'s error sink now, on the submitting thread).
    pub(crate) fn take_checked(&self, device: &Arc<Shared>) -> Option<Work> {
        let name = if self.label.is_empty() {
            "a command buffer".to_string()
        } else {
            format!("command buffer `{}`", self.label)
        };
        if !Arc::ptr_eq(device, &self.device) {
            device
                .errors
                .validation(format!("submit: {name} was encoded on another device"));
            return None;
        }
        if self.invalid {
            device.errors.validation(format!(
                "submit: {name} is invalid (an error was reported while it was encoded)"
            ));
            return None;
        }
        let Some(commands) = self
            .commands
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
        else {
            device
                .errors
                .validation(format!("submit: {name} was already submitted"));
            return None;
        };
        // WebGPU validates every buffer and texture the submission uses
        // first.
        for c in &commands {
            let checked = c
                .buffers()
                .iter()
                .try_for_each(|b| b.check_usable("submit"))
                .and_then(|()| {
                    c.textures()
                        .iter()
                        .try_for_each(|t| t.check_usable("submit"))
                });
            if let Err(e) = checked {
                device.errors.validation(format!("{e} ({name})"));
                return None;
            }
        }
        Some(Work { name, commands })
    }
}

/// A submitted command buffer's commands, run on the queue's worker.
pub(crate) struct Work {
    pub(crate) name: String,
    pub(crate) commands: Vec<Command>,
}

impl Work {
    /// Run the commands in order; the first error (a command that cannot
    /// run is skipped).
    pub(crate) fn run(self, device: &Shared) -> Result<(), String> {
        let mut first = Ok(());
        for c in self.commands {
            if let Err(e) = run(device, c) {
                first = first.and(Err(format!("submit ({}): {e}", self.name)));
            }
        }
        first
    }
}

fn run(device: &Shared, command: Command) -> Result<(), String> {
    match command {
        Command::Marker(_) => Ok(()),
        Command::CopyBuffer {
            source,
            source_offset,
            destination,
            destination_offset,
            size,
        } => {
            let bytes = source.read(source_offset..source_offset + size);
            destination.write(destination_offset, &bytes);
            Ok(())
        }
        Command::ClearBuffer { buffer, range } => {
            let zeros = vec![0; (range.end - range.start) as usize];
            buffer.write(range.start, &zeros);
            Ok(())
        }
        Command::Dispatch(d) => dispatch(device, d),
        Command::BufferToTexture {
            buffer,
            linear,
            texture,
            extent,
        } => {
            let mut packed =
                Vec::with_capacity((linear.row * linear.rows * linear.images) as usize);
            for r in linear.row_ranges() {
                packed.extend_from_slice(&buffer.read(r));
            }
            texture
                .texture
                .write_region(texture.mip_level, texture.origin, extent, &packed)
        }
        Command::TextureToBuffer {
            texture,
            buffer,
            linear,
            extent,
        } => {
            let packed = texture
                .texture
                .read_region(texture.mip_level, texture.origin, extent)?;
            for (r, row) in linear
                .row_ranges()
                .zip(packed.chunks(linear.row.max(1) as usize))
            {
                buffer.write(r.start, row);
            }
            Ok(())
        }
        Command::TextureToTexture {
            source,
            destination,
            extent,
        } => {
            let packed = source
                .texture
                .read_region(source.mip_level, source.origin, extent)?;
            destination.texture.write_region(
                destination.mip_level,
                destination.origin,
                extent,
                &packed,
            )
        }
        Command::Render(pass) => crate::render::execute(device, &pass),
        Command::ClearTexture {
            texture,
            levels,
            layers,
        } => {
            for level in levels {
                let [w, h, d] = texture.level_extent(level);
                let slices = if texture.dimension == wgpu::TextureDimension::D3 {
                    0..d
                } else {
                    layers.clone()
                };
                let extent = wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: slices.len() as u32,
                };
                let origin = wgpu::Origin3d {
                    x: 0,
                    y: 0,
                    z: slices.start,
                };
                match texture.images() {
                    Some(mut images) => {
                        for layer in slices {
                            match images.get_mut((level * texture.layers() + layer) as usize) {
                                Some(crate::texture::Image::Color(c)) => c.bytes_mut().fill(0),
                                Some(crate::texture::Image::Depth(d)) => {
                                    let (depth, stencil) = d.planes_mut();
                                    depth.fill(0.0);
                                    stencil.fill(0);
                                }
                                None => {}
                            }
                        }
                    }
                    None => {
                        let block = texture.block_size(wgpu::TextureAspect::All).unwrap_or(4);
                        let bytes = (u64::from(w)
                            * u64::from(h)
                            * u64::from(extent.depth_or_array_layers)
                            * u64::from(block)) as usize;
                        texture.write_region(level, origin, extent, &vec![0; bytes])?;
                    }
                }
            }
            Ok(())
        }
        Command::ResolveQueries {
            set,
            queries,
            buffer,
            offset,
        } => {
            let results = set.results.lock().unwrap_or_else(|e| e.into_inner());
            let bytes: Vec<u8> = results[queries.start as usize..queries.end as usize]
                .iter()
                .flat_map(|r| r.to_le_bytes())
                .collect();
            drop(results);
            buffer.write(offset, &bytes);
            Ok(())
        }
    }
}

/// Run a dispatch on the runtime: each binding of the program is the range
/// of its buffer the bind group (and its dynamic offset) exposes.
fn dispatch(device: &Shared, d: Dispatch) -> Result<(), String> {
    let Some(program) = &d.pipeline.program else {
        return Ok(());
    };
    let groups = match &d.size {
        DispatchSize::Direct(g) => *g,
        DispatchSize::Indirect { buffer, offset } => {
            let bytes = buffer.read(*offset..offset + 12);
            let g = [0, 1, 2].map(|k| {
                u32::from_le_bytes([
                    bytes[4 * k],
                    bytes[4 * k + 1],
                    bytes[4 * k + 2],
                    bytes[4 * k + 3],
                ])
            });
            // WebGPU: an indirect dispatch over the limit does nothing.
            let max = device.limits.max_compute_workgroups_per_dimension;
            if g.iter().any(|&n| n > max) {
                return Ok(());
            }
            g
        }
    };
    if groups.contains(&0) {
        return Ok(());
    }
    // The bound range of each (group, binding), with its dynamic offset.
    let bound = |g: u32, b: u32| -> Option<BoundBuffer> {
        let (group, offsets) = d.groups.get(g as usize)?.as_ref()?;
        group.bound_buffer(b, offsets)
    };
    let mut ranges: Vec<BoundBuffer> = Vec::new();
    let mut index = std::collections::BTreeMap::new();
    let immediates = wgsim_runtime::render::bind::GpuBuffer::new(&d.immediates);
    for slot in &program.memories {
        if slot.kind == wgsim_vm::bytecode::MemoryKind::Immediate {
            continue;
        }
        if let Some((g, b)) = slot.binding {
            let r = bound(g, b).ok_or_else(|| format!("@group({g}) @binding({b}) is not bound"))?;
            index.insert((g, b), ranges.len());
            ranges.push(r);
        }
    }
    // The immediate data is the memory after the bound ranges.
    let binding = wgsim_runtime::compute::bind_with(program, groups, |g, b| {
        if (g, b) == wgsim_vm::bytecode::IMMEDIATE_DATA {
            return Some((ranges.len(), d.immediates.len()));
        }
        let i = *index.get(&(g, b))?;
        Some((i, ranges[i].size as usize))
    })
    .map_err(|e| e.to_string())?;
    let mut memories: Vec<Memory> = ranges
        .iter()
        .map(|r| {
            let start = (r.offset / 4) as usize;
            let end = (r.offset + r.size).div_ceil(4) as usize;
            &r.buffer.gpu.words()[start..end]
        })
        .collect();
    memories.push(immediates.words());
    let bound = crate::render::bound_textures(program, &d.groups)?;
    let unit = crate::render::texture_unit(program, &bound)?;
    let textures: &dyn wgsim_vm::texture::TextureUnit = match &unit {
        Some(u) => u,
        None => &wgsim_vm::texture::NoTextures,
    };
    let options = wgsim_runtime::compute::ComputeOptions {
        warp_size: device.options.warp_size,
        threads: device.options.threads,
        math: device.options.math,
        ..Default::default()
    };
    wgsim_runtime::compute::dispatch_bound(
        program, &binding, &memories, textures, groups, &options,
    )
    .map_err(|e| format!("{} ({}): {e}", d.pipeline.label, program.entry))?;
    Ok(())
}

/// A render pass: draws validated as they are recorded, each with the
/// state it runs with; the encoder gets them when the pass is dropped.
#[derive(Debug)]
pub struct RenderPass {
    label: String,
    recording: Arc<Mutex<Recording>>,
    open_passes: Arc<AtomicUsize>,
    colors: Vec<Option<ColorTarget>>,
    depth: Option<DepthTarget>,
    recorder: Recorder,
    occlusion_set: Option<Arc<QuerySetShared>>,
    queries: Vec<(Arc<QuerySetShared>, u32)>,
    invalid: bool,
}

impl RenderPass {
    fn fail(&mut self, message: String) {
        self.invalid = true;
        let pass = if self.label.is_empty() {
            "render pass".to_string()
        } else {
            format!("render pass `{}`", self.label)
        };
        self.recorder
            .device()
            .errors
            .validation(format!("{pass}: {message}"));
    }

    fn check(&mut self, result: Result<(), String>) {
        if let Err(e) = result {
            self.fail(e);
        }
    }

    fn refuse(&mut self, call: &str, what: &str) {
        self.fail(format!("{call}: {what} (not supported by wgsim-wgpu yet)"));
    }
}

impl Drop for RenderPass {
    fn drop(&mut self) {
        let mut r = self.recording.lock().unwrap_or_else(|e| e.into_inner());
        if self.invalid {
            r.invalid = true;
        } else {
            r.commands.push(Command::Render(RenderPassCommands {
                colors: std::mem::take(&mut self.colors),
                depth: self.depth.take(),
                draws: std::mem::take(&mut self.recorder.draws),
                queries: std::mem::take(&mut self.queries),
            }));
        }
        drop(r);
        self.open_passes.fetch_sub(1, Ordering::AcqRel);
    }
}

impl RenderPassInterface for RenderPass {
    fn set_pipeline(&mut self, pipeline: &DispatchRenderPipeline) {
        let r = self.recorder.set_pipeline(pipeline);
        self.check(r);
    }

    fn set_bind_group(
        &mut self,
        index: u32,
        bind_group: Option<&DispatchBindGroup>,
        offsets: &[wgpu::DynamicOffset],
    ) {
        let r = self.recorder.set_bind_group(index, bind_group, offsets);
        self.check(r);
    }

    fn set_index_buffer(
        &mut self,
        buffer: &DispatchBuffer,
        index_format: wgpu::IndexFormat,
        offset: u64,
        size: Option<wgpu::BufferSize>,
    ) {
        let r = self
            .recorder
            .set_index_buffer(buffer, index_format, offset, size);
        self.check(r);
    }

    fn set_vertex_buffer(
        &mut self,
        slot: u32,
        buffer: Option<&DispatchBuffer>,
        offset: u64,
        size: Option<wgpu::BufferSize>,
    ) {
        let r = self.recorder.set_vertex_buffer(slot, buffer, offset, size);
        self.check(r);
    }

    fn set_immediates(&mut self, offset: u32, data: &[u8]) {
        let r = self.recorder.set_immediates(offset, data);
        self.check(r);
    }

    fn set_blend_constant(&mut self, c: wgpu::Color) {
        self.recorder.state.blend_constant = [c.r, c.g, c.b, c.a];
    }

    fn set_scissor_rect(&mut self, x: u32, y: u32, width: u32, height: u32) {
        let [w, h] = self.recorder.targets.size;
        if x.checked_add(width).is_none_or(|e| e > w) || y.checked_add(height).is_none_or(|e| e > h)
        {
            return self.fail(format!(
                "set_scissor_rect({x}, {y}, {width}, {height}): outside the {w}x{h} attachments"
            ));
        }
        self.recorder.state.scissor = Some(wgsim_runtime::raster::Rect {
            x,
            y,
            width,
            height,
        });
    }

    fn set_viewport(
        &mut self,
        x: f32,
        y: f32,
        width: f32,
        height: f32,
        min_depth: f32,
        max_depth: f32,
    ) {
        let [w, h] = self.recorder.targets.size;
        let ok = x >= 0.0
            && y >= 0.0
            && width >= 0.0
            && height >= 0.0
            && x + width <= w as f32
            && y + height <= h as f32
            && (0.0..=1.0).contains(&min_depth)
            && (0.0..=1.0).contains(&max_depth)
            && min_depth <= max_depth;
        if !ok {
            return self.fail(format!(
                "set_viewport({x}, {y}, {width}, {height}, {min_depth}, {max_depth}): outside the {w}x{h} attachments or depths outside 0..1"
            ));
        }
        self.recorder.state.viewport = Some(wgsim_runtime::raster::viewport::Viewport {
            x,
            y,
            width,
            height,
            min_depth,
            max_depth,
        });
    }

    fn set_stencil_reference(&mut self, reference: u32) {
        self.recorder.state.stencil_reference = reference;
    }

    fn draw(&mut self, vertices: Range<u32>, instances: Range<u32>) {
        if self.invalid {
            return;
        }
        let r = self.recorder.draw(
            "draw",
            DrawKind::Direct {
                vertices,
                instances,
            },
        );
        self.check(r);
    }

    fn draw_indexed(&mut self, indices: Range<u32>, base_vertex: i32, instances: Range<u32>) {
        if self.invalid {
            return;
        }
        let r = self.recorder.draw(
            "draw_indexed",
            DrawKind::Indexed {
                indices,
                base_vertex,
                instances,
            },
        );
        self.check(r);
    }

    fn draw_mesh_tasks(&mut self, _: u32, _: u32, _: u32) {
        self.refuse("draw_mesh_tasks", "mesh shaders");
    }

    fn draw_indirect(&mut self, indirect_buffer: &DispatchBuffer, indirect_offset: u64) {
        let r = self
            .recorder
            .indirect("draw_indirect", indirect_buffer, indirect_offset, false);
        self.check(r);
    }

    fn draw_indexed_indirect(&mut self, indirect_buffer: &DispatchBuffer, indirect_offset: u64) {
        let r = self.recorder.indirect(
            "draw_indexed_indirect",
            indirect_buffer,
            indirect_offset,
            true,
        );
        self.check(r);
    }

    fn draw_mesh_tasks_indirect(&mut self, _: &DispatchBuffer, _: u64) {
        self.refuse("draw_mesh_tasks_indirect", "mesh shaders");
    }

    fn multi_draw_indirect(&mut self, buffer: &DispatchBuffer, offset: u64, count: u32) {
        for k in 0..u64::from(count) {
            let r = self
                .recorder
                .indirect("multi_draw_indirect", buffer, offset + 16 * k, false);
            self.check(r);
        }
    }

    fn multi_draw_indexed_indirect(&mut self, buffer: &DispatchBuffer, offset: u64, count: u32) {
        for k in 0..u64::from(count) {
            let r = self.recorder.indirect(
                "multi_draw_indexed_indirect",
                buffer,
                offset + 20 * k,
                true,
            );
            self.check(r);
        }
    }

    fn multi_draw_indirect_count(
        &mut self,
        _: &DispatchBuffer,
        _: u64,
        _: &DispatchBuffer,
        _: u64,
        _: u32,
    ) {
        self.refuse("multi_draw_indirect_count", "indirect counts");
    }

    fn multi_draw_mesh_tasks_indirect(&mut self, _: &DispatchBuffer, _: u64, _: u32) {
        self.refuse("multi_draw_mesh_tasks_indirect", "mesh shaders");
    }

    fn multi_draw_indexed_indirect_count(
        &mut self,
        _: &DispatchBuffer,
        _: u64,
        _: &DispatchBuffer,
        _: u64,
        _: u32,
    ) {
        self.refuse("multi_draw_indexed_indirect_count", "indirect counts");
    }

    fn multi_draw_mesh_tasks_indirect_count(
        &mut self,
        _: &DispatchBuffer,
        _: u64,
        _: &DispatchBuffer,
        _: u64,
        _: u32,
    ) {
        self.refuse("multi_draw_mesh_tasks_indirect_count", "mesh shaders");
    }

    fn insert_debug_marker(&mut self, _: &str) {}

    fn push_debug_group(&mut self, _: &str) {}

    fn pop_debug_group(&mut self) {}

    fn write_timestamp(&mut self, _: &DispatchQuerySet, _: u32) {
        self.refuse("write_timestamp", "timestamp queries");
    }

    fn begin_occlusion_query(&mut self, query_index: u32) {
        let call = format!("begin_occlusion_query({query_index})");
        let Some(set) = self.occlusion_set.clone() else {
            return self.fail(format!("{call}: the pass has no occlusion_query_set"));
        };
        if self.recorder.occlusion.is_some() {
            return self.fail(format!("{call}: another occlusion query is active"));
        }
        if query_index >= set.count {
            return self.fail(format!("{call}: the query set has {} queries", set.count));
        }
        if self.queries.iter().any(|(_, q)| *q == query_index) {
            return self.fail(format!(
                "{call}: query {query_index} was already used in this pass"
            ));
        }
        self.queries.push((set.clone(), query_index));
        self.recorder.occlusion = Some((set, query_index));
    }

    fn end_occlusion_query(&mut self) {
        if self.recorder.occlusion.take().is_none() {
            self.fail("end_occlusion_query: no occlusion query is active".into());
        }
    }

    fn begin_pipeline_statistics_query(&mut self, _: &DispatchQuerySet, _: u32) {
        self.refuse(
            "begin_pipeline_statistics_query",
            "pipeline statistics queries",
        );
    }

    fn end_pipeline_statistics_query(&mut self) {
        self.refuse(
            "end_pipeline_statistics_query",
            "pipeline statistics queries",
        );
    }

    fn execute_bundles(&mut self, render_bundles: &mut dyn Iterator<Item = &DispatchRenderBundle>) {
        for bundle in render_bundles {
            let Some(bundle) = bundle.as_custom::<RenderBundle>() else {
                return self.fail("execute_bundles: a render bundle of another backend".into());
            };
            if !bundle.valid {
                return self.fail("execute_bundles: a render bundle is invalid".into());
            }
            let (ours, theirs) = (&self.recorder.targets, &bundle.targets);
            if ours.formats != theirs.formats
                || ours.depth != theirs.depth
                || ours.samples != theirs.samples
            {
                return self.fail(format!(
                    "execute_bundles: the bundle draws into {:?} / {:?} with {} samples, the pass has {:?} / {:?} with {}",
                    theirs.formats, theirs.depth, theirs.samples, ours.formats, ours.depth, ours.samples
                ));
            }
            for d in &bundle.draws {
                let mut d = d.clone();
                d.state = self.recorder.state;
                d.occlusion = self.recorder.occlusion.clone();
                self.recorder.draws.push(d);
            }
        }
        self.recorder.clear_bindings();
    }
}
