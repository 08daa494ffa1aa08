//! A current field defined outside the workspace crates, with public API
//! only: one file (the field, its `[environment.current]` table) plus one
//! registry line ([`Registry`]) — the proof that a current field is a unit
//! of extension (docs/architecture.md, "How to extend").
//!
//! **The field.** A Lamb–Oseen eddy: water turning about a centre `c` with
//! circulation `Γ` (m²/s, positive counter-clockwise) and a viscous core of
//! radius `r_c`, the same at every depth and time:
//!
//! `v_θ(r) = Γ / (2π r) · (1 − exp(−r²/r_c²))`
//!
//! solid-body rotation inside the core, a free vortex outside; its largest
//! speed is `0.63817 Γ / (2π r_c)` at `r ≈ 1.1209 r_c` (the bound `check`
//! compares with the fleet's speeds).
//!
//! In a file: `[environment.current] kind = "eddy"`, `center` (m, default
//! `[0, 0]`), `circulation` (m²/s, finite), `core_radius` (m, > 0).
//!
//! Run with `cargo run --release --example eddy_current`; a test
//! (`tests/example_current.rs`) builds and runs it.

use shoal::input::InputError;
use shoal::table::Kind;
use shoal::Scenario;
use shoal_hydro::current::{Field, Part};
use shoal_hydro::CurrentField;
use std::f64::consts::PI;
use std::sync::Arc;

/// `max_r v_θ(r) · 2π r_c / Γ`: the Lamb–Oseen profile's peak.
pub const PEAK: f64 = 0.638_172_686_4;

/// The eddy (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eddy {
    /// Centre (m).
    pub center: [f64; 2],
    /// Circulation Γ (m²/s; positive: counter-clockwise).
    pub circulation: f64,
    /// Core radius `r_c` (m).
    pub core_radius: f64,
}

impl CurrentField for Eddy {
    fn velocity(&self, x: f64, y: f64, _z: f64, _t: f64) -> [f64; 2] {
        let (dx, dy) = (x - self.center[0], y - self.center[1]);
        let r2 = dx * dx + dy * dy;
        let rc2 = self.core_radius * self.core_radius;
        // v_θ / r, finite at the centre (Γ / (2π r_c²) there).
        let omega = if r2 > 1e-12 * rc2 {
            self.circulation / (2.0 * PI * r2) * -(-r2 / rc2).exp_m1()
        } else {
            self.circulation / (2.0 * PI * rc2)
        };
        [-omega * dy, omega * dx]
    }
    fn max_speed(&self) -> f64 {
        PEAK * self.circulation.abs() / (2.0 * PI * self.core_radius)
    }
}

/// The field as `[environment.current]` names it: its keys and ranges.
pub const EDDY: Kind<Part> = Kind {
    name: "eddy",
    keys: &["center", "circulation", "core_radius"],
    read: |r| {
        let core_radius = r.number("core_radius")?;
        if core_radius <= 0.0 {
            return Err(r.err("core_radius", format!("must be > 0 (m), got {core_radius}")));
        }
        Ok(Part::Field(Field(Arc::new(Eddy {
            center: r.vector_or("center", [0.0, 0.0])?,
            circulation: r.number("circulation")?,
            core_radius,
        }))))
    },
};

/// The built-in laws, vehicles, current fields and stages, and this field.
pub struct Registry;

impl shoal::registry::Registry for Registry {
    type Laws = shoal::laws::Builtin;
    type Vehicles = shoal::vehicles::Builtin;
    fn currents(out: &mut Vec<Kind<Part>>) {
        out.extend_from_slice(shoal::currents::BUILTIN);
        out.push(EDDY);
    }
}

/// The bundled scenario `name` with its `environment.current` replaced by
/// `current` (TOML text of the field's table), read with [`Registry`].
pub fn with_current(name: &str, current: &str) -> Result<Scenario, InputError> {
    let path = shoal::resolve(name);
    let src = std::fs::read_to_string(&path)
        .map_err(|e| InputError::in_file(&path, format!("cannot read: {e}")))?;
    let mut doc: toml::Table = toml::from_str(&src).expect("a bundled scenario is valid TOML");
    let env = doc
        .entry("environment")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    env.as_table_mut().expect("a table").insert(
        "current".into(),
        toml::Value::Table(toml::from_str(current).expect("valid TOML")),
    );
    let text = toml::to_string(&doc).expect("a table writes as TOML");
    Scenario::parse_in::<Registry>(&path, &text, &[])
}

/// The INFANTE survey with its on-board current estimator, in an eddy of
/// 0.25 m/s peak centred on its track.
pub const EXAMPLE: &str =
    "kind = \"eddy\"\ncenter = [400.0, 0.0]\ncirculation = 1200.0\ncore_radius = 480.0";

#[allow(dead_code)] // the test includes this file and calls the functions above
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let sc = with_current("infante/survey-gyre-dvl", EXAMPLE)?;
    let s = shoal::simulate_in::<Registry>(&sc)?;
    println!(
        "infante/survey-gyre-dvl in an eddy of {:.3} m/s peak: final error {:.3} m, rms {:.3} m, {:?}",
        sc.config.current.max_speed(),
        s.overall.final_error,
        s.overall.rms_error,
        s.outcome
    );
    Ok(())
}
