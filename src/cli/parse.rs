//! Value parsers: every number on the command line is parsed and checked here (finite, in
//! range), so a command never starts with an argument it cannot use. Each returns a message that
//! quotes the value and says what was expected; clap adds the argument's name.

use prsviz_core::choice::Choice;
use prsviz_core::limits::{self, physical};
use prsviz_core::sweep::Axis;

/// An angle: radians, or degrees with a `deg` suffix; finite.
pub fn angle(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let (number, degrees) = match t.strip_suffix("deg") {
        Some(n) => (n.trim(), true),
        None => (t.strip_suffix("rad").unwrap_or(t).trim(), false),
    };
    let v: f64 = number
        .parse()
        .map_err(|_| format!("`{s}` is not an angle (radians, or degrees as `10deg`)"))?;
    if !v.is_finite() {
        return Err(format!("`{s}` is not a finite angle"));
    }
    let rad = if degrees { v.to_radians() } else { v };
    if rad.abs() > physical::MAX_ANGLE_RAD {
        return Err(format!(
            "`{s}`: an angle must be within one turn, ±360° (±2π rad)"
        ));
    }
    Ok(rad)
}

/// A length in metres (an optional `m` suffix); finite.
pub fn length(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let v: f64 = t
        .strip_suffix('m')
        .unwrap_or(t)
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a length in metres"))?;
    if !v.is_finite() {
        return Err(format!("`{s}` is not a finite length"));
    }
    if v.abs() > physical::MAX_LENGTH_M {
        return Err(format!(
            "`{s}`: a length must be within ±{} m",
            physical::MAX_LENGTH_M
        ));
    }
    Ok(v)
}

/// A slider travel in metres, or with `mm`; finite and not zero (a step).
pub fn travel(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let v = match t.strip_suffix("mm") {
        Some(mm) => mm.trim().parse::<f64>().map(|v| v * 1e-3),
        None => t.strip_suffix('m').unwrap_or(t).trim().parse::<f64>(),
    }
    .map_err(|_| format!("`{s}` is not a travel (metres, or with `mm`)"))?;
    if !v.is_finite() || v == 0.0 {
        return Err(format!("`{s}`: the step must be finite and not zero"));
    }
    if v.abs() > physical::MAX_LENGTH_M {
        return Err(format!(
            "`{s}`: a length must be within ±{} m",
            physical::MAX_LENGTH_M
        ));
    }
    Ok(v)
}

fn finite_f32(s: &str, what: &str) -> Result<f32, String> {
    let v: f32 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not {what}"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("`{s}` is not a finite number"))
    }
}

/// A camera azimuth in degrees: any finite number.
pub fn azimuth_deg(s: &str) -> Result<f32, String> {
    finite_f32(s, "an angle in degrees")
}

/// A camera elevation in degrees, −89 to 89 (straight up or down has no horizon to orient by).
pub fn elevation_deg(s: &str) -> Result<f32, String> {
    let v = finite_f32(s, "an angle in degrees")?;
    if (-89.0..=89.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "`{s}`: the elevation must be between -89 and 89 degrees"
        ))
    }
}

/// A camera distance in metres: positive, at most 1000.
pub fn distance_m(s: &str) -> Result<f32, String> {
    let v = finite_f32(s, "a distance in metres")?;
    if v > 0.0 && v <= 1000.0 {
        Ok(v)
    } else {
        Err(format!(
            "`{s}`: the distance must be positive and at most 1000 m"
        ))
    }
}

/// How long the window stays open (s): positive, at most [`physical::MAX_WALL_SECS`].
pub fn wall_seconds(s: &str) -> Result<f64, String> {
    let v = seconds(s)?;
    limits::within("the time", v, 0.0, physical::MAX_WALL_SECS, "s")
        .map_err(|e| format!("`{s}`: {e}"))
}

