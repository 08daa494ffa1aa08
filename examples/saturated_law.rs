//! A control law defined outside the workspace crates, run through the
//! engine on a bundled scenario with public API only — the proof that the
//! law is the unit of extension (docs/architecture.md, "How to extend").
//!
//! **The law.** Bounded-input consensus for double integrators, after
//! W. Ren, "On consensus algorithms for double-integrator dynamics", IEEE
//! Trans. Automatic Control 53(6):1503–1509, 2008 (the algorithm with
//! bounded control inputs), with the virtual leader as node 0:
//!
//! `u_i = −Σ_{j∈N_i∪{0}} a_ij [ k_p tanh((ξ_i − ξ_j)/ℓ_p) + k_v tanh((v_i − v_j)/ℓ_v) ]`
//!
//! per coordinate, so `|u_i| ≤ (k_p + k_v) Σ_j a_ij` whatever the error: a
//! thruster-friendly alternative to law B, whose linear part commands
//! `−Mη̃` (thousands of m/s² from the paper's 300 m initial errors).
//! Near consensus it is linear, `u ≈ −(k_p/ℓ_p)Mη̃ − (k_v/ℓ_v)Mṽ`.
//!
//! **Its theorem** (what `Theorem::analyse` reports). Ren's result is for a
//! leaderless fleet or, with the leader as a node without neighbours, a
//! leader of constant velocity: the conditions are `M > 0` and a leader of
//! zero acceleration. Under an accelerating leader (as in Fig. 5) the error
//! stays bounded but does not vanish. Sampled data: the ZOH test of the
//! linearisation, a second-order loop with position gain `(k_p/ℓ_p)λ` and
//! velocity gain `(k_v/ℓ_v)λ` per eigenvalue λ of M.
//!
//! **Its declaration** ([`Saturated`]): the `[law]` table a scenario file
//! gives it (`kind = "saturated"`, `kp`, `lp`, `kv`, `lv`), the ranges and
//! the construction, in this file; [`Registry`] is the one line that adds
//! it to the built-in laws, so `Scenario::load_in::<Registry>` reads files
//! that name it, and `check`, `run` and every figure of the runner work on
//! it as on a built-in law.
//!
//! Run with `cargo run --release --example saturated_law`; a test
//! (`tests/example_law.rs`) builds and runs it.

use serde::Deserialize;
use shoal::input::{pos, InputError, Locator};
use shoal::laws::{LawDecl, LawSetup};
use shoal::Scenario;
use shoal_consensus::laws::diff;
use shoal_consensus::{
    rel, CheckInput, Condition, Inbox, Law, LawB, Order, Report, SignFn, Theorem, Zoh,
};
use shoal_graph::algebra::SpectralData;
use shoal_graph::spectrum::SpectrumError;
use shoal_sim::{Engine, Frame, Observer, PointMass2, Summary};

/// Ren's bounded-input consensus law (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SaturatedLaw {
    /// Position gain `k_p` (m/s² per unit weight): the position term's bound.
    pub kp: f64,
    /// Position scale `ℓ_p` (m): the error at which the term saturates.
    pub lp: f64,
    /// Velocity gain `k_v` (m/s² per unit weight).
    pub kv: f64,
    /// Velocity scale `ℓ_v` (m/s).
    pub lv: f64,
}

impl<const P: usize> Law<P> for SaturatedLaw {
    fn name(&self) -> &'static str {
        "saturated"
    }
    fn order(&self) -> Order {
        Order::Second
    }
    fn command<I: Inbox<P>>(&self, i: usize, inbox: &I) -> [f64; P] {
        let (xi, vi) = inbox.own(i);
        let mut u = [0.0; P];
        inbox.for_each_heard(i, |h| {
            let dp = rel(&xi, &h.pos, inbox.third());
            let dv = diff(&vi, &h.vel);
            for k in 0..P {
                u[k] -= h.weight
                    * (self.kp * (dp[k] / self.lp).tanh() + self.kv * (dv[k] / self.lv).tanh());
            }
        });
        u
    }
}

impl Theorem for SaturatedLaw {
    fn analyse(&self, input: &CheckInput<'_>) -> Result<Report, SpectrumError> {
        let (mut r, spec): (Report, SpectralData) = Report::start("saturated", input)?;
        r.conditions.push(Condition::new(
            "leader acceleration zero",
            input.phi_a <= 1e-12,
            format!(
                "phi_a = {:.6}; Ren (2008) covers a leader of constant velocity",
                input.phi_a
            ),
        ));
        // The linearisation u = −(kp/lp)λη − (kv/lp)λv is the second-order
        // form −λ'η − α'λ'v with λ' = (kp/lp)λ and α' = (kv/lv)/(kp/lp).
        let scale = self.kp / self.lp;
        let alpha = (self.kv / self.lv) / scale;
        let scaled = SpectralData {
            extremes: spec.extremes.scaled(scale),
            eigenvalues: spec
                .eigenvalues
                .as_ref()
                .map(|ev| ev.iter().map(|l| scale * l).collect()),
        };
        r.set_zoh(Zoh::second_order(&scaled, alpha, input.h));
        r.notes.push(format!(
            "commands are bounded by (kp + kv) sum_j a_ij = {} x the row weight",
            self.kp + self.kv
        ));
        Ok(r)
    }
}

