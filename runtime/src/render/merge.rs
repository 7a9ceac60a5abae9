//! Output merging (WebGPU "Output Merging"): depth/stencil tests and blending.
