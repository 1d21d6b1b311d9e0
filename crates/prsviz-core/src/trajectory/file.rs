//! Trajectory files (TOML): a name, a duration and one expression, constant or keyframe table for
//! each of α, β and z.

use std::path::Path;

use serde::Deserialize;
use toml::Spanned;

use super::expr::{Expr, Jet};
use super::keyframes::{Interpolation, Keyframes};
use super::{Trajectory, TrajectorySample};
use crate::human::Num;
use crate::model::Pose;
use crate::toml_source::{Exactly, Source, SourceError};

/// One coordinate of a trajectory file.
#[derive(Clone, Debug, PartialEq)]
pub enum Coordinate {
    Constant(f64),
    Expression(Expr),
    Keyframes(Keyframes),
}

impl Coordinate {
    pub fn eval(&self, t: f64) -> Jet {
        match self {
            Coordinate::Constant(v) => Jet::constant(*v),
            Coordinate::Expression(e) => e.eval(t),
            Coordinate::Keyframes(k) => k.eval(t),
        }
    }
}

/// A loaded trajectory file.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryFile {
    pub name: String,
    pub description: String,
    pub duration_secs: f64,
    /// Hint for `export`: rows to write when `--samples` is not given.
    pub samples: Option<u64>,
    /// Hint for `render`: frames per second of animation.
    pub fps: Option<f64>,
    pub alpha: Coordinate,
    pub beta: Coordinate,
    pub z: Coordinate,
}

impl Trajectory for TrajectoryFile {
    fn name(&self) -> &str {
        &self.name
    }
    fn description(&self) -> &str {
        &self.description
    }
    fn duration_secs(&self) -> f64 {
        self.duration_secs
    }
    fn sample(&self, t_secs: f64) -> TrajectorySample {
        let (a, b, z) = (
            self.alpha.eval(t_secs),
            self.beta.eval(t_secs),
            self.z.eval(t_secs),
        );
        TrajectorySample {
            t_secs,
            pose: Pose::new(a.value, b.value, z.value),
            q_dot: nalgebra::Vector3::new(a.d1, b.d1, z.d1),
            q_ddot: nalgebra::Vector3::new(a.d2, b.d2, z.d2),
        }
    }
    fn samples_hint(&self) -> Option<u64> {
        self.samples
    }
}

/// The highest `fps` a file may ask for.
pub const MAX_FPS: f64 = 1000.0;

/// Why a trajectory file was refused.
pub type TrajectoryFileError = SourceError;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    name: Option<String>,
    description: Option<String>,
    duration: Spanned<f64>,
    samples: Option<Spanned<i64>>,
    fps: Option<Spanned<f64>>,
    alpha: Spanned<toml::Value>,
    beta: Spanned<toml::Value>,
    z: Spanned<toml::Value>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawKeyframes {
    interpolation: Interpolation,
    /// `[[t, value], ...]` with t in seconds.
    keyframes: Vec<Exactly<f64, 2>>,
    /// `rad` (default) or `deg`: the unit of the values (α and β only).
    unit: Option<String>,
}

impl TrajectoryFile {
    pub fn from_file(path: &Path) -> Result<Self, TrajectoryFileError> {
        let text = crate::toml_source::read(path, "trajectory file")?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Parses and validates TOML text; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, TrajectoryFileError> {
        let raw: RawFile = crate::toml_source::parse(text, origin)?;
        let source = Source { text, origin };
        let invalid = |field: &str, span: std::ops::Range<usize>, message: String| {
            source.invalid(field, span, message)
        };
        let duration = *raw.duration.get_ref();
        if !(duration.is_finite() && duration > 0.0) {
            return Err(invalid(
                "duration",
                raw.duration.span(),
                format!(
                    "must be a positive number of seconds, got {}",
                    Num(duration)
                ),
            ));
        }
        let samples = match &raw.samples {
            Some(s) if !(1..=crate::limits::MAX_EXPORT_ROWS as i64).contains(s.get_ref()) => {
                return Err(invalid(
                    "samples",
                    s.span(),
                    format!(
                        "must be 1 to {}, got {}",
                        crate::limits::MAX_EXPORT_ROWS,
                        s.get_ref()
                    ),
                ));
            }
            Some(s) => Some(*s.get_ref() as u64),
            None => None,
        };
        let fps = match &raw.fps {
            Some(f) if !(*f.get_ref() > 0.0 && *f.get_ref() <= MAX_FPS) => {
                return Err(invalid(
                    "fps",
                    f.span(),
                    format!(
                        "must be positive and at most {MAX_FPS}, got {}",
                        Num(*f.get_ref())
                    ),
                ));
            }
            Some(f) => Some(*f.get_ref()),
            None => None,
        };
        let coordinate = |field: &str, raw: &Spanned<toml::Value>, angle: bool| {
            let fail = |message: String| invalid(field, raw.span(), message);
            match raw.get_ref() {
                toml::Value::Integer(i) => Ok(Coordinate::Constant(*i as f64)),
                toml::Value::Float(v) if v.is_finite() => Ok(Coordinate::Constant(*v)),
                toml::Value::Float(v) => Err(fail(format!("must be finite, got {}", Num(*v)))),
                toml::Value::String(s) => Expr::parse(s)
                    .map(Coordinate::Expression)
                    .map_err(|e| fail(format!("expression error {e}\n{}", e.pointer(s)))),
                toml::Value::Table(table) => {
                    let k: RawKeyframes = table
                        .clone()
                        .try_into()
                        .map_err(|e: toml::de::Error| fail(e.message().trim().to_owned()))?;
                    let scale = match (k.unit.as_deref(), angle) {
                        (None | Some("rad"), _) => 1.0,
                        (Some("deg"), true) => std::f64::consts::PI / 180.0,
                        (Some("deg"), false) => {
                            return Err(fail("`unit = \"deg\"` applies to α and β only".into()));
                        }
                        (Some(u), _) => {
                            return Err(fail(format!("unknown unit `{u}` (use `rad` or `deg`)")));
                        }
                    };
                    let points: Vec<(f64, f64)> = k
                        .keyframes
                        .iter()
                        .map(|Exactly([t, v])| (*t, v * scale))
                        .collect();
                    Keyframes::new(&points, k.interpolation)
                        .map(Coordinate::Keyframes)
                        .map_err(|e| fail(e.to_string()))
                }
                other => Err(fail(format!(
                    "expected a number, an expression in t as a string, or a keyframe table \
                     {{ interpolation = \"cubic\", keyframes = [[t, value], ...] }}, got {}",
                    other.type_str()
                ))),
            }
        };
        Ok(Self {
            name: raw.name.unwrap_or_else(|| {
                Path::new(origin)
                    .file_stem()
                    .map_or_else(|| origin.to_owned(), |s| s.to_string_lossy().into_owned())
            }),
            description: raw.description.unwrap_or_default(),
            duration_secs: duration,
            samples,
            fps,
            alpha: coordinate("alpha", &raw.alpha, true)?,
            beta: coordinate("beta", &raw.beta, true)?,
            z: coordinate("z", &raw.z, false)?,
        })
    }
}
