//! How the window writes numbers, shared by every panel: field values (no trailing zeros,
//! never `-0`), fixed decimals that never read `-0.000`, and signed fixed decimals.

/// A number for a field: at most `decimals` decimals, no trailing zeros, and never `-0`.
pub fn field_number(x: f64, decimals: usize) -> String {
    let s = format!("{x:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    };
    if s == "-0" { "0".into() } else { s }
}

/// `x` with `digits` decimals; a value that rounds to zero shows as `0.000…`, never `-0.000…`.
pub fn unsigned_zero(x: f64, digits: usize) -> String {
    let s = format!("{x:.digits$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_owned(),
        _ => s,
    }
}

/// As [`unsigned_zero`] with a sign: `+0.0000` for every zero.
pub fn signed(x: f64, digits: usize) -> String {
    let s = unsigned_zero(x, digits);
    if s.starts_with('-') {
        s
    } else {
        format!("+{s}")
    }
}

/// A selector's text cut to what its width holds (30 characters), with "…".
pub fn short(text: &str) -> String {
    const MOST: usize = 30;
    if text.chars().count() <= MOST {
        text.to_owned()
    } else {
        text.chars().take(MOST - 1).chain(['…']).collect()
    }
}

/// A path's file name, as a selector names a file (the whole path when it has none).
pub fn file_name(path: &str) -> String {
    std::path::Path::new(path)
        .file_name()
        .map_or_else(|| path.to_owned(), |f| f.to_string_lossy().into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_never_show_minus_zero() {
        assert_eq!(field_number(-1e-17, 3), "0");
        assert_eq!(field_number(-0.0004, 3), "0");
        assert_eq!(field_number(51.9650001, 3), "51.965");
        assert_eq!(field_number(-12.5, 3), "-12.5");
        assert_eq!(field_number(84.846, 3), "84.846");
        // The fields always show three decimals (no 11.61 beside a −9.498), never −0.000.
        assert_eq!(unsigned_zero(11.61, 3), "11.610");
        assert_eq!(unsigned_zero(-9.498, 3), "-9.498");
        assert_eq!(unsigned_zero(-0.0004, 3), "0.000");
        assert_eq!(unsigned_zero(0.0, 3), "0.000");
        assert_eq!(signed(-0.0, 4), "+0.0000");
        assert_eq!(signed(0.25, 2), "+0.25");
        assert_eq!(signed(-0.25, 2), "-0.25");
    }
}
