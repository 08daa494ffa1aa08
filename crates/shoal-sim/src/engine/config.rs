//! Phase 0 — configuration and its validation: what a run is asked to do
//! ([`SimConfig`]) and who hears whom, as a rule ([`TopologySpec`]).
//!
//! These are the engine's own rules (a period that `dt` divides, positive
//! bounds, a loss probability below 1); the runner locates a violation in
//! the scenario file but does not restate the rule.

use crate::channel::Channel;
use crate::SimError;
use shoal_consensus::Neighbourhood;
use shoal_graph::Graph;

/// Run configuration. Times in seconds.
#[derive(Debug, Clone)]
pub struct SimConfig {
    /// Simulated duration (s).
    pub duration: f64,
    /// Plant integration step (s).
    pub dt: f64,
    /// Control and communication period (s); a whole multiple of `dt`.
    pub h: f64,
    /// Interval between recorded frames (s), rounded to whole steps.
    pub record_interval: f64,
    /// A planar error above this stops the run as diverged (m). The
    /// default, 10⁵ m (100 km), is far beyond any formation's scale and
    /// the paper's 300 m initial errors, yet stops an unstable run long
    /// before its numbers overflow.
    pub divergence_bound: f64,
    /// Band for the settling time (m).
    pub settle_band: f64,
    /// Time after which the error must stay within the band for a follower
    /// to count as settled (s): the transient ends here, and any later
    /// excursion beyond the band leaves it unsettled though it ends
    /// inside. `None`: the band need only hold from the last exit to the
    /// end. The runner sets the end of the leader's first leg for waypoint
    /// paths.
    pub settle_after: Option<f64>,
    /// The earth-frame ocean current (m/s; still water by default): a
    /// constant or a field ([`shoal_hydro::current`]), validated when built.
    pub current: shoal_hydro::Current,
    /// Depth (m, positive down) at which the planar fleet flies: where a
    /// depth-varying current is evaluated.
    pub depth: f64,
    /// The channel's stages (none: a perfect channel).
    pub channel: Channel,
    /// Seed of every random draw.
    pub seed: u64,
    /// Whether to use rayon for large fleets.
    pub parallel: bool,
    /// Law S: evaluate `λ_min(M̂)` every this many samples (≥ 1).
    pub connectivity_every: u64,
    /// Whether to compute the minimum inter-agent distance at records
    /// (when the safety distance is not watched at every sample).
    pub min_distance: bool,
    /// What the watch phase checks at every sample: separation and the
    /// depth envelope (nothing by default).
    pub safety: crate::safety::Safety,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            duration: 100.0,
            dt: 0.01,
            h: 0.01,
            record_interval: 0.1,
            divergence_bound: 1e5,
            settle_band: 1.0,
            settle_after: None,
            current: shoal_hydro::Current::still(),
            depth: 0.0,
            channel: Channel::perfect(),
            seed: 0,
            parallel: true,
            connectivity_every: 1,
            min_distance: true,
            safety: crate::safety::Safety::default(),
        }
    }
}

/// The step counts a valid configuration implies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Steps {
    /// Plant steps per control sample, `h/dt`.
    pub(crate) ratio: u64,
    /// Plant steps between recorded frames.
    pub(crate) record_every: u64,
    /// Plant steps of a full run.
    pub(crate) total: u64,
}

impl SimConfig {
    /// Checks every setting: the one place these rules live (the runner
    /// locates a violation in the scenario file through
    /// [`SimError::setting`]).
    pub fn validate(&self) -> Result<(), SimError> {
        self.steps().map(|_| ())
    }

