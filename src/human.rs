//! Numbers in messages, printed for people: `0.08464`, not `0.08463999999999999`.

use std::fmt;

/// Displays an `f64` with at most six significant digits and no trailing zeros (exponent form
/// for very large or small magnitudes); non-finite values as `NaN`, `inf`, `-inf`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if !x.is_finite() {
            return write!(f, "{x}");
        }
        // `+ 0.0` prints the zero of −0 as 0.
        let x = x + 0.0;
        if x == 0.0 {
            return write!(f, "0");
        }
        let magnitude = x.abs().log10().floor() as i32;
        if !(-4..6).contains(&magnitude) {
            let s = format!("{x:.5e}");
            let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
            return write!(f, "{}e{exponent}", trim(mantissa));
        }
        let decimals = (5 - magnitude).max(0) as usize;
        write!(f, "{}", trim(&format!("{x:.decimals$}")))
    }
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
    use super::Num;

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
