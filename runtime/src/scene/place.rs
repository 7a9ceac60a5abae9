//! Where a scene file's mistakes are reported ([`Place`]), and what
//! every part of loading shares: reading a WGSL module once per scene,
//! listing the names a dangling reference could have meant.

use super::file::{self, Spanned};
use crate::error::RuntimeError;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use wgsim_compiler::ShaderModule;

/// Errors at a place of the scene file.
pub(super) struct Place<'a> {
    pub(super) file: &'a str,
    pub(super) text: &'a str,
}

impl Place<'_> {
    pub(super) fn at<T>(&self, spanned: &Spanned<T>, message: impl Into<String>) -> RuntimeError {
        let (line, column) = file::line_col(self.text, spanned.span().start);
        RuntimeError::Scene {
            file: self.file.to_string(),
            line,
            column,
            message: message.into(),
        }
    }

    /// At byte offset `span.start` of the file.
    pub(super) fn span(
        &self,
        span: std::ops::Range<usize>,
        message: impl Into<String>,
    ) -> RuntimeError {
        let (line, column) = file::line_col(self.text, span.start);
        RuntimeError::Scene {
            file: self.file.to_string(),
            line,
            column,
            message: message.into(),
        }
    }

    pub(super) fn whole(&self, message: impl Into<String>) -> RuntimeError {
        RuntimeError::Scene {
            file: self.file.to_string(),
            line: 0,
            column: 0,
            message: message.into(),
        }
    }
}

/// The WGSL file `shader` names (relative to `dir`), parsed once per
/// scene: its path and module.
pub(super) fn load_module<'m>(
    place: &Place,
    dir: &Path,
    modules: &'m mut BTreeMap<PathBuf, ShaderModule>,
    shader: &Spanned<String>,
) -> Result<(PathBuf, &'m ShaderModule), RuntimeError> {
    let shader_path = dir.join(shader.get_ref());
    if !modules.contains_key(&shader_path) {
        let source = std::fs::read_to_string(&shader_path).map_err(|e| {
            place.at(
                shader,
                format!("cannot read {}: {e}", shader_path.display()),
            )
        })?;
        let module = ShaderModule::parse(&shader_path.display().to_string(), &source)
            .map_err(|diag| place.at(shader, diag.to_string()))?;
        modules.insert(shader_path.clone(), module);
    }
    let module = &modules[&shader_path];
    Ok((shader_path, module))
}

pub(super) fn names<T>(map: &BTreeMap<String, T>) -> String {
    if map.is_empty() {
        "none declared".into()
    } else {
        map.keys().cloned().collect::<Vec<_>>().join(", ")
    }
}