    /// Checks every setting and returns the step counts.
    pub(crate) fn steps(&self) -> Result<Steps, SimError> {
        let c = self;
        let bad = |setting: &'static str, why: String| Err(SimError::OutOfRange { setting, why });
        for (name, v) in [
            ("duration", c.duration),
            ("dt", c.dt),
            ("h", c.h),
            ("record_interval", c.record_interval),
            ("divergence_bound", c.divergence_bound),
            ("settle_band", c.settle_band),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(name, format!("must be finite and > 0, got {v}"));
            }
        }
        c.safety.validate()?;
        if let Some(a) = c.settle_after {
            if !(a.is_finite() && a >= 0.0 && a < c.duration) {
                return bad(
                    "settle_after",
                    format!(
                        "must be a time in [0, duration) = [0, {}) s, got {a}",
                        c.duration
                    ),
                );
            }
        }
        if !c.depth.is_finite() {
            return bad("depth", format!("must be finite, got {}", c.depth));
        }
        let ratio_f = c.h / c.dt;
        let ratio = ratio_f.round();
        if ratio < 1.0 || (ratio_f - ratio).abs() > 1e-9 * ratio_f {
            return Err(SimError::DtDoesNotDivideH { dt: c.dt, h: c.h });
        }
        if c.dt > c.duration {
            return bad(
                "dt",
                format!(
                    "dt = {} s is longer than the duration {} s",
                    c.dt, c.duration
                ),
            );
        }
        if c.h > c.duration {
            return bad(
                "h",
                format!(
                    "h = {} s is longer than the duration {} s: no control sample after t = 0",
                    c.h, c.duration
                ),
            );
        }
        if c.record_interval < c.dt * (1.0 - 1e-9) {
            return bad(
                "record_interval",
                format!("{} s is shorter than dt = {} s", c.record_interval, c.dt),
            );
        }
        // Records are taken every whole number of steps: a record interval
        // between two would be rounded silently.
        let every_f = c.record_interval / c.dt;
        let every = every_f.round();
        if (every_f - every).abs() > 1e-9 * every_f {
            return bad(
                "record_interval",
                format!(
                    "{} s is not a whole number of steps dt = {} s (records are taken every k steps): use {} or {}",
                    c.record_interval,
                    c.dt,
                    every_f.floor().max(1.0) * c.dt,
                    every_f.ceil() * c.dt
                ),
            );
        }
        c.channel.validate()?;
        if c.connectivity_every == 0 {
            return bad("connectivity_every", "must be >= 1".into());
        }
        Ok(Steps {
            ratio: ratio as u64,
            record_every: ((c.record_interval / c.dt).round() as u64).max(1),
            total: (c.duration / c.dt).round() as u64,
        })
    }
}

/// Who hears whom, as a rule.
#[derive(Debug, Clone)]
pub enum TopologySpec {
    /// A fixed graph with leader links.
    Fixed(Graph),
    /// Radius neighbourhoods `‖η_i − η_j‖ < R` (law S) with weights `b`, `b_0`.
    Radius {
        /// Sensing radius `R` (m).
        radius: f64,
        /// Follower weight `b`.
        b: f64,
        /// Leader weight `b_0`.
        b0: f64,
    },
    /// Law C's maintained edge set.
    Maintained {
        /// Sensing radius `R` (m).
        radius: f64,
        /// Hysteresis `δ` (m).
        hysteresis: f64,
        /// Base follower weight `b⁰`.
        b0: f64,
        /// Base leader weight `b⁰_0`.
        b0_leader: f64,
    },
}

impl TopologySpec {
    /// The neighbourhood rule this topology implements.
    pub fn rule(&self) -> Neighbourhood {
        match self {
            TopologySpec::Fixed(_) => Neighbourhood::Fixed,
            TopologySpec::Radius { .. } => Neighbourhood::Radius,
            TopologySpec::Maintained { .. } => Neighbourhood::Maintained,
        }
    }

    /// Checks the rule's parameters.
    pub(crate) fn validate(&self) -> Result<(), SimError> {
        match self {
            TopologySpec::Fixed(_) => {}
            TopologySpec::Radius { radius, b, b0 } => {
                if !(*radius > 0.0 && radius.is_finite() && *b > 0.0 && *b0 > 0.0) {
                    return Err(SimError::Invalid(
                        "radius topology needs R > 0, b > 0, b0 > 0".into(),
                    ));
                }
            }
            TopologySpec::Maintained {
                radius,
                hysteresis,
                b0,
                b0_leader,
            } => {
                if !(*radius > 0.0 && radius.is_finite() && *b0 > 0.0 && *b0_leader > 0.0) {
                    return Err(SimError::Invalid(
                        "maintained topology needs R > 0 and positive weights".into(),
                    ));
                }
                if !(*hysteresis >= 0.0 && *hysteresis < *radius) {
                    return Err(SimError::Invalid(format!(
                        "hysteresis {hysteresis} must be in [0, R = {radius})"
                    )));
                }
            }
        }
        Ok(())
    }
}
