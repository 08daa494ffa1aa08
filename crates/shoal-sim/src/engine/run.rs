//! The step and the run loop: [`Engine::step`] advances a world by one
//! plant step (a control sample first when one is due, a record when one is
//! due), [`Engine::advance`] and [`Engine::run`] own the loop, and
//! [`Engine::summary`] turns a world into its metrics (docs/theory.md §7).

use super::frame::Observer;
use super::integrate::{is_sound, StepConsts};
use super::sample::FusedStep;
use super::world::World;
use super::Engine;
use crate::actuators::ActuatorWatch;
use crate::filter::CommandFilter;
use crate::metrics::{self, AgentAcc, Outcome, Summary};
use crate::plant::{Plant, PlantState};
use crate::TopologyState;
use shoal_consensus::{Law, Order};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Wall time each chunk of steps of [`Engine::run_until`] aims at: how long
/// a caller's `stop` may wait to be seen (0.1 s, well inside the second a
/// person at Ctrl-C expects; long enough that the chunks' bookkeeping and,
/// for large fleets, their hand-off to the thread pool cost nothing).
pub const STOP_LATENCY: std::time::Duration = std::time::Duration::from_millis(100);

impl<const P: usize, L: Law<P>, Pl: Plant<P>, F: CommandFilter<P>> Engine<P, L, Pl, F> {
    /// Advances the world by one plant step `dt` (taking a control sample
    /// first when one is due). Returns `false` once the run has ended
    /// (completed or diverged); the outcome is in [`World::outcome`].
    pub fn step<O: Observer<P>>(&self, w: &mut World<Pl::State, P>, obs: &mut O) -> bool {
        if w.outcome != Outcome::Completed || w.clock.steps >= self.steps.total {
            return false;
        }
        let steps = w.clock.steps;
        let sample_now = steps % self.steps.ratio == 0;
        let record_now = steps % self.steps.record_every == 0;
        let next_sample = (steps + 1) % self.steps.ratio == 0;
        // A sample's commands and the plant step that follows happen in one
        // pass over the fleet once every input of the commands is settled
        // (broadcasts, links, deliveries, sign terms): nothing in between
        // reads them. Not when a frame is recorded at this step, which must
        // show the new commands. Same arithmetic, same results, one pass
        // fewer.
        let fuse = sample_now && !record_now;
        if sample_now {
            self.watch(w);
        }
        if sample_now && !fuse {
            self.sample(w, None);
        }
        if record_now {
            self.record(w, obs);
        }
        let dt = self.config.dt;
        let t1 = (steps + 1) as f64 * dt;
        let leader = self.trajectory.state(t1);
        let (lp, _, _) = leader.coords::<P>(Pl::THIRD);
        let any_bad = AtomicBool::new(false);
        let consts = StepConsts {
            dt,
            t1,
            lp,
            form: self.formation.at(&leader),
            first_order: self.law.order() == Order::First,
            // The water over the step that ends at t1.
            water: shoal_hydro::Water::of(
                &self.config.current,
                steps as f64 * dt,
                self.config.depth,
            ),
            band: self.config.settle_band,
            bound: self.config.divergence_bound,
            any_bad: &any_bad,
            ranges: self
                .plant
                .actuators()
                .map_or([f64::INFINITY; 3], |a| a.ranges),
        };
        let bound = consts.bound;
        if fuse {
            self.sample(
                w,
                Some(FusedStep {
                    consts: &consts,
                    next_sample,
                }),
            );
        } else {
            let par = self.parallel(w.fleet.len());
            let World { fleet, mailbox, .. } = &mut *w;
            self.integrate_all(
                fleet,
                &mut mailbox.msgs_next,
                &(),
                &consts,
                next_sample,
                par,
            );
        }
        w.mailbox.msgs_fresh = next_sample;
        w.clock.steps += 1;
        w.clock.t = t1;
        let bad = if any_bad.load(Ordering::Relaxed) {
            w.fleet
                .iter()
                .position(|s| !is_sound(&s.state, s.acc.last, bound))
        } else {
            None
        };
        if let Some(i) = bad {
            let finite = w.fleet[i].state.is_finite();
            let reason = if finite {
                format!(
                    "tracking error {:.3e} m exceeds the divergence bound {:.3e} m",
                    w.fleet[i].acc.last, bound
                )
            } else {
                "non-finite state".to_string()
            };
            w.outcome = Outcome::Diverged {
                t: t1,
                agent: i,
                reason,
            };
            if finite {
                self.record(w, obs);
            }
            return false;
        }
        if w.clock.steps == self.steps.total {
            self.record(w, obs);
            return false;
        }
        true
    }

    /// Takes up to `steps` steps, stopping early when the run ends; returns
    /// whether it can go on (like [`Engine::step`]).
    ///
    /// Large fleets run these steps as one task on rayon's pool, so the
    /// calling loop itself runs on a pool thread and the other threads stay
    /// busy stealing work between steps. Calling [`Engine::step`] from
    /// outside the pool instead hands every step to the pool and waits for
    /// it, waking sleeping threads each time (tens of µs per step, more on
    /// virtual machines — at N = 10⁴ that halved the two-thread speed-up).
    pub fn advance<O: Observer<P> + Send>(
        &self,
        w: &mut World<Pl::State, P>,
        obs: &mut O,
        steps: u64,
    ) -> bool
    where
        Pl::State: Send,
    {
        let go = |w: &mut World<Pl::State, P>, obs: &mut O| (0..steps).all(|_| self.step(w, obs));
        if self.parallel(w.fleet.len()) {
            rayon::scope(|_| go(w, obs))
        } else {
            go(w, obs)
        }
    }

