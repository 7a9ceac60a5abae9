//! The hostile cases that fail today, with the reason: the suite runs
//! them and prints their failures instead of failing, and fails when one
//! of them passes (remove it from this list then).

/// naga reports an invalid access found while lowering without a span.
const NAGA_SPAN: &str = "naga's error for the invalid index chain has no span";

/// `(case id, why it fails today)`.
pub const PENDING: &[(&str, &str)] = &[("wgsl-gen_index_chain_5000", NAGA_SPAN)];