/// An integrator time step (s), within [`physical::TIMESTEP_RANGE_S`].
pub fn timestep(s: &str) -> Result<f64, String> {
    let v = seconds(s)?;
    let (lo, hi) = physical::TIMESTEP_RANGE_S;
    limits::within("the time step", v, lo, hi, "s").map_err(|e| format!("`{s}`: {e}"))
}

/// A set-point's rise time (s, or with `s` or `ms`): not negative, at most the crosstalk
/// run's longest (10 s).
pub fn rise_time(s: &str) -> Result<f64, String> {
    let v = prsviz_core::simulate::time_secs(s)?;
    let max = prsviz_core::crosstalk::CrosstalkSettings::default().max_duration_secs;
    limits::within("the rise time", v, 0.0, max, "s").map_err(|e| format!("`{s}`: {e}"))
}

/// Seconds: positive and finite.
pub fn seconds(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number of seconds"))?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("`{s}`: must be a positive number of seconds"))
    }
}

/// A time on a run's clock (s): any finite number, zero and negative included.
pub fn time(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number of seconds"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("`{s}`: must be a finite number of seconds"))
    }
}

fn side(s: &str, text: &str) -> Result<u32, String> {
    let v: u32 = text
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a size in pixels"))?;
    let (lo, hi) = (limits::MIN_IMAGE_SIDE, limits::MAX_IMAGE_SIDE);
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(format!("`{s}`: each side must be {lo} to {hi} pixels"))
    }
}

/// `WxH` in pixels, each side 16 to 8192.
pub fn size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X', '×'])
        .ok_or_else(|| format!("`{s}` is not a size WIDTHxHEIGHT such as 1280x720"))?;
    Ok((side(s, w)?, side(s, h)?))
}

/// A width in pixels, 16 to 8192.
pub fn width(s: &str) -> Result<u32, String> {
    side(s, s)
}

/// `X,Y,Z` in metres, each finite.
pub fn point(s: &str) -> Result<[f32; 3], String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("`{s}` is not a point X,Y,Z"))?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok([*x, *y, *z]),
        [_, _, _] => Err(format!("`{s}`: every coordinate must be finite")),
        _ => Err(format!("`{s}` is not a point X,Y,Z")),
    }
}

/// `MIN:MAX` with finite MIN < MAX.
pub fn range(s: &str) -> Result<(f64, f64), String> {
    let bad = || format!("`{s}` is not a range MIN:MAX");
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let a: f64 = a.trim().parse().map_err(|_| bad())?;
    let b: f64 = b.trim().parse().map_err(|_| bad())?;
    if !(a.is_finite() && b.is_finite()) {
        return Err(format!("`{s}`: MIN and MAX must be finite"));
    }
    if a >= b {
        return Err(format!("`{s}`: MIN must be below MAX"));
    }
    if !(b - a).is_finite() {
        return Err(format!("`{s}`: MAX − MIN overflows"));
    }
    Ok((a, b))
}

/// The ICI values a colour map spans, `MIN:MAX` within the index's own range 0 to 1
/// (ICI = 1 − e^(−δ)).
pub fn ici_range(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = range(s)?;
    prsviz_render::IciColormap::checked(a, b).map_err(|e| format!("`{s}`: {e}"))?;
    Ok((a, b))
}