    /// Runs to the end (or divergence) and summarises.
    pub fn run<O: Observer<P> + Send>(&self, w: &mut World<Pl::State, P>, obs: &mut O) -> Summary
    where
        Pl::State: Send,
    {
        self.run_with_progress(w, obs, u64::MAX, |_| {})
    }

    /// Like [`Engine::run`], calling `progress(steps)` every `every` steps
    /// and at the end.
    pub fn run_with_progress<O: Observer<P> + Send>(
        &self,
        w: &mut World<Pl::State, P>,
        obs: &mut O,
        every: u64,
        progress: impl FnMut(u64),
    ) -> Summary
    where
        Pl::State: Send,
    {
        self.run_until(w, obs, every, progress, |_| false)
    }

    /// [`Engine::run_with_progress`] that also asks `stop(steps)` (the steps
    /// taken so far) between chunks of steps, each sized to take about [`STOP_LATENCY`] of wall time
    /// whatever the fleet (so a caller's interrupt is seen within about
    /// that long). A run stopped before its end has
    /// [`Outcome::Stopped`], and its summary covers the time reached. The
    /// chunking changes no result: the steps are the same steps.
    pub fn run_until<O: Observer<P> + Send>(
        &self,
        w: &mut World<Pl::State, P>,
        obs: &mut O,
        every: u64,
        mut progress: impl FnMut(u64),
        mut stop: impl FnMut(u64) -> bool,
    ) -> Summary
    where
        Pl::State: Send,
    {
        let every = every.max(1);
        let started = Instant::now();
        let record_before = w.recording.record_time;
        let mut chunk = 1u64;
        loop {
            let n = chunk.min(every - w.clock.steps % every);
            let t0 = Instant::now();
            let more = self.advance(w, obs, n);
            // Toward STOP_LATENCY per chunk: double while well under it,
            // halve when over.
            let took = t0.elapsed();
            if took < STOP_LATENCY / 4 {
                chunk = chunk.saturating_mul(2);
            } else if took > STOP_LATENCY {
                chunk = (chunk / 2).max(1);
            }
            if !more {
                break;
            }
            if w.clock.steps % every == 0 {
                progress(w.clock.steps);
            }
            if stop(w.clock.steps) {
                w.outcome = Outcome::Stopped { t: w.clock.t };
                break;
            }
        }
        progress(w.clock.steps);
        let wall =
            (started.elapsed().as_secs_f64() - (w.recording.record_time - record_before)).max(1e-9);
        self.summary(w, wall)
    }

    /// The summary of a world as it stands, with `wall` seconds of loop time.
    pub fn summary(&self, w: &World<Pl::State, P>, wall: f64) -> Summary {
        let duration = w.clock.t;
        let accs: Vec<AgentAcc> = w.fleet.iter().map(|s| s.acc).collect();
        let band = self.config.settle_band;
        let after = self.config.settle_after.unwrap_or(f64::INFINITY);
        let diverged = matches!(w.outcome, Outcome::Diverged { .. });
        let mut connectivity = w.links.connectivity.clone();
        if let (Some(c), TopologyState::Maintained(m)) = (connectivity.as_mut(), &w.links.topology)
        {
            c.edges_added = m.added_since_start();
        }
        Summary {
            outcome: w.outcome.clone(),
            steps: w.clock.steps,
            samples: w.clock.samples,
            t_end: w.clock.t,
            loop_wall_time_s: wall,
            agent_steps_per_s: (w.fleet.len() as f64 * w.clock.steps as f64) / wall,
            overall: metrics::overall(&accs, duration, band, after, diverged),
            per_agent: accs
                .iter()
                .map(|a| a.stats(duration, band, after, diverged))
                .collect(),
            min_distance: match w.safety.stats.closest {
                Some(c) if self.config.safety.separation.is_some() => Some(c.distance),
                _ => w.recording.min_distance,
            },
            safety: self.config.safety.any().then_some(w.safety.stats),
            settle_after: self.config.settle_after,
            connectivity,
            packets: w.mailbox.channel.as_ref().map(|c| c.stats()),
            filter: F::ACTIVE.then(|| {
                let mut f = crate::filter::FilterStats::default();
                for a in &accs {
                    f.merge(&a.filter);
                }
                f
            }),
            chatter: self.plant.actuators().map(|actuators| {
                let samples = w.clock.samples;
                let per = samples.max(1) as f64;
                crate::actuators::Chatter {
                    actuators,
                    samples,
                    per_agent: w
                        .fleet
                        .iter()
                        .map(|s| {
                            let n = s.watch.reversing_samples().unwrap_or([0; 3]);
                            n.map(|k| k as f64 / per)
                        })
                        .collect(),
                    limit: self.config.safety.chatter,
                }
            }),
        }
    }
}
