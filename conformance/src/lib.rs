//! Conformance of wgsim against a real Vulkan implementation.
//!
//! The reference side runs a WGSL compute shader with wgpu on the Vulkan
//! backend on lavapipe (Mesa's CPU Vulkan driver, Debian's
//! `mesa-vulkan-drivers`), and reads every storage buffer back, so that the
//! tests can compare the bytes with what wgsim's VM computed. Only this crate
//! depends on wgpu; the core crates never build it.
//!
//! The render side ([`render::render_scene`]) draws a loaded wgsim scene
//! the same way and reads its targets back; [`compare`] measures how far
//! wgsim's images are from them.
//!
//! [`conform`] is `wgsim conform` (scenes, shaders and compute buffers
//! compared from the command line) and [`table`] its `--table`, which runs
//! every family of [`families`] and writes the conformance table.
//! [`fuzz`] is `wgsim fuzz diff`: generated programs compared the same way.
//!
//! One device is created per process ([`Lavapipe::get`]) and shared: the
//! first pipeline of each shader pays lavapipe's shader compilation, and
//! Mesa's on-disk shader cache is left on so that later runs are faster.

pub mod buffers;
pub mod compare;
pub mod conform;
pub mod families;
pub mod fuzz;
pub mod render;
pub mod scenes;
pub mod table;

use std::sync::OnceLock;
use wgsim_runtime::compute::le_words as words;

/// ULP distance between two f32 values (shared with the file-test format).
pub use wgsim_runtime::filetest::ulp_distance;

/// How a buffer is bound (`var<storage, read_write>`, `var<storage, read>`,
/// `var<uniform>`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BufferKind {
    Storage,
    ReadOnly,
    Uniform,
}

/// One buffer of a dispatch: `(group, binding, initial contents, kind)`.
pub type BufferSpec = (u32, u32, Vec<u8>, BufferKind);

/// The buffers `specs` describe, as wgsim's dispatch takes them.
pub fn wgsim_buffers(specs: &[BufferSpec]) -> Vec<wgsim_runtime::compute::Buffer> {
    specs
        .iter()
        .map(|(g, b, data, _)| wgsim_runtime::compute::Buffer {
            group: *g,
            binding: *b,
            data: data.clone(),
        })
        .collect()
}

/// wgpu's device on lavapipe, shared by the whole process.
pub struct Lavapipe {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    subgroup_size: Option<u32>,
}

static LAVAPIPE: OnceLock<Result<Lavapipe, String>> = OnceLock::new();

