//! The device's objects: buffers (with their mapping), shader modules,
//! layouts, bind groups and pipelines, each validated when it is created
//! as WebGPU's `create*` steps validate it; and the objects of what is
//! refused so far (textures, samplers, render pipelines, ...), which are
//! always invalid.

use crate::error::{named, Checked, Invalid};
use crate::shader::{compile_stage, stage_source, StageSource};
use crate::shared::Shared;
use crate::texture::{Sampler, TextureView};
use std::collections::BTreeMap;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use wgpu::custom::*;
use wgsim_runtime::render::bind::GpuBuffer;
use wgsim_vm::bytecode::{
    ImageClass, ImageDim, MemoryKind, Program, ScalarKind, Stage, StorageFormat, TextureSlot,
};

// ---------------------------------------------------------------------------
// Buffers

/// A buffer's mapping state (WebGPU's "unmapped", "pending", "mapped").
#[derive(Debug)]
enum MapState {
    Unmapped,
    Pending {
        mode: wgpu::MapMode,
        range: Range<u64>,
    },
    /// `bytes` holds the mapped range; written back at `unmap` unless the
    /// mapping is for reading.
    Mapped {
        write: bool,
        range: Range<u64>,
        bytes: Vec<u8>,
    },
}

#[derive(Debug)]
struct MapSlot {
    state: MapState,
    /// Counts mappings, so that a mapped range or a pending map outliving
    /// its mapping does nothing.
    generation: u64,
    /// A `map_async` was refused and `unmap` not called since: wgpu's
    /// front end takes the buffer for mapped (it records the range before
    /// asking the backend).
    refused: bool,
}

/// A buffer's contents and state, shared by the buffer, its bind groups,
/// its mapped ranges and the commands that use it.
pub(crate) struct BufferShared {
    pub(crate) label: String,
    pub(crate) size: u64,
    pub(crate) usage: wgpu::BufferUsages,
    /// False for a buffer whose creation failed validation.
    pub(crate) valid: bool,
    /// The contents, as the runtime's buffers are (little-endian words).
    pub(crate) gpu: Arc<GpuBuffer>,
    map: Mutex<MapSlot>,
    destroyed: AtomicBool,
}

impl std::fmt::Debug for BufferShared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Buffer")
            .field("label", &self.label)
            .field("size", &self.size)
            .finish_non_exhaustive()
    }
}

impl BufferShared {
    fn slot(&self) -> std::sync::MutexGuard<'_, MapSlot> {
        self.map.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub(crate) fn name(&self) -> String {
        named("buffer", &self.label)
    }

    /// Bytes `range` of the contents.
    pub(crate) fn read(&self, range: Range<u64>) -> Vec<u8> {
        self.gpu.read(range.start as usize..range.end as usize)
    }

    /// Write `data` at byte `offset` (checked to be inside).
    pub(crate) fn write(&self, offset: u64, data: &[u8]) {
        self.gpu.write(offset as usize, data);
    }

    /// Why the buffer cannot be used by a command or a queue operation now.
    pub(crate) fn check_usable(&self, call: &str) -> Checked<()> {
        if !self.valid {
            return Err(format!("{call}: {} is invalid", self.name()));
        }
        if self.destroyed.load(Ordering::Acquire) {
            return Err(format!("{call}: {} was destroyed", self.name()));
        }
        if !matches!(self.slot().state, MapState::Unmapped) {
            return Err(format!(
                "{call}: {} is mapped (or a mapping is pending): unmap it first",
                self.name()
            ));
        }
        Ok(())
    }

    /// Check a write of `len` bytes at `offset` by the queue.
    pub(crate) fn check_write(&self, call: &str, offset: u64, len: u64) -> Checked<()> {
        self.check_usable(call)?;
        if !self.usage.contains(wgpu::BufferUsages::COPY_DST) {
            return Err(format!("{call}: {} lacks the usage COPY_DST", self.name()));
        }
        if !offset.is_multiple_of(4) || !len.is_multiple_of(4) {
            return Err(format!(
                "{call}: offset {offset} and size {len} must be multiples of 4"
            ));
        }
        if offset.checked_add(len).is_none_or(|end| end > self.size) {
            return Err(format!(
                "{call}: {len} bytes at offset {offset} run past the end of {} ({} bytes)",
                self.name(),
                self.size
            ));
        }
        Ok(())
    }

    /// A pending mapping of `generation` completes: `Err` when it was
    /// unmapped (or destroyed) meanwhile.
    pub(crate) fn finish_map(&self, generation: u64) -> Result<(), ()> {
        let mut slot = self.slot();
        if slot.generation != generation || self.destroyed.load(Ordering::Acquire) {
            return Err(());
        }
        let MapState::Pending { mode, range } = &slot.state else {
            return Err(());
        };
        let (write, range) = (*mode == wgpu::MapMode::Write, range.clone());
        let bytes = self.read(range.clone());
        slot.state = MapState::Mapped {
            write,
            range,
            bytes,
        };
        Ok(())
    }
}

/// A buffer.
#[derive(Debug)]
pub struct Buffer {
    pub(crate) shared: Arc<BufferShared>,
    device: Arc<Shared>,
}

impl Invalid for BufferShared {
    fn invalid() -> Self {
        BufferShared {
            label: String::new(),
            size: 0,
            usage: wgpu::BufferUsages::empty(),
            valid: false,
            gpu: Arc::new(GpuBuffer::zeroed(0)),
            map: Mutex::new(MapSlot {
                state: MapState::Unmapped,
                generation: 0,
                refused: false,
            }),
            destroyed: AtomicBool::new(false),
        }
    }
}

