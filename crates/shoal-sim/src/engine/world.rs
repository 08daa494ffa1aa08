//! Everything that changes during a run: a [`World`], grouped into named
//! sub-states (clock, fleet, mailbox, links, recording, outcome), and its
//! construction at `t = 0` ([`Engine::world`]).

use super::Engine;
use crate::channel::ChannelState;
use crate::filter::CommandFilter;
use crate::metrics::{AgentAcc, Connectivity, Outcome};
use crate::plant::{Plant, PlantState};
use crate::{SimError, TopologySpec};
use shoal_consensus::{
    position_error, tracking_error, Law, Link, MaintainedEdges, Message, RadiusNeighbours, Reach,
    Topology, LEADER,
};
use shoal_graph::{Graph, SpatialGrid};

use super::frame::AgentRecord;

/// One follower's plant state, held command and metric accumulators.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Slot<S: PlantState, const P: usize> {
    pub(crate) state: S,
    pub(crate) held: [f64; P],
    pub(crate) acc: AgentAcc,
    /// The actuators' reversals (nothing for plants without actuators).
    pub(crate) watch: S::Watch,
}

/// The simulated time.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Clock {
    /// Simulated time (s).
    pub(crate) t: f64,
    /// Plant steps taken.
    pub(crate) steps: u64,
    /// Control samples taken.
    pub(crate) samples: u64,
}

/// What the followers have broadcast and received.
#[derive(Debug, Clone)]
pub(crate) struct Mailbox<const P: usize> {
    /// This sample's broadcasts.
    pub(crate) msgs: Vec<Message<P>>,
    /// Next sample's broadcasts, written by the integration pass that
    /// precedes a sample (saves a pass over the fleet).
    pub(crate) msgs_next: Vec<Message<P>>,
    /// Whether `msgs_next` holds the next sample's broadcasts.
    pub(crate) msgs_fresh: bool,
    /// Broadcast planar positions (switching topologies).
    pub(crate) raw: Vec<[f64; 2]>,
    /// Sign terms of laws that broadcast them.
    pub(crate) signs: Vec<[f64; P]>,
    /// The channel, when any effect is on.
    pub(crate) channel: Option<ChannelState<P>>,
    /// The leader's broadcast at the last sample (what a perfect channel
    /// delivers of it; [`Engine::heard`]).
    pub(crate) leader: Message<P>,
}

/// The live topology and the connectivity figures taken on it.
#[derive(Debug, Clone)]
pub(crate) struct Links {
    pub(crate) topology: TopologyState,
    /// Buffers of the `M̂ > 0` search.
    pub(crate) reach: Reach,
    /// Whether `M̂ > 0` at the last sample (radius neighbourhoods), reused
    /// while the links stay the same.
    pub(crate) last_pd: Option<bool>,
    /// Connectivity metrics (switching topologies).
    pub(crate) connectivity: Option<Connectivity>,
    /// Samples at which `M̂ > 0`.
    pub(crate) pd_samples: u64,
    /// Maintained edges now beyond `R`.
    pub(crate) broken: Vec<(usize, Option<usize>)>,
    /// Law S: `λ_min(M̂)` at the last evaluation.
    pub(crate) last_lambda: Option<f64>,
    /// Law C: the smallest slack `R − d` at the last sample (m).
    pub(crate) last_slack: Option<f64>,
}

/// What recording frames needs, and what it measures.
#[derive(Debug, Clone)]
pub(crate) struct Recording<const P: usize> {
    pub(crate) records: Vec<AgentRecord<P>>,
    pub(crate) points: Vec<[f64; 2]>,
    pub(crate) grid: SpatialGrid,
    /// Wall time (s) spent recording frames and evaluating `λ_min(M̂)`:
    /// observation, not simulation, so left out of the loop's speed.
    pub(crate) record_time: f64,
    pub(crate) last_record_step: Option<u64>,
    /// The smallest inter-agent distance seen at records (m).
    pub(crate) min_distance: Option<f64>,
}

/// Everything that changes during a run.
#[derive(Debug, Clone)]
pub struct World<S: PlantState, const P: usize> {
    pub(crate) clock: Clock,
    pub(crate) fleet: Vec<Slot<S, P>>,
    pub(crate) mailbox: Mailbox<P>,
    pub(crate) links: Links,
    pub(crate) recording: Recording<P>,
    pub(crate) safety: Watch,
    pub(crate) outcome: Outcome,
}

impl<S: PlantState, const P: usize> World<S, P> {
    /// Simulated time (s).
    pub fn t(&self) -> f64 {
        self.clock.t
    }
    /// Plant steps taken.
    pub fn steps(&self) -> u64 {
        self.clock.steps
    }
    /// Follower plant states.
    pub fn states(&self) -> impl Iterator<Item = &S> {
        self.fleet.iter().map(|s| &s.state)
    }
    /// The live topology.
    pub fn topology(&self) -> &TopologyState {
        &self.links.topology
    }
    /// How the run stands.
    pub fn outcome(&self) -> &Outcome {
        &self.outcome
    }
}

/// The live topology.
#[derive(Debug, Clone)]
pub enum TopologyState {
    /// Fixed.
    Fixed(Graph),
    /// Radius neighbourhoods.
    Radius(RadiusNeighbours),
    /// Maintained edges.
    Maintained(MaintainedEdges),
}

