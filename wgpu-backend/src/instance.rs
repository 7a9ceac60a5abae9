//! The instance and its one adapter: what the virtual GPU offers.

use crate::device::{Device, Queue};
use crate::Options;
use std::future::ready;
use std::pin::Pin;
use wgpu::custom::{
    AdapterInterface, DispatchAdapter, DispatchDevice, DispatchQueue, DispatchSurface,
    InstanceInterface, RequestAdapterFuture, RequestDeviceFuture,
};

/// The instance: `wgpu::Instance::from_custom(Context)` (see
/// [`crate::instance_with`]).
#[derive(Debug)]
pub struct Context {
    options: Options,
}

impl Context {
    pub(crate) fn new(options: Options) -> Context {
        Context { options }
    }

    fn adapter(&self) -> DispatchAdapter {
        DispatchAdapter::custom(Adapter {
            options: self.options.clone(),
        })
    }
}

impl InstanceInterface for Context {
    fn new(_desc: wgpu::InstanceDescriptor) -> Self
    where
        Self: Sized,
    {
        Context::new(Options::default())
    }

    unsafe fn create_surface(
        &self,
        _target: wgpu::SurfaceTargetUnsafe,
    ) -> Result<DispatchSurface, wgpu::CreateSurfaceError> {
        // Offscreen only. `CreateSurfaceError` has no public constructor
        // but wgpu-core's error: the backend was not enabled.
        Err(wgpu::CreateSurfaceError::from(
            wgpu::wgc::instance::CreateSurfaceError::BackendNotEnabled(wgpu::Backend::Noop),
        ))
    }

    fn request_adapter(
        &self,
        options: &wgpu::RequestAdapterOptions<'_, '_>,
    ) -> Pin<Box<dyn RequestAdapterFuture>> {
        let result = if options.compatible_surface.is_some() {
            Err(wgpu::RequestAdapterError::NotFound {
                active_backends: wgpu::Backends::empty(),
                requested_backends: wgpu::Backends::empty(),
                supported_backends: wgpu::Backends::empty(),
                no_fallback_backends: wgpu::Backends::empty(),
                no_adapter_backends: wgpu::Backends::empty(),
                incompatible_surface_backends: wgpu::Backends::all(),
            })
        } else {
            Ok(self.adapter())
        };
        Box::pin(ready(result))
    }

    fn poll_all_devices(&self, force_wait: bool) -> bool {
        crate::shared::poll_all(force_wait);
        true
    }

    fn wgsl_language_features(&self) -> wgpu::WgslLanguageFeatures {
        wgpu::WgslLanguageFeatures::ReadOnlyAndReadWriteStorageTextures
            | wgpu::WgslLanguageFeatures::Packed4x8IntegerDotProduct
            | wgpu::WgslLanguageFeatures::UnrestrictedPointerParameters
            | wgpu::WgslLanguageFeatures::PointerCompositeAccess
    }

    fn enumerate_adapters(
        &self,
        _backends: wgpu::Backends,
    ) -> Pin<Box<dyn wgpu::custom::EnumerateAdapterFuture>> {
        Box::pin(ready(vec![self.adapter()]))
    }
}

/// The virtual GPU.
#[derive(Debug)]
pub struct Adapter {
    options: Options,
}

/// The optional features wgsim has: indirect draws with a first
/// instance, clearing textures from an encoder, `primitive_index`,
/// immediate data, dual-source blending, `f16` in shaders, clip distances,
/// and subgroups when the warps (the subgroups) have at least 4 lanes.
fn features(options: &Options) -> wgpu::Features {
    let mut f = wgpu::Features::INDIRECT_FIRST_INSTANCE
        | wgpu::Features::CLEAR_TEXTURE
        | wgpu::Features::PRIMITIVE_INDEX
        | wgpu::Features::IMMEDIATES
        | wgpu::Features::DUAL_SOURCE_BLENDING
        | wgpu::Features::SHADER_F16
        | wgpu::Features::CLIP_DISTANCES;
    if options.warp_size >= 4 {
        f |= wgpu::Features::SUBGROUP | wgpu::Features::SUBGROUP_BARRIER;
    }
    f
}

/// WebGPU's default limits: those the runtime checks (`runtime/src/limits.rs`).
fn limits() -> wgpu::Limits {
    wgpu::Limits {
        max_immediate_size: 128,
        ..wgpu::Limits::default()
    }
}