/// The law's declaration: `[law] kind = "saturated"`.
#[derive(Debug)]
pub struct Saturated;

/// `[law]` for the saturated law (each gain > 0; the scales default to 1).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    kp: f64,
    lp: Option<f64>,
    kv: f64,
    lv: Option<f64>,
}

impl LawDecl for Saturated {
    const NAME: &'static str = "saturated";
    type Spec = Spec;
    type Law = SaturatedLaw;
    fn build(s: Spec, l: &Locator<'_>) -> Result<LawSetup<SaturatedLaw>, InputError> {
        let law = SaturatedLaw {
            kp: pos(l, "law.kp", Some(s.kp), 0.0)?,
            lp: pos(l, "law.lp", s.lp, 1.0)?,
            kv: pos(l, "law.kv", Some(s.kv), 0.0)?,
            lv: pos(l, "law.lv", s.lv, 1.0)?,
        };
        let gains = vec![
            ("kp", law.kp),
            ("lp", law.lp),
            ("kv", law.kv),
            ("lv", law.lv),
        ];
        Ok(LawSetup::fixed(law, gains, SignFn::Exact))
    }
}

/// The built-in laws and vehicles, and this law.
pub type Registry =
    shoal::registry::With<(shoal::laws::Builtin, Saturated), shoal::vehicles::Builtin>;

/// The bundled scenario `name` with its `[law]` table replaced by
/// `law_table` (TOML text), read with [`Registry`].
pub fn with_law(name: &str, law_table: &str) -> Result<Scenario, InputError> {
    let path = shoal::resolve(name);
    let src = std::fs::read_to_string(&path)
        .map_err(|e| InputError::in_file(&path, format!("cannot read: {e}")))?;
    let mut doc: toml::Table = toml::from_str(&src).expect("a bundled scenario is valid TOML");
    doc.insert(
        "law".into(),
        toml::Value::Table(toml::from_str(law_table).expect("valid TOML")),
    );
    let text = toml::to_string(&doc).expect("a table writes as TOML");
    Scenario::parse_in::<Registry>(&path, &text, &[])
}

/// The largest command component any follower held over a run.
#[derive(Debug, Default)]
pub struct PeakCommand(pub f64);

impl<const P: usize> Observer<P> for PeakCommand {
    fn record(&mut self, f: &Frame<'_, P>) {
        for a in f.agents {
            for c in &a.cmd[..2] {
                self.0 = self.0.max(c.abs());
            }
        }
    }
}

/// Runs `law` on the bundled scenario `name` (its graph, leader, initial
/// states and timing, with double-integrator followers): the summary, the
/// largest command held, and the law's theorem report.
pub fn run_on<L: Law<2> + Theorem>(
    name: &str,
    law: L,
) -> Result<(Summary, f64, Report), Box<dyn std::error::Error>> {
    let sc = Scenario::load(&shoal::resolve(name), &[])?;
    let report = law.check(&CheckInput {
        graph: &sc.graph,
        phi_v: sc
            .leader
            .boxed()
            .bounds(0.0, sc.config.duration, false)
            .phi_v,
        phi_a: sc
            .leader
            .boxed()
            .bounds(0.0, sc.config.duration, false)
            .phi_a,
        h: sc.config.h,
        initial: None,
        tolerance: sc.tolerance,
        ends: None,
    })?;
    let engine = Engine::new(
        law,
        PointMass2::default(),
        sc.leader.boxed(),
        sc.formation.clone(),
        sc.topology.clone(),
        sc.config.clone(),
    )?;
    let mut world = engine.world(&sc.initial_p::<2>())?;
    let mut peak = PeakCommand::default();
    let summary = engine.run(&mut world, &mut peak);
    Ok((summary, peak.0, report))
}

/// The example's law on Fig. 5's scenario: linear part equal to law B's
/// near zero (`k_p/ℓ_p = 1`, `k_v/ℓ_v = α = 0.3`), bounded by 8 m/s² per
/// unit weight.
pub fn example_law() -> SaturatedLaw {
    SaturatedLaw {
        kp: 5.0,
        lp: 5.0,
        kv: 3.0,
        lv: 10.0,
    }
}

#[allow(dead_code)] // the test includes this file and calls the functions above
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let law = example_law();
    let (s, peak, report) = run_on("paper/fig5", law)?;
    println!("saturated law on paper/fig5 (Ren 2008, bounded inputs)");
    for c in &report.conditions {
        let verdict = if c.holds { "ok" } else { "FAIL" };
        println!("  [{verdict}] {:<28} {}", c.name, c.detail);
    }
    println!(
        "  final error {:.3} m, rms {:.3} m, largest command {peak:.2} m/s^2",
        s.overall.final_error, s.overall.rms_error
    );
    let b = LawB {
        alpha: 0.3,
        beta: 2.0,
        gamma: 0.7,
        sign: SignFn::Exact,
    };
    let (sb, peak_b, _) = run_on("paper/fig5", b)?;
    println!(
        "law B on the same scenario: final error {:.3} m, rms {:.3} m, largest command {peak_b:.2} m/s^2",
        sb.overall.final_error, sb.overall.rms_error
    );
    Ok(())
}
