//! The command-filter step: between a law's output and the plant's input,
//! per vehicle, at every control sample (docs/theory.md §5).
//!
//! At sample `k` follower `i`'s law gives `u_i`; the engine adds the
//! formation feed-forward and hands the sum to the filter, which may change
//! it before the plant holds it over `[kh, (k+1)h)` (ZOH). Safety filters
//! (keeping a distance from what the vehicle has heard of its neighbours)
//! and actuator models (rate limits, dead bands) are filters.
//!
//! **What a filter may read** — the same information the law has, and no
//! more ([`FilterInput`]):
//! * the vehicle's own broadcast state, through the inbox (`inbox.own(i)`:
//!   formation-shifted pose and velocity; `own_msgs()[i].raw`: its planar
//!   position);
//! * what it has heard of its neighbours, through the inbox
//!   (`for_each_heard`: their formation-shifted states and planar
//!   positions, as delayed, lost and noisy as the channel made them —
//!   never another vehicle's true state);
//! * the command it held over the last period (`previous`), the sample's
//!   time and period, the command's order;
//! * the formation at the sample, a plan every vehicle holds
//!   ([`FilterInput::actual`] turns a heard formation-shifted state back
//!   into where its sender is);
//! * its own settings (limits, distances), which the caller gives it when
//!   it builds the filter.
//!
//! A filter keeps no hidden state between samples (what it needs of the
//! past is `previous`), so it can run on any thread in any order; what it
//! did is reported per sample as a [`Filtered`] and summed by the engine
//! into [`FilterStats`]. The no-op filter `()` is the default: an engine
//! without a filter compiles to the same code as before the step existed
//! ([`CommandFilter::ACTIVE`] is false, so not even its counters run).
//!
//! Not guaranteed: a filter acts at the sample instants only; between them
//! the plant holds the filtered command, so any constraint it keeps must
//! be tightened for the period `h` by the filter itself.

use shoal_consensus::{FormationAt, Inbox, Order, Third, LEADER};

/// What a filter reads for follower `i` at a sample (see the module docs).
#[derive(Debug)]
pub struct FilterInput<'a, I, const P: usize> {
    /// The follower (0-based).
    pub i: usize,
    /// The sample's time (s).
    pub t: f64,
    /// The control period `h` (s).
    pub h: f64,
    /// The command held over the last period (zero before the first).
    pub previous: [f64; P],
    /// Whether this is the run's first sample (`previous` is then no
    /// command at all).
    pub first_sample: bool,
    /// What the command is: a velocity (first-order laws) or an
    /// acceleration (second-order).
    pub order: Order,
    /// What the third coordinate is, when `P = 3`.
    pub third: Third,
    /// What follower `i` knows: its own state and what it has heard.
    pub inbox: &'a I,
    /// The formation at this sample (a plan every vehicle holds): what
    /// turns a heard formation-shifted state back into where the sender
    /// is ([`FilterInput::actual`]).
    pub form: &'a FormationAt<'a>,
}

impl<I, const P: usize> FilterInput<'_, I, P> {
    /// Where a sender is and how fast it moves, from the formation-shifted
    /// state it broadcast (`η_j = ξ_j + d_j`, `η̇_j = ξ̇_j + ḋ_j`; the
    /// leader's broadcast is not shifted) and its unshifted planar
    /// position `raw` (which the plane takes as it is). `from` is a
    /// 0-based follower or [`LEADER`].
    #[inline]
    pub fn actual(
        &self,
        from: u32,
        pos: &[f64; P],
        vel: &[f64; P],
        raw: &[f64; 2],
    ) -> ([f64; P], [f64; P]) {
        if from == LEADER {
            return (*pos, *vel);
        }
        let depth = P == 3 && self.third == Third::Depth;
        let planar = |z: f64| -> [f64; P] {
            std::array::from_fn(|c| match c {
                0 | 1 => raw[c],
                _ => z,
            })
        };
        if !self.form.rotates() && !depth {
            // Earth-frame offsets: no ḋ, and no offset to read (a heading
            // is never shifted).
            return (planar(pos[P - 1]), *vel);
        }
        let (d, dd, _) = self.form.offset(from as usize).coords::<P>(self.third);
        (
            planar(pos[P - 1] + d[P - 1]),
            std::array::from_fn(|c| vel[c] + dd[c]),
        )
    }
}