impl Lavapipe {
    /// The process's lavapipe device, created on first use. `Err` says why
    /// there is none (no Vulkan loader, no lavapipe ICD, a non-CPU adapter).
    pub fn get() -> Result<&'static Lavapipe, String> {
        LAVAPIPE
            .get_or_init(Lavapipe::create)
            .as_ref()
            .map_err(Clone::clone)
    }

    /// The device, for programs written against wgpu directly.
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    fn create() -> Result<Lavapipe, String> {
        // Silences the Vulkan device-select layer's harmless warning. Set
        // once, before the instance (and so the Vulkan loader) exists.
        if std::env::var_os("NODEVICE_SELECT").is_none() {
            std::env::set_var("NODEVICE_SELECT", "1");
        }
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::VULKAN;
        let instance = wgpu::Instance::new(desc);
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::VULKAN));
        if adapters.is_empty() {
            return Err(
                "no Vulkan adapter (is `mesa-vulkan-drivers` with `libvulkan1` installed?)"
                    .to_string(),
            );
        }
        let mut seen = Vec::new();
        let mut chosen = None;
        for adapter in adapters {
            let info = adapter.get_info();
            if info.device_type == wgpu::DeviceType::Cpu && info.name.contains("llvmpipe") {
                chosen = Some(adapter);
                break;
            }
            seen.push(format!("{} ({:?})", info.name, info.device_type));
        }
        let Some(adapter) = chosen else {
            return Err(format!(
                "no lavapipe (llvmpipe CPU) Vulkan adapter among: {}",
                seen.join(", ")
            ));
        };
        let info = adapter.get_info();
        // Subgroups run on wgsim's warps of one width: only an adapter with
        // one subgroup size can be compared with them.
        let subgroups = adapter.features().contains(wgpu::Features::SUBGROUP)
            && info.subgroup_min_size == info.subgroup_max_size;
        let subgroup_size = subgroups.then_some(info.subgroup_min_size);
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("wgsim-conformance"),
            // Clamp-to-border samplers, where the adapter has them (the
            // sampling families use them; lavapipe does), and subgroups.
            required_features: adapter.features()
                & (wgpu::Features::ADDRESS_MODE_CLAMP_TO_BORDER
                    | wgpu::Features::SUBGROUP
                    | wgpu::Features::SUBGROUP_BARRIER
                    | wgpu::Features::PRIMITIVE_INDEX
                    | wgpu::Features::DUAL_SOURCE_BLENDING
                    | wgpu::Features::IMMEDIATES
                    | wgpu::Features::SHADER_F16
                    | wgpu::Features::CLIP_DISTANCES),
            // Immediate data up to wgsim's limit, where the adapter has it.
            required_limits: wgpu::Limits {
                max_immediate_size: adapter.limits().max_immediate_size.min(128),
                ..wgpu::Limits::default()
            },
            ..Default::default()
        }))
        .map_err(|e| format!("lavapipe: request_device failed: {e}"))?;
        Ok(Lavapipe {
            device,
            queue,
            info,
            subgroup_size,
        })
    }

    /// The adapter's one subgroup size, if it has subgroups (lavapipe: the
    /// lanes of llvmpipe's vectors, 8 with 256-bit vectors).
    pub fn subgroup_size(&self) -> Option<u32> {
        self.subgroup_size
    }

    /// The adapter's name, driver and driver info (for reports).
    pub fn describe(&self) -> String {
        format!(
            "{} ({}, {})",
            self.info.name, self.info.driver, self.info.driver_info
        )
    }

    /// Run `entry` of `wgsl` over `dispatch` workgroups with `buffers`
    /// bound, and return every buffer's contents afterwards, in the order of
    /// `buffers` (storage buffers read back from the device; uniform buffers
    /// are returned as given, since a shader cannot write them).
    /// `overrides` are pipeline-overridable constants, by name or by `@id`.
    pub fn run_compute(
        &self,
        wgsl: &str,
        entry: &str,
        buffers: &[BufferSpec],
        dispatch: [u32; 3],
    ) -> Result<Vec<Vec<u8>>, String> {
        self.run_compute_with(wgsl, entry, &[], buffers, dispatch)
    }

    /// [`Lavapipe::run_compute`] with pipeline-overridable constants (by
    /// name or by `@id` as a decimal string).
    pub fn run_compute_with(
        &self,
        wgsl: &str,
        entry: &str,
        overrides: &[(&str, f64)],
        buffers: &[BufferSpec],
        dispatch: [u32; 3],
    ) -> Result<Vec<Vec<u8>>, String> {
        let device = &self.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let result = self.encode_and_run(wgsl, entry, overrides, buffers, dispatch);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(format!("wgpu validation error: {e}"));
        }
        result
    }

    fn encode_and_run(
        &self,
        wgsl: &str,
        entry: &str,
        overrides: &[(&str, f64)],
        buffers: &[BufferSpec],
        dispatch: [u32; 3],
    ) -> Result<Vec<Vec<u8>>, String> {
        let device = &self.device;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(entry),
            // naga refuses `enable subgroups;` (see wgsim's compiler).
            source: wgpu::ShaderSource::Wgsl(wgsim_compiler::directives::for_naga(wgsl)),
        });

        // Device buffers, sized up to a multiple of 4 (wgpu's copy
        // alignment); the bindings keep the exact size, so arrayLength sees
        // what wgsim sees.
        let mut gpu = Vec::with_capacity(buffers.len());
        for (group, binding, data, kind) in buffers {
            let size = data.len().max(4).next_multiple_of(4) as u64;
            let usage = match kind {
                BufferKind::Uniform => wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                _ => {
                    wgpu::BufferUsages::STORAGE
                        | wgpu::BufferUsages::COPY_DST
                        | wgpu::BufferUsages::COPY_SRC
                }
            };
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(&format!("@group({group}) @binding({binding})")),
                size,
                usage,
                mapped_at_creation: true,
            });
            buffer
                .get_mapped_range_mut(..)
                .map_err(|e| format!("mapping @group({group}) @binding({binding}): {e:?}"))?
                .slice(..data.len())
                .copy_from_slice(data);
            buffer.unmap();
            gpu.push(buffer);
        }

        // Immediate data is set on the pass, not bound (wgsim's key for it).
        let is_immediate = |b: &BufferSpec| (b.0, b.1) == wgsim_vm::bytecode::IMMEDIATE_DATA;
        let immediates = buffers.iter().find(|b| is_immediate(b)).map(|b| &b.2);
        // One bind group layout per group index up to the highest used.
        let groups = buffers
            .iter()
            .filter(|b| !is_immediate(b))
            .map(|b| b.0 + 1)
            .max()
            .unwrap_or(0);
        let mut layouts = Vec::new();
        let mut bind_groups = Vec::new();
        for g in 0..groups {
            let members: Vec<usize> = (0..buffers.len()).filter(|&i| buffers[i].0 == g).collect();
            let entries: Vec<wgpu::BindGroupLayoutEntry> = members
                .iter()
                .map(|&i| wgpu::BindGroupLayoutEntry {
                    binding: buffers[i].1,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: match buffers[i].3 {
                            BufferKind::Storage => {
                                wgpu::BufferBindingType::Storage { read_only: false }
                            }
                            BufferKind::ReadOnly => {
                                wgpu::BufferBindingType::Storage { read_only: true }
                            }
                            BufferKind::Uniform => wgpu::BufferBindingType::Uniform,
                        },
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                })
                .collect();
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: None,
                entries: &entries,
            });
            let bind_entries: Vec<wgpu::BindGroupEntry> = members
                .iter()
                .map(|&i| wgpu::BindGroupEntry {
                    binding: buffers[i].1,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &gpu[i],
                        offset: 0,
                        size: wgpu::BufferSize::new(buffers[i].2.len().max(4) as u64),
                    }),
                })
                .collect();
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: None,
                layout: &layout,
                entries: &bind_entries,
            });
            layouts.push(layout);
            bind_groups.push(bind_group);
        }
        let layout_refs: Vec<Option<&wgpu::BindGroupLayout>> = layouts.iter().map(Some).collect();
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: None,
            bind_group_layouts: &layout_refs,
            immediate_size: immediates.map_or(0, |d| d.len() as u32),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: overrides,
                zero_initialize_workgroup_memory: true,
            },
            cache: None,
        });

        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor::default());
            pass.set_pipeline(&pipeline);
            for (g, bg) in bind_groups.iter().enumerate() {
                pass.set_bind_group(g as u32, bg, &[]);
            }
            if let Some(data) = immediates {
                pass.set_immediates(0, data);
            }
            pass.dispatch_workgroups(dispatch[0], dispatch[1], dispatch[2]);
        }
        let mut readbacks = Vec::new();
        for (i, b) in buffers.iter().enumerate() {
            if b.3 == BufferKind::Uniform || is_immediate(b) {
                readbacks.push(None);
                continue;
            }
            let size = gpu[i].size();
            let staging = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("readback"),
                size,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            encoder.copy_buffer_to_buffer(&gpu[i], 0, &staging, 0, size);
            readbacks.push(Some(staging));
        }
        self.queue.submit([encoder.finish()]);

        let (tx, rx) = std::sync::mpsc::channel();
        for (i, staging) in readbacks.iter().enumerate() {
            if let Some(s) = staging {
                let tx = tx.clone();
                s.map_async(wgpu::MapMode::Read, .., move |r| {
                    let _ = tx.send((i, r));
                });
            }
        }
        drop(tx);
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| format!("lavapipe: poll failed: {e}"))?;
        for (i, r) in rx.iter() {
            r.map_err(|e| format!("mapping the readback of buffer {i}: {e}"))?;
        }

        let mut out = Vec::with_capacity(buffers.len());
        for (i, (group, binding, data, _)) in buffers.iter().enumerate() {
            match &readbacks[i] {
                None => out.push(data.clone()),
                Some(s) => {
                    let view = s.get_mapped_range(..).map_err(|e| {
                        format!("reading @group({group}) @binding({binding}): {e:?}")
                    })?;
                    out.push(view[..data.len()].to_vec());
                    drop(view);
                    s.unmap();
                }
            }
        }
        Ok(out)
    }
}

