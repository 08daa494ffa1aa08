//! A vehicle model defined outside the workspace crates, with public API
//! only: one file (the plant, its `[vehicle]` table, its ranges and its
//! construction) plus one registry line ([`Registry`]) — the proof that a
//! vehicle model is a unit of extension (docs/architecture.md, "How to
//! extend").
//!
//! **The model.** A planar point mass with quadratic drag through the
//! water and bounded thrust (m/s², per unit mass):
//!
//! `ẋ = v`, `v̇ = sat_a(u) − c ‖v − V_c‖ (v − V_c)`
//!
//! with `c` the drag coefficient (1/m: `½ρC_dA/m` for a hull), `V_c` the
//! current where the vehicle is, `sat_a` the thrust bound `a_max` on the
//! commanded acceleration's norm, and for first-order laws the velocity
//! loop `u = k_v (u_cmd − v)`. At `c = 0` and an unbounded `a_max` it is
//! the built-in double integrator. Integrated by classical RK4 over each
//! `dt` with the command held (the current sampled at each stage).
//!
//! In a file: `[vehicle] model = "drag_point"`, `drag` (1/m, ≥ 0, default
//! 0.01), `a_max` (m/s², > 0, default 1), `k_v` (1/s, > 0, default 1).
//!
//! Run with `cargo run --release --example drag_vehicle`; a test
//! (`tests/example_vehicle.rs`) builds and runs it.

use serde::Deserialize;
use shoal::input::{nonneg, pos, InputError};
use shoal::vehicles::{AnyVehicle, Context, UsePlant, VehicleDecl, VehicleModel};
use shoal::Scenario;
use shoal_hydro::Water;
use shoal_sim::{Actuation, Plant};

/// The plant: see the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DragPoint {
    /// Quadratic drag coefficient `c` (1/m).
    pub drag: f64,
    /// Thrust bound on the acceleration's norm (m/s²).
    pub a_max: f64,
    /// Velocity-loop gain for first-order laws (1/s).
    pub k_v: f64,
}

impl DragPoint {
    /// `[ẋ, ẏ, v̇_x, v̇_y]` at state `s` under thrust `a`, `offset` s into
    /// the step.
    fn rate(&self, s: &[f64; 4], a: [f64; 2], water: &Water<'_>, offset: f64) -> [f64; 4] {
        let c = water.at(s[0], s[1], offset);
        let vr = [s[2] - c[0], s[3] - c[1]];
        let speed = vr[0].hypot(vr[1]);
        [
            s[2],
            s[3],
            a[0] - self.drag * speed * vr[0],
            a[1] - self.drag * speed * vr[1],
        ]
    }
}

impl Plant<2> for DragPoint {
    /// `[x, y, ẋ, ẏ]`.
    type State = [f64; 4];
    fn state_at(&self, pos: [f64; 2], vel: [f64; 2]) -> [f64; 4] {
        [pos[0], pos[1], vel[0], vel[1]]
    }
    fn pose(&self, s: &[f64; 4]) -> ([f64; 2], [f64; 2]) {
        ([s[0], s[1]], [s[2], s[3]])
    }
    fn step(
        &self,
        s: &[f64; 4],
        cmd: &[f64; 2],
        first_order: bool,
        dt: f64,
        water: Water<'_>,
    ) -> ([f64; 4], Actuation) {
        // The thrust asked for over the step, bounded in norm.
        let mut a = if first_order {
            [self.k_v * (cmd[0] - s[2]), self.k_v * (cmd[1] - s[3])]
        } else {
            *cmd
        };
        let norm = a[0].hypot(a[1]);
        let saturated = norm > self.a_max;
        if saturated {
            a = [a[0] * self.a_max / norm, a[1] * self.a_max / norm];
        }
        let at = |s: &[f64; 4], k: &[f64; 4], h: f64| -> [f64; 4] {
            std::array::from_fn(|c| s[c] + h * k[c])
        };
        let k1 = self.rate(s, a, &water, 0.0);
        let k2 = self.rate(&at(s, &k1, dt / 2.0), a, &water, dt / 2.0);
        let k3 = self.rate(&at(s, &k2, dt / 2.0), a, &water, dt / 2.0);
        let k4 = self.rate(&at(s, &k3, dt), a, &water, dt);
        let next =
            std::array::from_fn(|c| s[c] + dt / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]));
        (
            next,
            Actuation {
                effort: a[0].hypot(a[1]),
                saturated,
                ..Actuation::default()
            },
        )
    }
}

/// The model's declaration: `[vehicle] model = "drag_point"`.
#[derive(Debug)]
pub struct DragVehicle;

/// `[vehicle]` for the drag point.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    drag: Option<f64>,
    a_max: Option<f64>,
    k_v: Option<f64>,
}

impl VehicleDecl for DragVehicle {
    const NAME: &'static str = "drag_point";
    type Spec = Spec;
    type Vehicle = DragPoint;
    fn build(s: Spec, cx: &Context<'_>) -> Result<DragPoint, InputError> {
        Ok(DragPoint {
            drag: nonneg(cx.l, "vehicle.drag", s.drag, 0.01)?,
            a_max: pos(cx.l, "vehicle.a_max", s.a_max, 1.0)?,
            k_v: pos(cx.l, "vehicle.k_v", s.k_v, 1.0)?,
        })
    }
}

impl AnyVehicle for DragPoint {
    fn p(&self) -> usize {
        2
    }
    fn point_mass(&self) -> bool {
        true
    }
    fn k_v(&self) -> Option<f64> {
        Some(self.k_v)
    }
}

impl VehicleModel for DragPoint {
    fn with_plant<U: UsePlant>(&self, u: U) -> anyhow::Result<U::Out> {
        Ok(u.with2(*self))
    }
}

/// The built-in laws and vehicles, and this model.
pub type Registry =
    shoal::registry::With<shoal::laws::Builtin, (shoal::vehicles::Builtin, DragVehicle)>;

/// The bundled scenario `name` flown by drag points (`vehicle`: the
/// `[vehicle]` table's keys after `model`, TOML text), read with
/// [`Registry`].
pub fn with_vehicle(name: &str, vehicle: &str) -> Result<Scenario, InputError> {
    let path = shoal::resolve(name);
    let src = std::fs::read_to_string(&path)
        .map_err(|e| InputError::in_file(&path, format!("cannot read: {e}")))?;
    let text = format!("{src}\n[vehicle]\nmodel = \"drag_point\"\n{vehicle}\n");
    Scenario::parse_in::<Registry>(&path, &text, &[])
}

#[allow(dead_code)] // the test includes this file and calls the functions above
fn main() -> Result<(), Box<dyn std::error::Error>> {
    for (drag, a_max) in [(0.0, 1e9), (0.01, 5.0), (0.05, 2.0)] {
        let sc = with_vehicle("paper/fig5", &format!("drag = {drag}\na_max = {a_max}"))?;
        let s = shoal::simulate_in::<Registry>(&sc)?;
        println!(
            "paper/fig5 on drag points (c = {drag} 1/m, a_max = {a_max} m/s^2): final error {:.3} m, rms {:.3} m, thrust at its bound {:.1} s",
            s.overall.final_error,
            s.overall.rms_error,
            s.overall.saturation_time
        );
    }
    Ok(())
}