/// `NAME=START:STOP:COUNT` (or `NAME=VALUE`): a field of a mechanism file by its TOML path and
/// the values a design sweep gives it.
pub fn vary(s: &str) -> Result<prsviz_core::design::Vary, String> {
    let (name, spec) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}` is not NAME=START:STOP:COUNT"))?;
    let name = name.trim();
    let field = prsviz_core::design::DesignField::parse(name)?;
    let values = axis(spec.trim(), |v| {
        let x: f64 = v
            .trim()
            .parse()
            .map_err(|_| format!("`{v}` is not a number"))?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(format!("`{v}` must be finite"))
        }
    })
    .map_err(|e| format!("{name}: {e}"))?;
    Ok(prsviz_core::design::Vary {
        path: name.to_owned(),
        field,
        values,
    })
}

/// `NAME=MIN:MAX`: a field of a mechanism file and the range the optimiser searches.
pub fn bound(s: &str) -> Result<prsviz_core::design::optimise::Bound, String> {
    let (name, spec) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}` is not NAME=MIN:MAX"))?;
    let name = name.trim();
    let field = prsviz_core::design::DesignField::parse(name)?;
    let (min, max) = range(spec.trim()).map_err(|e| format!("{name}: {e}"))?;
    Ok(prsviz_core::design::optimise::Bound {
        path: name.to_owned(),
        field,
        min,
        max,
    })
}

/// A global index's name.
pub fn index(s: &str) -> Result<String, String> {
    prsviz_core::design::optimise::index_name(s.trim())
}

/// `INDEX>=VALUE` or `INDEX<=VALUE`.
pub fn requirement(s: &str) -> Result<prsviz_core::design::optimise::Requirement, String> {
    let (name, at_least, value) = if let Some((n, v)) = s.split_once(">=") {
        (n, true, v)
    } else if let Some((n, v)) = s.split_once("<=") {
        (n, false, v)
    } else {
        return Err(format!("`{s}` is not INDEX>=VALUE or INDEX<=VALUE"));
    };
    let index = index(name)?;
    let value: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: `{}` is not a number", value.trim()))?;
    if !value.is_finite() {
        return Err(format!("`{s}`: the value must be finite"));
    }
    Ok(prsviz_core::design::optimise::Requirement {
        index,
        at_least,
        value,
    })
}

/// A grid axis `VALUE` or `START:STOP:COUNT` (both ends included), each value parsed by `value`;
/// COUNT at most [`limits::MAX_AXIS_COUNT`].
pub fn axis(spec: &str, value: fn(&str) -> Result<f64, String>) -> Result<Axis, String> {
    let parts: Vec<&str> = spec.split(':').collect();
    let bad = |why: String| format!("`{spec}`: {why}");
    match parts.as_slice() {
        // A single value's own message quotes it already.
        [v] => Ok(Axis::single(value(v)?)),
        [a, b, n] => {
            let count: u64 = n
                .trim()
                .parse()
                .map_err(|_| bad(format!("COUNT `{n}` is not a whole number")))?;
            if count == 0 {
                return Err(bad("COUNT must be at least 1".into()));
            }
            limits::check("COUNT", count, limits::MAX_AXIS_COUNT)
                .map_err(|e| bad(e.to_string()))?;
            let start = value(a).map_err(bad)?;
            let stop = value(b).map_err(bad)?;
            if !(stop - start).is_finite() {
                return Err(bad(
                    "STOP − START overflows: the grid's values would not be finite".into(),
                ));
            }
            if count == 1 && start != stop {
                return Err(bad("COUNT 1 needs START = STOP".into()));
            }
            Ok(Axis {
                start,
                stop,
                count: count as usize,
            })
        }
        _ => Err(bad("expected a value or START:STOP:COUNT".into())),
    }
}

/// An α or β axis.
pub fn angle_axis(spec: &str) -> Result<Axis, String> {
    axis(spec, angle)
}

/// A z axis.
pub fn length_axis(spec: &str) -> Result<Axis, String> {
    axis(spec, length)
}

fn non_negative(s: &str, what: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number ({what})"))?;
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("`{s}`: {what} must be finite and not negative"))
    }
}

/// A per-slider gain: one value for all three, or `K1,K2,K3`; finite, not negative (its upper
/// bound is the library's, [`prsviz_core::simulate::plan::check_gains`]).
pub fn per_leg(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').collect();
    match parts.as_slice() {
        [one] => Ok([non_negative(one, "a gain")?; 3]),
        [a, b, c] => Ok([
            non_negative(a, "a gain")?,
            non_negative(b, "a gain")?,
            non_negative(c, "a gain")?,
        ]),
        _ => Err(format!(
            "`{s}`: give one value for every slider or three, `K1,K2,K3`"
        )),
    }
}

