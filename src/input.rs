//! User-input errors with `file:line:column` and the field's dotted name.
//!
//! Every mistake in a scenario or sweep file becomes an [`InputError`]: the
//! runner prints it and exits with code 2. Locations come from toml's spans
//! for parse and type errors, and from [`locate`] (a spanned re-parse of the
//! document) for the cross-field checks done after deserialising.

use std::fmt;
use std::path::{Path, PathBuf};
use toml::de::{DeTable, DeValue};

/// A user mistake, located where possible.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// The file at fault.
    pub file: PathBuf,
    /// 1-based line and column.
    pub at: Option<(usize, usize)>,
    /// Dotted field name, e.g. `time.dt`.
    pub field: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((l, c)) = self.at {
            write!(f, ":{l}:{c}")?;
        }
        write!(f, ": ")?;
        if let Some(field) = &self.field {
            write!(f, "field `{field}`: ")?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for InputError {}

/// 1-based (line, column) of a byte offset.
pub fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(src.len());
    let before = &src[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rfind('\n').map_or(offset, |p| offset - p - 1) + 1;
    (line, col)
}

/// The span of a dotted path (`law.beta`, `followers.positions.3`) in a
/// TOML document, or of its longest existing prefix.
pub fn locate(src: &str, path: &str) -> Option<(usize, usize)> {
    let doc = DeTable::parse(src).ok()?;
    let mut best = None;
    let mut table: &DeTable<'_> = doc.get_ref();
    let mut value: Option<&toml::Spanned<DeValue<'_>>> = None;
    for part in path.split('.') {
        let next = match value.map(|v| v.get_ref()) {
            None => table
                .iter()
                .find(|(k, _)| k.get_ref() == part)
                .map(|(k, v)| {
                    best = Some(k.span().start);
                    v
                }),
            Some(DeValue::Table(t)) => t.iter().find(|(k, _)| k.get_ref() == part).map(|(k, v)| {
                best = Some(k.span().start);
                v
            }),
            Some(DeValue::Array(a)) => {
                part.parse::<usize>()
                    .ok()
                    .and_then(|i| a.get(i))
                    .inspect(|v| {
                        best = Some(v.span().start);
                    })
            }
            Some(_) => None,
        };
        match next {
            Some(v) => {
                if let DeValue::Table(t) = v.get_ref() {
                    table = t;
                }
                value = Some(v);
            }
            None => break,
        }
    }
    best.map(|o| line_col(src, o))
}

/// Builds located errors for one file.
#[derive(Debug, Clone)]
pub struct Locator<'a> {
    /// The file's path.
    pub file: &'a Path,
    /// Its text.
    pub src: &'a str,
}

impl Locator<'_> {
    /// An error at `field`.
    pub fn err(&self, field: &str, message: impl Into<String>) -> InputError {
        InputError {
            file: self.file.to_path_buf(),
            at: locate(self.src, field),
            field: Some(field.to_string()),
            message: message.into(),
        }
    }

    /// A toml deserialisation error, with its span and, when the message
    /// names one, the field.
    pub fn toml_error(&self, e: &toml::de::Error) -> InputError {
        let at = e.span().map(|s| line_col(self.src, s.start));
        let msg = e.message().trim().to_string();
        let field = msg
            .split('`')
            .nth(1)
            .filter(|_| msg.starts_with("unknown field") || msg.starts_with("missing field"))
            .map(str::to_string);
        InputError {
            file: self.file.to_path_buf(),
            at,
            field,
            message: msg,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locates_dotted_paths() {
        let src =
            "name = \"x\"\n[time]\ndt = 0.1\nh = 0.3\n[followers]\npositions = [[1, 2], [3, 4]]\n";
        assert_eq!(locate(src, "time.h"), Some((4, 1)));
        assert_eq!(locate(src, "time.dt"), Some((3, 1)));
        assert_eq!(locate(src, "followers.positions.1"), Some((6, 22)));
        assert_eq!(locate(src, "time.missing"), Some((2, 2)));
        assert_eq!(line_col("a\nbc", 3), (2, 2));
    }
}
