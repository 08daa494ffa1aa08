//! The sampled-data engine (docs/theory.md §5), split by phase as physics
//! engines split their pipeline:
//!
//! | phase | file | what |
//! |---|---|---|
//! | 0 | `config.rs` | [`SimConfig`], [`TopologySpec`] and their validation |
//! | — | `world.rs` | [`World`]: clock, fleet, mailbox, links, recording, outcome |
//! | 1–5 | `sample.rs` | the control sample every `h`: broadcast, topology, channel, sign terms, commands (ZOH) |
//! | 3 | `integrate.rs` | the hot loop: every plant one step `dt`, metrics, divergence flag |
//! | 6 | `connectivity.rs` | `M̂ > 0`, `λ_min(M̂)`, law C's slack and breaks |
//! | — | `record.rs` | frames for [`Observer`]s (the no-op `()` records nothing) |
//! | — | `watch.rs` | separation and depth envelope at every sample ([`crate::safety`]) |
//! | — | `run.rs` | [`Engine::step`], the run loop and the [`Summary`](crate::Summary) |
//!
//! All mutable state lives in a [`World`]; an [`Engine`] holds the fixed
//! ingredients (law, plant, leader trajectory, formation, topology rule,
//! configuration) and [`Engine::step`] advances a world by one plant step
//! `dt`, taking all its state explicitly. Dependencies between the phase
//! files point one way: `run → sample → integrate`, `run → record`,
//! `sample → connectivity`, `run → watch`, and every phase reads `world` and `config`.
//!
//! Each step that starts a control sample (every `h/dt` steps) runs the
//! sample's steps 1–6 (`sample.rs`), then every plant advances by RK4 over
//! `dt` with its held command, and the error metrics are updated. A
//! non-finite state or a planar error above the divergence bound stops the
//! run with [`Outcome::Diverged`](crate::Outcome::Diverged).
//!
//! The command pass and the plant step read nothing of each other's
//! output, so a sample's command pass and the plant step are one pass over
//! the fleet (not at a step that records a frame, which must show the new
//! commands; either way the same arithmetic and the same results, tested).
//!
//! **Determinism.** Agents are processed independently (in parallel with
//! rayon above [`PARALLEL_THRESHOLD`] followers when enabled); every
//! reduction is either order-free (max, first index) or done sequentially,
//! and random draws come from one PCG stream per receiver. Same inputs and
//! seed ⇒ bit-identical results on any thread count.
//!
//! **Memory.** Nothing grows with the number of steps: recording goes to a
//! caller's [`Observer`]; metrics are accumulated online. After the first
//! sample the step loop does not allocate, except when law C admits a new
//! edge, when a stateful channel stage first sees a link, and when
//! connectivity eigenvalues are evaluated (at most once per
//! `connectivity_every` samples).

mod config;
mod connectivity;
mod frame;
mod integrate;
mod record;
mod run;
mod sample;
mod watch;
mod world;

pub use crate::parallel::PARALLEL_THRESHOLD;
pub use config::{SimConfig, TopologySpec};
pub use frame::{AgentRecord, Body, Frame, Observer};
pub use run::STOP_LATENCY;
pub use world::{TopologyState, World};

use crate::filter::CommandFilter;
use crate::plant::Plant;
use crate::SimError;
use config::Steps;
use shoal_consensus::{Formation, FormationAt, Law, LeaderState, Message, Trajectory};

/// The fixed ingredients of a run: the law, the command filter (none,
/// `()`, by default; [`Engine::with_filter`]), the plant, the leader, the
/// formation, the topology rule and the configuration.
pub struct Engine<const P: usize, L: Law<P>, Pl: Plant<P>, F: CommandFilter<P> = ()> {
    law: L,
    filter: F,
    plant: Pl,
    trajectory: Box<dyn Trajectory>,
    formation: Formation,
    topology: TopologySpec,
    config: SimConfig,
    steps: Steps,
}

impl<const P: usize, L: Law<P>, Pl: Plant<P>> Engine<P, L, Pl> {
    /// Checks the configuration, and that the plant takes the law's commands
    /// and the topology is the law's neighbourhood rule, and assembles an
    /// engine.
    pub fn new(
        law: L,
        plant: Pl,
        trajectory: Box<dyn Trajectory>,
        formation: Formation,
        topology: TopologySpec,
        config: SimConfig,
    ) -> Result<Self, SimError> {
        plant.accepts(law.order())?;
        let (wanted, given) = (law.neighbourhood(), topology.rule());
        if wanted != given {
            return Err(SimError::Incompatible(format!(
                "law {} hears its neighbours by the {wanted:?} rule, the topology given is {given:?}",
                law.name()
            )));
        }
        let steps = config.steps()?;
        topology.validate()?;
        Ok(Self {
            law,
            filter: (),
            plant,
            trajectory,
            formation,
            topology,
            config,
            steps,
        })
    }
}

impl<const P: usize, L: Law<P>, Pl: Plant<P>, F: CommandFilter<P>> Engine<P, L, Pl, F> {
    /// This engine with `filter` between the law's output and the plant's
    /// input ([`crate::filter`]).
    pub fn with_filter<G: CommandFilter<P>>(self, filter: G) -> Engine<P, L, Pl, G> {
        Engine {
            law: self.law,
            filter,
            plant: self.plant,
            trajectory: self.trajectory,
            formation: self.formation,
            topology: self.topology,
            config: self.config,
            steps: self.steps,
        }
    }

    /// The command filter.
    pub fn filter(&self) -> &F {
        &self.filter
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The plant.
    pub fn plant(&self) -> &Pl {
        &self.plant
    }

    /// The leader's state at `t`.
    pub fn leader(&self, t: f64) -> LeaderState {
        self.trajectory.state(t)
    }

    /// Total plant steps of a full run.
    pub fn total_steps(&self) -> u64 {
        self.steps.total
    }

    fn parallel(&self, n: usize) -> bool {
        // One thread: the plain loop (rayon's splitting would only add cost).
        self.config.parallel && n >= PARALLEL_THRESHOLD && rayon::current_num_threads() > 1
    }

    /// The formation offset of follower `i`, padded to `P` coordinates (a
    /// heading has no offset; a depth its constant `d_z`).
    #[inline(always)]
    fn offset(&self, i: usize, form: &FormationAt<'_>) -> ([f64; P], [f64; P], [f64; P]) {
        match self.formation {
            Formation::None => ([0.0; P], [0.0; P], [0.0; P]),
            _ => form.offset(i).coords(Pl::THIRD),
        }
    }

    /// What follower `i` broadcasts from plant state `state`.
    #[inline]
    fn message(&self, i: usize, state: &Pl::State, form: &FormationAt<'_>) -> Message<P> {
        let (pos, vel) = self.plant.pose(state);
        let (d, dd, _) = self.offset(i, form);
        Message {
            pos: std::array::from_fn(|c| pos[c] - d[c]),
            vel: std::array::from_fn(|c| vel[c] - dd[c]),
            sign: [0.0; P],
            raw: [pos[0], pos[1]],
        }
    }
}
