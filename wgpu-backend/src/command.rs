//! Command encoding and execution: an encoder records commands (copies,
//! clears, compute passes), validating each as it is recorded; a command
//! buffer runs them in order when it is submitted.

use crate::resource::{
    buffer_of, BindGroup, BoundBuffer, BufferShared, ComputePipeline, ComputeShared, GroupShared,
    Invalid, RenderBundle,
};
use crate::shared::Shared;
use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use wgpu::custom::*;
use wgsim_vm::exec::Memory;

/// One dispatch, with everything it reads resolved.
#[derive(Debug)]
struct Dispatch {
    pipeline: Arc<ComputeShared>,
    /// Per bind group index: the group and its dynamic offsets.
    groups: Vec<Option<(Arc<GroupShared>, Vec<u32>)>>,
    size: DispatchSize,
}

#[derive(Debug)]
enum DispatchSize {
    Direct([u32; 3]),
    /// Three `u32`s at `offset` (checked to be inside the buffer).
    Indirect {
        buffer: Arc<BufferShared>,
        offset: u64,
    },
}

/// A recorded command.
#[derive(Debug)]
enum Command {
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
}

impl Command {
    /// The buffers it uses (which must be unmapped when it runs).
    fn buffers(&self) -> Vec<&Arc<BufferShared>> {
        match self {
            Command::CopyBuffer {
                source,
                destination,
                ..
            } => vec![source, destination],
            Command::ClearBuffer { buffer, .. } => vec![buffer],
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
        _source: wgpu::TexelCopyBufferInfo<'_>,
        _destination: wgpu::TexelCopyTextureInfo<'_>,
        _copy_size: wgpu::Extent3d,
    ) {
        self.refuse("copy_buffer_to_texture", "textures");
    }

    fn copy_texture_to_buffer(
        &self,
        _source: wgpu::TexelCopyTextureInfo<'_>,
        _destination: wgpu::TexelCopyBufferInfo<'_>,
        _copy_size: wgpu::Extent3d,
    ) {
        self.refuse("copy_texture_to_buffer", "textures");
    }

    fn copy_texture_to_texture(
        &self,
        _source: wgpu::TexelCopyTextureInfo<'_>,
        _destination: wgpu::TexelCopyTextureInfo<'_>,
        _copy_size: wgpu::Extent3d,
    ) {
        self.refuse("copy_texture_to_texture", "textures");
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
            invalid: false,
        })
    }

    fn begin_render_pass(&self, desc: &wgpu::RenderPassDescriptor<'_>) -> DispatchRenderPass {
        self.refuse(
            &format!(
                "begin_render_pass{}",
                desc.label.map(|l| format!(" `{l}`")).unwrap_or_default()
            ),
            "render passes",
        );
        DispatchRenderPass::custom(RejectedRenderPass)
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

    fn clear_texture(&self, _texture: &DispatchTexture, _range: &wgpu::ImageSubresourceRange) {
        self.refuse("clear_texture", "textures");
    }

    fn clear_buffer(
        &self,
        buffer: &DispatchBuffer,
        offset: wgpu::BufferAddress,
        size: Option<wgpu::BufferAddress>,
    ) {
        self.record(self.check_clear(buffer, offset, size));
    }

    fn insert_debug_marker(&self, _label: &str) {}

    fn push_debug_group(&self, _label: &str) {}

    fn pop_debug_group(&self) {}

    fn write_timestamp(&self, _query_set: &DispatchQuerySet, _query_index: u32) {
        self.refuse("write_timestamp", "query sets");
    }

    fn resolve_query_set(
        &self,
        _query_set: &DispatchQuerySet,
        _first_query: u32,
        _query_count: u32,
        _destination: &DispatchBuffer,
        _destination_offset: wgpu::BufferAddress,
    ) {
        self.refuse("resolve_query_set", "query sets");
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
        for (i, layout) in pipeline.groups.iter().enumerate() {
            if layout.entries.is_empty() {
                continue;
            }
            let Some(Some((group, _))) = self.groups.get(i) else {
                return Err(format!("{call}: bind group {i} is not set"));
            };
            if !group.valid {
                return Err(format!("{call}: bind group {i} is invalid"));
            }
            if !group.layout.equivalent(layout) {
                return Err(format!(
                    "{call}: bind group {i} ({}) does not match the pipeline's layout for group {i}",
                    if group.label.is_empty() { "unlabelled".to_string() } else { format!("`{}`", group.label) }
                ));
            }
        }
        Ok(Dispatch {
            pipeline: pipeline.clone(),
            groups: self.groups.clone(),
            size: DispatchSize::Direct([0; 3]),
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
        let max = self.device.limits.max_bind_groups;
        if index >= max {
            return self.fail(format!(
                "set_bind_group({index}): beyond maxBindGroups of {max}"
            ));
        }
        let group = match bind_group {
            None => None,
            Some(g) => match g.as_custom::<BindGroup>() {
                Some(g) => Some(g.shared.clone()),
                None => {
                    return self.fail(format!(
                        "set_bind_group({index}): a bind group of another backend"
                    ))
                }
            },
        };
        if let Some(g) = &group {
            if let Err(e) = check_dynamic_offsets(&self.device, g, offsets) {
                return self.fail(format!("set_bind_group({index}): {e}"));
            }
        }
        let i = index as usize;
        if self.groups.len() <= i {
            self.groups.resize(i + 1, None);
        }
        self.groups[i] = group.map(|g| (g, offsets.to_vec()));
    }

    fn set_immediates(&mut self, _offset: u32, _data: &[u8]) {
        self.fail("set_immediates: immediates (not supported by wgsim-wgpu yet)".into());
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

/// WebGPU's `setBindGroup` checks of dynamic offsets: one per dynamic
/// binding, aligned, and the binding still inside its buffer.
fn check_dynamic_offsets(
    device: &Shared,
    group: &GroupShared,
    offsets: &[u32],
) -> Result<(), String> {
    let dynamic: Vec<&wgpu::BindGroupLayoutEntry> = group.layout.dynamic().collect();
    if dynamic.len() != offsets.len() {
        return Err(format!(
            "{} dynamic offsets given, the bind group has {} dynamic bindings",
            offsets.len(),
            dynamic.len()
        ));
    }
    for (entry, &offset) in dynamic.iter().zip(offsets) {
        let alignment = match entry.ty {
            wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                ..
            } => device.limits.min_uniform_buffer_offset_alignment,
            _ => device.limits.min_storage_buffer_offset_alignment,
        };
        if offset % alignment != 0 {
            return Err(format!(
                "dynamic offset {offset} of binding {} is not a multiple of {alignment}",
                entry.binding
            ));
        }
        if let Some(b) = group.buffers.get(&entry.binding) {
            if b.offset + u64::from(offset) + b.size > b.buffer.size {
                return Err(format!(
                    "dynamic offset {offset} of binding {} puts its {} bytes past the end of {}",
                    entry.binding,
                    b.size,
                    b.buffer.name()
                ));
            }
        }
    }
    Ok(())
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
    /// Run the commands in order. Errors go to `device`'s error sink; a
    /// command that cannot run is skipped.
    pub(crate) fn execute(&self, device: &Arc<Shared>) {
        let name = if self.label.is_empty() {
            "a command buffer".to_string()
        } else {
            format!("command buffer `{}`", self.label)
        };
        if !Arc::ptr_eq(device, &self.device) {
            device
                .errors
                .validation(format!("submit: {name} was encoded on another device"));
            return;
        }
        if self.invalid {
            device.errors.validation(format!(
                "submit: {name} is invalid (an error was reported while it was encoded)"
            ));
            return;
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
            return;
        };
        // WebGPU validates every buffer the submission uses first.
        for c in &commands {
            for b in c.buffers() {
                if let Err(e) = b.check_usable("submit") {
                    device.errors.validation(format!("{e} ({name})"));
                    return;
                }
            }
        }
        for c in commands {
            if let Err(e) = run(device, c) {
                device.errors.validation(format!("submit ({name}): {e}"));
            }
        }
    }
}

fn run(device: &Shared, command: Command) -> Result<(), String> {
    match command {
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
        let mut buffer = group.buffers.get(&b)?.clone();
        let k = group.layout.dynamic().position(|e| e.binding == b);
        if let Some(k) = k {
            buffer.offset += u64::from(offsets[k]);
        }
        Some(buffer)
    };
    let mut ranges: Vec<BoundBuffer> = Vec::new();
    let mut index = std::collections::BTreeMap::new();
    for slot in &program.memories {
        if let Some((g, b)) = slot.binding {
            let r = bound(g, b).ok_or_else(|| format!("@group({g}) @binding({b}) is not bound"))?;
            index.insert((g, b), ranges.len());
            ranges.push(r);
        }
    }
    let binding = wgsim_runtime::compute::bind_with(program, groups, |g, b| {
        let i = *index.get(&(g, b))?;
        Some((i, ranges[i].size as usize))
    })
    .map_err(|e| e.to_string())?;
    let memories: Vec<Memory> = ranges
        .iter()
        .map(|r| {
            let start = (r.offset / 4) as usize;
            let end = (r.offset + r.size).div_ceil(4) as usize;
            &r.buffer.words[start..end]
        })
        .collect();
    let options = wgsim_runtime::compute::ComputeOptions {
        warp_size: device.options.warp_size,
        threads: device.options.threads,
        math: device.options.math,
        ..Default::default()
    };
    wgsim_runtime::compute::dispatch_bound(
        program,
        &binding,
        &memories,
        &wgsim_vm::texture::NoTextures,
        groups,
        &options,
    )
    .map_err(|e| format!("{} ({}): {e}", d.pipeline.label, program.entry))?;
    Ok(())
}

/// The render pass of a refused `begin_render_pass`: it records nothing
/// (the error was reported when it began).
#[derive(Debug)]
pub struct RejectedRenderPass;

impl Drop for RejectedRenderPass {
    fn drop(&mut self) {}
}

impl RenderPassInterface for RejectedRenderPass {
    fn set_pipeline(&mut self, _: &DispatchRenderPipeline) {}
    fn set_bind_group(&mut self, _: u32, _: Option<&DispatchBindGroup>, _: &[wgpu::DynamicOffset]) {
    }
    fn set_index_buffer(
        &mut self,
        _: &DispatchBuffer,
        _: wgpu::IndexFormat,
        _: u64,
        _: Option<wgpu::BufferSize>,
    ) {
    }
    fn set_vertex_buffer(
        &mut self,
        _: u32,
        _: Option<&DispatchBuffer>,
        _: u64,
        _: Option<wgpu::BufferSize>,
    ) {
    }
    fn set_immediates(&mut self, _: u32, _: &[u8]) {}
    fn set_blend_constant(&mut self, _: wgpu::Color) {}
    fn set_scissor_rect(&mut self, _: u32, _: u32, _: u32, _: u32) {}
    fn set_viewport(&mut self, _: f32, _: f32, _: f32, _: f32, _: f32, _: f32) {}
    fn set_stencil_reference(&mut self, _: u32) {}
    fn draw(&mut self, _: Range<u32>, _: Range<u32>) {}
    fn draw_indexed(&mut self, _: Range<u32>, _: i32, _: Range<u32>) {}
    fn draw_mesh_tasks(&mut self, _: u32, _: u32, _: u32) {}
    fn draw_indirect(&mut self, _: &DispatchBuffer, _: u64) {}
    fn draw_indexed_indirect(&mut self, _: &DispatchBuffer, _: u64) {}
    fn draw_mesh_tasks_indirect(&mut self, _: &DispatchBuffer, _: u64) {}
    fn multi_draw_indirect(&mut self, _: &DispatchBuffer, _: u64, _: u32) {}
    fn multi_draw_indexed_indirect(&mut self, _: &DispatchBuffer, _: u64, _: u32) {}
    fn multi_draw_indirect_count(
        &mut self,
        _: &DispatchBuffer,
        _: u64,
        _: &DispatchBuffer,
        _: u64,
        _: u32,
    ) {
    }
    fn multi_draw_mesh_tasks_indirect(&mut self, _: &DispatchBuffer, _: u64, _: u32) {}
    fn multi_draw_indexed_indirect_count(
        &mut self,
        _: &DispatchBuffer,
        _: u64,
        _: &DispatchBuffer,
        _: u64,
        _: u32,
    ) {
    }
    fn multi_draw_mesh_tasks_indirect_count(
        &mut self,
        _: &DispatchBuffer,
        _: u64,
        _: &DispatchBuffer,
        _: u64,
        _: u32,
    ) {
    }
    fn insert_debug_marker(&mut self, _: &str) {}
    fn push_debug_group(&mut self, _: &str) {}
    fn pop_debug_group(&mut self) {}
    fn write_timestamp(&mut self, _: &DispatchQuerySet, _: u32) {}
    fn begin_occlusion_query(&mut self, _: u32) {}
    fn end_occlusion_query(&mut self) {}
    fn begin_pipeline_statistics_query(&mut self, _: &DispatchQuerySet, _: u32) {}
    fn end_pipeline_statistics_query(&mut self) {}
    fn execute_bundles(&mut self, _: &mut dyn Iterator<Item = &DispatchRenderBundle>) {}
}

/// The encoder of a refused `create_render_bundle_encoder`.
#[derive(Debug)]
pub struct RejectedRenderBundleEncoder;

impl Invalid for RejectedRenderBundleEncoder {
    fn invalid() -> Self {
        RejectedRenderBundleEncoder
    }
}

impl RenderBundleEncoderInterface for RejectedRenderBundleEncoder {
    fn set_pipeline(&mut self, _: &DispatchRenderPipeline) {}
    fn set_bind_group(&mut self, _: u32, _: Option<&DispatchBindGroup>, _: &[wgpu::DynamicOffset]) {
    }
    fn set_index_buffer(
        &mut self,
        _: &DispatchBuffer,
        _: wgpu::IndexFormat,
        _: u64,
        _: Option<wgpu::BufferSize>,
    ) {
    }
    fn set_vertex_buffer(
        &mut self,
        _: u32,
        _: Option<&DispatchBuffer>,
        _: u64,
        _: Option<wgpu::BufferSize>,
    ) {
    }
    fn set_immediates(&mut self, _: u32, _: &[u8]) {}
    fn draw(&mut self, _: Range<u32>, _: Range<u32>) {}
    fn draw_indexed(&mut self, _: Range<u32>, _: i32, _: Range<u32>) {}
    fn draw_indirect(&mut self, _: &DispatchBuffer, _: u64) {}
    fn draw_indexed_indirect(&mut self, _: &DispatchBuffer, _: u64) {}

    fn finish(self, _desc: &wgpu::RenderBundleDescriptor<'_>) -> DispatchRenderBundle
    where
        Self: Sized,
    {
        DispatchRenderBundle::custom(RenderBundle)
    }

    fn finish_boxed(
        self: Box<Self>,
        desc: &wgpu::RenderBundleDescriptor<'_>,
    ) -> DispatchRenderBundle {
        (*self).finish(desc)
    }
}
