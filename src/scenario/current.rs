//! `[environment] current`: the ocean current a scenario sets
//! (docs/scenarios.md, "Currents"), read into a [`shoal_hydro::Current`].
//!
//! Three forms: `current = [x, y]` (a constant, m/s, as before); one field
//! as a table (`[environment.current]` with `kind = ...`); or several
//! fields, summed, as an array of tables (`[[environment.current]]`).
//! Every mistake names its field (`environment.current.1.period`) and line.
//! Directions are in degrees, counter-clockwise from the x axis (east when
//! x is east), the direction the water flows *towards*.

use crate::input::{InputError, Locator};
use shoal_hydro::current::{DoubleGyre, Part, Profile, Shear, Tidal};
use shoal_hydro::Current;
use toml::Value;

/// Field kinds, as the `kind` key names them.
const KINDS: &str = "constant, shear, tidal, double_gyre";

/// The current described by `v` (the value of `environment.current`).
pub(super) fn current(l: &Locator<'_>, v: &Value) -> Result<Current, InputError> {
    let base = "environment.current";
    let parts = match v {
        Value::Array(items) if items.iter().all(|x| x.is_table()) && !items.is_empty() => items
            .iter()
            .enumerate()
            .map(|(k, t)| part(l, &format!("{base}.{k}"), t.as_table().expect("a table")))
            .collect::<Result<Vec<_>, _>>()?,
        Value::Array(_) => vec![Part::Constant(vector(l, base, v)?)],
        Value::Table(t) => vec![part(l, base, t)?],
        _ => {
            return Err(l.err(
                base,
                format!("must be [x, y] (m/s) or a table of fields with `kind` (one of: {KINDS})"),
            ))
        }
    };
    Current::new(parts).map_err(|(k, e)| {
        let field = match v {
            Value::Array(items) if items.iter().all(|x| x.is_table()) => format!("{base}.{k}"),
            _ => base.to_string(),
        };
        l.err(&field, e.to_string())
    })
}

/// One field from its table at `at` (`environment.current` or
/// `environment.current.K`).
fn part(l: &Locator<'_>, at: &str, t: &toml::Table) -> Result<Part, InputError> {
    let kind = match t.get("kind") {
        Some(Value::String(s)) => s.as_str(),
        Some(_) => return Err(l.err(&format!("{at}.kind"), "must be a string")),
        None => {
            return Err(l.err(
                &format!("{at}.kind"),
                format!("is required (one of: {KINDS})"),
            ))
        }
    };
    let r = Reader { l, at, t };
    let (part, keys): (Part, &[&str]) = match kind {
        "constant" => (
            Part::Constant(r.velocity("velocity")?),
            &["velocity", "speed", "direction"],
        ),
        "shear" => {
            let profile = match t.get("profile") {
                None => Profile::Power(r.number_or("exponent", Shear::SEVENTH)?),
                Some(Value::String(p)) if p == "power" => {
                    Profile::Power(r.number_or("exponent", Shear::SEVENTH)?)
                }
                Some(Value::String(p)) if p == "linear" => {
                    if t.contains_key("exponent") {
                        return Err(l.err(
                            &format!("{at}.exponent"),
                            "is not used with profile = \"linear\"; remove it",
                        ));
                    }
                    Profile::Linear
                }
                Some(_) => {
                    return Err(l.err(&format!("{at}.profile"), "must be \"power\" or \"linear\""))
                }
            };
            (
                Part::Shear(Shear {
                    surface: r.velocity("surface")?,
                    water_depth: r.number("water_depth")?,
                    profile,
                }),
                &[
                    "surface",
                    "speed",
                    "direction",
                    "water_depth",
                    "profile",
                    "exponent",
                ],
            )
        }
        "tidal" => (
            Part::Tidal(Tidal {
                amplitude: r.number("amplitude")?,
                direction: r.number("direction")?.to_radians(),
                period: r.number_or("period", Tidal::M2)?,
                phase: r.number_or("phase", 0.0)?.to_radians(),
            }),
            &["amplitude", "direction", "period", "phase"],
        ),
        "double_gyre" => (
            Part::DoubleGyre(DoubleGyre {
                speed: r.number("speed")?,
                scale: r.number("scale")?,
                epsilon: r.number_or("epsilon", 0.0)?,
                period: r.number_or("period", 3600.0)?,
                origin: match t.get("origin") {
                    None => [0.0, 0.0],
                    Some(v) => vector(l, &format!("{at}.origin"), v)?,
                },
            }),
            &["speed", "scale", "epsilon", "period", "origin"],
        ),
        other => {
            return Err(l.err(
                &format!("{at}.kind"),
                format!("`{other}` is not one of: {KINDS}"),
            ))
        }
    };
    if let Some(k) = t
        .keys()
        .find(|k| *k != "kind" && !keys.contains(&k.as_str()))
    {
        return Err(l.err(
            &format!("{at}.{k}"),
            format!(
                "unknown field for kind = \"{kind}\" (expected one of: {})",
                keys.join(", ")
            ),
        ));
    }
    Ok(part)
}

/// Reads the numbers of one field's table.
struct Reader<'a> {
    l: &'a Locator<'a>,
    at: &'a str,
    t: &'a toml::Table,
}

impl Reader<'_> {
    fn field(&self, key: &str) -> String {
        format!("{}.{key}", self.at)
    }

    fn number(&self, key: &str) -> Result<f64, InputError> {
        match self.t.get(key) {
            None => Err(self.l.err(&self.field(key), "is required")),
            Some(v) => number(self.l, &self.field(key), v),
        }
    }

    fn number_or(&self, key: &str, default: f64) -> Result<f64, InputError> {
        match self.t.get(key) {
            None => Ok(default),
            Some(v) => number(self.l, &self.field(key), v),
        }
    }

    /// A velocity given as `key = [x, y]` or as `speed` and `direction`.
    fn velocity(&self, key: &str) -> Result<[f64; 2], InputError> {
        match (
            self.t.get(key),
            self.t.contains_key("speed") || self.t.contains_key("direction"),
        ) {
            (Some(v), false) => vector(self.l, &self.field(key), v),
            (Some(_), true) => Err(self.l.err(
                &self.field(key),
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

fn number(l: &Locator<'_>, field: &str, v: &Value) -> Result<f64, InputError> {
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

fn vector(l: &Locator<'_>, field: &str, v: &Value) -> Result<[f64; 2], InputError> {
    match v.as_array().map(|a| a.as_slice()) {
        Some([x, y]) => Ok([number(l, field, x)?, number(l, field, y)?]),
        _ => Err(l.err(field, "must be [x, y]")),
    }
}
