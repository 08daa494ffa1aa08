//! Tables picked by a `kind` key from a list of kinds: the one reader of
//! the scenario entries that are open lists (`[[environment.current]]`
//! fields, `[[channel.stages]]`), and the type they are declared with
//! (the built-in lists: `crate::currents::BUILTIN`, `crate::stages::BUILTIN`;
//! a program adds its own through its `Registry`).
//!
//! A kind is declared once, as a [`Kind`]: its name, the keys its table
//! takes and how to read them. [`read`] picks the kind by the table's
//! `kind`, reads it, then refuses any key the kind does not take; every
//! mistake names its field (`channel.stages.1.p_gb`) and line.

use crate::input::{InputError, Locator};
use toml::Value;

/// One kind of table in an open list: its name (the `kind` value), the
/// keys it takes besides `kind`, and how it is read.
#[derive(Debug)]
pub struct Kind<T> {
    /// The value of `kind` that names it.
    pub name: &'static str,
    /// The keys its table may have (besides `kind`).
    pub keys: &'static [&'static str],
    /// Reads the table into the library's value.
    pub read: fn(&Reader<'_>) -> Result<T, InputError>,
}

impl<T> Clone for Kind<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for Kind<T> {}

/// The names of `kinds`, for messages (`constant, shear, tidal`).
pub fn names<T>(kinds: &[Kind<T>]) -> String {
    kinds.iter().map(|k| k.name).collect::<Vec<_>>().join(", ")
}

/// Reads the table `t` at `at` (`channel.stages.2`) as the kind its `kind`
/// key names.
pub fn read<T>(
    l: &Locator<'_>,
    at: &str,
    t: &toml::Table,
    kinds: &[Kind<T>],
) -> Result<T, InputError> {
    let kind = match t.get("kind") {
        Some(Value::String(s)) => s.as_str(),
        Some(_) => return Err(l.err(&format!("{at}.kind"), "must be a string")),
        None => {
            return Err(l.err(
                &format!("{at}.kind"),
                format!("is required (one of: {})", names(kinds)),
            ))
        }
    };
    let Some(k) = kinds.iter().find(|k| k.name == kind) else {
        return Err(l.err(
            &format!("{at}.kind"),
            format!("`{kind}` is not one of: {}", names(kinds)),
        ));
    };
    let value = (k.read)(&Reader { l, at, t })?;
    if let Some(key) = t
        .keys()
        .find(|key| *key != "kind" && !k.keys.contains(&key.as_str()))
    {
        return Err(l.err(
            &format!("{at}.{key}"),
            format!(
                "unknown field for kind = \"{kind}\" (expected one of: {})",
                k.keys.join(", ")
            ),
        ));
    }
    Ok(value)
}

/// Reads the values of one table of an open list.
pub struct Reader<'a> {
    /// Where errors are located.
    pub l: &'a Locator<'a>,
    /// The table's dotted name (`environment.current.1`).
    pub at: &'a str,
    /// The table.
    pub t: &'a toml::Table,
}

impl Reader<'_> {
    /// The dotted name of `key` in this table.
    pub fn field(&self, key: &str) -> String {
        format!("{}.{key}", self.at)
    }

    /// An error at `key` of this table.
    pub fn err(&self, key: &str, message: impl Into<String>) -> InputError {
        self.l.err(&self.field(key), message)
    }

    /// A required finite number.
    pub fn number(&self, key: &str) -> Result<f64, InputError> {
        match self.t.get(key) {
            None => Err(self.err(key, "is required")),
            Some(v) => number(self.l, &self.field(key), v),
        }
    }

    /// A finite number, `default` when absent.
    pub fn number_or(&self, key: &str, default: f64) -> Result<f64, InputError> {
        match self.t.get(key) {
            None => Ok(default),
            Some(v) => number(self.l, &self.field(key), v),
        }
    }

    /// A pair `key = [x, y]`, `default` when absent.
    pub fn vector_or(&self, key: &str, default: [f64; 2]) -> Result<[f64; 2], InputError> {
        match self.t.get(key) {
            None => Ok(default),
            Some(v) => vector(self.l, &self.field(key), v),
        }
    }

    /// A velocity given as `key = [x, y]` or as `speed` and `direction`
    /// (degrees, counter-clockwise from the x axis).
    pub fn velocity(&self, key: &str) -> Result<[f64; 2], InputError> {
        match (
            self.t.get(key),
            self.t.contains_key("speed") || self.t.contains_key("direction"),
        ) {
            (Some(v), false) => vector(self.l, &self.field(key), v),
            (Some(_), true) => Err(self.err(
                key,
                "conflicts with speed and direction (give one or the other)",
            )),
            (None, _) => {
                let speed = self.number("speed").map_err(|mut e| {
                    e.message = format!("is required, or {key} = [x, y]");
                    e
                })?;
                let dir = self.number("direction")?.to_radians();
                Ok([speed * dir.cos(), speed * dir.sin()])
            }
        }
    }
}

/// A finite number at `field`.
pub fn number(l: &Locator<'_>, field: &str, v: &Value) -> Result<f64, InputError> {
    let x = match v {
        Value::Float(x) => *x,
        Value::Integer(i) => *i as f64,
        _ => return Err(l.err(field, "must be a number")),
    };
    if x.is_finite() {
        Ok(x)
    } else {
        Err(l.err(field, format!("must be finite, got {x}")))
    }
}

/// A pair of finite numbers `[x, y]` at `field`.
pub fn vector(l: &Locator<'_>, field: &str, v: &Value) -> Result<[f64; 2], InputError> {
    match v.as_array().map(|a| a.as_slice()) {
        Some([x, y]) => Ok([number(l, field, x)?, number(l, field, y)?]),
        _ => Err(l.err(field, "must be [x, y]")),
    }
}
