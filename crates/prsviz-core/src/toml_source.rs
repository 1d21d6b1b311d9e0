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
        TomlError {
            origin: origin.to_owned(),
            line,
            column,
            message: e.message().trim().to_owned(),
        }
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
