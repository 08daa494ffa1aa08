//! What a run must keep besides tracking (docs/theory.md §14): the
//! followers apart and inside their depth envelope. [`Safety`] says what
//! to watch; the engine's watch phase (`engine/watch.rs`) measures it at
//! every control sample into [`SafetyStats`]; a run that breaks a limit
//! has [`Violation`]s, and its outcome is *violated* however well it
//! tracked.
//!
//! Measured at the control samples (every `h`), not between them: two
//! followers closing at relative speed `v_rel` can pass up to `v_rel·h/2`
//! closer between two samples than either sample shows (0.3 m for INFANTE
//! hulls closing at 2 m/s at `h` = 0.3 s). Distances are centre to centre,
//! in 3-D where the third coordinate is depth (in the plane for vessels,
//! whose third coordinate is the heading). The virtual leader is not a
//! vehicle and is not counted.

/// What the watch phase checks. Nothing by default.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Safety {
    /// The least centre-to-centre distance two followers may come to (m;
    /// `None`: the closest pair is not watched at every sample).
    pub separation: Option<f64>,
    /// The depths the vehicles must stay between, `(shallowest, deepest)`
    /// (m, positive down; 3-D runs in depth only; `None`: not watched).
    pub depth: Option<(f64, f64)>,
    /// The largest fraction of control samples in which an actuator may
    /// reverse across more than half its range ([`crate::actuators`];
    /// `None`: reported, never a violation).
    pub chatter: Option<f64>,
}

impl Safety {
    /// Whether anything is watched.
    pub fn any(&self) -> bool {
        self.separation.is_some() || self.depth.is_some()
    }

    /// Checks the limits (the one place these rules live).
    pub fn validate(&self) -> Result<(), crate::SimError> {
        let bad =
            |setting: &'static str, why: String| Err(crate::SimError::OutOfRange { setting, why });
        if let Some(d) = self.separation {
            if !(d.is_finite() && d > 0.0) {
                return bad(
                    "safety.distance",
                    format!("must be finite and > 0, got {d}"),
                );
            }
        }
        if let Some(c) = self.chatter {
            if !(0.0..=1.0).contains(&c) {
                return bad(
                    "safety.chatter",
                    format!("is a fraction of the samples, between 0 and 1, got {c}"),
                );
            }
        }
        if let Some((lo, hi)) = self.depth {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return bad(
                    "safety.depth",
                    format!("needs a finite shallowest < deepest, got {lo} and {hi}"),
                );
            }
        }
        Ok(())
    }
}

/// Two followers (0-based, `i < j`) at a time: how far apart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closest {
    /// Simulated time (s).
    pub t: f64,
    /// The pair, 0-based, `i < j`.
    pub pair: (usize, usize),
    /// Their centre-to-centre distance (m).
    pub distance: f64,
}

/// A follower outside the depth envelope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excursion {
    /// Simulated time (s).
    pub t: f64,
    /// The follower, 0-based.
    pub agent: usize,
    /// Its depth (m, positive down).
    pub z: f64,
}

/// What the watch phase measured over a run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SafetyStats {
    /// What was watched.
    pub limits: Safety,
    /// Control samples watched.
    pub samples: u64,
    /// The closest two followers came, and when (separation watched).
    pub closest: Option<Closest>,
    /// Samples with some pair closer than the safety distance.
    pub samples_too_close: u64,
    /// The first sample with a pair closer than the safety distance.
    pub first_too_close: Option<Closest>,
    /// Samples with some follower outside the depth envelope.
    pub samples_outside: u64,
    /// The first follower outside the envelope.
    pub first_outside: Option<Excursion>,
    /// The shallowest and the deepest any follower flew (depth watched).
    pub depth_range: Option<(Excursion, Excursion)>,
}

/// A limit a run broke.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Violation {
    /// Two followers closer than the safety distance.
    Separation {
        /// The closest approach.
        closest: Closest,
        /// The first sample too close.
        first: Closest,
        /// The safety distance (m).
        limit: f64,
        /// Samples too close.
        samples: u64,
    },
    /// A follower outside its depth envelope.
    Depth {
        /// The farthest outside.
        worst: Excursion,
        /// The first sample outside.
        first: Excursion,
        /// The envelope `(shallowest, deepest)` (m).
        limits: (f64, f64),
        /// Samples outside.
        samples: u64,
    },
    /// An actuator reversing across more than half its range in more of
    /// the samples than allowed.
    Chatter {
        /// The actuator's name.
        actuator: &'static str,
        /// The follower reversing most often (0-based).
        agent: usize,
        /// Its fraction of the samples.
        fraction: f64,
        /// The allowed fraction.
        limit: f64,
        /// Followers over the limit.
        followers: usize,
    },
}

