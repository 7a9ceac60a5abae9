//! wgsim's WGSL front end: parsing and validation with naga, and lowering
//! of one entry point to wgsim bytecode ([`wgsim_vm::bytecode::Program`]).
//!
//! ```text
//! WGSL --naga parse + validate--> ShaderModule --process_overrides--> naga Module
//!      --lower (inline calls, scalarise, structured masks)--> Program (verified)
//! ```
//!
//! # API boundary
//!
//! [`ShaderModule::parse`] and [`compile`] are the whole interface; the
//! runtime and the CLI see only [`wgsim_vm::bytecode`] types and
//! [`Diagnostic`]s.
//!
//! # Architecture invariants
//!
//! - The compiler never panics on user WGSL: every failure is a
//!   [`Diagnostic`] with file, line, column and an excerpt. Features it does
//!   not implement are `unsupported: <feature>` at the expression or
//!   statement using them.
//! - A returned [`Program`] passes
//!   `Program::verify`; a program that does not is reported as an internal
//!   compiler error, never returned.
//! - The VM never sees naga: lowering is the only place that knows both.

mod diagnostic;
pub mod directives;
mod layout;
mod locate;
mod lower;
pub mod nesting;
mod peephole;
mod regalloc;
mod uniformity;

pub use diagnostic::Diagnostic;
pub use lower::MAX_INSTRUCTIONS;

use std::collections::HashMap;
use wgsim_vm::bytecode::{Program, Stage};

/// A parsed and validated WGSL module.
pub struct ShaderModule {
    file: String,
    source: String,
    module: naga::Module,
    info: naga::valid::ModuleInfo,
}

impl ShaderModule {
    /// Parse and validate `source`; `file` names it in diagnostics.
    ///
    /// Validation accepts every capability naga knows, so that a shader
    /// using a feature wgsim lacks (f16, subgroups, ...) gets an
    /// `unsupported` diagnostic at the place of use rather than a
    /// capability error.
    ///
    /// Expressions nested deeper than [`nesting::MAX_EXPRESSION_DEPTH`]
    /// are refused before naga parses them, and parsing runs on a thread
    /// with a stack sized for that depth, so no input overflows a stack.
    pub fn parse(file: &str, source: &str) -> Result<ShaderModule, Diagnostic> {
        if let Some((span, depth)) = nesting::too_deep(source, nesting::MAX_EXPRESSION_DEPTH) {
            return Err(Diagnostic::at(
                file,
                source,
                span,
                format!(
                    "expression nested too deeply: {depth} levels of operators and brackets \
                     in one statement, more than wgsim's limit of {}; split it with `let`s",
                    nesting::MAX_EXPRESSION_DEPTH
                ),
            ));
        }
        nesting::with_stack(|| Self::parse_here(file, source))
    }

    fn parse_here(file: &str, source: &str) -> Result<ShaderModule, Diagnostic> {
        let module = naga::front::wgsl::parse_str(&directives::for_naga(source)).map_err(|e| {
            let d = Diagnostic::from_parse(file, source, &e);
            if d.line == 0 {
                // Some errors naga finds while lowering have no span: find
                // the statement by parsing truncated copies.
                if let Some(span) = locate::spanless_parse_error(source, e.message()) {
                    return Diagnostic::at(file, source, span, d.message);
                }
            }
            d
        })?;
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .map_err(|e| {
            let d = Diagnostic::from_validation(file, source, &e);
            if d.line == 0 {
                // naga gives layout errors no span: point at a variable
                // of the type named, if there is one.
                if let Some(span) = type_user(&module, &d.message) {
                    return Diagnostic::at(file, source, span, d.message);
                }
            }
            d
        })?;
        if let Some((span, message)) = uniformity::check(source, &module) {
            return Err(Diagnostic::at(file, source, span, message));
        }
        Ok(ShaderModule {
            file: file.to_string(),
            source: source.to_string(),
            module,
            info,
        })
    }

