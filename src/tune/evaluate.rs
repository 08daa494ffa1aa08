//! One candidate of `shoal tune`: its scenario, `check`, then the
//! simulation over the seeds, and the score the optimiser ranks it by.
//!
//! A candidate that fails any `check` condition (docs/theory.md §6 and §10; an
//! undecided one counts as failed) is rejected before it is simulated. The
//! optimiser still needs to know *how far* from feasible a rejected
//! candidate is, or a start outside the feasible set (an exact sign
//! replaced by a thin boundary layer, say) leaves it on a flat plateau:
//! [`violation`] measures it, and the scores are ordered
//! ok < broken < violated < diverged < rejected, each class graded within.
//! Only an `ok` candidate can be the result: one whose run loses the
//! leader or an edge, breaks a safety limit (two followers closer than
//! the safety distance, a depth outside the envelope: docs/theory.md §14)
//! or diverges is never written.

use super::space::{round_sig, Relative, Space};
use crate::check::{check, Check};
use crate::scenario::Scenario;
use shoal_sim::Summary;
use std::path::Path;

/// Score offset of a run that lost a maintained edge or the leader (law S,
/// C): worse than any completed run (errors are far below 10⁶ m).
const BROKEN: f64 = 1e6;
/// Score offset of a run that broke a safety limit: worse than a broken
/// graph, better than a divergence.
const VIOLATED: f64 = 1e8;
/// Score of a run that diverged.
const DIVERGED: f64 = 1e9;
/// Score offset of a candidate `check` rejects, times `1 + violation`.
const REJECTED: f64 = 1e10;

/// The metrics `--objective` may weigh (all to be minimised).
pub const OBJECTIVE_METRICS: &[&str] = &[
    "rms_error",
    "final_error",
    "max_error",
    "settling_time",
    "effort",
    "chattering",
    "saturation_time",
];

/// What is minimised: a weighted sum of metrics, each averaged over the
/// seeds (`rms_error`, or `rms_error + 0.5*final_error`).
#[derive(Debug, Clone, PartialEq)]
pub struct Objective {
    /// `(weight, metric)`.
    pub terms: Vec<(f64, String)>,
}

impl Objective {
    /// Parses `metric`, or terms `[w*]metric` joined by `+`.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut terms = Vec::new();
        for term in text.split('+') {
            let term = term.trim();
            let (w, m) = match term.split_once('*') {
                Some((w, m)) => {
                    let w: f64 = w
                        .trim()
                        .parse()
                        .map_err(|_| format!("`{}` in `{term}` is not a number", w.trim()))?;
                    (w, m.trim())
                }
                None => (1.0, term),
            };
            if !(w.is_finite() && w > 0.0) {
                return Err(format!("the weight in `{term}` must be finite and > 0"));
            }
            if !OBJECTIVE_METRICS.contains(&m) {
                return Err(format!(
                    "`{m}` is not one of: {}",
                    OBJECTIVE_METRICS.join(", ")
                ));
            }
            terms.push((w, m.to_string()));
        }
        Ok(Self { terms })
    }

    /// As written back (`rms_error + 0.5*final_error`).
    pub fn text(&self) -> String {
        self.terms
            .iter()
            .map(|(w, m)| {
                if *w == 1.0 {
                    m.clone()
                } else {
                    format!("{w}*{m}")
                }
            })
            .collect::<Vec<_>>()
            .join(" + ")
    }

    /// Its unit when every term shares one (`m` for `rms_error +
    /// 0.5*final_error`), `""` otherwise.
    pub fn unit(&self) -> &'static str {
        let mut units = self.terms.iter().map(|(_, m)| crate::sweep::metric_unit(m));
        let first = units.next().unwrap_or("");
        if units.all(|u| u == first) {
            first
        } else {
            ""
        }
    }

    /// Its value for one run; a run that never settled counts its whole
    /// duration as settling time.
    fn value(&self, s: &Summary, duration: f64) -> f64 {
        self.terms
            .iter()
            .map(|(w, m)| {
                let v = match m.as_str() {
                    "settling_time" => s.overall.settling_time.unwrap_or(duration),
                    other => crate::sweep::metric(other, s).unwrap_or(f64::INFINITY),
                };
                w * v
            })
            .sum()
    }
}

/// How a candidate fared, from best to worst.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    /// Every condition holds and every run completed with its graph intact
    /// (it may still not have settled: that is what the objective weighs).
    Ok,
    /// Some run lost a maintained edge (law C) or the leader (law S).
    Broken,
    /// Some run broke a safety limit (separation, depth envelope).
    Violated,
    /// Some run diverged.
    Diverged,
    /// A `check` condition fails: not simulated.
    Rejected,
}

