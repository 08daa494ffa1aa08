//! `[environment] current`: the ocean current a scenario sets
//! (docs/scenarios.md, "Currents"), read into a [`shoal_hydro::Current`].
//!
//! Three forms: `current = [x, y]` (a constant, m/s, as before); one field
//! as a table (`[environment.current]` with `kind = ...`); or several
//! fields, summed, as an array of tables (`[[environment.current]]`).
//! Every mistake names its field (`environment.current.1.period`) and line.
//! Directions are in degrees, counter-clockwise from the x axis (east when
//! x is east), the direction the water flows *towards*.

use super::table::{self, vector, Kind, Reader};
use crate::input::{InputError, Locator};
use shoal_hydro::current::{DoubleGyre, Part, Profile, Shear, Tidal};
use shoal_hydro::Current;
use toml::Value;

/// The current fields a scenario can sum, each declared once: its `kind`,
/// its keys and how it is read (docs/scenarios.md, "Currents").
const FIELDS: &[Kind<Part>] = &[
    Kind {
        name: "constant",
        keys: &["velocity", "speed", "direction"],
        read: |r| Ok(Part::Constant(r.velocity("velocity")?)),
    },
    Kind {
        name: "shear",
        keys: &[
            "surface",
            "speed",
            "direction",
            "water_depth",
            "profile",
            "exponent",
        ],
        read: shear,
    },
    Kind {
        name: "tidal",
        keys: &["amplitude", "direction", "period", "phase"],
        read: |r| {
            Ok(Part::Tidal(Tidal {
                amplitude: r.number("amplitude")?,
                direction: r.number("direction")?.to_radians(),
                period: r.number_or("period", Tidal::M2)?,
                phase: r.number_or("phase", 0.0)?.to_radians(),
            }))
        },
    },
    Kind {
        name: "double_gyre",
        keys: &["speed", "scale", "epsilon", "period", "origin"],
        read: |r| {
            Ok(Part::DoubleGyre(DoubleGyre {
                speed: r.number("speed")?,
                scale: r.number("scale")?,
                epsilon: r.number_or("epsilon", 0.0)?,
                period: r.number_or("period", 3600.0)?,
                origin: r.vector_or("origin", [0.0, 0.0])?,
            }))
        },
    },
];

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
                format!(
                    "must be [x, y] (m/s) or a table of fields with `kind` (one of: {})",
                    table::names(FIELDS)
                ),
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
    table::read(l, at, t, FIELDS)
}

/// A depth-shear field: a power law (the 1/7 law by default) or linear.
fn shear(r: &Reader<'_>) -> Result<Part, InputError> {
    let profile = match r.t.get("profile") {
        None => Profile::Power(r.number_or("exponent", Shear::SEVENTH)?),
        Some(Value::String(p)) if p == "power" => {
            Profile::Power(r.number_or("exponent", Shear::SEVENTH)?)
        }
        Some(Value::String(p)) if p == "linear" => {
            if r.t.contains_key("exponent") {
                return Err(r.err(
                    "exponent",
                    "is not used with profile = \"linear\"; remove it",
                ));
            }
            Profile::Linear
        }
        Some(_) => return Err(r.err("profile", "must be \"power\" or \"linear\"")),
    };
    Ok(Part::Shear(Shear {
        surface: r.velocity("surface")?,
        water_depth: r.number("water_depth")?,
        profile,
    }))
}