impl Violation {
    /// Its name in outputs (`separation`, `depth`, `chatter`).
    pub fn kind(&self) -> &'static str {
        match self {
            Violation::Separation { .. } => "separation",
            Violation::Depth { .. } => "depth",
            Violation::Chatter { .. } => "chatter",
        }
    }

    /// One sentence, followers 1-based.
    pub fn describe(&self) -> String {
        match self {
            Violation::Separation {
                closest,
                first,
                limit,
                samples,
            } => format!(
                "separation: followers {} and {} came {:.3} m apart at t = {:.3} s, closer than the {limit} m safety distance (first: followers {} and {} at t = {:.3} s; {samples} sample(s) too close)",
                closest.pair.0 + 1,
                closest.pair.1 + 1,
                closest.distance,
                closest.t,
                first.pair.0 + 1,
                first.pair.1 + 1,
                first.t,
            ),
            Violation::Depth {
                worst,
                first,
                limits,
                samples,
            } => format!(
                "depth envelope: follower {} at {:.3} m at t = {:.3} s, outside [{}, {}] m (first: follower {} at t = {:.3} s; {samples} sample(s) outside)",
                worst.agent + 1,
                worst.z,
                worst.t,
                limits.0,
                limits.1,
                first.agent + 1,
                first.t,
            ),
            Violation::Chatter {
                actuator,
                agent,
                fraction,
                limit,
                followers,
            } => format!(
                "chatter: follower {}'s {actuator} reversed across more than half its range in {:.1} % of the samples, more than the {:.1} % allowed ({followers} follower(s) over)",
                agent + 1,
                100.0 * fraction,
                100.0 * limit,
            ),
        }
    }
}

impl SafetyStats {
    /// The limits broken, separation first.
    pub fn violations(&self) -> Vec<Violation> {
        let mut out = Vec::new();
        if let (Some(limit), Some(closest), Some(first)) =
            (self.limits.separation, self.closest, self.first_too_close)
        {
            out.push(Violation::Separation {
                closest,
                first,
                limit,
                samples: self.samples_too_close,
            });
        }
        if let (Some(limits), Some(first), Some((shallow, deep))) =
            (self.limits.depth, self.first_outside, self.depth_range)
        {
            // The farther outside of the two extremes.
            let above = limits.0 - shallow.z;
            let below = deep.z - limits.1;
            let worst = if above >= below { shallow } else { deep };
            out.push(Violation::Depth {
                worst,
                first,
                limits,
                samples: self.samples_outside,
            });
        }
        out
    }

    /// Takes one sample's closest pair.
    pub(crate) fn pair(&mut self, c: Closest) {
        if self.closest.is_none_or(|b| c.distance < b.distance) {
            self.closest = Some(c);
        }
        if self.limits.separation.is_some_and(|d| c.distance < d) {
            self.samples_too_close += 1;
            self.first_too_close.get_or_insert(c);
        }
    }

    /// Takes one sample's shallowest and deepest follower.
    pub(crate) fn depths(&mut self, shallow: Excursion, deep: Excursion) {
        let (lo, hi) = match self.depth_range {
            None => (shallow, deep),
            Some((a, b)) => (
                if shallow.z < a.z { shallow } else { a },
                if deep.z > b.z { deep } else { b },
            ),
        };
        self.depth_range = Some((lo, hi));
        if let Some((top, bottom)) = self.limits.depth {
            if shallow.z < top || deep.z > bottom {
                self.samples_outside += 1;
                let first = if shallow.z < top { shallow } else { deep };
                self.first_outside.get_or_insert(first);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(t: f64, i: usize, j: usize, d: f64) -> Closest {
        Closest {
            t,
            pair: (i, j),
            distance: d,
        }
    }

    #[test]
    fn the_closest_approach_and_the_first_breach_are_kept_apart() {
        let mut s = SafetyStats {
            limits: Safety {
                separation: Some(5.0),
                depth: None,
                chatter: None,
            },
            ..SafetyStats::default()
        };
        s.pair(at(0.0, 0, 1, 9.0));
        assert!(s.violations().is_empty());
        s.pair(at(1.0, 1, 2, 4.0));
        s.pair(at(2.0, 0, 2, 2.5));
        s.pair(at(3.0, 0, 1, 6.0));
        assert_eq!(s.samples_too_close, 2);
        let v = s.violations();
        let Violation::Separation { closest, first, .. } = v[0] else {
            panic!("{v:?}")
        };
        assert_eq!(
            (closest.pair, closest.t, first.pair, first.t),
            ((0, 2), 2.0, (1, 2), 1.0)
        );
        let text = v[0].describe();
        assert!(
            text.contains("followers 1 and 3 came 2.500 m apart at t = 2.000 s"),
            "{text}"
        );
    }

    #[test]
    fn a_depth_excursion_names_the_farthest_outside() {
        let mut s = SafetyStats {
            limits: Safety {
                separation: None,
                depth: Some((1.0, 100.0)),
                chatter: None,
            },
            ..SafetyStats::default()
        };
        let e = |t, agent, z| Excursion { t, agent, z };
        s.depths(e(0.0, 0, 20.0), e(0.0, 1, 30.0));
        assert!(s.violations().is_empty());
        s.depths(e(1.0, 2, 0.5), e(1.0, 1, 30.0));
        s.depths(e(2.0, 2, 2.0), e(2.0, 3, 104.0));
        let v = s.violations();
        let Violation::Depth {
            worst,
            first,
            samples,
            ..
        } = v[0]
        else {
            panic!("{v:?}")
        };
        assert_eq!(
            (worst.agent, worst.z, first.agent, first.z, samples),
            (3, 104.0, 2, 0.5, 2)
        );
    }

    #[test]
    fn limits_are_validated() {
        for bad in [
            Safety {
                separation: Some(0.0),
                depth: None,
                chatter: None,
            },
            Safety {
                separation: Some(f64::NAN),
                depth: None,
                chatter: None,
            },
            Safety {
                separation: None,
                depth: Some((5.0, 5.0)),
                chatter: None,
            },
            Safety {
                chatter: Some(1.5),
                ..Safety::default()
            },
            Safety {
                chatter: Some(f64::NAN),
                ..Safety::default()
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
        assert!(Safety::default().validate().is_ok() && !Safety::default().any());
    }
}
