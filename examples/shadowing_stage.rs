//! A channel stage with per-link state, defined outside the workspace
//! crates and run through the engine on a bundled scenario with public API
//! only — the proof that a stateful channel effect is one file
//! (docs/architecture.md, "How to extend").
//!
//! **The stage.** Correlated log-normal shadowing (Gudmundson's model,
//! "Correlation model for shadow fading in mobile radio systems",
//! Electronics Letters 27(23), 1991, applied per acoustic link): each
//! directed link carries a shadowing term `x` (dB) that evolves as a
//! first-order autoregression, one step per due packet,
//!
//! `x ← ρ x + √(1 − ρ²) σ w`,  `w ~ N(0, 1)`,
//!
//! starting from its stationary law `N(0, σ²)`, and a packet is lost when
//! the spreading loss beyond a reference range plus the shadowing exceeds
//! the link's margin: `20 log₁₀(max(d, d₀)/d₀) + x > margin`. With `ρ`
//! near 1 a link that fades stays faded for about `1/(1 − ρ)` packets; the
//! marginal loss rate at a fixed range does not depend on `ρ`.
//!
//! **Its declaration** ([`SHADOWING`]): the `[[channel.stages]]` table
//! that names it (`kind = "shadowing"`, `margin_db`, `sigma_db`, `rho`,
//! `reference`); [`Registry`] adds it to the built-in stages, so a
//! scenario file can list it with the others.
//!
//! Run with `cargo run --release --example shadowing_stage`; a test
//! (`tests/example_stage.rs`) builds and runs it.

use rand::Rng;
use rand_distr::StandardNormal;
use shoal::table::Kind;
use shoal::Scenario;
use shoal_consensus::LawB;
use shoal_sim::channel::stages::{Packet, Stage, StageError, StageRng};
use shoal_sim::Channel;
use shoal_sim::{Engine, PointMass2, Summary};

/// Correlated shadowing (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shadowing {
    /// Link margin at the reference range (dB).
    pub margin_db: f64,
    /// Standard deviation of the shadowing (dB).
    pub sigma_db: f64,
    /// Correlation of the shadowing from one packet to the next, in [0, 1).
    pub rho: f64,
    /// Reference range `d₀` (m): no spreading loss within it.
    pub reference: f64,
}

impl Stage for Shadowing {
    /// The link's shadowing term (dB); `None` before its first packet.
    type Link = Option<f64>;

    fn drops(&self, packet: &Packet, link: &mut Option<f64>, rng: &mut StageRng) -> bool {
        let w: f64 = rng.sample(StandardNormal);
        let x = match *link {
            None => self.sigma_db * w,
            Some(x) => self.rho * x + (1.0 - self.rho * self.rho).sqrt() * self.sigma_db * w,
        };
        *link = Some(x);
        let spreading = 20.0 * (packet.route.range.max(self.reference) / self.reference).log10();
        spreading + x > self.margin_db
    }

    fn validate(&self) -> Result<(), StageError> {
        if !(0.0..1.0).contains(&self.rho) {
            return Err(StageError::new(
                "rho",
                format!("{} must be in [0, 1)", self.rho),
            ));
        }
        if !(self.sigma_db.is_finite() && self.sigma_db >= 0.0) {
            return Err(StageError::new("sigma_db", "must be finite and >= 0"));
        }
        if !(self.reference.is_finite() && self.reference > 0.0) {
            return Err(StageError::new("reference", "must be finite and > 0"));
        }
        if !self.margin_db.is_finite() {
            return Err(StageError::new("margin_db", "must be finite"));
        }
        Ok(())
    }
}

/// The stage as `[[channel.stages]]` names it: its keys and defaults.
pub const SHADOWING: Kind<Channel> = Kind {
    name: "shadowing",
    keys: &["margin_db", "sigma_db", "rho", "reference"],
    read: |r| {
        Ok(shoal::stages::one(Shadowing {
            margin_db: r.number("margin_db")?,
            sigma_db: r.number("sigma_db")?,
            rho: r.number_or("rho", 0.0)?,
            reference: r.number_or("reference", 1.0)?,
        }))
    },
};

/// The built-in laws, vehicles, current fields and stages, and this stage.
pub struct Registry;

impl shoal::registry::Registry for Registry {
    type Laws = shoal::laws::Builtin;
    type Vehicles = shoal::vehicles::Builtin;
    fn stages(out: &mut Vec<Kind<Channel>>) {
        out.extend_from_slice(shoal::stages::BUILTIN);
        out.push(SHADOWING);
    }
}

/// Runs the bundled scenario `name` (a law-B scenario of point masses,
/// such as `paper/fig5`) with `stage` after the scenario's own channel.
pub fn run_on(name: &str, stage: Shadowing) -> Result<Summary, Box<dyn std::error::Error>> {
    let sc = Scenario::load(&shoal::resolve(name), &[])?;
    let mut config = sc.config.clone();
    config.channel = config.channel.then(stage);
    let law = *sc
        .law
        .get::<LawB>()
        .ok_or_else(|| format!("{name} is not a law-B scenario"))?;
    let engine = Engine::new(
        law,
        PointMass2::default(),
        sc.leader.boxed(),
        sc.formation.clone(),
        sc.topology.clone(),
        config,
    )?;
    let mut world = engine.world(&sc.initial_p::<2>())?;
    Ok(engine.run(&mut world, &mut ()))
}

/// Fig. 5's fleet behind a fading link: 6 dB of margin at 100 m, 4 dB of
/// shadowing correlated over ~20 packets.
pub fn example_stage() -> Shadowing {
    Shadowing {
        margin_db: 6.0,
        sigma_db: 4.0,
        rho: 0.95,
        reference: 100.0,
    }
}

#[allow(dead_code)]
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let s = run_on("paper/fig5", example_stage())?;
    let p = s.packets.expect("a channel with a stage counts packets");
    println!(
        "paper/fig5 with correlated shadowing: {} of {} packets lost ({:.1} %), final error {:.3} m, {:?}",
        p.lost,
        p.sent,
        100.0 * p.lost as f64 / p.sent as f64,
        s.overall.final_error,
        s.outcome
    );
    Ok(())
}
