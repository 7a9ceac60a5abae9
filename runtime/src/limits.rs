//! The limits checked before anything is allocated: WebGPU's default
//! limits (the `GPUSupportedLimits` every adapter offers, under their
//! WebGPU names) where WebGPU has one, and wgsim's own, for what WebGPU
//! leaves to the implementation's memory (vertex counts, attachment
//! bytes, generated meshes). A request beyond one is an error naming the
//! limit and its value, never an allocation that aborts the process.

use std::fmt;

/// Who sets a limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// One of WebGPU's default limits.
    WebGpu,
    /// wgsim's own bound, where WebGPU has none.
    Wgsim,
}

/// A limit: its name, who sets it, and the largest value allowed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limit {
    pub name: &'static str,
    pub source: Source,
    pub max: u64,
}

impl Limit {
    const fn webgpu(name: &'static str, max: u64) -> Limit {
        Limit {
            name,
            source: Source::WebGpu,
            max,
        }
    }

    const fn wgsim(name: &'static str, max: u64) -> Limit {
        Limit {
            name,
            source: Source::Wgsim,
            max,
        }
    }

    /// `Err` with the message "WHAT is VALUE, beyond LIMIT" when `value`
    /// exceeds the limit.
    pub fn check(&self, what: impl fmt::Display, value: u64) -> Result<(), String> {
        if value > self.max {
            Err(format!("{what} is {value}, beyond {self}"))
        } else {
            Ok(())
        }
    }
}

impl fmt::Display for Limit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.source {
            Source::WebGpu => write!(f, "WebGPU's {} of {}", self.name, self.max),
            Source::Wgsim => write!(f, "wgsim's limit on {} of {}", self.name, self.max),
        }
    }
}

/// `maxBufferSize`: bytes of one buffer.
pub const MAX_BUFFER_SIZE: Limit = Limit::webgpu("maxBufferSize", 268_435_456);
/// `maxStorageBufferBindingSize`: bytes a storage binding sees.
pub const MAX_STORAGE_BUFFER_BINDING_SIZE: Limit =
    Limit::webgpu("maxStorageBufferBindingSize", 134_217_728);
/// `maxUniformBufferBindingSize`: bytes a uniform binding sees.
pub const MAX_UNIFORM_BUFFER_BINDING_SIZE: Limit =
    Limit::webgpu("maxUniformBufferBindingSize", 65_536);
/// `maxImmediateSize`: bytes of immediate data (`var<immediate>`); WebGPU
/// sets no default (the feature is optional), wgsim offers Vulkan's
/// guaranteed push-constant size.
pub const MAX_IMMEDIATE_SIZE: Limit = Limit::webgpu("maxImmediateSize", 128);
/// `maxBindGroups`: group indices are below it.
pub const MAX_BIND_GROUPS: Limit = Limit::webgpu("maxBindGroups", 4);
/// `maxBindingsPerBindGroup`: binding numbers are below it.
pub const MAX_BINDINGS_PER_BIND_GROUP: Limit = Limit::webgpu("maxBindingsPerBindGroup", 1000);
/// `maxTextureDimension1D`: width of 1D textures.
pub const MAX_TEXTURE_DIMENSION_1D: Limit = Limit::webgpu("maxTextureDimension1D", 8192);
/// `maxTextureDimension2D`: width and height of 2D textures, cube faces
/// and render targets.
pub const MAX_TEXTURE_DIMENSION_2D: Limit = Limit::webgpu("maxTextureDimension2D", 8192);
/// `maxTextureDimension3D`: every side of a 3D texture.
pub const MAX_TEXTURE_DIMENSION_3D: Limit = Limit::webgpu("maxTextureDimension3D", 2048);
/// `maxTextureArrayLayers`.
pub const MAX_TEXTURE_ARRAY_LAYERS: Limit = Limit::webgpu("maxTextureArrayLayers", 256);
/// `maxColorAttachments`: colour targets of one render pass.
pub const MAX_COLOR_ATTACHMENTS: Limit = Limit::webgpu("maxColorAttachments", 8);
/// `maxComputeWorkgroupsPerDimension`.
pub const MAX_COMPUTE_WORKGROUPS_PER_DIMENSION: Limit =
    Limit::webgpu("maxComputeWorkgroupsPerDimension", 65_535);
