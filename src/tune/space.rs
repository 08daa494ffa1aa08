//! The search space of `shoal tune` (docs/theory.md §11): which gains a scenario's law
//! has, their bounds, and the map between gains and the optimiser's unit box.
//!
//! Every gain is searched on `[lo, hi]`, on a log scale (all of them span
//! decades); the optimiser sees `u ∈ [0, 1]` per gain with
//! `gain = lo (hi/lo)^u`. Bounds are wide on purpose (two decades either
//! side of the file's value): the theorems' own bounds (β above its bound,
//! γ below γ_max(α), the ZOH limits on h) are enforced by `check` on every
//! candidate, not by the box, because they move with the other gains.
//! γ and β are searched relative to their theorem bounds, which move with
//! the other gains (γ_max with α; β's bound with the weights b, b⁰ of laws
//! S and C): γ as the fraction `γ/γ_max(α, λ_min)` in
//! `[GAMMA_FRACTION_LO, GAMMA_FRACTION_HI]`, β as the multiple `β/β_min`
//! in `[BETA_FACTOR_LO, BETA_FACTOR_HI]` (laws F, B, S, C; law A's β only
//! needs to be positive and is searched around the file's value). The
//! candidate's own bounds come from `check` of the candidate
//! (the figures `gamma_max` and `beta_min` of its `Report`).
//!
//! Candidates are rounded to [`SIGNIFICANT`] significant digits before
//! they are evaluated, so the `tuned.toml` written from the best one
//! reproduces its evaluation exactly.

use crate::scenario::Scenario;
use shoal_consensus::{Report, SignFn};

/// Significant digits of a tuned gain (what `tuned.toml` holds).
pub const SIGNIFICANT: usize = 3;

/// How far the box reaches either side of the file's value (a factor).
const SPAN: f64 = 100.0;

/// How far below the file's value the follower weight `b` is searched.
const WEIGHT_SPAN_BELOW: f64 = 1e4;

/// γ's range as a fraction of γ_max(α): the theorem needs `0 < γ < γ_max`;
/// the ends keep a margin from both.
pub const GAMMA_FRACTION_LO: f64 = 0.02;
/// See [`GAMMA_FRACTION_LO`].
pub const GAMMA_FRACTION_HI: f64 = 0.98;

/// β's range as a multiple of its theorem bound β_min: just above it (the
/// theorem needs `β > β_min`) to two decades above.
pub const BETA_FACTOR_LO: f64 = 1.02;
/// See [`BETA_FACTOR_LO`].
pub const BETA_FACTOR_HI: f64 = 100.0;

/// Below this ratio of the follower weight to the leader weight (`b/b⁰`)
/// the neighbour terms are negligible: each follower tracks the leader
/// alone, and law C's connectivity maintenance (which acts through `b`)
/// does nearly nothing. `tune` warns when its gains end there.
pub const COUPLING_NEGLIGIBLE: f64 = 0.01;

/// A box for one gain set by the user (`--bounds name=lo:hi`), in the
/// gain's own unit (β and γ themselves, not relative to their bounds).
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    /// The gain's name (one of those `shoal tune --gains` accepts).
    pub name: String,
    /// Lower end (> 0).
    pub lo: f64,
    /// Upper end (> `lo`).
    pub hi: f64,
}

impl std::str::FromStr for Bound {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (name, range) = s
            .split_once('=')
            .ok_or("expected NAME=LO:HI, e.g. b=0.1:10")?;
        let (lo, hi) = range
            .split_once(':')
            .ok_or("expected NAME=LO:HI, e.g. b=0.1:10")?;
        let num = |v: &str| {
            v.trim()
                .parse::<f64>()
                .map_err(|_| format!("`{v}` is not a number"))
        };
        let (lo, hi) = (num(lo)?, num(hi)?);
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
            return Err(format!(
                "need 0 < LO < HI (the search is on a log scale), got {lo}:{hi}"
            ));
        }
        Ok(Self {
            name: name.trim().to_string(),
            lo,
            hi,
        })
    }
}