    /// Whether the module uses `f16` (`enable f16;`): WebGPU requires the
    /// device's `shader-f16` feature for it.
    pub fn uses_f16(&self) -> bool {
        self.module.types.iter().any(|(_, t)| {
            t.inner
                .scalar()
                .is_some_and(|s| s.kind == naga::ScalarKind::Float && s.width == 2)
        })
    }

    /// Whether an entry point writes `@builtin(clip_distances)`: WebGPU
    /// requires the device's `clip-distances` feature for it.
    pub fn uses_clip_distances(&self) -> bool {
        let clip = |b: &Option<naga::Binding>| {
            matches!(
                b,
                Some(naga::Binding::BuiltIn(naga::BuiltIn::ClipDistances))
            )
        };
        self.module.entry_points.iter().any(|ep| {
            ep.function.result.as_ref().is_some_and(|r| {
                clip(&r.binding)
                    || match self.module.types[r.ty].inner {
                        naga::TypeInner::Struct { ref members, .. } => {
                            members.iter().any(|m| clip(&m.binding))
                        }
                        _ => false,
                    }
            })
        })
    }

    /// The entry points of a stage wgsim runs (vertex, fragment, compute),
    /// in source order.
    pub fn entry_points(&self) -> Vec<(String, Stage)> {
        self.module
            .entry_points
            .iter()
            .filter_map(|ep| Some((ep.name.clone(), stage(ep.stage)?)))
            .collect()
    }

    /// Every entry point of the module with its stage as WGSL names it
    /// (`"vertex"`, `"fragment"`, `"compute"`, `"task"`, `"mesh"`) and
    /// whether wgsim runs that stage, in source order (what `wgsim check`
    /// lists).
    pub fn all_entry_points(&self) -> Vec<(String, &'static str, bool)> {
        self.module
            .entry_points
            .iter()
            .map(|ep| {
                let name = match ep.stage {
                    naga::ShaderStage::Vertex => "vertex",
                    naga::ShaderStage::Fragment => "fragment",
                    naga::ShaderStage::Compute => "compute",
                    naga::ShaderStage::Task => "task",
                    naga::ShaderStage::Mesh => "mesh",
                    _ => "other",
                };
                (ep.name.clone(), name, stage(ep.stage).is_some())
            })
            .collect()
    }

    /// The `override`s without a default value, each by the key
    /// [`CompileOptions::overrides`] takes (its `@id`, else its name).
    pub fn overrides_without_default(&self) -> Vec<String> {
        self.module
            .overrides
            .iter()
            .filter(|(_, o)| o.init.is_none())
            .filter_map(|(_, o)| match (o.id, &o.name) {
                (Some(id), _) => Some(id.to_string()),
                (None, Some(n)) => Some(n.clone()),
                (None, None) => None,
            })
            .collect()
    }

    pub fn source(&self) -> &str {
        &self.source
    }

    pub fn file(&self) -> &str {
        &self.file
    }

    /// The naga IR.
    pub fn naga(&self) -> &naga::Module {
        &self.module
    }

    /// naga's validation results (expression types, uniformity).
    pub fn naga_info(&self) -> &naga::valid::ModuleInfo {
        &self.info
    }
}

fn stage(stage: naga::ShaderStage) -> Option<Stage> {
    match stage {
        naga::ShaderStage::Vertex => Some(Stage::Vertex),
        naga::ShaderStage::Fragment => Some(Stage::Fragment),
        naga::ShaderStage::Compute => Some(Stage::Compute),
        _ => None,
    }
}

/// Options of [`compile`].
#[derive(Clone, Debug)]
pub struct CompileOptions {
    /// Values of `override` declarations, keyed by name, or by the `@id`
    /// number (as a decimal string) for those that have one.
    pub overrides: HashMap<String, f64>,
    /// Let values whose lifetimes do not overlap share registers (the
    /// default). Off, every value keeps a register of its own: a larger
    /// register file and exactly the same results, to check the allocator.
    pub share_registers: bool,
    /// Emit an [`Op::CheckBounds`](wgsim_vm::bytecode::Op::CheckBounds)
    /// before every dynamic index into an array, vector or matrix
    /// (`--check bounds`). Off (the default), none is emitted: the program
    /// is exactly the one without the check.
    pub check_bounds: bool,
}