/// `maxComputeWorkgroupSizeX`.
pub const MAX_COMPUTE_WORKGROUP_SIZE_X: Limit = Limit::webgpu("maxComputeWorkgroupSizeX", 256);
/// `maxComputeWorkgroupSizeY`.
pub const MAX_COMPUTE_WORKGROUP_SIZE_Y: Limit = Limit::webgpu("maxComputeWorkgroupSizeY", 256);
/// `maxComputeWorkgroupSizeZ`.
pub const MAX_COMPUTE_WORKGROUP_SIZE_Z: Limit = Limit::webgpu("maxComputeWorkgroupSizeZ", 64);
/// `maxComputeInvocationsPerWorkgroup`.
pub const MAX_COMPUTE_INVOCATIONS_PER_WORKGROUP: Limit =
    Limit::webgpu("maxComputeInvocationsPerWorkgroup", 256);
/// `maxComputeWorkgroupStorageSize`: bytes of workgroup memory.
pub const MAX_COMPUTE_WORKGROUP_STORAGE_SIZE: Limit =
    Limit::webgpu("maxComputeWorkgroupStorageSize", 16_384);

/// Vertex shader invocations of one draw (vertices times instances):
/// each keeps its outputs until the draw's primitives are assembled.
pub const MAX_VERTEX_INVOCATIONS_PER_DRAW: Limit = Limit::wgsim(
    "vertex invocations per draw (vertices x instances)",
    1 << 24,
);
/// Bytes of one render attachment (all its samples).
pub const MAX_ATTACHMENT_BYTES: Limit = Limit::wgsim("bytes of one attachment", 1 << 30);
/// Vertices of one generated mesh (sphere, torus, plane).
pub const MAX_MESH_VERTICES: Limit = Limit::wgsim("vertices of a generated mesh", 1 << 22);
/// Memory of the warps one dispatch or draw creates (each holds its own
/// verified copy of the code, branch counters and registers).
pub const MAX_WARP_BYTES: Limit = Limit::wgsim("bytes of warp state", 1 << 30);
/// Workgroups of one dispatch run under `--check races` (the checker
/// numbers them in 32 bits).
pub const MAX_CHECKED_WORKGROUPS: Limit = Limit::wgsim(
    "workgroups of a dispatch checked for races",
    u32::MAX as u64 - 1,
);

/// `a * b`, saturating: sizes multiplied for a check cannot wrap past it.
pub fn product(factors: &[u64]) -> u64 {
    factors
        .iter()
        .try_fold(1u64, |acc, &n| acc.checked_mul(n))
        .unwrap_or(u64::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_value_beyond_a_limit_names_it() {
        assert!(MAX_BUFFER_SIZE.check("x", 268_435_456).is_ok());
        let e = MAX_BUFFER_SIZE
            .check("buffer `b`'s size", 268_435_457)
            .unwrap_err();
        assert_eq!(
            e,
            "buffer `b`'s size is 268435457, beyond WebGPU's maxBufferSize of 268435456"
        );
        let e = MAX_MESH_VERTICES.check("sphere", u64::MAX).unwrap_err();
        assert!(
            e.contains("wgsim's limit on vertices of a generated mesh"),
            "{e}"
        );
    }

    #[test]
    fn products_saturate_instead_of_wrapping() {
        assert_eq!(product(&[1 << 40, 1 << 40]), u64::MAX);
        assert_eq!(product(&[3, 5, 7]), 105);
        assert_eq!(product(&[]), 1);
    }
}