/// What wgsim does with `format`: WebGPU's guaranteed features, less what
/// the runtime cannot do (sample or store a format its texture unit lacks,
/// draw into a format its output merger lacks).
pub(crate) fn format_features(format: wgpu::TextureFormat) -> wgpu::TextureFormatFeatures {
    use wgpu::TextureUsages as U;
    use wgsim_runtime::render::texel_format::{ColorFormat, DepthFormat};
    // The guaranteed format features depend on no feature wgsim offers.
    let mut f = format.guaranteed_format_features(wgpu::Features::empty());
    let sampleable = wgsim_runtime::texture::is_supported(format);
    let drawable = ColorFormat::from_texture_format(format).is_ok()
        || DepthFormat::from_texture_format(format).is_ok();
    if !sampleable {
        f.allowed_usages -= U::TEXTURE_BINDING | U::STORAGE_BINDING;
        f.flags -= wgpu::TextureFormatFeatureFlags::FILTERABLE;
    }
    if !drawable {
        f.allowed_usages -= U::RENDER_ATTACHMENT;
        f.flags -= wgpu::TextureFormatFeatureFlags::MULTISAMPLE_X4
            | wgpu::TextureFormatFeatureFlags::MULTISAMPLE_RESOLVE
            | wgpu::TextureFormatFeatureFlags::BLENDABLE;
    }
    if !(sampleable || drawable) {
        f.allowed_usages = U::empty();
        f.flags = wgpu::TextureFormatFeatureFlags::empty();
    }
    f
}

/// Why `required` cannot be had from `offered` (the first limit beyond).
fn limits_beyond(required: &wgpu::Limits, offered: &wgpu::Limits) -> Option<String> {
    let mut beyond = None;
    required.check_limits_with_fail_fn(offered, true, |name, wanted, allowed| {
        beyond.get_or_insert(format!(
            "limit `{name}` of {wanted} requested, wgsim offers {allowed}"
        ));
    });
    beyond
}

impl AdapterInterface for Adapter {
    fn request_device(
        &self,
        desc: &wgpu::DeviceDescriptor<'_>,
    ) -> Pin<Box<dyn RequestDeviceFuture>> {
        let missing = desc.required_features - features(&self.options);
        let result = if !missing.is_empty() {
            Err(wgpu::RequestDeviceError::from_message(format!(
                "wgsim does not support the features {missing:?}"
            )))
        } else if let Some(why) = limits_beyond(&desc.required_limits, &limits()) {
            Err(wgpu::RequestDeviceError::from_message(why))
        } else {
            let device = Device::new(self.options.clone(), desc.required_features, limits());
            let queue = Queue::new(&device);
            Ok((DispatchDevice::custom(device), DispatchQueue::custom(queue)))
        };
        Box::pin(ready(result))
    }

    fn is_surface_supported(&self, _surface: &DispatchSurface) -> bool {
        false
    }

    fn features(&self) -> wgpu::Features {
        features(&self.options)
    }

    fn limits(&self) -> wgpu::Limits {
        limits()
    }

    fn downlevel_capabilities(&self) -> wgpu::DownlevelCapabilities {
        use wgpu::DownlevelFlags as F;
        wgpu::DownlevelCapabilities {
            flags: F::COMPUTE_SHADERS
                | F::INDIRECT_EXECUTION
                | F::FRAGMENT_WRITABLE_STORAGE
                | F::VERTEX_STORAGE
                | F::INDEPENDENT_BLEND
                | F::MULTISAMPLED_SHADING
                | F::DEPTH_TEXTURE_AND_BUFFER_COPIES
                | F::FULL_DRAW_INDEX_UINT32
                | F::READ_ONLY_DEPTH_STENCIL
                | F::NON_POWER_OF_TWO_MIPMAPPED_TEXTURES
                | F::CUBE_ARRAY_TEXTURES
                | F::COMPARISON_SAMPLERS
                | F::ANISOTROPIC_FILTERING
                | F::BASE_VERTEX
                | F::FRAGMENT_STORAGE
                | F::VIEW_FORMATS,
            limits: wgpu::DownlevelLimits::default(),
            shader_model: wgpu::ShaderModel::Sm5,
        }
    }

    fn get_info(&self) -> wgpu::AdapterInfo {
        crate::shared::info(self.options.warp_size)
    }

    fn get_texture_format_features(
        &self,
        format: wgpu::TextureFormat,
    ) -> wgpu::TextureFormatFeatures {
        format_features(format)
    }

    fn get_presentation_timestamp(&self) -> wgpu::PresentationTimestamp {
        wgpu::PresentationTimestamp::INVALID_TIMESTAMP
    }

    fn cooperative_matrix_properties(&self) -> Vec<wgpu::wgt::CooperativeMatrixProperties> {
        Vec::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_beyond_names_the_limit() {
        let mut wanted = limits();
        assert_eq!(limits_beyond(&wanted, &limits()), None);
        wanted.max_bind_groups = 16;
        let why = limits_beyond(&wanted, &limits()).unwrap();
        assert!(
            why.contains("max_bind_groups") && why.contains("16"),
            "{why}"
        );
    }
}
