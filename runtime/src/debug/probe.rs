//! Visual debugging: `wgsim render ... --probe EXPR@LINE PATH`.
//!
//! A [`Probe`] runs every fragment warp one instruction at a time (as a
//! [`WarpRunner`], so only probed renders pay for it) and, the first time
//! each fragment's lane is active at an instruction of source line `LINE`,
//! reads the variable path `EXPR` (`n`, `n.z`, `color.rgb`, `a[1]`) in
//! that lane, before the instruction runs: the value a breakpoint on that
//! line would show (the variable of that name the line's function sees
//! there, by the rules of [`super::scope`]). The image holds, per pixel, the value of the last
//! fragment (in draw order) that reached the line:
//!
//! - a scalar is grey (`r = g = b = value`, `a = 1`);
//! - a `vec2` is red and green (`b = 0`, `a = 1`), a `vec3` RGB (`a = 1`),
//!   a `vec4` RGBA;
//! - each channel is clamped to `[0, 1]` (NaN gives 0), integers and bools
//!   convert to their value (`true` is 1);
//! - pixels no fragment reached the line with are transparent black (a
//!   fragment that discarded before the line does not reach it, even as
//!   the helper lane it became).

use super::error::DebugError;
use super::path::Path;
use super::scope;
use super::syntax::parse_path_text;
use super::value::{Ty, TypeTable, Value};
use crate::render::capture::{WarpRun, WarpRunner};
use std::sync::Mutex;
use wgsim_vm::bytecode::{Op, Pc, Program, ScalarKind};
use wgsim_vm::exec::{ExecOptions, Status, Trap, TrapKind, Warp};

/// A probe: what to read, where, and the image it fills.
pub struct Probe {
    path: Path,
    line: u32,
    /// Struct types of each shader source, by file name.
    types: Vec<(String, TypeTable)>,
    size: [u32; 2],
    /// Per pixel, row-major: the RGBA value.
    values: Mutex<Vec<Option<[f32; 4]>>>,
}

/// Split `EXPR@LINE` into the path and the line.
pub fn parse_spec(spec: &str) -> Result<(Path, u32), DebugError> {
    let Some((expr, line)) = spec.rsplit_once('@') else {
        return Err(DebugError(format!(
            "--probe {spec}: expected EXPR@LINE, like `n.z@12`"
        )));
    };
    let line: u32 = line
        .trim()
        .parse()
        .ok()
        .filter(|&l| l > 0)
        .ok_or_else(|| DebugError(format!("--probe {spec}: `{line}` is not a line number")))?;
    let path =
        parse_path_text(expr.trim()).map_err(|e| DebugError(format!("--probe {spec}: {e}")))?;
    Ok((path, line))
}

/// The source line instruction `pc` belongs to (0: none; the `CallEnd`
/// of an inlined call belongs to no line of its own).
fn line_of(program: &Program, pc: Pc) -> u32 {
    match program.code.get(pc as usize) {
        Some(Op::CallEnd) | None => 0,
        Some(_) => program.debug.locs.get(pc as usize).map_or(0, |l| l.line),
    }
}

/// A value as RGBA in `[0, 1]`, or why it cannot be one.
fn to_rgba(v: &Value) -> Result<[f32; 4], String> {
    let channel = |k: ScalarKind, bits: u32| {
        let x = match k {
            ScalarKind::Float | ScalarKind::Half => f32::from_bits(bits),
            ScalarKind::Sint => bits as i32 as f32,
            ScalarKind::Uint => bits as f32,
            ScalarKind::Bool => (bits != 0) as u32 as f32,
        };
        if x.is_nan() {
            0.0
        } else {
            x.clamp(0.0, 1.0)
        }
    };
    match &v.ty {
        Ty::Scalar(k) => {
            let g = channel(*k, v.bits[0]);
            Ok([g, g, g, 1.0])
        }
        Ty::Vector(n, k) if (2..=4).contains(n) => {
            let mut out = [0.0, 0.0, 0.0, 1.0];
            for (o, &b) in out.iter_mut().zip(&v.bits) {
                *o = channel(*k, b);
            }
            Ok(out)
        }
        ty => Err(format!(
            "a probe shows a scalar or a vector, not {ty} (pick a member or a component)"
        )),
    }
}

