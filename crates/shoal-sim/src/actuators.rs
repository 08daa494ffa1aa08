//! Actuator chatter (docs/theory.md §14): how often an actuator's command
//! swings back across most of its range.
//!
//! A plant with actuators ([`Plant::actuators`](crate::Plant::actuators))
//! names up to three and gives each its full range `R` (`2·τ_max` for a
//! thruster force limited to `±τ_max`, `2·δ_max` for a fin). The engine
//! feeds every plant step's command ([`Plant::force`](crate::Plant::force):
//! the forces applied, after saturation and slew limits; the torpedo's fin
//! and rpm commands) to a [`Reversals`] per follower, which finds the
//! *swings* by hysteresis: the command has turned when it has come back
//! more than `R/2` from its latest extreme. A swing that turns back counts
//! as a **reversal**; the first swing of a run does not (a single step from
//! one limit to the other is a manoeuvre, not chatter), nor does any
//! excursion smaller than `R/2` (noise, a controller's fine corrections).
//!
//! The chatter figure of an actuator is the fraction of control samples
//! (intervals of `h`) in which it reversed: exact `sgn` swinging a force
//! from `−τ_max` to `+τ_max` and back every sample scores 1; a full-range
//! sinusoid of period `T` scores `2h/T`. Every plant step is read, so a
//! swing inside one sample interval (an inner loop ringing at `dt`) is not
//! missed, and a sample interval counts once however many it holds.
//!
//! Not measured: swings smaller than half the range however fast (they are
//! wear, not chatter, and show in the `chattering` total variation), and
//! actuators without a finite range.

/// The actuators of a plant: names, full ranges and rate limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuators {
    /// Names in outputs (e.g. `tau_v`, `rudder`).
    pub names: [&'static str; 3],
    /// Full range of each (its units: N, N·m, rad, rpm); infinite when
    /// unlimited (never counted).
    pub ranges: [f64; 3],
    /// Largest rate of change of each (units per second); infinite
    /// without a rate limit.
    pub rates: [f64; 3],
}

/// What a follower's state carries to count reversals: nothing for plants
/// without actuators (`()`), a [`Reversals`] for the others.
pub trait ActuatorWatch: Copy + Default + Send + Sync + std::fmt::Debug {
    /// Takes one plant step's commands, against full `ranges`.
    fn observe(&mut self, commands: &[f64; 3], ranges: &[f64; 3]);
    /// Closes a control-sample interval.
    fn close_sample(&mut self);
    /// Sample intervals with a reversal, per actuator (`None` for `()`),
    /// the interval still open included.
    fn reversing_samples(&self) -> Option<[u64; 3]>;
}

impl ActuatorWatch for () {
    #[inline(always)]
    fn observe(&mut self, _: &[f64; 3], _: &[f64; 3]) {}
    #[inline(always)]
    fn close_sample(&mut self) {}
    fn reversing_samples(&self) -> Option<[u64; 3]> {
        None
    }
}

/// Hysteresis swing counting for three actuators (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reversals {
    /// Per actuator: `+1` rising, `−1` falling, `0` before the first swing.
    dir: [i8; 3],
    /// Bit `c`: actuator `c` reversed in the open sample interval.
    open: u8,
    /// The extreme of the current swing (before the first: the lowest).
    ext: [f64; 3],
    /// Before the first swing: the highest value so far.
    high: [f64; 3],
    /// Closed sample intervals with a reversal.
    samples: [u32; 3],
}

impl Default for Reversals {
    fn default() -> Self {
        Self {
            dir: [0; 3],
            open: 0,
            ext: [f64::INFINITY; 3],
            high: [f64::NEG_INFINITY; 3],
            samples: [0; 3],
        }
    }
}

impl ActuatorWatch for Reversals {
    #[inline]
    fn observe(&mut self, commands: &[f64; 3], ranges: &[f64; 3]) {
        for c in 0..3 {
            let (x, turn) = (commands[c], ranges[c] / 2.0);
            if !(x.is_finite() && turn.is_finite()) {
                continue;
            }
            match self.dir[c] {
                0 => {
                    self.ext[c] = self.ext[c].min(x);
                    self.high[c] = self.high[c].max(x);
                    if self.high[c] - self.ext[c] > turn {
                        // The first swing, toward where the command is now.
                        self.dir[c] = if x == self.high[c] { 1 } else { -1 };
                        self.ext[c] = x;
                    }
                }
                d => {
                    let d = f64::from(d);
                    if d * (x - self.ext[c]) >= 0.0 {
                        self.ext[c] = x;
                    } else if d * (self.ext[c] - x) > turn {
                        self.dir[c] = -self.dir[c];
                        self.ext[c] = x;
                        self.open |= 1 << c;
                    }
                }
            }
        }
    }

    #[inline]
    fn close_sample(&mut self) {
        if self.open != 0 {
            for c in 0..3 {
                self.samples[c] += u32::from(self.open >> c & 1);
            }
            self.open = 0;
        }
    }

    fn reversing_samples(&self) -> Option<[u64; 3]> {
        Some(std::array::from_fn(|c| {
            u64::from(self.samples[c]) + u64::from(self.open >> c & 1)
        }))
    }
}

/// The chatter figures of a run's followers.
#[derive(Debug, Clone, PartialEq)]
pub struct Chatter {
    /// What the actuators are.
    pub actuators: Actuators,
    /// Control samples of the run.
    pub samples: u64,
    /// Per follower and actuator: the fraction of samples with a reversal.
    pub per_agent: Vec<[f64; 3]>,
    /// The largest fraction a follower may have (`None`: not a violation
    /// however large).
    pub limit: Option<f64>,
}