/// A gain searched relative to a bound `check` reports for the candidate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Relative {
    /// `γ = f · γ_max(α, λ_min)`.
    GammaMax,
    /// `β = m · β_min`.
    BetaMin,
}

/// One searched gain.
#[derive(Debug, Clone, PartialEq)]
pub struct Gain {
    /// The name used on the command line, in tables and in `history.csv`.
    pub name: &'static str,
    /// Its dotted key in the scenario file.
    pub key: &'static str,
    /// The starting value (the file's, or [`Space::new`]'s choice when the
    /// file has none, e.g. ε for an exact sign).
    pub start: f64,
    /// The value in the file (`None` for ε when the file's sign is exact);
    /// γ itself, not its fraction.
    pub file: Option<f64>,
    /// Searched relative to a bound: `start`, `lo`, `hi` are then the
    /// fraction or multiple, `file` the gain itself.
    pub relative: Option<Relative>,
    /// That bound for the file's own gains (`β_min` or `γ_max(α)`): what
    /// turns the relative box into the gain's unit for people (the
    /// candidate's own bound moves with the other gains).
    pub file_bound: Option<f64>,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

impl Gain {
    fn around(name: &'static str, key: &'static str, start: f64) -> Self {
        Self {
            name,
            key,
            start,
            file: Some(start),
            relative: None,
            file_bound: None,
            lo: start / SPAN,
            hi: start * SPAN,
        }
    }

    /// The value at `u ∈ [0, 1]` (log scale between the bounds), rounded.
    pub fn at(&self, u: f64) -> f64 {
        round_sig(self.lo * (self.hi / self.lo).powf(u.clamp(0.0, 1.0)))
    }

    /// The box coordinate of `v` (clamped to the box).
    pub fn unit(&self, v: f64) -> f64 {
        ((v / self.lo).ln() / (self.hi / self.lo).ln()).clamp(0.0, 1.0)
    }
}

/// The gains of one scenario's law, in a fixed order.
#[derive(Debug, Clone, PartialEq)]
pub struct Space {
    /// The searched gains.
    pub gains: Vec<Gain>,
    /// Whether the file's sign is exact and ε is searched: candidates then
    /// use `sign = "boundary_layer"`.
    pub adds_layer: bool,
    /// The file's follower and leader weights `(b, b⁰)`, for rules that
    /// have them (laws S, C).
    pub weights: Option<(f64, f64)>,
}

/// The gain names a law can search, for `--gains` and error messages.
pub fn names(sc: &Scenario) -> Vec<&'static str> {
    let mut v: Vec<&'static str> = sc.law.gains().iter().map(|g| g.0).collect();
    v.retain(|n| *n != "radius");
    v.push("epsilon");
    // The neighbourhood weights the law's declaration says are worth
    // searching (crate::laws).
    v.extend(sc.law.tuned_weights());
    if sc.vehicle.k_v().is_some() && first_order(sc) {
        v.push("k_v");
    }
    v
}

/// The velocity loop `k_v` only turns a first-order law's command into the
/// vehicle's input; second-order laws command the acceleration or force.
fn first_order(sc: &Scenario) -> bool {
    sc.law.order() == shoal_consensus::Order::First
}