impl Buffer {
    pub(crate) fn new(device: &Arc<Shared>, desc: &wgpu::BufferDescriptor<'_>) -> Buffer {
        let label = desc.label.unwrap_or_default().to_string();
        let checked = Buffer::check(device, desc);
        let valid = device.errors.check(checked).is_some();
        let mut shared = BufferShared::invalid();
        shared.label = label;
        shared.usage = desc.usage;
        if valid {
            shared.valid = true;
            shared.size = desc.size;
            shared.gpu = Arc::new(GpuBuffer::zeroed(desc.size as usize));
        }
        if desc.mapped_at_creation {
            // An invalid buffer is still mapped (WebGPU maps a scratch area);
            // one too large to allocate maps nothing.
            let size = if valid { desc.size } else { 0 };
            shared
                .map
                .get_mut()
                .unwrap_or_else(|e| e.into_inner())
                .state = MapState::Mapped {
                write: true,
                range: 0..size,
                bytes: vec![0; size as usize],
            };
        }
        Buffer {
            shared: Arc::new(shared),
            device: device.clone(),
        }
    }

    fn check(device: &Shared, desc: &wgpu::BufferDescriptor<'_>) -> Checked<()> {
        use wgpu::BufferUsages as U;
        let name = named("buffer", desc.label.unwrap_or_default());
        let call = format!("create_buffer ({name})");
        let max = device.limits.max_buffer_size;
        if desc.size > max {
            return Err(format!(
                "{call}: {} bytes, beyond maxBufferSize of {max}",
                desc.size
            ));
        }
        if desc.usage.is_empty() {
            return Err(format!("{call}: no usage"));
        }
        if desc.usage.contains(U::MAP_READ) && !(U::MAP_READ | U::COPY_DST).contains(desc.usage) {
            return Err(format!(
                "{call}: MAP_READ may only be combined with COPY_DST (usage {:?})",
                desc.usage
            ));
        }
        if desc.usage.contains(U::MAP_WRITE) && !(U::MAP_WRITE | U::COPY_SRC).contains(desc.usage) {
            return Err(format!(
                "{call}: MAP_WRITE may only be combined with COPY_SRC (usage {:?})",
                desc.usage
            ));
        }
        if desc.mapped_at_creation && !desc.size.is_multiple_of(4) {
            return Err(format!(
                "{call}: mapped at creation, its size {} must be a multiple of 4",
                desc.size
            ));
        }
        Ok(())
    }

    fn check_map(&self, mode: wgpu::MapMode, range: &Range<u64>) -> Checked<()> {
        let b = &self.shared;
        let call = format!("map_async ({})", b.name());
        if !b.valid {
            return Err(format!("{call}: the buffer is invalid"));
        }
        if b.destroyed.load(Ordering::Acquire) {
            return Err(format!("{call}: the buffer was destroyed"));
        }
        if !matches!(b.slot().state, MapState::Unmapped) {
            return Err(format!(
                "{call}: the buffer is already mapped or being mapped"
            ));
        }
        let usage = match mode {
            wgpu::MapMode::Read => wgpu::BufferUsages::MAP_READ,
            wgpu::MapMode::Write => wgpu::BufferUsages::MAP_WRITE,
        };
        if !b.usage.contains(usage) {
            return Err(format!(
                "{call}: mapping for {mode:?} needs the usage {usage:?}"
            ));
        }
        if !range.start.is_multiple_of(wgpu::MAP_ALIGNMENT)
            || !(range.end - range.start).is_multiple_of(4)
        {
            return Err(format!(
                "{call}: range {range:?} must start at a multiple of 8 and be a multiple of 4 long"
            ));
        }
        if range.end > b.size || range.start > range.end {
            return Err(format!(
                "{call}: range {range:?} is outside the buffer's {} bytes",
                b.size
            ));
        }
        Ok(())
    }
}

impl BufferInterface for Buffer {
    fn map_async(&self, mode: wgpu::MapMode, range: Range<u64>, callback: BufferMapCallback) {
        let checked = self.check_map(mode, &range);
        if self.device.errors.check(checked).is_none() {
            self.shared.slot().refused = true;
            self.device
                .defer(Box::new(move || callback(Err(wgpu::BufferAsyncError))));
            return;
        }
        let generation = {
            let mut slot = self.shared.slot();
            slot.generation += 1;
            slot.state = MapState::Pending { mode, range };
            slot.generation
        };
        let buffer = self.shared.clone();
        self.device.defer(Box::new(move || {
            let mapped = buffer.finish_map(generation);
            callback(mapped.map_err(|()| wgpu::BufferAsyncError));
        }));
    }

    fn get_mapped_range(
        &self,
        sub_range: Range<u64>,
    ) -> Result<DispatchBufferMappedRange, wgpu::MapRangeError> {
        let slot = self.shared.slot();
        let len = sub_range.end.saturating_sub(sub_range.start);
        let mapped = match &slot.state {
            MapState::Mapped {
                write,
                range,
                bytes,
            } if range.start <= sub_range.start && sub_range.end <= range.end => {
                let at = (sub_range.start - range.start) as usize;
                Some((*write, bytes[at..at + len as usize].to_vec()))
            }
            _ => None,
        };
        // Not mapped there. Where wgpu's front end knows (the buffer is
        // unmapped, the range outside the mapping) its check after this
        // call returns the error; where it does not (the mapping is still
        // pending, or was refused), the error is reported here. Either way
        // the view is of zeros: `MapRangeError` has no public constructor.
        if mapped.is_none() && (slot.refused || matches!(slot.state, MapState::Pending { .. })) {
            self.device.errors.validation(format!(
                "get_mapped_range ({}): the buffer is not mapped (its mapping {}); the view holds zeros",
                self.shared.name(),
                if slot.refused { "was refused" } else { "is pending: poll until its callback has run" }
            ));
        }
        let (write, data) = mapped.unwrap_or_else(|| {
            (
                false,
                vec![
                    0;
                    if len <= self.shared.size {
                        len as usize
                    } else {
                        0
                    }
                ],
            )
        });
        Ok(DispatchBufferMappedRange::custom(MappedRange {
            buffer: self.shared.clone(),
            generation: slot.generation,
            offset: sub_range.start,
            write,
            data,
        }))
    }