impl Default for CompileOptions {
    fn default() -> CompileOptions {
        CompileOptions {
            overrides: HashMap::new(),
            share_registers: true,
            check_bounds: false,
        }
    }
}

/// Compile entry point `entry` of `module` (`None`: its only entry point),
/// on a thread with a stack sized for the deepest expression
/// [`ShaderModule::parse`] accepts.
pub fn compile(
    module: &ShaderModule,
    entry: Option<&str>,
    options: &CompileOptions,
) -> Result<Program, Diagnostic> {
    nesting::with_stack(|| compile_here(module, entry, options))
}

fn compile_here(
    module: &ShaderModule,
    entry: Option<&str>,
    options: &CompileOptions,
) -> Result<Program, Diagnostic> {
    let file = module.file.as_str();
    let no_location = |message: String| Diagnostic::without_location(file, message);
    let list = || {
        module
            .module
            .entry_points
            .iter()
            .map(|ep| format!("`{}` ({:?})", ep.name, ep.stage))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let eps = &module.module.entry_points;
    let ep = match entry {
        Some(name) => eps.iter().find(|ep| ep.name == name).ok_or_else(|| {
            no_location(if eps.is_empty() {
                format!("no entry point named `{name}`: the shader has no entry points")
            } else {
                format!("no entry point named `{name}`; the shader has {}", list())
            })
        })?,
        None => match &eps[..] {
            [ep] => ep,
            [] => return Err(no_location("the shader has no entry point".into())),
            _ => {
                return Err(no_location(format!(
                    "the shader has several entry points, choose one of {}",
                    list()
                )))
            }
        },
    };

    let mut constants = naga::back::PipelineConstants::default();
    for (name, &value) in &options.overrides {
        if !value.is_finite() {
            let span = override_span(module, name);
            return Err(Diagnostic::at(
                file,
                &module.source,
                span,
                format!("override `{name}` = {value}: an override's value must be finite"),
            ));
        }
        if let Some(range) = override_range(module, name).filter(|r| !r.fits(value)) {
            return Err(Diagnostic::at(
                file,
                &module.source,
                override_span(module, name),
                format!(
                    "override `{name}` = {}: does not fit in its type {} ({})",
                    if value.abs() >= 1e16 {
                        format!("{value:e}")
                    } else {
                        value.to_string()
                    },
                    range.ty,
                    range.text
                ),
            ));
        }
        constants.insert(name.clone(), value);
    }
    let (processed, info) = naga::back::pipeline_constants::process_overrides(
        &module.module,
        &module.info,
        Some((ep.stage, &ep.name)),
        &constants,
    )
    .map_err(|e| override_error(module, e))?;
    let index = processed
        .entry_points
        .iter()
        .position(|e| e.name == ep.name && e.stage == ep.stage)
        .ok_or_else(|| {
            no_location("internal compiler error: entry point lost in override processing".into())
        })?;
    let mut program = lower::lower_entry_point(
        &processed,
        &info,
        index,
        file,
        &module.source,
        options.check_bounds,
    )?;
    if options.share_registers {
        regalloc::share_registers(&mut program);
        program.verify().map_err(|e| {
            no_location(format!(
                "internal compiler error: register allocation produced {e}"
            ))
        })?;
    }
    Ok(program)
}

/// The declaration of a variable (global, or local to a function or entry
/// point) whose type is or contains the type `[N]` that `message` names.
fn type_user(module: &naga::Module, message: &str) -> Option<naga::Span> {
    let at = message.find("type [")? + "type [".len();
    let n: usize = message[at..].split(']').next()?.parse().ok()?;
    let contains = |mut ty: naga::Handle<naga::Type>| loop {
        if ty.index() == n {
            return true;
        }
        match module.types[ty].inner {
            naga::TypeInner::Array { base, .. } | naga::TypeInner::BindingArray { base, .. } => {
                ty = base
            }
            naga::TypeInner::Struct { ref members, .. } => {
                break members.iter().any(|m| m.ty.index() == n);
            }
            _ => return false,
        }
    };
    if let Some((h, _)) = module.global_variables.iter().find(|(_, g)| contains(g.ty)) {
        return Some(module.global_variables.get_span(h));
    }
    let functions = module
        .functions
        .iter()
        .map(|(_, f)| f)
        .chain(module.entry_points.iter().map(|ep| &ep.function));
    for f in functions {
        if let Some((h, _)) = f.local_variables.iter().find(|(_, v)| contains(v.ty)) {
            return Some(f.local_variables.get_span(h));
        }
    }
    None
}

/// The declaration of the override named `name` (or with `@id(name)`).
fn override_span(module: &ShaderModule, name: &str) -> naga::Span {
    let overrides = &module.module.overrides;
    overrides
        .iter()
        .find(|(_, o)| {
            o.name.as_deref() == Some(name)
                || o.id.map(|id| id.to_string()).as_deref() == Some(name)
        })
        .map_or(naga::Span::UNDEFINED, |(h, _)| overrides.get_span(h))
}

/// The values an override of a numeric type can take.
struct OverrideRange {
    ty: &'static str,
    min: f64,
    max: f64,
    text: &'static str,
}

impl OverrideRange {
    fn fits(&self, v: f64) -> bool {
        (self.min..=self.max).contains(&v)
    }
}

/// The range of override `name`'s type (`None`: not found, or a type
/// whose values naga checks itself).
fn override_range(module: &ShaderModule, name: &str) -> Option<OverrideRange> {
    let (_, o) = module.module.overrides.iter().find(|(_, o)| {
        o.name.as_deref() == Some(name) || o.id.map(|id| id.to_string()).as_deref() == Some(name)
    })?;
    let naga::TypeInner::Scalar(scalar) = module.module.types[o.ty].inner else {
        return None;
    };
    use naga::ScalarKind as K;
    Some(match (scalar.kind, scalar.width) {
        (K::Uint, 4) => OverrideRange {
            ty: "u32",
            min: 0.0,
            max: u32::MAX as f64,
            text: "0 to 4294967295",
        },
        (K::Sint, 4) => OverrideRange {
            ty: "i32",
            min: i32::MIN as f64,
            max: i32::MAX as f64,
            text: "-2147483648 to 2147483647",
        },
        (K::Float, 4) => OverrideRange {
            ty: "f32",
            min: f32::MIN as f64,
            max: f32::MAX as f64,
            text: "at most 3.4028235e38 in magnitude",
        },
        _ => return None,
    })
}

fn override_error(
    module: &ShaderModule,
    e: naga::back::pipeline_constants::PipelineConstantError,
) -> Diagnostic {
    use naga::back::pipeline_constants::PipelineConstantError as P;
    let (file, source) = (module.file.as_str(), module.source.as_str());
    match e {
        P::MissingValue(name) => {
            let span = override_span(module, &name);
            Diagnostic::at(
                file,
                source,
                span,
                format!("missing value for override `{name}`, which has no default"),
            )
        }
        P::NotFound(name) => Diagnostic::without_location(
            file,
            format!("override `{name}` is not declared in the shader"),
        ),
        P::ValidationError(e) => Diagnostic::from_validation(file, source, &e),
        other => Diagnostic::without_location(file, format!("invalid override value: {other}")),
    }
}
#[cfg(test)]
mod tests {
    #[test]
    fn clip_distance_and_f16_use_is_seen() {
        let src = "enable clip_distances;
struct O { @builtin(position) p: vec4<f32>, @builtin(clip_distances) d: array<f32, 3> }
@vertex fn vs() -> O { var o: O; return o; }";
        let m = crate::ShaderModule::parse("t.wgsl", src).unwrap();
        assert!(m.uses_clip_distances());
        assert!(!m.uses_f16());
        let m = crate::ShaderModule::parse(
            "t.wgsl",
            "enable f16;\n@compute @workgroup_size(1) fn main() { var h = 1.0h; }",
        )
        .unwrap();
        assert!(m.uses_f16());
        assert!(!m.uses_clip_distances());
    }
}
