//! Shader modules: WGSL parsed and validated by naga when a module is
//! created (with WebGPU's feature rule for `f16`), and the compilation of
//! a pipeline stage's entry point from one.

use crate::error::{named, Checked, Invalid};
use crate::shared::Shared;
use std::sync::Arc;
use wgpu::custom::*;
use wgsim_vm::bytecode::{Program, Stage};

/// Why a shader module is invalid: naga's (or wgsim's) message and where.
#[derive(Debug)]
pub(crate) struct Failure {
    message: String,
    /// 1-based; 0 without a location.
    line: u32,
    column: u32,
}

/// A WGSL module, parsed and validated by naga when it is created;
/// compiled per pipeline (entry point and overrides come with it).
pub struct ShaderModule {
    label: String,
    source: String,
    pub(crate) parsed: Result<Arc<wgsim_compiler::ShaderModule>, Failure>,
}

impl std::fmt::Debug for ShaderModule {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ShaderModule")
            .field("label", &self.label)
            .field("valid", &self.parsed.is_ok())
            .finish_non_exhaustive()
    }
}

impl Invalid for ShaderModule {
    fn invalid() -> Self {
        ShaderModule {
            label: String::new(),
            source: String::new(),
            parsed: Err(Failure {
                message: "the shader module is invalid".into(),
                line: 0,
                column: 0,
            }),
        }
    }
}

/// Why WebGPU refuses `module` on a device with `features`, if it does: a
/// WGSL extension it uses needs a feature the device lacks.
fn missing_feature(
    module: &wgsim_compiler::ShaderModule,
    features: wgpu::Features,
) -> Option<&'static str> {
    if module.uses_f16() && !features.contains(wgpu::Features::SHADER_F16) {
        return Some(
            "the module uses f16 (`enable f16;`), which needs the device's Features::SHADER_F16",
        );
    }
    if module.uses_clip_distances() && !features.contains(wgpu::Features::CLIP_DISTANCES) {
        return Some(
            "the module writes @builtin(clip_distances), which needs the device's Features::CLIP_DISTANCES",
        );
    }
    None
}

impl ShaderModule {
    pub(crate) fn new(device: &Shared, desc: wgpu::ShaderModuleDescriptor<'_>) -> ShaderModule {
        let label = desc.label.unwrap_or_default().to_string();
        let file = if label.is_empty() {
            "shader.wgsl".to_string()
        } else {
            label.clone()
        };
        let source = match desc.source {
            wgpu::ShaderSource::Wgsl(text) => text.into_owned(),
            _ => {
                device.errors.validation(format!(
                    "create_shader_module ({}): only WGSL sources are supported",
                    named("shader module", &label)
                ));
                let mut m = ShaderModule::invalid();
                m.label = label;
                return m;
            }
        };
        // The failure, and the validation error's text (naga's whole
        // diagnostic, with its excerpt).
        let parsed = match wgsim_compiler::ShaderModule::parse(&file, &source) {
            Ok(m) => match missing_feature(&m, device.features) {
                Some(message) => Err((
                    Failure {
                        message: message.into(),
                        line: 0,
                        column: 0,
                    },
                    message.to_string(),
                )),
                None => Ok(Arc::new(m)),
            },
            Err(d) => Err((
                Failure {
                    message: d.message.clone(),
                    line: d.line,
                    column: d.column,
                },
                d.to_string(),
            )),
        };
        let parsed = parsed.map_err(|(failure, text)| {
            device.errors.validation(format!(
                "create_shader_module ({}): {text}",
                named("shader module", &label)
            ));
            failure
        });
        ShaderModule {
            label,
            source,
            parsed,
        }
    }

    pub(crate) fn name(&self) -> String {
        named("shader module", &self.label)
    }

    fn messages(&self) -> Vec<wgpu::CompilationMessage> {
        let Err(d) = &self.parsed else {
            return Vec::new();
        };
        let location = (d.line > 0).then(|| {
            let line_start: usize = self
                .source
                .split_inclusive('\n')
                .take(d.line as usize - 1)
                .map(str::len)
                .sum();
            wgpu::SourceLocation {
                line_number: d.line,
                line_position: d.column,
                offset: (line_start + d.column.saturating_sub(1) as usize) as u32,
                length: 0,
            }
        });
        vec![wgpu::CompilationMessage {
            message: d.message.clone(),
            message_type: wgpu::CompilationMessageType::Error,
            location,
        }]
    }
}

impl ShaderModuleInterface for ShaderModule {
    fn get_compilation_info(&self) -> std::pin::Pin<Box<dyn ShaderCompilationInfoFuture>> {
        Box::pin(std::future::ready(wgpu::CompilationInfo {
            messages: self.messages(),
        }))
    }
}

/// What a pipeline stage was compiled from: its module's label and WGSL
/// and the override constants (what a capture writes).
#[derive(Debug, Clone)]
pub(crate) struct StageSource {
    pub(crate) module: String,
    pub(crate) source: String,
    pub(crate) overrides: Vec<(String, f64)>,
}

/// The source of a stage compiled from `module` with `options`.
pub(crate) fn stage_source(
    module: &wgpu::ShaderModule,
    options: &wgpu::PipelineCompilationOptions<'_>,
) -> Option<StageSource> {
    let m = module.as_custom::<ShaderModule>()?;
    Some(StageSource {
        module: m.label.clone(),
        source: m.source.clone(),
        overrides: options
            .constants
            .iter()
            .map(|(k, v)| (k.to_string(), *v))
            .collect(),
    })
}

/// Compile `module`'s entry point `entry` for `stage` with the pipeline's
/// override constants. Without a name, the module's one entry point of
/// that stage (WebGPU's rule).
pub(crate) fn compile_stage(
    module: &wgpu::ShaderModule,
    entry: Option<&str>,
    options: &wgpu::PipelineCompilationOptions<'_>,
    stage: Stage,
) -> Checked<Program> {
    let module = module
        .as_custom::<ShaderModule>()
        .ok_or("a shader module of another backend")?;
    let parsed = module
        .parsed
        .as_ref()
        .map_err(|_| format!("{} is invalid", module.name()))?;
    let compile_options = wgsim_compiler::CompileOptions {
        overrides: options
            .constants
            .iter()
            .map(|(k, v)| (k.to_string(), *v))
            .collect(),
        ..Default::default()
    };
    let name = match entry {
        Some(e) => e.to_string(),
        None => {
            let names: Vec<String> = parsed
                .entry_points()
                .into_iter()
                .filter(|(_, s)| *s == stage)
                .map(|(n, _)| n)
                .collect();
            match names.as_slice() {
                [one] => one.clone(),
                [] => return Err(format!("{} has no {stage:?} entry point", module.name())),
                _ => {
                    return Err(format!(
                        "{} has {} {stage:?} entry points ({}): name one",
                        module.name(),
                        names.len(),
                        names.join(", ")
                    ))
                }
            }
        }
    };
    let program = wgsim_compiler::compile(parsed, Some(&name), &compile_options)
        .map_err(|d| d.to_string())?;
    if program.stage != stage {
        return Err(format!(
            "`{}` is not a {stage:?} entry point",
            program.entry
        ));
    }
    Ok(program)
}