    fn unmap(&self) {
        let mut slot = self.shared.slot();
        slot.refused = false;
        let state = std::mem::replace(&mut slot.state, MapState::Unmapped);
        if let MapState::Mapped {
            write: true,
            range,
            bytes,
        } = state
        {
            if self.shared.valid {
                self.shared.write(range.start, &bytes);
            }
        }
    }

    fn destroy(&self) {
        self.shared.destroyed.store(true, Ordering::Release);
        self.shared.slot().state = MapState::Unmapped;
    }
}

/// A view of a mapped range: a copy of its bytes, written into the
/// mapping when it is dropped (for a write mapping).
#[derive(Debug)]
pub struct MappedRange {
    buffer: Arc<BufferShared>,
    generation: u64,
    offset: u64,
    write: bool,
    data: Vec<u8>,
}

impl BufferMappedRangeInterface for MappedRange {
    fn len(&self) -> usize {
        self.data.len()
    }

    unsafe fn read_slice(&self) -> &[u8] {
        &self.data
    }

    unsafe fn write_slice(&mut self) -> wgpu::WriteOnly<'_, [u8]> {
        wgpu::WriteOnly::from(&mut self.data[..])
    }
}

impl Drop for MappedRange {
    fn drop(&mut self) {
        if !self.write {
            return;
        }
        let mut slot = self.buffer.slot();
        if slot.generation != self.generation {
            return;
        }
        if let MapState::Mapped { range, bytes, .. } = &mut slot.state {
            let at = (self.offset - range.start) as usize;
            bytes[at..at + self.data.len()].copy_from_slice(&self.data);
        }
    }
}

/// The buffer behind `buffer`, if it is one of this backend's (else a
/// validation error of `call`).
pub(crate) fn buffer_of(
    device: &Shared,
    call: &str,
    buffer: &DispatchBuffer,
) -> Option<Arc<BufferShared>> {
    match buffer.as_custom::<Buffer>() {
        Some(b) => Some(b.shared.clone()),
        None => {
            device
                .errors
                .validation(format!("{call}: a buffer of another backend"));
            None
        }
    }
}

// ---------------------------------------------------------------------------
// Shader modules

// ---------------------------------------------------------------------------
// Layouts and bind groups

/// A bind group layout's entries, by binding.
#[derive(Debug, PartialEq)]
pub(crate) struct LayoutShared {
    pub(crate) label: String,
    pub(crate) entries: BTreeMap<u32, wgpu::BindGroupLayoutEntry>,
    pub(crate) valid: bool,
}

impl LayoutShared {
    /// WebGPU's group-equivalence: the same entries.
    pub(crate) fn equivalent(&self, other: &LayoutShared) -> bool {
        self.entries == other.entries
    }

    /// The bindings with a dynamic offset, in binding order.
    pub(crate) fn dynamic(&self) -> impl Iterator<Item = &wgpu::BindGroupLayoutEntry> {
        self.entries.values().filter(|e| {
            matches!(
                e.ty,
                wgpu::BindingType::Buffer {
                    has_dynamic_offset: true,
                    ..
                }
            )
        })
    }
}

#[derive(Debug)]
pub struct BindGroupLayout {
    pub(crate) shared: Arc<LayoutShared>,
}

impl BindGroupLayout {
    pub(crate) fn new(
        device: &Shared,
        desc: &wgpu::BindGroupLayoutDescriptor<'_>,
    ) -> BindGroupLayout {
        let label = desc.label.unwrap_or_default().to_string();
        let mut entries = BTreeMap::new();
        let mut error = None;
        for e in desc.entries {
            if entries.insert(e.binding, *e).is_some() {
                error.get_or_insert(format!("binding {} appears twice", e.binding));
            }
            if e.count.is_some() {
                error.get_or_insert(format!(
                    "binding {}: binding arrays are not supported",
                    e.binding
                ));
            }
        }
        let max = device.limits.max_bindings_per_bind_group;
        if let Some(b) = entries.keys().find(|&&b| b >= max) {
            error.get_or_insert(format!(
                "binding {b} is beyond maxBindingsPerBindGroup of {max}"
            ));
        }
        let valid = match error {
            Some(e) => {
                device.errors.validation(format!(
                    "create_bind_group_layout ({}): {e}",
                    named("bind group layout", &label)
                ));
                false
            }
            None => true,
        };
        BindGroupLayout {
            shared: Arc::new(LayoutShared {
                label,
                entries,
                valid,
            }),
        }
    }

    pub(crate) fn empty() -> BindGroupLayout {
        BindGroupLayout {
            shared: Arc::new(LayoutShared {
                label: String::new(),
                entries: BTreeMap::new(),
                valid: true,
            }),
        }
    }
}

impl BindGroupLayoutInterface for BindGroupLayout {}

/// A buffer bound at a binding: the range it exposes.
#[derive(Debug, Clone)]
pub(crate) struct BoundBuffer {
    pub(crate) buffer: Arc<BufferShared>,
    pub(crate) offset: u64,
    pub(crate) size: u64,
}

#[derive(Debug, Default)]
pub(crate) struct GroupResources {
    pub(crate) buffers: BTreeMap<u32, BoundBuffer>,
    pub(crate) textures: BTreeMap<u32, TextureView>,
    pub(crate) samplers: BTreeMap<u32, wgsim_runtime::texture::Sampler>,
}

#[derive(Debug)]
pub(crate) struct GroupShared {
    pub(crate) label: String,
    pub(crate) layout: Arc<LayoutShared>,
    pub(crate) buffers: BTreeMap<u32, BoundBuffer>,
    pub(crate) textures: BTreeMap<u32, TextureView>,
    pub(crate) samplers: BTreeMap<u32, wgsim_runtime::texture::Sampler>,
    pub(crate) valid: bool,
}