impl Space {
    /// The space of `sc`'s law, restricted to `only` when given (names from
    /// [`names`]; an unknown name is an error naming the known ones).
    /// `report` is `check`'s report of the file as it is: its sampled sign
    /// band sets ε's range.
    ///
    /// `bounds` replaces the box of the gains it names (in their own unit;
    /// β's and γ's are turned into multiples of the file's `β_min`,
    /// `γ_max`).
    pub fn new(
        sc: &Scenario,
        report: &Report,
        only: Option<&[String]>,
        bounds: &[Bound],
    ) -> Result<Self, String> {
        let known = names(sc);
        if let Some(only) = only {
            for n in only {
                if !known.contains(&n.as_str()) {
                    return Err(format!(
                        "`{n}` is not a gain of law {} here; it has: {}",
                        sc.law.name(),
                        known.join(", ")
                    ));
                }
            }
            if only.is_empty() {
                return Err("no gain to search".into());
            }
        }
        let wanted = |n: &str| only.is_none_or(|o| o.iter().any(|x| x == n));
        let mut gains = Vec::new();
        let mut adds_layer = false;
        for &(name, value) in sc.law.gains() {
            if !wanted(name) {
                continue;
            }
            match name {
                "alpha" => {
                    // α = 0 is allowed by the laws; the search is centred on
                    // a modest value then.
                    let mut g =
                        Gain::around("alpha", "law.alpha", if value > 0.0 { value } else { 0.1 });
                    g.file = Some(value);
                    gains.push(g);
                }
                "beta" => gains.push(match report.figure("beta_min").filter(|b| *b > 0.0) {
                    Some(bmin) => Gain {
                        name: "beta",
                        key: "law.beta",
                        start: (value / bmin).clamp(BETA_FACTOR_LO, BETA_FACTOR_HI),
                        file: Some(value),
                        relative: Some(Relative::BetaMin),
                        file_bound: Some(bmin),
                        lo: BETA_FACTOR_LO,
                        hi: BETA_FACTOR_HI,
                    },
                    None => Gain::around("beta", "law.beta", value),
                }),
                "gamma" => {
                    let gmax = report.figure("gamma_max");
                    let f = gmax
                        .map_or(0.5, |g| value / g)
                        .clamp(GAMMA_FRACTION_LO, GAMMA_FRACTION_HI);
                    gains.push(Gain {
                        name: "gamma",
                        key: "law.gamma",
                        start: f,
                        file: Some(value),
                        relative: Some(Relative::GammaMax),
                        file_bound: gmax,
                        lo: GAMMA_FRACTION_LO,
                        hi: GAMMA_FRACTION_HI,
                    });
                }
                _ => {}
            }
        }
        if wanted("epsilon") {
            let band = sc.config.settle_band;
            // The band the sampled exact sign term chatters in (docs/theory.md §10).
            let chatter = report.sign_band.as_ref().map_or(0.0, |s| s.metres);
            let (start, file) = match sc.law.sign {
                SignFn::BoundaryLayer { eps } => (eps, Some(eps)),
                SignFn::Exact => {
                    adds_layer = true;
                    // A layer as wide as the chatter band takes the chatter
                    // out; never thinner than the settling band.
                    (chatter.max(band), None)
                }
            };
            // Up to ten times the chatter band: beyond it the layer holds
            // the whole run and the law is linear.
            gains.push(Gain {
                name: "epsilon",
                key: "law.epsilon",
                start,
                file,
                relative: None,
                file_bound: None,
                lo: start.min(band) / SPAN,
                hi: 10.0 * start.max(band).max(chatter),
            });
        }
        let rule = crate::neighbourhoods::of(sc.topology.rule());
        let weights = rule.weights(&sc.topology);
        if let Some((b, b0)) = weights {
            if wanted("b") && sc.law.tunes_weight("b") {
                // The follower weight may matter far less than the
                // leader's (on fig7 the best b is ~10⁻⁴ of the file's).
                let mut g = Gain::around("b", "law.b", b);
                g.lo = b / WEIGHT_SPAN_BELOW;
                gains.push(g);
            }
            if wanted("b0") && sc.law.tunes_weight("b0") {
                gains.push(Gain::around("b0", "law.b0", b0));
            }
        }
        if let Some(k) = sc
            .vehicle
            .k_v()
            .filter(|_| wanted("k_v") && first_order(sc))
        {
            gains.push(Gain::around("k_v", "vehicle.k_v", k));
        }
        for b in bounds {
            let searched: Vec<&str> = gains.iter().map(|g| g.name).collect();
            let Some(g) = gains.iter_mut().find(|g| g.name == b.name) else {
                return Err(format!(
                    "--bounds {}: not a searched gain here; searched: {}",
                    b.name,
                    searched.join(", ")
                ));
            };
            // The file's bound turns β and γ into the multiples searched.
            let scale = match g.relative {
                None => 1.0,
                Some(_) => g.file_bound.ok_or_else(|| {
                    format!("--bounds {}: the file has no bound to scale it by", b.name)
                })?,
            };
            g.lo = b.lo / scale;
            g.hi = b.hi / scale;
            g.start = g.start.clamp(g.lo, g.hi);
        }
        Ok(Self {
            gains,
            adds_layer,
            weights,
        })
    }

