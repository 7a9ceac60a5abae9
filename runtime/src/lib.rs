//! wgsim's runtime: binds resources, drives the VM through the stages of
//! WebGPU's pipelines: compute dispatch and a first render pipeline.

pub mod check;
pub mod compute;
pub mod debug;
pub mod error;
pub mod filetest;
pub mod limits;
pub mod output;
pub mod progress;
pub mod raster;
pub mod render;
pub mod scene;
pub mod texture;
pub mod watchdog;

pub use error::RuntimeError;
