//! TOML files read, parsed and validated with errors that name the file, line and field; shared
//! by mechanism and trajectory files.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer};

/// A TOML array of exactly `N` values. serde's `[T; N]` reads the first `N` of a longer array
/// and drops the rest without a word (a four-number `gravity_mps2` was taken as its first
/// three); this refuses any other length, and the error names the line and the field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exactly<T, const N: usize>(pub [T; N]);

impl<'de, T: Deserialize<'de>, const N: usize> Deserialize<'de> for Exactly<T, N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let values = Vec::<T>::deserialize(d)?;
        let len = values.len();
        <[T; N]>::try_from(values).map(Exactly).map_err(|_| {
            serde::de::Error::invalid_length(len, &format!("an array of {N} numbers").as_str())
        })
    }
}

/// A TOML syntax or schema error at a place in a named source.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{origin}:{line}:{column}: {message}")]
pub struct TomlError {
    pub origin: String,
    pub line: usize,
    pub column: usize,
    pub message: String,
}

/// 1-based line and column of a byte offset in `text`.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

/// Deserialises `text`, naming `origin` and the line and column of any error.
pub fn parse<T: DeserializeOwned>(text: &str, origin: &str) -> Result<T, TomlError> {
    toml::from_str(text).map_err(|e| {
        let (line, column) = e
            .span()
            .map(|s| line_column(text, s.start))
            .unwrap_or((0, 0));
        let message = e.message().trim();
        TomlError {
            origin: origin.to_owned(),
            line,
            column,
            // A value of the wrong shape names its field, as a value out of range does.
            message: match e.span().and_then(|s| field_at(text, s.start)) {
                Some(field) => format!("field `{field}`: {message}"),
                None => message.to_owned(),
            },
        }
    })
}

/// The dotted name of the field whose `key = value` line holds byte `offset` of `text`: the
/// nearest `[table]` header above it and the key (`joints.spherical_axis`); `None` on a line
/// that is no `key = value` (a header, or the inside of a value spanning lines).
fn field_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line = text[start..].lines().next().unwrap_or("");
    let key = line.split_once('=')?.0.trim().trim_matches('"');
    if key.is_empty() || key.starts_with('[') || key.starts_with('#') {
        return None;
    }
    let table = text[..start].lines().rev().find_map(|l| {
        let l = l.trim();
        (l.starts_with('[') && !l.starts_with("[[")).then(|| {
            l.trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .trim()
                .to_owned()
        })
    });
    Some(match table {
        Some(t) if !t.is_empty() => format!("{t}.{key}"),
        _ => key.to_owned(),
    })
}

/// Why a TOML source was refused: unreadable, malformed, or a field with a bad value.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    /// The I/O error is part of the message, not a separate cause: printed with its causes
    /// (`{:#}`), it would say "No such file or directory" twice.
    #[error("cannot read {what} {path}: {error}")]
    Io {
        what: &'static str,
        path: String,
        error: std::io::Error,
    },
    #[error("{what} {path} is larger than {limit} bytes; it is refused unread")]
    TooLarge {
        what: &'static str,
        path: String,
        limit: u64,
    },
    #[error(transparent)]
    Parse(#[from] TomlError),
    #[error("{origin}:{line}: field `{field}`: {message}")]
    Invalid {
        origin: String,
        line: usize,
        field: String,
        message: String,
    },
}

/// Reads a file as text; `what` names its kind in the error ("mechanism file"). Files over
/// [`crate::limits::MAX_SOURCE_BYTES`] are refused before they are read.
pub fn read(path: &std::path::Path, what: &'static str) -> Result<String, SourceError> {
    use std::io::Read;
    let io = |source| SourceError::Io {
        what,
        path: path.display().to_string(),
        error: source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let limit = crate::limits::MAX_SOURCE_BYTES;
    let mut text = String::new();
    // Read one byte past the limit to tell a file of exactly the limit from a longer one (the
    // size in the metadata is not trusted: pipes and /proc files have none).
    file.take(limit + 1).read_to_string(&mut text).map_err(io)?;
    if text.len() as u64 > limit {
        return Err(SourceError::TooLarge {
            what,
            path: path.display().to_string(),
            limit,
        });
    }
    Ok(text)
}

/// A text and its name, for errors that point into it.
#[derive(Clone, Copy)]
pub struct Source<'a> {
    pub text: &'a str,
    pub origin: &'a str,
}

impl Source<'_> {
    /// A bad value of `field`, at the line where `span` starts.
    pub fn invalid(
        &self,
        field: &str,
        span: std::ops::Range<usize>,
        message: String,
    ) -> SourceError {
        SourceError::Invalid {
            origin: self.origin.to_owned(),
            line: line_column(self.text, span.start).0,
            field: field.to_owned(),
            message,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[allow(dead_code)]
    struct File {
        name: String,
        joints: Joints,
    }

    #[derive(Debug, serde::Deserialize)]
    #[allow(dead_code)]
    struct Joints {
        axis: crate::toml_source::Exactly<f64, 3>,
    }

    /// A value of the wrong shape is refused at its line and column, naming its field with its
    /// table (`joints.axis`); one at the top level by its key alone.
    #[test]
    fn a_schema_error_names_its_field() {
        let e = parse::<File>("name = \"x\"\n\n[joints]\naxis = [0, 1]\n", "f.toml").unwrap_err();
        assert_eq!((e.line, e.column), (4, 8));
        assert!(
            e.to_string()
                .starts_with("f.toml:4:8: field `joints.axis`: "),
            "{e}"
        );
        let e = parse::<File>("name = 3\n[joints]\naxis = [0, 1, 2]\n", "f.toml").unwrap_err();
        assert!(e.to_string().contains("field `name`: "), "{e}");
        assert_eq!(field_at("[joints]\n", 2), None);
        assert_eq!(field_at("a = [\n  1,\n]\n", 8), None);
    }
}
