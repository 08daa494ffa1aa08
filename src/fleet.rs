//! A scenario's fleet stepped by its caller: the engine of `shoal run`
//! built once, advanced a few control samples at a time, looked at between
//! steps, with chosen followers flown by commands the caller sets
//! (`shoal_sim::External`) while the others keep their law. The Python
//! package's `Fleet` and its multi-agent environment stand on it.
//!
//! Stepping a fleet to its end without setting a command gives the run's
//! own states (the same engine, the same steps):
//! `crates/shoal-py/tests/test_fleet.py` compares the last state with the
//! run's last frame, bit for bit, for a point-mass and an INFANTE fleet.
//!
//! [`Fleet::state`] is the true state; [`Fleet::heard`] is the channel's
//! view of it (what each vehicle held of its neighbours at the last
//! sample, stale or missing where packets were delayed or lost).

use crate::laws::{LawSet, RunnerLaw, UseLaw};
use crate::registry::Registry;
use crate::vehicles::{UsePlant, VehicleSet};
use crate::Scenario;
use shoal_consensus::{rel, Law, LEADER};
use shoal_sim::{
    AgentRecord, Barrier, Engine, External, ExternalCommands, Outcome, Plant, Summary, World,
};
use std::sync::Arc;

/// What a [`Fleet`] holds of one engine and its world, whatever the law
/// and plant (one implementation per pair, chosen once at build).
trait Stepped {
    fn advance(&mut self, samples: u64) -> bool;
    fn t(&self) -> f64;
    fn samples(&self) -> u64;
    fn outcome(&self) -> Outcome;
    fn write(&mut self, out: &mut Vec<f64>);
    fn heard(&self, out: &mut Vec<f64>);
    fn summary(&self) -> Summary;
}

struct On<const P: usize, L: Law<P>, Pl: Plant<P>> {
    engine: Engine<P, L, Pl, External<Option<Barrier>>>,
    world: World<Pl::State, P>,
    ratio: u64,
    scratch: Vec<AgentRecord<P>>,
}

impl<const P: usize, L: Law<P>, Pl: Plant<P>> Stepped for On<P, L, Pl> {
    fn advance(&mut self, samples: u64) -> bool {
        let mut go = true;
        for _ in 0..samples * self.ratio {
            go = self.engine.step(&mut self.world, &mut ());
            if !go {
                break;
            }
        }
        go
    }
    fn t(&self) -> f64 {
        self.world.t()
    }
    fn samples(&self) -> u64 {
        self.world.steps() / self.ratio
    }
    fn outcome(&self) -> Outcome {
        self.world.outcome().clone()
    }
    fn write(&mut self, out: &mut Vec<f64>) {
        let (lp, lv) = self.engine.snapshot(&self.world, &mut self.scratch);
        out.clear();
        out.extend(lp.iter().chain(&lv));
        out.extend(std::iter::repeat_n(0.0, 3 * P));
        for r in &self.scratch {
            out.extend(
                r.pos
                    .iter()
                    .chain(&r.vel)
                    .chain(&r.err)
                    .chain(&r.verr)
                    .chain(&r.cmd),
            );
        }
    }
    fn heard(&self, out: &mut Vec<f64>) {
        out.clear();
        for i in 0..self.world.states().count() {
            let Some(own) = self.engine.sent(&self.world, i) else {
                return;
            };
            self.engine.heard(&self.world, i, |h, age| {
                let sender = if h.from == LEADER {
                    0.0
                } else {
                    h.from as f64 + 1.0
                };
                out.extend([i as f64 + 1.0, sender, age]);
                out.extend(rel(&h.pos, &own.pos, Pl::THIRD));
                out.extend(rel(&h.vel, &own.vel, Pl::THIRD));
                out.extend([h.raw[0] - own.raw[0], h.raw[1] - own.raw[1]]);
            });
        }
    }
    fn summary(&self) -> Summary {
        self.engine.summary(&self.world, 0.0)
    }
}

/// The columns of [`Fleet::heard`]'s rows before the relative states:
/// then `width` coordinates of `ξ_j − ξ_i`, `width` of `ξ̇_j − ξ̇_i`, and
/// the planar offset `(x_j − x_i, y_j − y_i)` (m).
pub const HEARD: [&str; 3] = ["receiver", "sender", "age"];

/// A scenario's fleet, stepped by its caller (see the module docs).
pub struct Fleet {
    stepped: Box<dyn Stepped>,
    commands: Arc<ExternalCommands>,
    width: usize,
    followers: usize,
}

/// The quantities of [`Fleet::state`], in order, each of `width`
/// coordinates.
pub const STATE: [&str; 5] = ["position", "velocity", "error", "velocity_error", "command"];

impl Fleet {
    /// Builds the fleet of `sc` at `t = 0` (read with registry `R`).
    pub fn new<R: Registry>(sc: &Scenario) -> anyhow::Result<Fleet> {
        let width = sc.vehicle.p();
        let commands = Arc::new(ExternalCommands::new(sc.n(), width));
        let stepped = match R::Laws::with(
            &sc.law,
            Build::<R> {
                sc,
                commands: commands.clone(),
                registry: std::marker::PhantomData,
            },
        ) {
            Ok(b) => b?,
            Err(_) => anyhow::bail!(
                "law `{}` is not among the laws this program was built with",
                sc.law.kind
            ),
        };
        Ok(Fleet {
            stepped,
            commands,
            width,
            followers: sc.n(),
        })
    }

