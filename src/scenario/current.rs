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
use crate::table::{self, vector, Kind};
use shoal_hydro::current::Part;
use shoal_hydro::Current;
use toml::Value;

/// The current described by `v` (the value of `environment.current`), its
/// fields of the kinds `fields` declares.
pub(super) fn current(
    l: &Locator<'_>,
    v: &Value,
    fields: &[Kind<Part>],
) -> Result<Current, InputError> {
    let base = "environment.current";
    let parts = match v {
        Value::Array(items) if items.iter().all(|x| x.is_table()) && !items.is_empty() => items
            .iter()
            .enumerate()
            .map(|(k, t)| {
                table::read(
                    l,
                    &format!("{base}.{k}"),
                    t.as_table().expect("a table"),
                    fields,
                )
            })
            .collect::<Result<Vec<_>, _>>()?,
        Value::Array(_) => vec![Part::Constant(vector(l, base, v)?)],
        Value::Table(t) => vec![table::read(l, base, t, fields)?],
        _ => {
            return Err(l.err(
                base,
                format!(
                    "must be [x, y] (m/s) or a table of fields with `kind` (one of: {})",
                    table::names(fields)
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