/// What a filter did to one command.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Filtered {
    /// Whether the command was changed.
    pub changed: bool,
    /// How far a constraint had to be relaxed to find a command (0 when
    /// none was; in the constraint's units).
    pub slack: f64,
    /// Whether no command met the constraints (the filter then applied
    /// its documented fallback).
    pub infeasible: bool,
}

/// A step between the law's output and the plant's input (see the module
/// docs). One required method.
pub trait CommandFilter<const P: usize>: Sync {
    /// Whether the filter does anything: false only for the no-op `()`,
    /// whose calls and counters the engine then leaves out.
    const ACTIVE: bool = true;

    /// Changes follower `cx.i`'s `command` in place, from what the follower
    /// knows, and says what it did.
    fn filter<I: Inbox<P>>(&self, cx: &FilterInput<'_, I, P>, command: &mut [f64; P]) -> Filtered;
}

/// No filter: the law's command reaches the plant as it is.
impl<const P: usize> CommandFilter<P> for () {
    const ACTIVE: bool = false;

    #[inline(always)]
    fn filter<I: Inbox<P>>(
        &self,
        _cx: &FilterInput<'_, I, P>,
        _command: &mut [f64; P],
    ) -> Filtered {
        Filtered::default()
    }
}

/// A filter chosen at run time: `None` passes the command as it is (the
/// call and its counters still run; the summary's figures then count
/// commands only). One engine type serves runs with and without it.
impl<const P: usize, F: CommandFilter<P>> CommandFilter<P> for Option<F> {
    const ACTIVE: bool = F::ACTIVE;

    #[inline]
    fn filter<I: Inbox<P>>(&self, cx: &FilterInput<'_, I, P>, command: &mut [f64; P]) -> Filtered {
        match self {
            Some(f) => f.filter(cx, command),
            None => Filtered::default(),
        }
    }
}

/// A rate limit on the command: each coordinate moves at most
/// `rate[c] · h` from the last held command per sample (units of the
/// command per second: m/s² per s for an acceleration command). An
/// actuator model for thrusters that cannot reverse in one sample; the
/// first sample's command passes as it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateLimit<const P: usize> {
    /// Largest change per second, per coordinate (> 0; `f64::INFINITY`
    /// for none).
    pub rate: [f64; P],
}

impl<const P: usize> CommandFilter<P> for RateLimit<P> {
    fn filter<I: Inbox<P>>(&self, cx: &FilterInput<'_, I, P>, command: &mut [f64; P]) -> Filtered {
        let mut out = Filtered::default();
        if cx.first_sample {
            return out;
        }
        for c in 0..P {
            let step = self.rate[c] * cx.h;
            let lo = cx.previous[c] - step;
            let hi = cx.previous[c] + step;
            let v = command[c].clamp(lo, hi);
            if v != command[c] {
                out.changed = true;
                out.slack = out.slack.max((command[c] - v).abs());
                command[c] = v;
            }
        }
        out
    }
}

/// What a filter did over a run, summed over followers and samples.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FilterStats {
    /// Commands filtered (followers × samples).
    pub commands: u64,
    /// Commands the filter changed.
    pub changed: u64,
    /// Commands for which no command met the constraints.
    pub infeasible: u64,
    /// The largest slack reported.
    pub max_slack: f64,
}

impl FilterStats {
    /// Adds one sample's report.
    #[inline]
    pub(crate) fn add(&mut self, f: &Filtered) {
        self.commands += 1;
        self.changed += f.changed as u64;
        self.infeasible += f.infeasible as u64;
        self.max_slack = self.max_slack.max(f.slack);
    }

    /// The counts of `o` added to these.
    pub(crate) fn merge(&mut self, o: &FilterStats) {
        self.commands += o.commands;
        self.changed += o.changed;
        self.infeasible += o.infeasible;
        self.max_slack = self.max_slack.max(o.max_slack);
    }

    /// The fraction of commands the filter changed.
    pub fn changed_fraction(&self) -> f64 {
        if self.commands == 0 {
            0.0
        } else {
            self.changed as f64 / self.commands as f64
        }
    }
}
