//! The hostile cases that fail today, with the reason: the suite runs
//! them and prints their failures instead of failing, and fails when one
//! of them passes (remove it from this list then).

/// naga's uniformity analysis does not report a `workgroupBarrier` in
/// non-uniform control flow, which WGSL makes an error.
const NAGA_UNIFORMITY: &str = "naga accepts a barrier in non-uniform control flow";
/// naga reports an invalid access found while lowering without a span.
const NAGA_SPAN: &str = "naga's error for the invalid index chain has no span";

/// `(case id, why it fails today)`.
pub const PENDING: &[(&str, &str)] = &[
    ("wgsl-barrier_nonuniform", NAGA_UNIFORMITY),
    ("wgsl-gen_index_chain_5000", NAGA_SPAN),
];
