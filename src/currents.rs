//! The current fields a scenario can sum in `[environment] current`
//! (docs/scenarios.md, "Currents"), each declared once as a [`Kind`]: its
//! `kind`, its keys and how it is read into a [`shoal_hydro::current::Part`].
//! Directions are in degrees, counter-clockwise from the x axis, the
//! direction the water flows *towards*.
//!
//! Adding a field is one entry here (with its `CurrentField` in
//! shoal-hydro); a program adds its own field to its `Registry`'s
//! `currents` instead (`examples/eddy_current.rs`).

use crate::input::InputError;
use crate::table::{Kind, Reader};
use shoal_hydro::current::{DoubleGyre, Part, Profile, Shear, Tidal};
use toml::Value;

/// The current fields a scenario can sum, each declared once: its `kind`,
/// its keys and how it is read (docs/scenarios.md, "Currents").
pub const BUILTIN: &[Kind<Part>] = &[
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