/// An actuator stiffness (N/m): one positive value or three, `K1,K2,K3`.
pub fn stiffness(s: &str) -> Result<[f64; 3], String> {
    let k = per_leg(s)?;
    if k.iter()
        .all(|k| *k > 0.0 && *k <= physical::MAX_STIFFNESS_N_PER_M)
    {
        Ok(k)
    } else {
        Err(format!(
            "`{s}`: every stiffness must be positive and at most {:e} N/m",
            physical::MAX_STIFFNESS_N_PER_M
        ))
    }
}

/// A set-point step, `LEG=DH@T` (e.g. `1=0.002@0.1`, `2=-1mm@0.05`): the library's
/// [`prsviz_core::simulate::SetpointStep`]'s own syntax, which Python takes too.
pub fn setpoint_step(s: &str) -> Result<prsviz_core::simulate::SetpointStep, String> {
    s.parse()
}

/// A wrench on the platform, `FX,FY,FZ,MX,MY,MZ` (N and N·m, base frame); finite.
pub fn wrench(s: &str) -> Result<prsviz_core::model::Wrench, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("`{s}` is not a wrench: expected six numbers FX,FY,FZ,MX,MY,MZ"))?;
    if v.len() != 6 || !v.iter().all(|x| x.is_finite()) {
        return Err(format!(
            "`{s}` is not a wrench: expected six finite numbers FX,FY,FZ,MX,MY,MZ"
        ));
    }
    if !v.iter().all(|x| x.abs() <= physical::MAX_FORCE_N) {
        return Err(format!(
            "`{s}`: every force and moment must be within ±{:e} N (N·m)",
            physical::MAX_FORCE_N
        ));
    }
    Ok(prsviz_core::model::Wrench {
        force_n: nalgebra::Vector3::new(v[0], v[1], v[2]),
        moment_nm: nalgebra::Vector3::new(v[3], v[4], v[5]),
    })
}

/// A value of a closed set by its name, with each name's help in `--help` (the library's
/// [`Choice`]: plot kinds, controllers, feedforwards).
pub fn choice<T: Choice + Send + Sync>() -> impl clap::builder::TypedValueParser<Value = T> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser as _};
    PossibleValuesParser::new(
        T::ALL
            .iter()
            .map(|c| PossibleValue::new(c.name()).help(c.help())),
    )
    .try_map(|name: String| T::from_name(&name).ok_or(format!("no such name: {name}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_number_is_finite_and_in_range() {
        assert!(distance_m("0").is_err());
        assert!(distance_m("-1").is_err());
        assert!(distance_m("nan").is_err());
        assert!(distance_m("inf").is_err());
        assert_eq!(distance_m("0.5"), Ok(0.5));
        assert!(elevation_deg("nan").is_err());
        assert!(elevation_deg("90").is_err());
        assert_eq!(elevation_deg("-30"), Ok(-30.0));
        assert!(azimuth_deg("inf").is_err());
        assert!(point("0,nan,0").is_err());
        assert!(point("0,0").is_err());
        assert!(width("0").is_err());
        assert!(width("8193").is_err());
        assert_eq!(width("640"), Ok(640));
        assert!(size("0x10").is_err());
        assert!(range("0:nan").is_err());
        assert!(range("1:0").is_err());
        assert!(seconds("0").is_err());
        assert!(seconds("nan").is_err());
        assert!(angle("nan").is_err());
        assert!(length("inf").is_err());
        assert!(angle_axis("0:1:0").is_err());
        assert!(angle_axis("0:1:1000001").is_err());
        assert!(angle_axis("0:nan:3").is_err());
        assert_eq!(angle_axis("-10deg:10deg:3").map(|a| a.count), Ok(3));
    }
}