impl Chatter {
    /// Per actuator: the follower (0-based) with the largest fraction, and
    /// that fraction (`None` for an unlimited actuator or no followers).
    pub fn worst(&self) -> [Option<(usize, f64)>; 3] {
        std::array::from_fn(|c| {
            if !self.actuators.ranges[c].is_finite() {
                return None;
            }
            self.per_agent
                .iter()
                .enumerate()
                .map(|(i, f)| (i, f[c]))
                .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
        })
    }

    /// One violation per actuator some follower reversed more often than
    /// the limit allows.
    pub fn violations(&self) -> Vec<crate::Violation> {
        let (over, worst) = (self.over(), self.worst());
        (0..3)
            .filter_map(|c| match (self.limit, worst[c]) {
                (Some(limit), Some((agent, fraction))) if over[c] > 0 => {
                    Some(crate::Violation::Chatter {
                        actuator: self.actuators.names[c],
                        agent,
                        fraction,
                        limit,
                        followers: over[c],
                    })
                }
                _ => None,
            })
            .collect()
    }

    /// Followers over the limit, per actuator.
    pub fn over(&self) -> [usize; 3] {
        std::array::from_fn(|c| match self.limit {
            Some(l) if self.actuators.ranges[c].is_finite() => {
                self.per_agent.iter().filter(|f| f[c] > l).count()
            }
            _ => 0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: [f64; 3] = [2.0, 2.0, f64::INFINITY];

    /// Observes `xs` in actuator 0, closing a sample every `per` steps.
    fn count(xs: &[f64], per: usize) -> u64 {
        let mut w = Reversals::default();
        for (k, &x) in xs.iter().enumerate() {
            if k > 0 && k % per == 0 {
                w.close_sample();
            }
            w.observe(&[x, 0.0, x], &R);
        }
        let s = w.reversing_samples().unwrap();
        // Actuator 1 is constant and actuator 2 unlimited: never counted.
        assert_eq!(&s[1..], &[0, 0]);
        s[0]
    }

    #[test]
    fn limit_to_limit_every_sample_reverses_every_sample_but_the_first() {
        let xs: Vec<f64> = (0..100)
            .map(|k| if k % 2 == 0 { -1.0 } else { 1.0 })
            .collect();
        // The first swing (−1 → 1) is not a reversal: 98 of 100 samples.
        assert_eq!(count(&xs, 1), 98);
        // Held for five plant steps each: one reversal per sample still.
        let held: Vec<f64> = xs.iter().flat_map(|&x| [x; 5]).collect();
        assert_eq!(count(&held, 5), 98);
    }

    #[test]
    fn one_step_across_the_range_is_a_manoeuvre_not_chatter() {
        let mut xs = vec![-1.0; 10];
        xs.extend([1.0; 10]);
        assert_eq!(count(&xs, 1), 0);
        // And back once: one reversal.
        xs.extend([-1.0; 10]);
        assert_eq!(count(&xs, 1), 1);
    }

    #[test]
    fn swings_below_half_the_range_are_not_counted() {
        // ±0.49 around 0.5 (range 2, turn 1): never more than 0.98 back.
        let xs: Vec<f64> = (0..200)
            .map(|k| 0.5 + if k % 2 == 0 { -0.49 } else { 0.49 })
            .collect();
        assert_eq!(count(&xs, 1), 0);
        // A slow drift across the whole range with small ringing on top:
        // one swing, no reversal.
        let xs: Vec<f64> = (0..200)
            .map(|k| -1.0 + 0.01 * k as f64 + if k % 2 == 0 { 0.3 } else { -0.3 })
            .collect();
        assert_eq!(count(&xs, 1), 0);
    }

    #[test]
    fn a_full_range_sinusoid_reverses_twice_a_period() {
        // Period 50 samples, 10 steps a sample, 20 periods.
        let xs: Vec<f64> = (0..10_000)
            .map(|k| (std::f64::consts::TAU * k as f64 / 500.0).sin())
            .collect();
        let n = count(&xs, 10);
        // 2 per period, but the first half period is the first swing and
        // the next turn ends it: 38 in 1000 samples.
        assert_eq!(n, 38);
    }

    #[test]
    fn several_reversals_inside_one_sample_count_it_once() {
        let xs: Vec<f64> = (0..40)
            .map(|k| if k % 2 == 0 { -1.0 } else { 1.0 })
            .collect();
        // Ten steps a sample: four samples, each with reversals (the first
        // one's first swing aside).
        assert_eq!(count(&xs, 10), 4);
    }

    #[test]
    fn non_finite_commands_are_skipped() {
        let xs = [-1.0, f64::NAN, 1.0, f64::INFINITY, -1.0];
        assert_eq!(count(&xs, 1), 1);
    }

    #[test]
    fn the_worst_follower_and_the_count_over_the_limit() {
        let c = Chatter {
            actuators: Actuators {
                names: ["a", "b", "c"],
                ranges: R,
                rates: [f64::INFINITY; 3],
            },
            samples: 100,
            per_agent: vec![[0.01, 0.2, 0.9], [0.3, 0.0, 0.9], [0.06, 0.0, 0.0]],
            limit: Some(0.05),
        };
        assert_eq!(c.worst(), [Some((1, 0.3)), Some((0, 0.2)), None]);
        assert_eq!(c.over(), [2, 1, 0]);
    }
}