    /// `b/b⁰` of `gains` (values in [`Space::gains`]'s order; the file's
    /// weight for one not searched), when the rule has both weights.
    pub fn coupling(&self, gains: &[f64]) -> Option<f64> {
        let (b, b0) = self.weights?;
        let of = |name: &str, file: f64| {
            self.gains
                .iter()
                .position(|g| g.name == name)
                .map_or(file, |k| gains[k])
        };
        Some(of("b", b) / of("b0", b0))
    }

    /// The box point of the starting gains.
    pub fn start(&self) -> Vec<f64> {
        self.gains.iter().map(|g| g.unit(g.start)).collect()
    }

    /// The searched values at box point `u` (rounded; relative gains as
    /// their fraction or multiple, [`Gain::relative`]).
    pub fn values(&self, u: &[f64]) -> Vec<f64> {
        self.gains.iter().zip(u).map(|(g, &u)| g.at(u)).collect()
    }

    /// The gains as the file has them (β and γ themselves, not relative;
    /// NaN for an ε the file does not have).
    pub fn file_values(&self) -> Vec<f64> {
        self.gains
            .iter()
            .map(|g| g.file.unwrap_or(f64::NAN))
            .collect()
    }

    /// Whether some gain is searched relative to a bound.
    pub fn has_relative(&self) -> bool {
        self.gains.iter().any(|g| g.relative.is_some())
    }
}

/// `v` rounded to [`SIGNIFICANT`] significant digits (the shortest decimal
/// that reads back to the same `f64`).
pub fn round_sig(v: f64) -> f64 {
    if !v.is_finite() || v == 0.0 {
        return v;
    }
    format!("{v:.*e}", SIGNIFICANT - 1).parse().unwrap_or(v)
}

/// The distance of `u` outside the unit box (0 inside): the optimiser's
/// penalty for leaving the box, so that it does not drift along a bound.
pub fn outside(u: &[f64]) -> f64 {
    u.iter()
        .map(|&x| (x - x.clamp(0.0, 1.0)).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_read_name_lo_hi() {
        let b: Bound = "b=0.1:10".parse().unwrap();
        assert_eq!((b.name.as_str(), b.lo, b.hi), ("b", 0.1, 10.0));
        for bad in ["b", "b=1", "b=x:2", "b=2:1", "b=0:1", "b=-1:1", "b=1:inf"] {
            assert!(bad.parse::<Bound>().is_err(), "{bad}");
        }
    }

    #[test]
    fn rounding_keeps_three_significant_digits() {
        assert_eq!(round_sig(0.123456), 0.123);
        assert_eq!(round_sig(123456.0), 123000.0);
        assert_eq!(round_sig(2.0), 2.0);
        assert_eq!(round_sig(0.0299999), 0.03);
    }

    #[test]
    fn the_box_maps_on_a_log_scale_and_back() {
        let g = Gain::around("beta", "law.beta", 20.0);
        assert_eq!((g.lo, g.hi), (0.2, 2000.0));
        assert_eq!(g.at(0.5), 20.0);
        assert_eq!(g.at(0.0), 0.2);
        assert_eq!(g.at(1.0), 2000.0);
        assert_eq!(g.at(-3.0), 0.2, "outside the box: clamped");
        assert!((g.unit(20.0) - 0.5).abs() < 1e-12);
        assert_eq!(g.at(0.75), 200.0);
        assert!((outside(&[0.5, -0.3, 1.4]) - 0.5).abs() < 1e-12);
        assert_eq!(outside(&[0.0, 1.0]), 0.0);
    }
}
