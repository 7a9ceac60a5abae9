//! The hostile cases that fail today, with the reason: the suite runs
//! them and prints their failures instead of failing, and fails when one
//! of them passes (remove it from this list then).

/// `(case id, why it fails today)`.
pub const PENDING: &[(&str, &str)] = &[];