impl Status {
    /// As `history.csv` writes it.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Broken => "broken",
            Status::Violated => "violated",
            Status::Diverged => "diverged",
            Status::Rejected => "rejected",
        }
    }
}

/// The metrics of a candidate, averaged over its seeds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Metrics {
    /// RMS error (m).
    pub rms_error: f64,
    /// Final error (m).
    pub final_error: f64,
    /// Max error (m).
    pub max_error: f64,
    /// Settling time (s), when every seed's run settled.
    pub settling_time: Option<f64>,
    /// Control effort.
    pub effort: f64,
    /// Runs that ended outside the settling band.
    pub not_settled: usize,
}

/// One evaluated candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// The gains as simulated (γ itself, not its fraction).
    pub gains: Vec<f64>,
    /// The outcome class.
    pub status: Status,
    /// Names of the failing (or undecided) conditions.
    pub failed: Vec<String>,
    /// How far from feasible, for a rejected candidate (0 otherwise).
    pub violation: f64,
    /// The objective (mean over seeds); `None` unless simulated.
    pub objective: Option<f64>,
    /// The metrics; `None` unless simulated.
    pub metrics: Option<Metrics>,
    /// What went wrong in the runs (from `Summary::tracking`), first seed
    /// that had a problem.
    pub problems: Vec<String>,
}

impl Evaluation {
    /// The score the optimiser minimises.
    pub fn score(&self) -> f64 {
        let obj = self.objective.unwrap_or(0.0).min(BROKEN / 2.0);
        match self.status {
            Status::Ok => obj,
            Status::Broken => BROKEN + obj,
            Status::Violated => VIOLATED + obj,
            Status::Diverged => DIVERGED,
            Status::Rejected => REJECTED * (1.0 + self.violation),
        }
    }
}

/// A tuning problem: the file, what is searched and how it is scored.
pub struct Problem<'a> {
    /// The scenario file.
    pub path: &'a Path,
    /// The search space.
    pub space: &'a Space,
    /// The objective.
    pub objective: &'a Objective,
    /// The seeds every candidate runs with (`None`: the file's own).
    pub seeds: &'a [Option<u64>],
}

impl Problem<'_> {
    /// The `--set` overrides that give the scenario of `gains` (β and γ
    /// themselves, not relative).
    pub fn overrides(&self, gains: &[f64]) -> Vec<String> {
        let mut set: Vec<String> = self
            .space
            .gains
            .iter()
            .zip(gains)
            .map(|(g, v)| format!("{}={v:?}", g.key))
            .collect();
        if self.space.adds_layer {
            set.push("law.sign=\"boundary_layer\"".into());
        }
        set
    }

    fn load(&self, gains: Option<&[f64]>, seed: Option<u64>) -> anyhow::Result<Scenario> {
        let mut set = gains.map_or_else(Vec::new, |g| self.overrides(g));
        set.extend(seed.map(|s| format!("seed={s}")));
        let mut sc = Scenario::load(self.path, &set)?;
        // Candidates run side by side; each one stays on one thread.
        sc.config.parallel = false;
        Ok(sc)
    }

    /// Evaluates the candidate whose searched values are `values`
    /// (relative gains as their fractions or multiples, [`Space::values`]),
    /// or with `None` the file as it is. With `always_simulate` a rejected
    /// candidate is simulated anyway (for the "before" column).
    pub fn evaluate(
        &self,
        values: Option<&[f64]>,
        always_simulate: bool,
    ) -> anyhow::Result<Evaluation> {
        let mut gains = values.map_or_else(|| self.space.file_values(), <[f64]>::to_vec);
        let mut failed: Vec<String> = Vec::new();
        let mut violation = 0.0;
        let mut scenarios = Vec::with_capacity(self.seeds.len());
        if let Some(v) = values.filter(|_| self.space.has_relative()) {
            gains = self.realise(v, self.seeds[0])?;
        }
        for &seed in self.seeds {
            let sc = self.load(values.map(|_| gains.as_slice()), seed)?;
            let c = check(&sc)?;
            for cond in c.report.conditions.iter().filter(|c| !c.holds) {
                if !failed.contains(&cond.name) {
                    failed.push(cond.name.clone());
                }
            }
            violation = f64::max(violation, self::violation(&c));
            scenarios.push(sc);
        }
        let mut e = Evaluation {
            gains,
            status: Status::Rejected,
            failed,
            violation,
            objective: None,
            metrics: None,
            problems: Vec::new(),
        };
        if !e.failed.is_empty() && !always_simulate {
            return Ok(e);
        }
        let mut status = Status::Ok;
        let mut m = Metrics::default();
        let (mut objective, mut settled_all, mut settling) = (0.0, true, 0.0);
        for sc in &scenarios {
            let s = crate::run::simulate(sc)?;
            let t = s.tracking();
            let violations = s.violations();
            if e.problems.is_empty() {
                e.problems = violations.iter().map(|v| v.describe()).collect();
                e.problems.extend(t.problems(sc.config.settle_band, sc.n()));
            }
            status = status.max(if s.diverged() {
                Status::Diverged
            } else if !violations.is_empty() {
                Status::Violated
            } else if t.edge_breaks > 0 || t.leader_lost_at.is_some() {
                Status::Broken
            } else {
                Status::Ok
            });
            objective += self.objective.value(&s, sc.config.duration);
            let o = &s.overall;
            m.rms_error += o.rms_error;
            m.final_error += o.final_error;
            m.max_error += o.max_error;
            m.effort += o.effort;
            m.not_settled += usize::from(!t.settled);
            match o.settling_time {
                Some(ts) => settling += ts,
                None => settled_all = false,
            }
        }
        let k = scenarios.len() as f64;
        m.rms_error /= k;
        m.final_error /= k;
        m.max_error /= k;
        m.effort /= k;
        m.settling_time = settled_all.then_some(settling / k);
        e.objective = Some(objective / k);
        e.metrics = Some(m);
        if e.failed.is_empty() {
            e.status = status;
        }
        Ok(e)
    }

    /// The gains of searched values `v` whose relative ones (γ, β) are
    /// turned into gains with the bounds `check` reports for this
    /// candidate: a probe with γ small and β as in the file (any valid
    /// values serve; neither bound depends on γ or β).
    fn realise(&self, v: &[f64], seed: Option<u64>) -> anyhow::Result<Vec<f64>> {
        let probe: Vec<f64> = self
            .space
            .gains
            .iter()
            .zip(v)
            .map(|(g, &x)| match g.relative {
                Some(Relative::GammaMax) => 1e-3,
                Some(Relative::BetaMin) => g.file.unwrap_or(1.0),
                None => x,
            })
            .collect();
        let r = check(&self.load(Some(&probe), seed)?)?.report;
        Ok(self
            .space
            .gains
            .iter()
            .zip(v)
            .map(|(g, &x)| match g.relative {
                Some(Relative::GammaMax) => round_sig(x * r.figure("gamma_max").unwrap_or(1.0)),
                Some(Relative::BetaMin) => round_sig(x * r.figure("beta_min").unwrap_or(1.0)),
                None => x,
            })
            .collect())
    }
}

