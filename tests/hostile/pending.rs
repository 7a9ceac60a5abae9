//! The hostile cases that fail today, with the reason: the suite runs
//! them and prints their failures instead of failing, and fails when one
//! of them passes (remove it from this list then).

/// A size from the input is allocated before it is checked against a
/// limit: the process aborts with `memory allocation of N bytes failed`.
const ALLOC: &str = "allocates before checking the size: abort";
/// Input WebGPU (or the flag's meaning) forbids is accepted.
const ACCEPTED: &str = "invalid value accepted (exit 0)";
/// The error does not name the place (no line, no item, no flag).
const PLACE: &str = "error names no place";
/// A failed run leaves files or directories behind.
const LEFTOVER: &str = "a failed run writes or replaces outputs";
/// Invalid UTF-8 on the debugger's stdin ends the session silently.
const UTF8: &str = "debugger stops silently at invalid UTF-8 on stdin";

/// `(case id, why it fails today)`.
pub const PENDING: &[(&str, &str)] = &[
    ("cb-bench_accuracy_runs_huge", ALLOC),
    ("cb-conform_vertices_huge", ALLOC),
    ("scene-buffer_size_1e12", ALLOC),
    ("scene-file_cube_instances_huge", ALLOC),
    ("scene-instances_4e9", ALLOC),
    ("scene-vertices_4e9", ALLOC),
    ("arg-buffer_empty_file", ACCEPTED),
    ("arg-buffer_unaligned", ACCEPTED),
    ("arg-buffer_zero", ACCEPTED),
    ("arg-uniform_on_storage", ACCEPTED),
    ("scene-scissor_huge", ACCEPTED),
    ("scene-viewport_negative", ACCEPTED),
    ("scene-size_three", ACCEPTED),
    ("wgsl-barrier_nonuniform", ACCEPTED),
    ("cb-bench_accuracy_runs_zero", ACCEPTED),
    ("cb-conform_tolerance_1e400", ACCEPTED),
    ("cb-conform_tolerance_inf", ACCEPTED),
    ("arg-override_inf", PLACE),
    ("wgsl-gen_index_chain_5000", PLACE),
    ("wgsl-huge_array_of_arrays", PLACE),
    ("wgsl-huge_function_array", PLACE),
    ("wgsl-huge_private_array", PLACE),
    ("wgsl-huge_workgroup_array", PLACE),
    ("wgsl-max_u32_array", PLACE),
    ("cb-bench_accuracy_readme_directory", LEFTOVER),
    ("cb-bench_accuracy_readme_missing", LEFTOVER),
    ("cb-bench_accuracy_scene_garbage", LEFTOVER),
    ("cb-bench_accuracy_scene_missing", LEFTOVER),
    ("out-heatmap_dev_full", LEFTOVER),
    ("out-heatmap_parent_missing", LEFTOVER),
    ("out-heatmap_to_directory", LEFTOVER),
    ("out-scene_target_file_is_dir", LEFTOVER),
    ("dbg-binary_garbage", UTF8),
    ("dbg-invalid_utf8_line", UTF8),
];