/// The process's lavapipe device for a test, or `None` (after saying so
/// loudly on stderr, once) when there is none. With
/// `WGSIM_REQUIRE_LAVAPIPE=1` a missing adapter panics instead, so that a
/// CI machine that should have lavapipe cannot skip silently.
pub fn lavapipe_or_skip() -> Option<&'static Lavapipe> {
    match Lavapipe::get() {
        Ok(l) => Some(l),
        Err(e) => {
            if std::env::var("WGSIM_REQUIRE_LAVAPIPE").is_ok_and(|v| v == "1") {
                panic!("WGSIM_REQUIRE_LAVAPIPE=1 but there is no lavapipe adapter: {e}");
            }
            // Written to the real stderr, not through `eprintln!`, which the
            // test harness captures (and hides) for passing tests; once.
            static SAID: std::sync::Once = std::sync::Once::new();
            SAID.call_once(|| {
                use std::io::Write;
                let bar = "=".repeat(70);
                let _ = writeln!(
                    std::io::stderr(),
                    "\n{bar}\nSKIPPED: no lavapipe adapter ({e})\n\
                     The wgsim-conformance tests did not run. Install \
                     `mesa-vulkan-drivers libvulkan1`,\nor set \
                     WGSIM_REQUIRE_LAVAPIPE=1 to make this a failure.\n{bar}"
                );
            });
            None
        }
    }
}

