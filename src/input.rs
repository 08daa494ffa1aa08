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

impl InputError {
    /// A mistake about the file as a whole (no line, no field).
    pub fn in_file(file: &Path, message: impl Into<String>) -> Self {
        Self {
            file: file.to_path_buf(),
            at: None,
            field: None,
            message: message.into(),
        }
    }
}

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

/// A serde message in the words of a scenario file: `f64` is a number,
/// `usize`/`u64` a whole number, a sequence an array, a struct a table.
fn plain(msg: &str) -> String {
    let mut m = msg.to_string();
    for (serde, file) in [
        ("expected f64", "expected a number"),
        ("expected usize", "expected a whole number (0 or more)"),
        ("expected u64", "expected a whole number (0 or more)"),
        ("expected u32", "expected a whole number (0 or more)"),
        ("expected a sequence", "expected an array"),
        ("expected an array of length", "expected an array of length"),
        ("invalid type: floating point", "invalid type: the number"),
        ("invalid type: sequence", "invalid type: an array"),
        ("invalid type: map", "invalid type: a table"),
    ] {
        m = m.replace(serde, file);
    }
    if let Some(i) = m.find("expected struct ") {
        m.replace_range(i.., "expected a table");
    }
    m
}

/// The dotted path of the innermost key whose value contains byte `offset`
/// of a TOML document (`law.beta` for an offset inside `beta`'s value).
pub fn field_at(src: &str, offset: usize) -> Option<String> {
    // A `[table]` header's value span is the header alone: always look
    // inside tables.
    fn walk(t: &DeTable<'_>, offset: usize) -> Option<Vec<String>> {
        for (k, v) in t.iter() {
            let here = || vec![k.get_ref().to_string()];
            if k.span().contains(&offset) {
                return Some(here());
            }
            if let DeValue::Table(inner) = v.get_ref() {
                if let Some(mut sub) = walk(inner, offset) {
                    sub.insert(0, k.get_ref().to_string());
                    return Some(sub);
                }
            }
            if v.span().contains(&offset) {
                return Some(here());
            }
        }
        None
    }
    let doc = DeTable::parse(src).ok()?;
    walk(doc.get_ref(), offset).map(|p| p.join("."))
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
        let msg = plain(e.message().trim());
        // The field a message names (unknown or missing field), else the
        // one whose value the error points into.
        let named = msg
            .split('`')
            .nth(1)
            .filter(|_| msg.starts_with("unknown field") || msg.starts_with("missing field"));
        let path = e.span().and_then(|s| field_at(self.src, s.start));
        let field = match (named, path) {
            // An unknown key: the error points at it.
            (Some(n), Some(p)) if p == n || p.ends_with(&format!(".{n}")) => Some(p),
            // A missing key: the error points at its table.
            (Some(n), Some(p)) => Some(format!("{p}.{n}")),
            (Some(n), None) => Some(n.to_string()),
            (None, p) => p,
        };
        // The parser says only "duplicate key": name it from its line.
        if msg.starts_with("duplicate key") && field.is_none() {
            let key = at
                .and_then(|(line, _)| self.src.lines().nth(line - 1))
                .and_then(|l| l.split('=').next())
                .map(|k| k.trim().trim_matches(['[', ']']).trim().to_string())
                .filter(|k| !k.is_empty());
            if let Some(k) = key {
                return InputError {
                    file: self.file.to_path_buf(),
                    at,
                    field: Some(k.clone()),
                    message: format!("`{k}` is given twice"),
                };
            }
        }
        InputError {
            file: self.file.to_path_buf(),
            at,
            field,
            message: msg,
        }
    }
}

/// `v` (or `default`), refused unless finite and > 0.
pub fn pos(l: &Locator<'_>, field: &str, v: Option<f64>, default: f64) -> Result<f64, InputError> {
    let x = v.unwrap_or(default);
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(l.err(field, format!("must be finite and > 0, got {x}")))
    }
}

/// `v` (or `default`), refused unless finite and >= 0.
pub fn nonneg(
    l: &Locator<'_>,
    field: &str,
    v: Option<f64>,
    default: f64,
) -> Result<f64, InputError> {
    let x = v.unwrap_or(default);
    if x.is_finite() && x >= 0.0 {
        Ok(x)
    } else {
        Err(l.err(field, format!("must be finite and >= 0, got {x}")))
    }
}

/// `v`, refused unless both entries are finite.
pub fn finite2(l: &Locator<'_>, field: &str, v: [f64; 2]) -> Result<[f64; 2], InputError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(l.err(field, format!("must be finite, got {v:?}")))
    }
}

/// Refuses a key that is given but not used (`why`: when it is not).
pub fn refuse<T>(l: &Locator<'_>, field: &str, v: &Option<T>, why: &str) -> Result<(), InputError> {
    if v.is_some() {
        Err(l.err(field, format!("is not used {why}; remove it")))
    } else {
        Ok(())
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

    #[test]
    fn serde_words_become_the_file_s_words() {
        assert_eq!(
            plain("invalid type: string \"x\", expected f64"),
            "invalid type: string \"x\", expected a number"
        );
        assert_eq!(
            plain("invalid type: floating point `2.5`, expected usize"),
            "invalid type: the number `2.5`, expected a whole number (0 or more)"
        );
        assert_eq!(
            plain("invalid type: integer `3`, expected struct LawSpec"),
            "invalid type: integer `3`, expected a table"
        );
    }

    #[test]
    fn finds_the_field_an_offset_falls_in() {
        let src = "a = 1\n[time]\ndt = \"x\"\nh = 2\n[law]\nkind = \"B\"\n";
        let at = |needle: &str| field_at(src, src.find(needle).unwrap());
        assert_eq!(at("\"x\"").as_deref(), Some("time.dt"));
        assert_eq!(at("h =").as_deref(), Some("time.h"));
        assert_eq!(at("[law]").as_deref(), Some("law"));
        assert_eq!(at("\"B\"").as_deref(), Some("law.kind"));
        assert_eq!(at("1").as_deref(), Some("a"));
    }
}