#[derive(Debug)]
pub struct BindGroup {
    pub(crate) shared: Arc<GroupShared>,
}

impl BindGroup {
    pub(crate) fn new(device: &Shared, desc: &wgpu::BindGroupDescriptor<'_>) -> BindGroup {
        let label = desc.label.unwrap_or_default().to_string();
        let layout = desc
            .layout
            .as_custom::<BindGroupLayout>()
            .map(|l| l.shared.clone());
        let checked = layout
            .as_ref()
            .ok_or_else(|| "a layout of another backend".to_string())
            .and_then(|l| BindGroup::check(device, l, desc.entries));
        let (resources, valid) = match checked {
            Ok(r) => (r, true),
            Err(e) => {
                device.errors.validation(format!(
                    "create_bind_group ({}): {e}",
                    named("bind group", &label)
                ));
                (GroupResources::default(), false)
            }
        };
        BindGroup {
            shared: Arc::new(GroupShared {
                label,
                layout: layout.unwrap_or_else(|| BindGroupLayout::empty().shared),
                buffers: resources.buffers,
                textures: resources.textures,
                samplers: resources.samplers,
                valid,
            }),
        }
    }

    fn check(
        device: &Shared,
        layout: &LayoutShared,
        entries: &[wgpu::BindGroupEntry<'_>],
    ) -> Checked<GroupResources> {
        if !layout.valid {
            return Err(format!(
                "{} is invalid",
                named("bind group layout", &layout.label)
            ));
        }
        let mut out = GroupResources::default();
        let mut seen = std::collections::BTreeSet::new();
        for entry in entries {
            let b = entry.binding;
            if !seen.insert(b) {
                return Err(format!("binding {b} appears twice"));
            }
            let Some(le) = layout.entries.get(&b) else {
                return Err(format!("binding {b} is not in the layout"));
            };
            match (&entry.resource, le.ty) {
                (
                    wgpu::BindingResource::Buffer(binding),
                    wgpu::BindingType::Buffer {
                        ty,
                        min_binding_size,
                        ..
                    },
                ) => {
                    let bound = BindGroup::check_buffer(device, b, binding, ty, min_binding_size)?;
                    out.buffers.insert(b, bound);
                }
                (wgpu::BindingResource::TextureView(view), ty) => {
                    let view = check_texture(b, view, ty)?;
                    out.textures.insert(b, view);
                }
                (wgpu::BindingResource::Sampler(sampler), wgpu::BindingType::Sampler(ty)) => {
                    let Some(s) = sampler.as_custom::<Sampler>() else {
                        return Err(format!("binding {b}: a sampler of another backend"));
                    };
                    let Some(s) = s.sampler else {
                        return Err(format!("binding {b}: the sampler is invalid"));
                    };
                    let comparison = s.compare.is_some();
                    let filtering = [s.mag_filter, s.min_filter]
                        .contains(&wgpu::FilterMode::Linear)
                        || s.mipmap_filter == wgpu::MipmapFilterMode::Linear;
                    let ok = match ty {
                        wgpu::SamplerBindingType::Comparison => comparison,
                        wgpu::SamplerBindingType::Filtering => !comparison,
                        wgpu::SamplerBindingType::NonFiltering => !comparison && !filtering,
                    };
                    if !ok {
                        return Err(format!(
                            "binding {b}: the sampler does not fit the layout's {ty:?}"
                        ));
                    }
                    out.samplers.insert(b, s);
                }
                (wgpu::BindingResource::Sampler(_), ty) => {
                    return Err(format!(
                        "binding {b}: a sampler where the layout has {ty:?}"
                    ));
                }
                (wgpu::BindingResource::Buffer(_), ty) => {
                    return Err(format!("binding {b}: a buffer where the layout has {ty:?}"));
                }
                (_, wgpu::BindingType::Buffer { .. }) => {
                    return Err(format!("binding {b}: the layout has a buffer there"));
                }
                _ => {
                    return Err(format!(
                        "binding {b}: binding arrays and external textures are not supported by wgsim-wgpu yet"
                    ));
                }
            }
        }
        if let Some(missing) = layout.entries.keys().find(|b| !seen.contains(b)) {
            return Err(format!("binding {missing} of the layout has no entry"));
        }
        Ok(out)
    }

    fn check_buffer(
        device: &Shared,
        b: u32,
        binding: &wgpu::BufferBinding<'_>,
        ty: wgpu::BufferBindingType,
        min_binding_size: Option<wgpu::BufferSize>,
    ) -> Checked<BoundBuffer> {
        let Some(buffer) = binding.buffer.as_custom::<Buffer>() else {
            return Err(format!("binding {b}: a buffer of another backend"));
        };
        if !std::ptr::eq(&*buffer.device, device) {
            return Err(format!(
                "binding {b}: {} belongs to another device",
                buffer.shared.name()
            ));
        }
        let buffer = buffer.shared.clone();
        if !buffer.valid {
            return Err(format!("binding {b}: {} is invalid", buffer.name()));
        }
        let limits = &device.limits;
        let (usage, alignment, max) = match ty {
            wgpu::BufferBindingType::Uniform => (
                wgpu::BufferUsages::UNIFORM,
                limits.min_uniform_buffer_offset_alignment,
                limits.max_uniform_buffer_binding_size,
            ),
            wgpu::BufferBindingType::Storage { .. } => (
                wgpu::BufferUsages::STORAGE,
                limits.min_storage_buffer_offset_alignment,
                limits.max_storage_buffer_binding_size,
            ),
        };
        if !buffer.usage.contains(usage) {
            return Err(format!(
                "binding {b}: {} lacks the usage {usage:?}",
                buffer.name()
            ));
        }
        let offset = binding.offset;
        if !offset.is_multiple_of(u64::from(alignment)) {
            return Err(format!(
                "binding {b}: offset {offset} is not a multiple of {alignment}"
            ));
        }
        if offset > buffer.size {
            return Err(format!(
                "binding {b}: offset {offset} is past the end of {} ({} bytes)",
                buffer.name(),
                buffer.size
            ));
        }
        let size = binding.size.map_or(buffer.size - offset, |s| s.get());
        if size == 0 || offset + size > buffer.size {
            return Err(format!(
                "binding {b}: {size} bytes at offset {offset} do not fit {} ({} bytes)",
                buffer.name(),
                buffer.size
            ));
        }
        if size > max {
            return Err(format!(
                "binding {b}: {size} bytes, beyond the binding size limit of {max}"
            ));
        }
        if matches!(ty, wgpu::BufferBindingType::Storage { .. }) && !size.is_multiple_of(4) {
            return Err(format!(
                "binding {b}: a storage binding's size {size} must be a multiple of 4"
            ));
        }
        if let Some(min) = min_binding_size {
            if size < min.get() {
                return Err(format!(
                    "binding {b}: {size} bytes, less than the layout's min_binding_size of {min}"
                ));
            }
        }
        Ok(BoundBuffer {
            buffer,
            offset,
            size,
        })
    }
}

/// WebGPU's `setBindGroup` checks of dynamic offsets: one per dynamic
/// binding, aligned, and the binding still inside its buffer.
pub(crate) fn check_dynamic_offsets(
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

/// The bind groups a pass has set, by index, each with its dynamic
/// offsets.
pub(crate) type BoundGroups = Vec<Option<(Arc<GroupShared>, Vec<u32>)>>;

impl GroupShared {
    /// The range binding `b` exposes, moved by its dynamic offset (one of
    /// `offsets`, checked by `set_bind_group`).
    pub(crate) fn bound_buffer(&self, b: u32, offsets: &[u32]) -> Option<BoundBuffer> {
        let mut bound = self.buffers.get(&b)?.clone();
        if let Some(k) = self.layout.dynamic().position(|e| e.binding == b) {
            bound.offset += u64::from(*offsets.get(k)?);
        }
        Some(bound)
    }
}

/// WebGPU's `setBindGroup` on a pass's `groups`: `bind_group` (or none)
/// at `index` with `offsets`, checked.
pub(crate) fn set_bind_group(
    device: &Shared,
    groups: &mut BoundGroups,
    index: u32,
    bind_group: Option<&DispatchBindGroup>,
    offsets: &[wgpu::DynamicOffset],
) -> Checked<()> {
    let max = device.limits.max_bind_groups;
    if index >= max {
        return Err(format!(
            "set_bind_group({index}): beyond maxBindGroups of {max}"
        ));
    }
    let group = match bind_group {
        None => None,
        Some(g) => Some(
            g.as_custom::<BindGroup>()
                .ok_or_else(|| format!("set_bind_group({index}): a bind group of another backend"))?
                .shared
                .clone(),
        ),
    };
    if let Some(g) = &group {
        check_dynamic_offsets(device, g, offsets)
            .map_err(|e| format!("set_bind_group({index}): {e}"))?;
    }
    let i = index as usize;
    if groups.len() <= i {
        groups.resize(i + 1, None);
    }
    groups[i] = group.map(|g| (g, offsets.to_vec()));
    Ok(())
}

/// The groups a pipeline's `layouts` need are set, valid, and
/// group-equivalent to them (WebGPU's draw and dispatch checks).
pub(crate) fn check_groups(
    call: &str,
    layouts: &[Arc<LayoutShared>],
    groups: &BoundGroups,
) -> Checked<()> {
    for (i, layout) in layouts.iter().enumerate() {
        if layout.entries.is_empty() {
            continue;
        }
        let Some(Some((group, _))) = groups.get(i) else {
            return Err(format!("{call}: bind group {i} is not set"));
        };
        if !group.valid {
            return Err(format!("{call}: bind group {i} is invalid"));
        }
        if !group.layout.equivalent(layout) {
            return Err(format!(
                "{call}: bind group {i} ({}) does not match the pipeline's layout for group {i}",
                if group.label.is_empty() {
                    "unlabelled".to_string()
                } else {
                    format!("`{}`", group.label)
                }
            ));
        }
    }
    Ok(())
}

/// `get_bind_group_layout(index)` of a pipeline (`what`, e.g. "compute
/// pipeline `x`") with `layouts`: past the last, an error (unless the
/// pipeline is invalid, which was reported) and an empty layout.
pub(crate) fn layout_at(
    device: &Shared,
    what: &str,
    valid: bool,
    layouts: &[Arc<LayoutShared>],
    index: u32,
) -> DispatchBindGroupLayout {
    let layout = match layouts.get(index as usize) {
        Some(l) => BindGroupLayout { shared: l.clone() },
        None => {
            if valid {
                device.errors.validation(format!(
                    "get_bind_group_layout({index}) of {what}: it has {} bind group layouts",
                    layouts.len()
                ));
            }
            BindGroupLayout::empty()
        }
    };
    DispatchBindGroupLayout::custom(layout)
}

impl BindGroupInterface for BindGroup {}

/// A texture view bound where the layout has `ty`: WebGPU's checks of
/// usage, dimension, sample type, multisampling and storage format.
fn check_texture(b: u32, view: &wgpu::TextureView, ty: wgpu::BindingType) -> Checked<TextureView> {
    let Some(view) = view.as_custom::<TextureView>() else {
        return Err(format!("binding {b}: a texture view of another backend"));
    };
    if !view.valid {
        return Err(format!("binding {b}: the texture view is invalid"));
    }
    let t = &view.texture;
    t.check_usable(&format!("binding {b}"))?;
    let (usage, dimension) = match ty {
        wgpu::BindingType::Texture {
            sample_type,
            view_dimension,
            multisampled,
        } => {
            if multisampled != (t.sample_count > 1) {
                return Err(format!(
                    "binding {b}: multisampling of {} does not match the layout",
                    t.name()
                ));
            }
            let has = view.format.sample_type(Some(view.aspect), None);
            let fits = match (sample_type, has) {
                (
                    wgpu::TextureSampleType::Float { filterable },
                    Some(wgpu::TextureSampleType::Float { filterable: f }),
                ) => f || !filterable,
                // A depth texture may also be read as unfilterable float.
                (
                    wgpu::TextureSampleType::Float { filterable: false },
                    Some(wgpu::TextureSampleType::Depth),
                ) => true,
                (wanted, has) => has == Some(wanted),
            };
            if !fits {
                return Err(format!(
                    "binding {b}: {:?} texels do not fit the layout's {sample_type:?}",
                    view.format
                ));
            }
            (wgpu::TextureUsages::TEXTURE_BINDING, view_dimension)
        }
        wgpu::BindingType::StorageTexture {
            format,
            view_dimension,
            ..
        } => {
            if format != view.format {
                return Err(format!(
                    "binding {b}: a {:?} view where the layout has a {format:?} storage texture",
                    view.format
                ));
            }
            if view.mip_level_count != 1 {
                return Err(format!(
                    "binding {b}: a storage texture view sees one mip level"
                ));
            }
            (wgpu::TextureUsages::STORAGE_BINDING, view_dimension)
        }
        other => {
            return Err(format!(
                "binding {b}: a texture view where the layout has {other:?}"
            ))
        }
    };
    if !t.usage.contains(usage) {
        return Err(format!(
            "binding {b}: {} lacks the usage {usage:?}",
            t.name()
        ));
    }
    if view.dimension != dimension {
        return Err(format!(
            "binding {b}: a {:?} view where the layout has {dimension:?}",
            view.dimension
        ));
    }
    if t.texels().is_none() {
        return Err(format!(
            "binding {b}: {} ({:?}) cannot be sampled by wgsim",
            t.name(),
            t.format
        ));
    }
    Ok(view.clone())
}

#[derive(Debug)]
pub struct PipelineLayout {
    pub(crate) groups: Vec<Arc<LayoutShared>>,
    pub(crate) valid: bool,
}

impl PipelineLayout {
    pub(crate) fn new(
        device: &Shared,
        desc: &wgpu::PipelineLayoutDescriptor<'_>,
    ) -> PipelineLayout {
        let label = desc.label.unwrap_or_default();
        let mut groups = Vec::new();
        let mut error = None;
        for (i, l) in desc.bind_group_layouts.iter().enumerate() {
            match l {
                Some(l) => match l.as_custom::<BindGroupLayout>() {
                    Some(l) if l.shared.valid => groups.push(l.shared.clone()),
                    _ => {
                        error.get_or_insert(format!("bind group layout {i} is invalid"));
                        groups.push(BindGroupLayout::empty().shared);
                    }
                },
                None => groups.push(BindGroupLayout::empty().shared),
            }
        }
        let max = device.limits.max_bind_groups as usize;
        if groups.len() > max {
            error.get_or_insert(format!(
                "{} bind group layouts, beyond maxBindGroups of {max}",
                groups.len()
            ));
        }
        if desc.immediate_size > device.limits.max_immediate_size {
            error.get_or_insert(format!(
                "immediate_size {} is beyond the limit of {}",
                desc.immediate_size, device.limits.max_immediate_size
            ));
        }
        let valid = match error {
            Some(e) => {
                device.errors.validation(format!(
                    "create_pipeline_layout ({}): {e}",
                    named("pipeline layout", label)
                ));
                false
            }
            None => true,
        };
        PipelineLayout { groups, valid }
    }
}

impl PipelineLayoutInterface for PipelineLayout {}

// ---------------------------------------------------------------------------
// Compute pipelines

#[derive(Debug)]
pub(crate) struct ComputeShared {
    pub(crate) label: String,
    /// `None` when creation failed.
    pub(crate) program: Option<Arc<Program>>,
    pub(crate) groups: Vec<Arc<LayoutShared>>,
    pub(crate) source: Option<StageSource>,
}

#[derive(Debug)]
pub struct ComputePipeline {
    pub(crate) shared: Arc<ComputeShared>,
    device: Arc<Shared>,
}

/// The layout entry `program`'s binding needs: the buffer type of its
/// memory slot.
fn buffer_type(kind: MemoryKind) -> Option<wgpu::BufferBindingType> {
    match kind {
        MemoryKind::Uniform => Some(wgpu::BufferBindingType::Uniform),
        MemoryKind::Storage { read_only } => Some(wgpu::BufferBindingType::Storage { read_only }),
        // Immediate data is set by the pass, not bound in a group.
        MemoryKind::Workgroup | MemoryKind::Immediate => None,
    }
}

/// The view dimension a texture slot declares.
fn view_dimension(slot: &TextureSlot) -> wgpu::TextureViewDimension {
    use wgpu::TextureViewDimension as V;
    match (slot.dim, slot.arrayed) {
        (ImageDim::D1, _) => V::D1,
        (ImageDim::D2, false) => V::D2,
        (ImageDim::D2, true) => V::D2Array,
        (ImageDim::D3, _) => V::D3,
        (ImageDim::Cube, false) => V::Cube,
        (ImageDim::Cube, true) => V::CubeArray,
    }
}

/// The texture format of a WGSL storage texel format.
fn storage_format(f: StorageFormat) -> wgpu::TextureFormat {
    use wgpu::TextureFormat as T;
    match f {
        StorageFormat::Rgba8Unorm => T::Rgba8Unorm,
        StorageFormat::Rgba8Snorm => T::Rgba8Snorm,
        StorageFormat::Rgba8Uint => T::Rgba8Uint,
        StorageFormat::Rgba8Sint => T::Rgba8Sint,
        StorageFormat::Rgba16Uint => T::Rgba16Uint,
        StorageFormat::Rgba16Sint => T::Rgba16Sint,
        StorageFormat::Rgba16Float => T::Rgba16Float,
        StorageFormat::R32Uint => T::R32Uint,
        StorageFormat::R32Sint => T::R32Sint,
        StorageFormat::R32Float => T::R32Float,
        StorageFormat::Rg32Uint => T::Rg32Uint,
        StorageFormat::Rg32Sint => T::Rg32Sint,
        StorageFormat::Rg32Float => T::Rg32Float,
        StorageFormat::Rgba32Uint => T::Rgba32Uint,
        StorageFormat::Rgba32Sint => T::Rgba32Sint,
        StorageFormat::Rgba32Float => T::Rgba32Float,
        StorageFormat::Bgra8Unorm => T::Bgra8Unorm,
    }
}

/// The layout entry type a texture slot needs (for `layout: None`: the
/// most permissive one WebGPU's default layout allows).
fn texture_type(slot: &TextureSlot) -> wgpu::BindingType {
    let view_dimension = view_dimension(slot);
    match slot.class {
        ImageClass::Sampled { kind, multisampled } => wgpu::BindingType::Texture {
            sample_type: match kind {
                ScalarKind::Sint => wgpu::TextureSampleType::Sint,
                ScalarKind::Uint => wgpu::TextureSampleType::Uint,
                _ => wgpu::TextureSampleType::Float { filterable: false },
            },
            view_dimension,
            multisampled,
        },
        ImageClass::Depth { multisampled } => wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Depth,
            view_dimension,
            multisampled,
        },
        ImageClass::Storage {
            format,
            read,
            write,
        } => wgpu::BindingType::StorageTexture {
            access: match (read, write) {
                (true, true) => wgpu::StorageTextureAccess::ReadWrite,
                (true, false) => wgpu::StorageTextureAccess::ReadOnly,
                _ => wgpu::StorageTextureAccess::WriteOnly,
            },
            format: storage_format(format),
            view_dimension,
        },
    }
}

/// Every binding of `program` as a layout entry: `(group, binding, type)`.
fn bindings_of(program: &Program) -> Vec<(u32, u32, wgpu::BindingType, String)> {
    let mut out = Vec::new();
    for slot in &program.memories {
        if let (Some((g, b)), Some(ty)) = (slot.binding, buffer_type(slot.kind)) {
            let ty = wgpu::BindingType::Buffer {
                ty,
                has_dynamic_offset: false,
                min_binding_size: wgpu::BufferSize::new(u64::from(slot.min_size)),
            };
            out.push((g, b, ty, format!("`{}: {}`", slot.name, slot.type_name)));
        }
    }
    for slot in &program.textures {
        let (g, b) = slot.binding;
        out.push((
            g,
            b,
            texture_type(slot),
            format!("`{}: {}`", slot.name, slot.type_name),
        ));
    }
    for slot in &program.samplers {
        let (g, b) = slot.binding;
        let ty = if slot.comparison {
            wgpu::SamplerBindingType::Comparison
        } else {
            wgpu::SamplerBindingType::Filtering
        };
        out.push((
            g,
            b,
            wgpu::BindingType::Sampler(ty),
            format!("`{}`", slot.name),
        ));
    }
    out
}

/// `layout: None`: the layouts derived from the stages' bindings (one
/// layout per group up to the highest used; visible to the stages that
/// use each binding).
pub(crate) fn default_layout(stages: &[(&Program, wgpu::ShaderStages)]) -> Vec<Arc<LayoutShared>> {
    let mut groups: Vec<BTreeMap<u32, wgpu::BindGroupLayoutEntry>> = Vec::new();
    for (program, stage) in stages {
        for (g, b, ty, _) in bindings_of(program) {
            if groups.len() <= g as usize {
                groups.resize_with(g as usize + 1, BTreeMap::new);
            }
            let entry = groups[g as usize]
                .entry(b)
                .or_insert(wgpu::BindGroupLayoutEntry {
                    binding: b,
                    visibility: wgpu::ShaderStages::empty(),
                    ty,
                    count: None,
                });
            entry.visibility |= *stage;
            // Two stages declaring one buffer: the larger minimum size.
            if let (
                wgpu::BindingType::Buffer {
                    min_binding_size: Some(have),
                    ..
                },
                wgpu::BindingType::Buffer {
                    min_binding_size: Some(more),
                    ..
                },
            ) = (&mut entry.ty, ty)
            {
                *have = (*have).max(more);
            }
        }
    }
    groups
        .into_iter()
        .map(|entries| {
            Arc::new(LayoutShared {
                label: String::new(),
                entries,
                valid: true,
            })
        })
        .collect()
}

/// Whether a layout entry of type `have` serves a binding needing `need`.
fn serves(have: wgpu::BindingType, need: wgpu::BindingType) -> bool {
    use wgpu::BindingType as B;
    match (have, need) {
        (B::Buffer { ty: a, .. }, B::Buffer { ty: b, .. }) => a == b,
        (
            B::Texture {
                sample_type: a,
                view_dimension: da,
                multisampled: ma,
            },
            B::Texture {
                sample_type: b,
                view_dimension: db,
                multisampled: mb,
            },
        ) => {
            let types = match (a, b) {
                (wgpu::TextureSampleType::Float { .. }, wgpu::TextureSampleType::Float { .. }) => {
                    true
                }
                (x, y) => x == y,
            };
            types && da == db && ma == mb
        }
        (
            B::StorageTexture {
                access: a,
                format: fa,
                view_dimension: da,
            },
            B::StorageTexture {
                access: b,
                format: fb,
                view_dimension: db,
            },
        ) => a == b && fa == fb && da == db,
        (B::Sampler(a), B::Sampler(b)) => {
            (a == wgpu::SamplerBindingType::Comparison)
                == (b == wgpu::SamplerBindingType::Comparison)
        }
        _ => false,
    }
}

/// Every binding of `program` must be in `groups`, of a type that serves
/// it and visible to `stage`.
pub(crate) fn check_layout(
    program: &Program,
    stage: wgpu::ShaderStages,
    groups: &[Arc<LayoutShared>],
) -> Checked<()> {
    for (g, b, need, what) in bindings_of(program) {
        let at = format!("@group({g}) @binding({b}) ({what})");
        let Some(entry) = groups.get(g as usize).and_then(|l| l.entries.get(&b)) else {
            return Err(format!("{at} is not in the pipeline layout"));
        };
        if !serves(entry.ty, need) {
            return Err(format!(
                "{at} needs {need:?}; the layout has {:?}",
                entry.ty
            ));
        }
        if !entry.visibility.contains(stage) {
            return Err(format!(
                "{at} is not visible to the {stage:?} stage in the layout"
            ));
        }
    }
    Ok(())
}

impl ComputePipeline {
    pub(crate) fn new(
        device: &Arc<Shared>,
        desc: &wgpu::ComputePipelineDescriptor<'_>,
    ) -> ComputePipeline {
        let label = desc.label.unwrap_or_default().to_string();
        let built = ComputePipeline::build(desc);
        let (program, groups) = match built {
            Ok(v) => (Some(v.0), v.1),
            Err(e) => {
                device.errors.validation(format!(
                    "create_compute_pipeline ({}): {e}",
                    named("compute pipeline", &label)
                ));
                (None, Vec::new())
            }
        };
        ComputePipeline {
            shared: Arc::new(ComputeShared {
                label,
                program,
                groups,
                source: stage_source(desc.module, &desc.compilation_options),
            }),
            device: device.clone(),
        }
    }