/// How the elements of a buffer are compared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ElemKind {
    /// Bit-exact.
    U32,
    /// Bit-exact.
    I32,
    /// At most `max_ulp` ULP apart (NaN equals any NaN; +0 and -0 are 0 ULP
    /// apart, as WGSL ignores the sign of zero).
    F32 { max_ulp: u64 },
}

/// The outcome of comparing two buffers element by element.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Comparison {
    /// Elements beyond the tolerance (a length difference counts as one).
    pub mismatches: usize,
    /// The largest ULP distance seen (floats; 0 for integers).
    pub max_ulp: u64,
    /// The first mismatching element: `(index, wgsim, reference)`, shown
    /// in the element's type.
    pub first_mismatch: Option<(usize, String, String)>,
    /// Elements compared.
    pub elements: usize,
}

impl Comparison {
    pub fn is_match(&self) -> bool {
        self.mismatches == 0
    }
}

fn show(word: u32, elem: ElemKind) -> String {
    match elem {
        ElemKind::U32 => format!("{word}"),
        ElemKind::I32 => format!("{}", word as i32),
        ElemKind::F32 { .. } => format!("{:?} (0x{word:08x})", f32::from_bits(word)),
    }
}

/// Compare `wgsim`'s buffer with `reference`'s, as 32-bit little-endian
/// elements of kind `elem`.
pub fn compare_buffers(wgsim: &[u8], reference: &[u8], elem: ElemKind) -> Comparison {
    let a = words(wgsim);
    let b = words(reference);
    let mut c = Comparison {
        elements: a.len().min(b.len()),
        ..Comparison::default()
    };
    for (i, (&x, &y)) in a.iter().zip(&b).enumerate() {
        let ok = match elem {
            ElemKind::U32 | ElemKind::I32 => x == y,
            ElemKind::F32 { max_ulp } => {
                let d = ulp_distance(f32::from_bits(x), f32::from_bits(y));
                if d != u64::MAX {
                    c.max_ulp = c.max_ulp.max(d);
                }
                d <= max_ulp
            }
        };
        if !ok {
            c.mismatches += 1;
            if c.first_mismatch.is_none() {
                c.first_mismatch = Some((i, show(x, elem), show(y, elem)));
            }
        }
    }
    if a.len() != b.len() {
        c.mismatches += 1;
        if c.first_mismatch.is_none() {
            c.first_mismatch = Some((
                c.elements,
                format!("{} elements", a.len()),
                format!("{} elements", b.len()),
            ));
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(v: &[f32]) -> Vec<u8> {
        v.iter().flat_map(|x| x.to_le_bytes()).collect()
    }

    #[test]
    fn ulp_basics() {
        assert_eq!(ulp_distance(1.0, 1.0), 0);
        assert_eq!(ulp_distance(0.0, -0.0), 0);
        assert_eq!(ulp_distance(1.0, f32::from_bits(1.0f32.to_bits() + 3)), 3);
        assert_eq!(ulp_distance(f32::from_bits(1), -f32::from_bits(1)), 2);
        assert_eq!(ulp_distance(f32::NAN, -f32::NAN), 0);
        assert_eq!(ulp_distance(f32::NAN, 1.0), u64::MAX);
    }

    #[test]
    fn compare_floats_and_ints() {
        let c = compare_buffers(
            &f(&[1.0, 2.0]),
            &f(&[1.0, 2.0]),
            ElemKind::F32 { max_ulp: 0 },
        );
        assert!(c.is_match());
        let near = f32::from_bits(2.0f32.to_bits() + 2);
        let c = compare_buffers(
            &f(&[1.0, 2.0]),
            &f(&[1.0, near]),
            ElemKind::F32 { max_ulp: 1 },
        );
        assert_eq!(c.mismatches, 1);
        assert_eq!(c.max_ulp, 2);
        assert_eq!(c.first_mismatch.as_ref().unwrap().0, 1);
        let c = compare_buffers(
            &f(&[f32::NAN]),
            &f(&[f32::NAN]),
            ElemKind::F32 { max_ulp: 0 },
        );
        assert!(c.is_match());
        let c = compare_buffers(&[1, 0, 0, 0], &[2, 0, 0, 0], ElemKind::U32);
        assert_eq!(c.first_mismatch, Some((0, "1".into(), "2".into())));
        let c = compare_buffers(&[0xff; 4], &[0xff; 8], ElemKind::I32);
        assert_eq!(c.mismatches, 1);
        assert_eq!(c.first_mismatch.unwrap().1, "1 elements");
    }
}
