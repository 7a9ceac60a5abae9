//! wgsim's runtime: binds resources, drives the VM through the stages of
//! WebGPU's pipelines. Today: compute dispatch.

pub mod compute;
pub mod error;
pub mod raster;

pub use error::RuntimeError;