impl<const P: usize, L: Law<P>, Pl: Plant<P>, F: CommandFilter<P>> Engine<P, L, Pl, F> {
    /// A world at `t = 0` with followers at poses `η_i(0)` and velocities
    /// `η̇_i(0)`.
    pub fn world(&self, initial: &[([f64; P], [f64; P])]) -> Result<World<Pl::State, P>, SimError> {
        let n = initial.len();
        if n == 0 {
            return Err(SimError::Invalid("no followers".into()));
        }
        for (i, (p, v)) in initial.iter().enumerate() {
            if p.iter().chain(v).any(|x| !x.is_finite()) {
                return Err(SimError::Invalid(format!(
                    "initial state of follower {i} is not finite"
                )));
            }
        }
        if !self.formation.is_empty() && self.formation.len() != n {
            return Err(SimError::Invalid(format!(
                "{} formation offsets for {n} followers",
                self.formation.len()
            )));
        }
        let raw: Vec<[f64; 2]> = initial.iter().map(|(p, _)| [p[0], p[1]]).collect();
        let l0 = self.trajectory.state(0.0).pos;
        let (topology, max_range) = match &self.topology {
            TopologySpec::Fixed(g) => {
                if g.n() != n {
                    return Err(SimError::Invalid(format!(
                        "graph has {} followers, initial states {n}",
                        g.n()
                    )));
                }
                let mut far: f64 = 0.0;
                for i in 0..n {
                    g.for_each_link(i, |l: Link| {
                        let q = if l.from == LEADER {
                            l0
                        } else {
                            raw[l.from as usize]
                        };
                        far = far
                            .max(((raw[i][0] - q[0]).powi(2) + (raw[i][1] - q[1]).powi(2)).sqrt());
                    });
                }
                (TopologyState::Fixed(g.clone()), 4.0 * far.max(250.0))
            }
            TopologySpec::Radius { radius, b, b0 } => {
                let mut r = RadiusNeighbours::new(*radius, *b, *b0);
                r.update(&raw, l0);
                (TopologyState::Radius(r), *radius)
            }
            TopologySpec::Maintained {
                radius,
                hysteresis,
                b0,
                b0_leader,
            } => (
                TopologyState::Maintained(MaintainedEdges::initial(
                    &raw,
                    l0,
                    *radius,
                    *hysteresis,
                    *b0,
                    *b0_leader,
                )),
                *radius,
            ),
        };
        // The metrics start from the error at t = 0, so that `max_error`
        // includes the initial error (docs/theory.md §7).
        let leader0 = self.trajectory.state(0.0);
        let (lp0, _, _) = leader0.coords::<P>(Pl::THIRD);
        let form0 = self.formation.at(&leader0);
        let fleet = initial
            .iter()
            .enumerate()
            .map(|(i, (p, v))| {
                let state = self.plant.state_at(*p, *v);
                let (pos, _) = self.plant.pose(&state);
                let (d, _, _) = self.offset(i, &form0);
                let e0 = position_error(&tracking_error(&pos, &lp0, &d, Pl::THIRD), Pl::THIRD);
                Slot {
                    state,
                    held: [0.0; P],
                    acc: AgentAcc {
                        max: e0,
                        last: e0,
                        last_outside: 0.0,
                        ..AgentAcc::default()
                    },
                    watch: Default::default(),
                }
            })
            .collect();
        let channel = (!self.config.channel.is_perfect()).then(|| {
            ChannelState::new(
                self.config.channel.clone(),
                n,
                self.config.h,
                max_range,
                self.config.seed,
            )
        });
        let connectivity = self
            .topology
            .rule()
            .is_switching()
            .then(Connectivity::default);
        Ok(World {
            clock: Clock::default(),
            fleet,
            mailbox: Mailbox {
                msgs: vec![Message::default(); n],
                msgs_next: vec![Message::default(); n],
                msgs_fresh: false,
                raw,
                signs: vec![[0.0; P]; n],
                channel,
                leader: Message::default(),
            },
            links: Links {
                topology,
                reach: Reach::with_capacity(n),
                last_pd: None,
                connectivity,
                pd_samples: 0,
                broken: Vec::new(),
                last_lambda: None,
                last_slack: None,
            },
            recording: Recording {
                records: vec![AgentRecord::default(); n],
                points: Vec::with_capacity(n),
                grid: SpatialGrid::new(),
                record_time: 0.0,
                last_record_step: None,
                min_distance: None,
            },
            safety: Watch::new(
                crate::safety::SafetyStats {
                    limits: self.config.safety,
                    ..Default::default()
                },
                n,
            ),
            outcome: Outcome::Completed,
        })
    }
}

/// The watch phase's buffers and tallies.
#[derive(Debug, Clone, Default)]
pub(crate) struct Watch {
    /// The followers' positions this sample (`z` = 0 in the plane).
    pub(super) points: Vec<[f64; 3]>,
    pub(super) grid: shoal_graph::SpatialGrid,
    pub(crate) stats: crate::safety::SafetyStats,
    /// The closest pair at the samples since the last frame (taken by
    /// the record phase).
    pub(crate) since_record: Option<crate::safety::Closest>,
}

impl Watch {
    pub(crate) fn new(stats: crate::safety::SafetyStats, n: usize) -> Self {
        Watch {
            points: Vec::with_capacity(n),
            grid: shoal_graph::SpatialGrid::new(),
            stats,
            since_record: None,
        }
    }
}