    /// Advances `samples` control periods (`h` each); `false` once the run
    /// has ended (its duration reached, or diverged: [`Fleet::outcome`]).
    pub fn step(&mut self, samples: u64) -> bool {
        self.stepped.advance(samples)
    }

    /// Simulated time (s).
    pub fn t(&self) -> f64 {
        self.stepped.t()
    }

    /// Control samples taken.
    pub fn samples(&self) -> u64 {
        self.stepped.samples()
    }

    /// How the run stands (completed so far, or diverged).
    pub fn outcome(&self) -> Outcome {
        self.stepped.outcome()
    }

    /// Whether the run has diverged (a state no longer finite).
    pub fn diverged(&self) -> bool {
        !matches!(self.stepped.outcome(), Outcome::Completed)
    }

    /// The number of followers.
    pub fn followers(&self) -> usize {
        self.followers
    }

    /// Coordinates per quantity (2, or 3 with a heading or depth).
    pub fn width(&self) -> usize {
        self.width
    }

    /// The state now into `out`, shape `(1 + followers, STATE.len(),
    /// width)` row-major: the leader first (its position and velocity;
    /// zeros for the rest), then each follower's [`STATE`].
    pub fn state(&mut self, out: &mut Vec<f64>) {
        self.stepped.write(out);
    }

    /// What every follower held of its neighbours at the last control
    /// sample (the copies its law used), into `out`: one row per held copy,
    /// receivers in order, [`Fleet::heard_width`] values each — the
    /// receiver (numbered from 1), the sender (0 for the leader), the
    /// copy's age then (s), and the sender's state relative to the
    /// receiver's own broadcast of that sample: formation-shifted position
    /// `ξ_j − ξ_i` (a heading difference wrapped to (−π, π]), velocity
    /// `ξ̇_j − ξ̇_i`, and planar offset. Through a lossy or delayed
    /// channel the copies are stale or missing; with a perfect one they
    /// are every neighbour's broadcast (age 0). Empty before the first
    /// sample.
    pub fn heard(&self, out: &mut Vec<f64>) {
        self.stepped.heard(out);
    }

    /// Values per row of [`Fleet::heard`].
    pub fn heard_width(&self) -> usize {
        HEARD.len() + 2 * self.width + 2
    }

    /// Flies follower `i` (0-based) by `command` from the next sample on
    /// (the law's kind: acceleration or velocity); `None` when `i` or the
    /// length is wrong.
    pub fn command(&self, i: usize, command: &[f64]) -> Option<()> {
        self.commands.set(i, command)
    }

    /// Gives follower `i` back to its law.
    pub fn release(&self, i: usize) {
        self.commands.release(i)
    }

    /// The summary of the run so far (wall-clock figures zero).
    pub fn summary(&self) -> Summary {
        self.stepped.summary()
    }
}

struct Build<'a, R> {
    sc: &'a Scenario,
    commands: Arc<ExternalCommands>,
    registry: std::marker::PhantomData<R>,
}

impl<R: Registry> UseLaw for Build<'_, R> {
    type Out = anyhow::Result<Box<dyn Stepped>>;
    fn with<L: RunnerLaw>(self, law: L) -> Self::Out {
        let on = OnPlant {
            sc: self.sc,
            law,
            commands: self.commands,
        };
        match R::Vehicles::with(&self.sc.vehicle, on) {
            Ok(out) => out?,
            Err(_) => anyhow::bail!(
                "vehicle model `{}` is not among the models this program was built with",
                self.sc.vehicle.name()
            ),
        }
    }
}

struct OnPlant<'a, L> {
    sc: &'a Scenario,
    law: L,
    commands: Arc<ExternalCommands>,
}

impl<L: RunnerLaw> OnPlant<'_, L> {
    fn build<const P: usize, Pl: Plant<P> + 'static>(
        self,
        plant: Pl,
    ) -> anyhow::Result<Box<dyn Stepped>>
    where
        L: Law<P>,
    {
        let sc = self.sc;
        let engine = Engine::new(
            self.law,
            plant,
            sc.leader.boxed(),
            sc.formation.clone(),
            sc.topology.clone(),
            sc.config.clone(),
        )?
        .with_filter(External {
            commands: self.commands,
            then: sc.filter,
        });
        let world = engine.world(&sc.initial_p::<P>())?;
        let ratio = (sc.config.h / sc.config.dt).round().max(1.0) as u64;
        Ok(Box::new(On {
            engine,
            world,
            ratio,
            scratch: Vec::new(),
        }))
    }
}

impl<L: RunnerLaw> UsePlant for OnPlant<'_, L> {
    type Out = anyhow::Result<Box<dyn Stepped>>;
    fn with2<Pl: Plant<2> + 'static>(self, plant: Pl) -> Self::Out {
        self.build::<2, Pl>(plant)
    }
    fn with3<Pl: Plant<3> + 'static>(self, plant: Pl) -> Self::Out {
        self.build::<3, Pl>(plant)
    }
}