/// How far a checked candidate is from satisfying every condition: one per
/// failing condition, plus by how much each measured one fails — the ZOH
/// spectral radii above 1 (outside and inside the boundary layer) and the
/// feed-forward peaks above the thrust limits (relative).
pub fn violation(c: &Check) -> f64 {
    let r = &c.report;
    let failing = r.conditions.iter().filter(|c| !c.holds).count() as f64;
    if failing == 0.0 {
        return 0.0;
    }
    let excess = |rho: f64| (rho - 1.0).max(0.0);
    let mut v = failing + excess(r.zoh.spectral_radius);
    if let Some(z) = &r.zoh_layer {
        v += excess(z.spectral_radius);
    }
    if let Some(f) = &c.feasibility {
        for k in f.exceeded() {
            v += f.peaks[k].tau / f.limits[k] - 1.0;
        }
    }
    if v.is_finite() {
        v
    } else {
        1e6
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn objectives_parse_and_refuse() {
        let o = Objective::parse("rms_error + 0.5*final_error").unwrap();
        assert_eq!(
            o.terms,
            vec![(1.0, "rms_error".into()), (0.5, "final_error".into())]
        );
        assert_eq!(o.text(), "rms_error + 0.5*final_error");
        assert!(Objective::parse("rms")
            .unwrap_err()
            .contains("is not one of"));
        assert!(Objective::parse("-1*rms_error").is_err());
        assert!(Objective::parse("x*rms_error").is_err());
    }

    #[test]
    fn scores_order_the_classes() {
        let e = |status, objective: Option<f64>, violation| Evaluation {
            gains: vec![],
            status,
            failed: vec![],
            violation,
            objective,
            metrics: None,
            problems: vec![],
        };
        let ok = e(Status::Ok, Some(1e5), 0.0).score();
        let broken = e(Status::Broken, Some(0.1), 0.0).score();
        let violated = e(Status::Violated, Some(1.0), 0.0).score();
        let diverged = e(Status::Diverged, Some(1.0), 0.0).score();
        let near = e(Status::Rejected, None, 1.2).score();
        let far = e(Status::Rejected, None, 40.0).score();
        assert!(ok < broken && broken < violated && violated < diverged);
        assert!(diverged < near && near < far);
    }
}