impl Probe {
    /// A probe of `path` at `line` over an image of `size`; `sources`: the
    /// WGSL files (name and text) of the fragment shaders drawn.
    pub fn new(path: Path, line: u32, sources: &[(String, &str)], size: [u32; 2]) -> Probe {
        Probe {
            path,
            line,
            types: sources
                .iter()
                .map(|(f, s)| (f.clone(), TypeTable::from_source(s)))
                .collect(),
            size,
            values: Mutex::new(vec![None; size[0] as usize * size[1] as usize]),
        }
    }

    fn types(&self, program: &Program) -> Option<&TypeTable> {
        self.types
            .iter()
            .find(|(f, _)| *f == program.debug.file)
            .or(self.types.first())
            .map(|(_, t)| t)
    }

    /// Whether `program` can be probed: `line` has code and the path names
    /// a scalar or vector in scope there. `Ok(())` or the one-line reason.
    pub fn check(&self, program: &Program) -> Result<(), DebugError> {
        let Some(first) =
            (0..program.code.len() as Pc).find(|&pc| line_of(program, pc) == self.line)
        else {
            return Err(DebugError(format!(
                "--probe: line {} of {} has no code in `{}`",
                self.line, program.debug.file, program.entry
            )));
        };
        let function = scope::function_at(&program.code, first);
        let Some(var) = scope::lookup(&program.debug.vars, first, function, &self.path.root) else {
            return Err(DebugError(format!(
                "--probe: no variable `{}` in scope at line {} of `{}`",
                self.path.root, self.line, program.entry
            )));
        };
        let types = self.types(program).cloned().unwrap_or_default();
        let value = Value {
            ty: types.var_type(&var.type_name, &var.components),
            bits: vec![0; var.components.len()],
        };
        let projected = value
            .project(&self.path.steps)
            .map_err(|e| DebugError(format!("--probe {}: {e}", self.path)))?;
        to_rgba(&projected).map_err(|e| DebugError(format!("--probe {}: {e}", self.path)))?;
        Ok(())
    }

    /// The image: RGBA8, row-major, unset pixels transparent black.
    pub fn rgba8(&self) -> Vec<u8> {
        let values = self.values.lock().unwrap_or_else(|e| e.into_inner());
        values
            .iter()
            .flat_map(|v| {
                v.unwrap_or([0.0; 4])
                    .map(|c| (c * 255.0 + 0.5).floor().clamp(0.0, 255.0) as u8)
            })
            .collect()
    }

    /// The value of pixel `(x, y)`, if a fragment reached the line there.
    pub fn value(&self, x: u32, y: u32) -> Option<[f32; 4]> {
        if x >= self.size[0] || y >= self.size[1] {
            return None;
        }
        let values = self.values.lock().unwrap_or_else(|e| e.into_inner());
        values[(y * self.size[0] + x) as usize]
    }

    /// Image width and height.
    pub fn size(&self) -> [u32; 2] {
        self.size
    }

    /// Read the path in `lane` of `warp` (at `pc`) and store it at `pixel`.
    fn record(
        &self,
        program: &Program,
        types: &TypeTable,
        warp: &Warp,
        lane: usize,
        pixel: [u32; 2],
    ) {
        let function = scope::function_of(warp.frames());
        let Some(var) = scope::lookup(&program.debug.vars, warp.pc(), function, &self.path.root)
        else {
            return;
        };
        let value = Value {
            ty: types.var_type(&var.type_name, &var.components),
            bits: (0..var.components.len() as u32)
                .map(|i| warp.reg(var.first.offset(i))[lane])
                .collect(),
        };
        let Ok(rgba) = value
            .project(&self.path.steps)
            .and_then(|v| to_rgba(&v).map_err(super::value::ValueError))
        else {
            return;
        };
        let [x, y] = pixel;
        if x < self.size[0] && y < self.size[1] {
            let mut values = self.values.lock().unwrap_or_else(|e| e.into_inner());
            values[(y * self.size[0] + x) as usize] = Some(rgba);
        }
    }
}