    fn build(
        desc: &wgpu::ComputePipelineDescriptor<'_>,
    ) -> Checked<(Arc<Program>, Vec<Arc<LayoutShared>>)> {
        let program = compile_stage(
            desc.module,
            desc.entry_point,
            &desc.compilation_options,
            Stage::Compute,
        )?;
        let groups = match desc.layout {
            None => default_layout(&[(&program, wgpu::ShaderStages::COMPUTE)]),
            Some(l) => {
                let l = l
                    .as_custom::<PipelineLayout>()
                    .ok_or("a pipeline layout of another backend")?;
                if !l.valid {
                    return Err("its pipeline layout is invalid".into());
                }
                check_layout(&program, wgpu::ShaderStages::COMPUTE, &l.groups)?;
                l.groups.clone()
            }
        };
        Ok((Arc::new(program), groups))
    }
}

impl ComputePipelineInterface for ComputePipeline {
    fn get_bind_group_layout(&self, index: u32) -> DispatchBindGroupLayout {
        let what = named("compute pipeline", &self.shared.label);
        let valid = self.shared.program.is_some();
        layout_at(&self.device, &what, valid, &self.shared.groups, index)
    }
}

// ---------------------------------------------------------------------------
// What is not supported yet: always invalid objects.

macro_rules! invalid_objects {
    ($($(#[$doc:meta])* $name:ident: $iface:ident { $($body:tt)* })*) => {$(
        $(#[$doc])*
        #[derive(Debug)]
        pub struct $name;
        impl Invalid for $name {
            fn invalid() -> Self {
                $name
            }
        }
        impl $iface for $name { $($body)* }
    )*};
}

invalid_objects! {
    ExternalTexture: ExternalTextureInterface {
        fn destroy(&self) {}
    }
    RejectedRenderPipeline: RenderPipelineInterface {
        fn get_bind_group_layout(&self, _index: u32) -> DispatchBindGroupLayout {
            DispatchBindGroupLayout::custom(BindGroupLayout::empty())
        }
    }
    Blas: BlasInterface {
        fn prepare_compact_async(&self, callback: BlasCompactCallback) {
            callback(Err(wgpu::BlasAsyncError));
        }
        fn ready_for_compaction(&self) -> bool {
            false
        }
    }
    Tlas: TlasInterface {}
}

/// A cache that keeps nothing (wgsim compiles quickly).
#[derive(Debug)]
pub struct PipelineCache;

impl PipelineCacheInterface for PipelineCache {
    fn get_data(&self) -> Option<Vec<u8>> {
        None
    }
}

/// How many bytes of immediate data `device` takes: none without the
/// `IMMEDIATES` feature.
pub(crate) fn immediate_limit(device: &Shared) -> u32 {
    if device.features.contains(wgpu::Features::IMMEDIATES) {
        device.limits.max_immediate_size
    } else {
        0
    }
}

/// `set_immediates(offset, data)` into a pass's immediate data `state`:
/// WebGPU's rules (offset and size multiples of 4, within the device's
/// `max_immediate_size`).
pub(crate) fn set_immediates(
    state: &mut Vec<u8>,
    offset: u32,
    data: &[u8],
    max: u32,
) -> Result<(), String> {
    let end = offset as u64 + data.len() as u64;
    if !offset.is_multiple_of(4) || !data.len().is_multiple_of(4) {
        return Err(format!(
            "set_immediates({offset}, {} bytes): offset and size must be multiples of 4",
            data.len()
        ));
    }
    if end > u64::from(max) {
        return Err(format!(
            "set_immediates({offset}, {} bytes): beyond the device's max_immediate_size of {max} (request the IMMEDIATES feature and the limit)",
            data.len()
        ));
    }
    if state.len() < end as usize {
        state.resize(end as usize, 0);
    }
    state[offset as usize..end as usize].copy_from_slice(data);
    Ok(())
}
