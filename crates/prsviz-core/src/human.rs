//! Numbers in messages, printed for people: `0.08464`, not `0.08463999999999999`.

use std::fmt;

/// Displays an `f64` with at most six significant digits and no trailing zeros (exponent form
/// for very large or small magnitudes); non-finite values as `NaN`, `inf`, `-inf`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&significant(self.0, 6))
    }
}

/// `x` with at most `digits` significant digits, as [`Num`] prints it.
fn significant(x: f64, digits: i32) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    // `+ 0.0` prints the zero of −0 as 0.
    let x = x + 0.0;
    if x == 0.0 {
        return "0".into();
    }
    let magnitude = x.abs().log10().floor() as i32;
    if !(-4..6).contains(&magnitude) {
        let s = format!("{x:.*e}", (digits - 1) as usize);
        let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
        return format!("{}e{exponent}", trim(mantissa));
    }
    let decimals = (digits - 1 - magnitude).max(0) as usize;
    trim(&format!("{x:.decimals$}")).to_owned()
}

/// Two numbers that a message compares (a value and the limit it passed), each with as many
/// significant digits as tell them apart (six at least, 17 at most): never "h = 0.012 m, below
/// the rail's lower end at 0.012 m".
pub fn apart(a: f64, b: f64) -> (String, String) {
    let mut digits = 6;
    loop {
        let (sa, sb) = (significant(a, digits), significant(b, digits));
        if sa != sb || a == b || digits >= 17 {
            return (sa, sb);
        }
        digits += 1;
    }
}

/// `x` for a table column of `width` characters: fixed with `decimals` decimals when that fits
/// and shows at least two significant digits, else in exponent form with as many digits as fit
/// (`1.5415e3`, `-4.6228e7`, `2.8e-17`); zero as `0` with its decimals, never `-0`. A column of
/// these right-aligned to `width` never runs into the next, whatever the pose.
/// A per-leg value as a person writes it: one number when the three legs share it, else the
/// three joined by `separator` (`","` as the command line takes them, `" / "` in titles).
pub fn per_leg(values: &[f64; 3], separator: &str) -> String {
    if values[0] == values[1] && values[1] == values[2] {
        Num(values[0]).to_string()
    } else {
        format!(
            "{}{separator}{}{separator}{}",
            Num(values[0]),
            Num(values[1]),
            Num(values[2])
        )
    }
}

pub fn fit(x: f64, decimals: usize, width: usize) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    let x = x + 0.0;
    let fixed = format!("{x:.decimals$}");
    let fixed = match fixed.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_owned(),
        _ => fixed,
    };
    let shows = x == 0.0 || x.abs() >= 10f64.powi(1 - decimals as i32);
    if fixed.len() <= width && shows {
        return fixed;
    }
    for digits in (0..=decimals.min(16)).rev() {
        let s = format!("{x:.digits$e}");
        if s.len() <= width {
            return s;
        }
    }
    format!("{x:.0e}")
}

fn trim(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::{Num, apart, fit};

    /// Every value fits its column, whatever its size; fixed where it shows two significant
    /// digits; the number it prints reads back to within its last digit.
    #[test]
    fn fit_keeps_to_its_width() {
        for &x in &[
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.3155802,
            0.0144103,
            15122.452449476,
            -46228423.62798605,
            1541.534398511,
            1e26,
            -3.7e-17,
            6.8e-8,
            123456789.0,
            -0.00001,
        ] {
            for (decimals, width) in [(9, 15), (4, 8), (5, 10), (3, 8)] {
                let s = fit(x, decimals, width);
                assert!(s.len() <= width, "{x} as {s:?} in {width}");
                let back: f64 = s.parse().unwrap();
                let tolerance = if s.contains('e') {
                    // The exponent form keeps at least one digit: within a tenth, relative.
                    0.06 * x.abs()
                } else {
                    0.5 * 10f64.powi(-(decimals as i32))
                };
                assert!((back - x).abs() <= tolerance, "{x} as {s}");
            }
        }
        assert_eq!(fit(0.3155802, 4, 8), "0.3156");
        assert_eq!(fit(-0.0, 4, 8), "0.0000");
        assert_eq!(fit(-46228423.62798605, 4, 8), "-4.623e7");
        assert_eq!(fit(1e26, 5, 8), "1.000e26");
        assert_eq!(fit(1541.534398511, 9, 15), "1541.534398511");
        assert_eq!(fit(-3.7e-17, 9, 15), "-3.70000000e-17");
    }

    #[test]
    fn compared_numbers_are_told_apart() {
        let pair = |a: &str, b: &str| (a.to_owned(), b.to_owned());
        assert_eq!(apart(0.0119999999, 0.012), pair("0.0119999999", "0.012"));
        assert_eq!(apart(0.2000004, 0.2), pair("0.2000004", "0.2"));
        assert_eq!(apart(0.0305, 0.04), pair("0.0305", "0.04"));
        assert_eq!(apart(0.04, 0.04), pair("0.04", "0.04"));
        // The next float after 0.012 needs all 17 digits.
        let next = f64::from_bits(0.012f64.to_bits() + 1);
        let (a, b) = apart(next, 0.012);
        assert_ne!(a, b);
        assert_eq!(a.parse::<f64>().unwrap(), next);
    }

    #[test]
    fn numbers_read_as_people_write_them() {
        let cases = [
            (0.08463999999999999, "0.08464"),
            (0.055 - 0.03536, "0.01964"),
            (0.084846, "0.084846"),
            (1.0, "1"),
            (-2.5, "-2.5"),
            (-0.0, "0"),
            (0.0015000000000000002, "0.0015"),
            (123456.0, "123456"),
            (1234567.0, "1.23457e6"),
            (3.248451590e-3, "0.00324845"),
            (1e-9, "1e-9"),
            (f64::NAN, "NaN"),
        ];
        for (x, want) in cases {
            assert_eq!(Num(x).to_string(), want, "{x:?}");
        }
    }
}