impl WarpRunner for Probe {
    fn run(&self, warp: &mut Warp, run: &WarpRun) -> Result<(), Trap> {
        let program = run.program;
        let types = self.types(program).filter(|_| self.check(program).is_ok());
        let Some(types) = types else {
            while warp.run_with(program, run.memories, run.textures, run.exec)? != Status::Done {}
            return Ok(());
        };
        let step = ExecOptions {
            step_limit: Some(1),
            ..run.exec.clone()
        };
        let mut pending = run
            .pixels
            .iter()
            .enumerate()
            .filter(|(_, p)| p.is_some())
            .fold(0u64, |m, (l, _)| m | 1 << l);
        let mut issued = 0u64;
        loop {
            let pc = warp.pc();
            if pending != 0 && line_of(program, pc) == self.line {
                // Lanes demoted to helpers by `discard` no longer count.
                let hit = warp.exec_mask() & !warp.helpers() & pending;
                let mut bits = hit;
                while bits != 0 {
                    let lane = bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    if let Some(Some(pixel)) = run.pixels.get(lane) {
                        self.record(program, types, warp, lane, *pixel);
                    }
                }
                pending &= !hit;
            }
            if warp.run_with(program, run.memories, run.textures, &step)? == Status::Done {
                return Ok(());
            }
            issued += 1;
            if issued > run.exec.budget {
                return Err(Trap {
                    pc: warp.pc(),
                    kind: TrapKind::BudgetExceeded {
                        budget: run.exec.budget,
                    },
                    lane: None,
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_name_a_path_and_a_line() {
        let (path, line) = parse_spec("color.rgb@12").unwrap();
        assert_eq!((path.to_string(), line), ("color.rgb".to_string(), 12));
        assert_eq!(
            parse_spec("n").unwrap_err().0,
            "--probe n: expected EXPR@LINE, like `n.z@12`"
        );
        assert_eq!(
            parse_spec("n@x").unwrap_err().0,
            "--probe n@x: `x` is not a line number"
        );
        assert!(parse_spec("n +@3").is_err());
    }

    #[test]
    fn values_map_to_grey_rg_rgb_and_rgba_clamped() {
        let f = |x: f32| x.to_bits();
        let v = |ty: Ty, bits: Vec<u32>| Value { ty, bits };
        assert_eq!(
            to_rgba(&v(Ty::Scalar(ScalarKind::Float), vec![f(0.25)])),
            Ok([0.25, 0.25, 0.25, 1.0])
        );
        assert_eq!(
            to_rgba(&v(Ty::Vector(2, ScalarKind::Float), vec![f(2.0), f(-1.0)])),
            Ok([1.0, 0.0, 0.0, 1.0])
        );
        assert_eq!(
            to_rgba(&v(
                Ty::Vector(3, ScalarKind::Float),
                vec![f(f32::NAN), f(0.5), f(1.0)]
            )),
            Ok([0.0, 0.5, 1.0, 1.0])
        );
        assert_eq!(
            to_rgba(&v(Ty::Vector(4, ScalarKind::Uint), vec![0, 1, 7, 0])),
            Ok([0.0, 1.0, 1.0, 0.0])
        );
        assert_eq!(
            to_rgba(&v(Ty::Scalar(ScalarKind::Bool), vec![1])),
            Ok([1.0, 1.0, 1.0, 1.0])
        );
        assert!(to_rgba(&v(
            Ty::Matrix {
                columns: 2,
                rows: 2
            },
            vec![0; 4]
        ))
        .is_err());
    }
}
