//! The sampled-data engine (SPEC §5).
//!
//! All mutable state lives in a [`World`]; an [`Engine`] holds the fixed
//! ingredients (law, plant, leader trajectory, formation, topology rule,
//! configuration) and [`Engine::step`] advances a world by one plant step
//! `dt`. [`Engine::run`] owns the loop and the clock.
//!
//! Each step that starts a control sample (every `h/dt` steps) does, in
//! order:
//! 1. every follower broadcasts its formation-shifted state (a [`Message`]);
//! 2. the topology is updated from the broadcast positions (law S's radius
//!    neighbourhoods, law C's maintained edges; fixed graphs stay);
//! 3. the channel delivers packets (or, with no channel effects, each
//!    follower reads the broadcast snapshot directly);
//! 4. laws S and C: every follower computes and broadcasts its sign term;
//! 5. every follower computes its command from its inbox, adds the
//!    formation feed-forward, and holds it (zero-order hold) until the next
//!    sample;
//! 6. connectivity figures are taken.
//!
//! Then every plant advances by RK4 over `dt` with its held command, and
//! the error metrics are updated. A non-finite state or a planar error above
//! the divergence bound stops the run with [`Outcome::Diverged`].
//!
//! Steps 5 and 6 read nothing the plant step writes, so the command pass and
//! the plant step are one pass over the fleet (not at a step that records a
//! frame, which must show the new commands; either way the same arithmetic
//! and the same results, tested).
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
//! edge and when connectivity eigenvalues are evaluated (at most once per
//! `connectivity_every` samples).

use crate::channel::{ChannelConfig, ChannelInbox, ChannelState};
use crate::metrics::{self, AgentAcc, Break, Connectivity, Outcome, Summary};
use crate::plant::{Plant, PlantState};
use crate::SimError;
use rayon::prelude::*;
use shoal_consensus::{
    rel, Formation, FormationAt, Inbox, Law, LeaderState, Link, MaintainedEdges, Message,
    Neighbourhood, Order, RadiusNeighbours, SnapshotInbox, Topology, Trajectory, LEADER,
};
use shoal_graph::{Graph, SpatialGrid};
use std::time::Instant;

/// Followers above which per-agent work is spread over rayon's threads
/// (below it the fork/join overhead outweighs the work).
pub const PARALLEL_THRESHOLD: usize = 4096;

/// Runs `f(i, &mut v[i])` for every element, in parallel if asked.
pub(crate) fn each_mut<T: Send>(
    v: &mut [T],
    parallel: bool,
    f: impl Fn(usize, &mut T) + Sync + Send,
) {
    if parallel {
        v.par_iter_mut().enumerate().for_each(|(i, x)| f(i, x));
    } else {
        v.iter_mut().enumerate().for_each(|(i, x)| f(i, x));
    }
}

/// Rayon tasks per thread in [`each_pair_mut2`]: enough to even out a
/// thread that falls behind, few enough that scheduling costs nothing.
const TASKS_PER_THREAD: usize = 8;

/// Runs `group(i, [&mut a[i], …, &mut a[i+G-1]], [&mut b[i], …])` over the
/// groups `(0‥G−1), (G‥2G−1), …` and `one(i, &mut a[i], &mut b[i])` on the
/// last `len % G` elements, in parallel (contiguous tasks of a multiple of
/// `G` elements, [`TASKS_PER_THREAD`] per thread) if asked, so the groups are
/// the same whatever the thread count. `group` must compute exactly what
/// `G` calls of `one` would.
pub(crate) fn each_group_mut2<const G: usize, A: Send, B: Send>(
    a: &mut [A],
    b: &mut [B],
    parallel: bool,
    one: impl Fn(usize, &mut A, &mut B) + Sync + Send,
    group: impl Fn(usize, [&mut A; G], [&mut B; G]) + Sync + Send,
) {
    let run = |i0: usize, a: &mut [A], b: &mut [B]| {
        let mut ga = a.chunks_exact_mut(G);
        let mut gb = b.chunks_exact_mut(G);
        let mut i = i0;
        for (x, y) in (&mut ga).zip(&mut gb) {
            if let (Ok(x), Ok(y)) = (<&mut [A; G]>::try_from(x), <&mut [B; G]>::try_from(y)) {
                group(i, x.each_mut(), y.each_mut());
            }
            i += G;
        }
        for (x, y) in ga.into_remainder().iter_mut().zip(gb.into_remainder()) {
            one(i, x, y);
            i += 1;
        }
    };
    if parallel {
        // A task size that is a multiple of G, so that groups never
        // straddle two tasks.
        let tasks = TASKS_PER_THREAD * rayon::current_num_threads();
        let chunk = a.len().div_ceil(tasks).max(G).next_multiple_of(G);
        a.par_chunks_mut(chunk)
            .zip(b.par_chunks_mut(chunk))
            .enumerate()
            .for_each(|(c, (x, y))| run(c * chunk, x, y));
    } else {
        run(0, a, b);
    }
}

/// Whether `M̂ > 0` on radius neighbourhoods: every follower is reachable
/// from a leader-linked one along the links (a depth-first search; `bfs`
/// and `stack` are reused buffers).
fn leader_reaches_all(r: &RadiusNeighbours, bfs: &mut Vec<bool>, stack: &mut Vec<usize>) -> bool {
    let n = r.n();
    bfs.clear();
    bfs.resize(n, false);
    stack.clear();
    for i in 0..n {
        r.for_each_link(i, |l: Link| {
            if l.from == LEADER {
                stack.push(i);
            }
        });
    }
    for &i in stack.iter() {
        bfs[i] = true;
    }
    while let Some(i) = stack.pop() {
        r.for_each_link(i, |l: Link| {
            if l.from != LEADER && !bfs[l.from as usize] {
                bfs[l.from as usize] = true;
                stack.push(l.from as usize);
            }
        });
    }
    bfs.iter().all(|&b| b)
}

/// Run configuration. Times in seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Simulated duration (s).
    pub duration: f64,
    /// Plant integration step (s).
    pub dt: f64,
    /// Control and communication period (s); a whole multiple of `dt`.
    pub h: f64,
    /// Interval between recorded frames (s), rounded to whole steps.
    pub record_interval: f64,
    /// A planar error above this stops the run as diverged (m).
    pub divergence_bound: f64,
    /// Band for the settling time (m).
    pub settle_band: f64,
    /// Constant earth-frame ocean current (m/s).
    pub current: [f64; 2],
    /// Channel effects.
    pub channel: ChannelConfig,
    /// Seed of every random draw.
    pub seed: u64,
    /// Whether to use rayon for large fleets.
    pub parallel: bool,
    /// Law S: evaluate `λ_min(M̂)` every this many samples (≥ 1).
    pub connectivity_every: u64,
    /// Whether to compute the minimum inter-agent distance at records.
    pub min_distance: bool,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            duration: 100.0,
            dt: 0.01,
            h: 0.01,
            record_interval: 0.1,
            divergence_bound: 1e6,
            settle_band: 1.0,
            current: [0.0, 0.0],
            channel: ChannelConfig::default(),
            seed: 0,
            parallel: true,
            connectivity_every: 1,
            min_distance: true,
        }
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

impl TopologyState {
    /// `M̂` now, as a graph (fixed: the graph itself; allocates otherwise).
    pub fn graph(&self, raw: &[[f64; 2]], leader: [f64; 2]) -> Option<Graph> {
        match self {
            TopologyState::Fixed(g) => Some(g.clone()),
            TopologyState::Radius(r) => r.graph().ok(),
            TopologyState::Maintained(m) => m.graph(raw, leader).ok(),
        }
    }
}

/// One follower's recorded values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentRecord<const P: usize> {
    /// Earth-frame pose `η`.
    pub pos: [f64; P],
    /// Earth-frame velocity `η̇`.
    pub vel: [f64; P],
    /// Tracking error `η − η_0 − d` (heading wrapped).
    pub err: [f64; P],
    /// Velocity error `η̇ − η̇_0 − ḋ`.
    pub verr: [f64; P],
    /// Held command.
    pub cmd: [f64; P],
    /// Applied body forces over the last step (vessels).
    pub force: [f64; 3],
}

impl<const P: usize> Default for AgentRecord<P> {
    fn default() -> Self {
        Self {
            pos: [0.0; P],
            vel: [0.0; P],
            err: [0.0; P],
            verr: [0.0; P],
            cmd: [0.0; P],
            force: [0.0; 3],
        }
    }
}

/// A recorded instant.
#[derive(Debug)]
pub struct Frame<'a, const P: usize> {
    /// Time (s).
    pub t: f64,
    /// Leader pose in `P` coordinates.
    pub leader_pos: [f64; P],
    /// Leader velocity.
    pub leader_vel: [f64; P],
    /// Every follower.
    pub agents: &'a [AgentRecord<P>],
    /// `‖x‖₂ = ‖[η̃; ṽ]‖₂` over all followers and coordinates (law B's bound).
    pub norm_x: f64,
    /// Law S: `λ_min(M̂)` at the last evaluated sample.
    pub lambda_min: Option<f64>,
    /// Law C: the smallest slack `R − d` at the last sample (m).
    pub min_slack: Option<f64>,
}

/// Receives recorded frames (the no-op `()` records nothing).
pub trait Observer<const P: usize> {
    /// Called at every recorded instant, including `t = 0` and the end.
    fn record(&mut self, frame: &Frame<'_, P>);
}

impl<const P: usize> Observer<P> for () {
    fn record(&mut self, _frame: &Frame<'_, P>) {}
}

#[derive(Debug, Clone, Copy)]
struct Slot<S, const P: usize> {
    state: S,
    held: [f64; P],
    acc: AgentAcc,
}

/// Everything that changes during a run.
#[derive(Debug, Clone)]
pub struct World<S, const P: usize> {
    t: f64,
    steps: u64,
    samples: u64,
    slots: Vec<Slot<S, P>>,
    records: Vec<AgentRecord<P>>,
    points: Vec<[f64; 2]>,
    /// Wall time (s) spent recording frames and evaluating `λ_min(M̂)`:
    /// observation, not simulation, so left out of the loop's speed.
    record_time: f64,
    last_record_step: Option<u64>,
    msgs: Vec<Message<P>>,
    /// Next sample's broadcasts, written by the integration pass that
    /// precedes a sample (saves a pass over the fleet).
    msgs_next: Vec<Message<P>>,
    msgs_fresh: bool,
    raw: Vec<[f64; 2]>,
    signs: Vec<[f64; P]>,
    topology: TopologyState,
    channel: Option<ChannelState<P>>,
    connectivity: Option<Connectivity>,
    pd_samples: u64,
    broken: Vec<(usize, Option<usize>)>,
    last_lambda: Option<f64>,
    last_slack: Option<f64>,
    min_distance: Option<f64>,
    grid: SpatialGrid,
    bfs: Vec<bool>,
    stack: Vec<usize>,
    /// Whether `M̂ > 0` at the last sample (radius neighbourhoods), reused
    /// while the links stay the same.
    last_pd: Option<bool>,
    outcome: Outcome,
}

impl<S: Copy, const P: usize> World<S, P> {
    /// Simulated time (s).
    pub fn t(&self) -> f64 {
        self.t
    }
    /// Plant steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Follower plant states.
    pub fn states(&self) -> impl Iterator<Item = &S> {
        self.slots.iter().map(|s| &s.state)
    }
    /// The live topology.
    pub fn topology(&self) -> &TopologyState {
        &self.topology
    }
    /// How the run stands.
    pub fn outcome(&self) -> &Outcome {
        &self.outcome
    }
}

/// Whether a follower may go on: a finite state and a planar error `e`
/// within the divergence bound (false for a NaN error).
#[inline(always)]
fn is_sound<S: PlantState>(s: &S, e: f64, bound: f64) -> bool {
    s.is_finite() && e <= bound
}

/// Per-step constants shared by every follower's integration.
struct StepConsts<'a, const P: usize> {
    dt: f64,
    t1: f64,
    lp: [f64; P],
    /// The formation at `t1`.
    form: FormationAt<'a>,
    first_order: bool,
    current: [f64; 2],
    band: f64,
    bound: f64,
    any_bad: &'a std::sync::atomic::AtomicBool,
}

/// The plant step a sample's command pass also takes (see
/// [`Engine::step`]).
#[derive(Clone, Copy)]
struct FusedStep<'a, 'k, const P: usize> {
    consts: &'a StepConsts<'k, P>,
    next_sample: bool,
}

/// What a plant-step pass does first for each follower: nothing (`()`), or
/// on a fused sample its new command ([`Hold`]). A trait rather than a
/// closure so that it is always inlined into the pass.
trait PreStep<S, const P: usize>: Sync {
    fn apply(&self, i: usize, slot: &mut Slot<S, P>);
}

impl<S, const P: usize> PreStep<S, P> for () {
    #[inline(always)]
    fn apply(&self, _: usize, _: &mut Slot<S, P>) {}
}

/// Every follower's command from `inbox` ([`Engine::hold`]).
struct Hold<'a, E, I> {
    engine: &'a E,
    inbox: &'a I,
    form: FormationAt<'a>,
    first_sample: bool,
}

impl<const P: usize, L: Law<P>, Pl: Plant<P>, I: Inbox<P>> PreStep<Pl::State, P>
    for Hold<'_, Engine<P, L, Pl>, I>
{
    #[inline(always)]
    fn apply(&self, i: usize, slot: &mut Slot<Pl::State, P>) {
        self.engine
            .hold(i, self.inbox, slot, &self.form, self.first_sample)
    }
}

/// The fixed ingredients of a run.
pub struct Engine<const P: usize, L: Law<P>, Pl: Plant<P>> {
    law: L,
    plant: Pl,
    trajectory: Box<dyn Trajectory>,
    formation: Formation,
    topology: TopologySpec,
    config: SimConfig,
    ratio: u64,
    record_every: u64,
    total_steps: u64,
}

fn pad<const P: usize>(v: [f64; 2]) -> [f64; P] {
    std::array::from_fn(|k| if k < 2 { v[k] } else { 0.0 })
}

impl<const P: usize, L: Law<P>, Pl: Plant<P>> Engine<P, L, Pl> {
    /// Checks the configuration and assembles an engine.
    pub fn new(
        law: L,
        plant: Pl,
        trajectory: Box<dyn Trajectory>,
        formation: Formation,
        topology: TopologySpec,
        config: SimConfig,
    ) -> Result<Self, SimError> {
        plant.accepts(law.order())?;
        let wanted = law.neighbourhood();
        let given = match &topology {
            TopologySpec::Fixed(_) => Neighbourhood::Fixed,
            TopologySpec::Radius { .. } => Neighbourhood::Radius,
            TopologySpec::Maintained { .. } => Neighbourhood::Maintained,
        };
        if wanted != given {
            return Err(SimError::Incompatible(format!(
                "law {} hears its neighbours by the {wanted:?} rule, the topology given is {given:?}",
                law.name()
            )));
        }
        let c = &config;
        for (name, v) in [
            ("duration", c.duration),
            ("dt", c.dt),
            ("h", c.h),
            ("record_interval", c.record_interval),
            ("divergence_bound", c.divergence_bound),
            ("settle_band", c.settle_band),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SimError::Invalid(format!(
                    "{name} = {v} must be finite and > 0"
                )));
            }
        }
        if !(c.current[0].is_finite() && c.current[1].is_finite()) {
            return Err(SimError::Invalid("current must be finite".into()));
        }
        let ratio_f = c.h / c.dt;
        let ratio = ratio_f.round();
        if ratio < 1.0 || (ratio_f - ratio).abs() > 1e-9 * ratio_f {
            return Err(SimError::DtDoesNotDivideH { dt: c.dt, h: c.h });
        }
        let ch = &c.channel;
        if !(0.0..1.0).contains(&ch.loss) {
            return Err(SimError::Invalid(format!(
                "channel loss {} must be in [0, 1)",
                ch.loss
            )));
        }
        for (name, v) in [
            ("latency", ch.latency),
            ("noise_pos", ch.noise_pos),
            ("noise_vel", ch.noise_vel),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::Invalid(format!(
                    "channel {name} = {v} must be finite and >= 0"
                )));
            }
        }
        if !(ch.sound_speed.is_finite() && ch.sound_speed > 0.0) {
            return Err(SimError::Invalid("sound speed must be > 0".into()));
        }
        match &topology {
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
        let record_every = ((c.record_interval / c.dt).round() as u64).max(1);
        let total_steps = (c.duration / c.dt).round() as u64;
        if c.connectivity_every == 0 {
            return Err(SimError::Invalid("connectivity_every must be >= 1".into()));
        }
        Ok(Self {
            law,
            plant,
            trajectory,
            formation,
            topology,
            config,
            ratio: ratio as u64,
            record_every,
            total_steps,
        })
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
        self.total_steps
    }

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
        let slots = initial
            .iter()
            .map(|(p, v)| Slot {
                state: self.plant.state_at(*p, *v),
                held: [0.0; P],
                acc: AgentAcc::default(),
            })
            .collect();
        let channel = (!self.config.channel.is_perfect()).then(|| {
            ChannelState::new(
                self.config.channel,
                n,
                self.config.h,
                max_range,
                self.config.seed,
            )
        });
        let connectivity = matches!(
            self.topology,
            TopologySpec::Radius { .. } | TopologySpec::Maintained { .. }
        )
        .then(Connectivity::default);
        Ok(World {
            t: 0.0,
            steps: 0,
            samples: 0,
            slots,
            records: vec![AgentRecord::default(); n],
            points: Vec::with_capacity(n),
            record_time: 0.0,
            last_record_step: None,
            msgs: vec![Message::default(); n],
            msgs_next: vec![Message::default(); n],
            msgs_fresh: false,
            raw,
            signs: vec![[0.0; P]; n],
            topology,
            channel,
            connectivity,
            pd_samples: 0,
            broken: Vec::new(),
            last_lambda: None,
            last_slack: None,
            min_distance: None,
            grid: SpatialGrid::new(),
            bfs: vec![false; n],
            // A follower is pushed at most once per search.
            stack: Vec::with_capacity(n),
            last_pd: None,
            outcome: Outcome::Completed,
        })
    }

    fn parallel(&self, n: usize) -> bool {
        // One thread: the plain loop (rayon's splitting would only add cost).
        self.config.parallel && n >= PARALLEL_THRESHOLD && rayon::current_num_threads() > 1
    }

    /// The formation offset of follower `i`, padded to `P` coordinates.
    #[inline(always)]
    fn offset(&self, i: usize, form: &FormationAt<'_>) -> ([f64; P], [f64; P], [f64; P]) {
        match self.formation {
            Formation::None => ([0.0; P], [0.0; P], [0.0; P]),
            _ => {
                let o = form.offset(i);
                (pad(o.d), pad(o.d_dot), pad(o.d_ddot))
            }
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

    /// The held command of follower `i` (law output plus formation
    /// feed-forward), accumulating the chattering metric.
    #[inline(always)]
    fn hold<I: Inbox<P>>(
        &self,
        i: usize,
        inbox: &I,
        slot: &mut Slot<Pl::State, P>,
        form: &FormationAt<'_>,
        first_sample: bool,
    ) {
        let u = self.law.command(i, inbox);
        let (_, dd, ddd) = self.offset(i, form);
        let ff = if self.law.order() == Order::First {
            dd
        } else {
            ddd
        };
        let held: [f64; P] = std::array::from_fn(|c| u[c] + ff[c]);
        if !first_sample {
            slot.acc.chatter += held
                .iter()
                .zip(&slot.held)
                .map(|(a, b)| (a - b).abs())
                .sum::<f64>();
        }
        slot.held = held;
    }

    /// Advances follower `i`'s plant by `dt` and updates its metrics.
    #[inline]
    fn integrate(&self, i: usize, slot: &mut Slot<Pl::State, P>, k: &StepConsts<'_, P>) {
        let (s, act) = self
            .plant
            .step(&slot.state, &slot.held, k.first_order, k.dt, k.current);
        self.account(i, slot, s, act, k);
    }

    /// [`Engine::integrate`] for followers `i` and `i + 1`, for plants that
    /// do not step in lanes: the same results as one at a time, but the two
    /// dependency chains side by side let the processor overlap them (and
    /// this exact shape measured fastest for the double integrator).
    #[inline]
    fn integrate_pair(&self, i: usize, slots: [&mut Slot<Pl::State, P>; 2], k: &StepConsts<'_, P>) {
        let [a, b] = slots;
        let [(sa, aa), (sb, ab)] = self.plant.step_pair(
            [&a.state, &b.state],
            [&a.held, &b.held],
            k.first_order,
            k.dt,
            k.current,
        );
        self.account(i, a, sa, aa, k);
        self.account(i + 1, b, sb, ab, k);
    }

    /// [`Engine::integrate_all`] for one follower (fleets smaller than a
    /// group, and the last followers).
    #[inline(always)]
    fn integrate_one(
        &self,
        i: usize,
        slot: &mut Slot<Pl::State, P>,
        next: &mut Message<P>,
        pre: &impl PreStep<Pl::State, P>,
        k: &StepConsts<'_, P>,
        next_sample: bool,
    ) {
        pre.apply(i, slot);
        self.integrate(i, slot, k);
        if next_sample {
            *next = self.message(i, &slot.state, &k.form);
        }
    }

    /// A plant step over the whole fleet: `pre.apply(i, slot)` first (on a
    /// fused sample, each follower's new command; otherwise nothing), the
    /// plant step and the metrics, and the next broadcasts when
    /// `next_sample` — in groups of four for plants that step in SIMD lanes
    /// ([`Plant::STEPS_IN_LANES`]), in pairs otherwise.
    #[inline(always)]
    fn integrate_all(
        &self,
        slots: &mut [Slot<Pl::State, P>],
        msgs_next: &mut [Message<P>],
        pre: &impl PreStep<Pl::State, P>,
        k: &StepConsts<'_, P>,
        next_sample: bool,
        par: bool,
    ) {
        if Pl::STEPS_IN_LANES {
            each_group_mut2::<4, _, _>(
                slots,
                msgs_next,
                par,
                |i, slot, next| self.integrate_one(i, slot, next, pre, k, next_sample),
                |i, group, next| {
                    let [a, b, c, d] = group;
                    pre.apply(i, a);
                    pre.apply(i + 1, b);
                    pre.apply(i + 2, c);
                    pre.apply(i + 3, d);
                    let [(sa, aa), (sb, ab), (sc, ac), (sd, ad)] = self.plant.step_quad(
                        [&a.state, &b.state, &c.state, &d.state],
                        [&a.held, &b.held, &c.held, &d.held],
                        k.first_order,
                        k.dt,
                        k.current,
                    );
                    self.account(i, a, sa, aa, k);
                    self.account(i + 1, b, sb, ab, k);
                    self.account(i + 2, c, sc, ac, k);
                    self.account(i + 3, d, sd, ad, k);
                    if next_sample {
                        let [na, nb, nc, nd] = next;
                        *na = self.message(i, &a.state, &k.form);
                        *nb = self.message(i + 1, &b.state, &k.form);
                        *nc = self.message(i + 2, &c.state, &k.form);
                        *nd = self.message(i + 3, &d.state, &k.form);
                    }
                },
            );
            return;
        }
        each_group_mut2::<2, _, _>(
            slots,
            msgs_next,
            par,
            |i, slot, next| self.integrate_one(i, slot, next, pre, k, next_sample),
            |i, [a, b], [na, nb]| {
                pre.apply(i, a);
                pre.apply(i + 1, b);
                self.integrate_pair(i, [a, b], k);
                if next_sample {
                    *na = self.message(i, &a.state, &k.form);
                    *nb = self.message(i + 1, &b.state, &k.form);
                }
            },
        );
    }

    /// Stores follower `i`'s new state and updates its error metrics and
    /// divergence flag.
    #[inline(always)]
    fn account(
        &self,
        i: usize,
        slot: &mut Slot<Pl::State, P>,
        s: Pl::State,
        act: crate::plant::Actuation,
        k: &StepConsts<'_, P>,
    ) {
        slot.state = s;
        let (pos, _) = self.plant.pose(&s);
        let (d, _, _) = self.offset(i, &k.form);
        let e = ((pos[0] - k.lp[0] - d[0]).powi(2) + (pos[1] - k.lp[1] - d[1]).powi(2)).sqrt();
        let a = &mut slot.acc;
        a.sum_sq += e * e * k.dt;
        a.max = a.max.max(e);
        a.last = e;
        if e > k.band {
            a.last_outside = k.t1;
        }
        a.effort += act.effort * k.dt;
        if act.saturated {
            a.sat_time += k.dt;
        }
        if !is_sound(&s, e, k.bound) {
            k.any_bad.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    }

    /// Step 1 of a sample: every follower's broadcast, unless the previous
    /// integration pass already wrote it (`msgs_fresh`).
    fn broadcast(&self, w: &mut World<Pl::State, P>, leader: &LeaderState) {
        if w.msgs_fresh {
            std::mem::swap(&mut w.msgs, &mut w.msgs_next);
            w.msgs_fresh = false;
        } else {
            let slots = &w.slots;
            let par = self.parallel(slots.len());
            let form = self.formation.at(leader);
            each_mut(&mut w.msgs, par, |i, m| {
                *m = self.message(i, &slots[i].state, &form)
            });
        }
    }

    /// A control sample at `w.t`; with `fused`, the command pass also takes
    /// the plant step that follows.
    fn sample(&self, w: &mut World<Pl::State, P>, fused: Option<FusedStep<'_, '_, P>>) {
        let par = self.parallel(w.slots.len());
        let k = w.samples;
        let leader = self.trajectory.state(w.t);
        let (lp, lv, _) = leader.coords::<P>();
        let leader_msg = Message {
            pos: lp,
            vel: lv,
            sign: [0.0; P],
            raw: leader.pos,
        };
        // 1. Broadcast.
        self.broadcast(w, &leader);
        if !matches!(w.topology, TopologyState::Fixed(_)) {
            let msgs = &w.msgs;
            each_mut(&mut w.raw, par, |i, r| *r = msgs[i].raw);
        }
        // 2. Topology.
        let links_changed = match &mut w.topology {
            TopologyState::Fixed(_) => false,
            TopologyState::Radius(r) => r.update_with(&w.raw, leader.pos, par),
            TopologyState::Maintained(m) => {
                m.update(&w.raw, leader.pos);
                true
            }
        };
        // 3–5. Channel, signs, commands.
        let first_sample = k == 0;
        let World {
            topology,
            slots,
            msgs,
            msgs_next,
            channel,
            signs,
            bfs,
            stack,
            connectivity,
            last_pd,
            ..
        } = w;
        // One monomorphised `decide` per topology kind.
        macro_rules! on_topology {
            ($t:ident) => {
                self.decide(
                    $t,
                    slots,
                    msgs,
                    msgs_next,
                    fused,
                    signs,
                    channel,
                    &leader_msg,
                    &leader,
                    k,
                    first_sample,
                    par,
                )
            };
        }
        let mut decide = || match &*topology {
            TopologyState::Fixed(g) => on_topology!(g),
            TopologyState::Radius(r) => on_topology!(r),
            TopologyState::Maintained(m) => on_topology!(m),
        };
        // 6. Connectivity: whether M̂ > 0 on radius neighbourhoods. M̂
        // depends on the links only, so the answer is reused while they stay
        // the same (most samples: neighbours change rarely at h); otherwise a
        // serial graph search that reads only the topology, which a parallel
        // run does beside the command passes.
        let known = if links_changed { None } else { *last_pd };
        let mut test = || match (&*topology, connectivity.is_some()) {
            (TopologyState::Radius(r), true) => {
                Some(known.unwrap_or_else(|| leader_reaches_all(r, bfs, stack)))
            }
            _ => None,
        };
        let searches = known.is_none()
            && connectivity.is_some()
            && matches!(&*topology, TopologyState::Radius(_));
        let positive_definite = if par && searches {
            rayon::join(test, decide).0
        } else {
            decide();
            test()
        };
        w.last_pd = positive_definite;
        self.connectivity(w, leader.pos, positive_definite);
        w.samples += 1;
    }

    /// Steps 3–5 of a sample on a concrete topology.
    fn decide<T: Topology>(
        &self,
        topo: &T,
        slots: &mut [Slot<Pl::State, P>],
        msgs: &mut [Message<P>],
        msgs_next: &mut [Message<P>],
        fused: Option<FusedStep<'_, '_, P>>,
        signs: &mut [[f64; P]],
        channel: &mut Option<ChannelState<P>>,
        leader_msg: &Message<P>,
        leader: &LeaderState,
        k: u64,
        first_sample: bool,
        par: bool,
    ) {
        let uses_signs = self.law.uses_signs();
        if let Some(ch) = channel.as_mut() {
            ch.store(k, msgs, *leader_msg);
            ch.deliver(k, topo, msgs, leader_msg, par);
            if uses_signs {
                {
                    let inbox = ChannelInbox {
                        receivers: &ch.receivers,
                        msgs,
                    };
                    each_mut(signs, par, |i, s| *s = self.law.sign(i, &inbox));
                }
                each_mut(msgs, par, |i, m| m.sign = signs[i]);
                ch.store_signs(k, msgs, par);
            }
            let inbox = ChannelInbox {
                receivers: &ch.receivers,
                msgs,
            };
            self.commands(&inbox, slots, msgs_next, fused, leader, first_sample, par);
        } else {
            if uses_signs {
                {
                    let inbox = SnapshotInbox {
                        topology: topo,
                        msgs,
                        leader: *leader_msg,
                    };
                    each_mut(signs, par, |i, s| *s = self.law.sign(i, &inbox));
                }
                each_mut(msgs, par, |i, m| m.sign = signs[i]);
            }
            let inbox = SnapshotInbox {
                topology: topo,
                msgs,
                leader: *leader_msg,
            };
            self.commands(&inbox, slots, msgs_next, fused, leader, first_sample, par);
        }
    }

    /// Step 5 of a sample: every follower's command, and with `fused` the
    /// plant step in the same pass.
    #[allow(clippy::too_many_arguments)]
    fn commands<I: Inbox<P>>(
        &self,
        inbox: &I,
        slots: &mut [Slot<Pl::State, P>],
        msgs_next: &mut [Message<P>],
        fused: Option<FusedStep<'_, '_, P>>,
        leader: &LeaderState,
        first_sample: bool,
        par: bool,
    ) {
        let hold = Hold {
            engine: self,
            inbox,
            form: self.formation.at(leader),
            first_sample,
        };
        match fused {
            None => each_mut(slots, par, |i, slot| hold.apply(i, slot)),
            Some(f) => self.integrate_all(slots, msgs_next, &hold, f.consts, f.next_sample, par),
        }
    }

    /// Step 6 of a sample: the connectivity metrics, given on radius
    /// neighbourhoods whether `M̂ > 0` ([`leader_reaches_all`]).
    fn connectivity(
        &self,
        w: &mut World<Pl::State, P>,
        leader: [f64; 2],
        positive_definite: Option<bool>,
    ) {
        let t = w.t;
        let Some(conn) = w.connectivity.as_mut() else {
            return;
        };
        match &w.topology {
            TopologyState::Fixed(_) => {}
            TopologyState::Radius(r) => {
                let pd = positive_definite.unwrap_or(false);
                if pd {
                    w.pd_samples += 1;
                }
                conn.fraction_positive_definite =
                    Some(w.pd_samples as f64 / (w.samples + 1) as f64);
                if w.samples % self.config.connectivity_every == 0 {
                    let started = Instant::now();
                    let lmin = if !pd {
                        0.0
                    } else {
                        r.graph()
                            .ok()
                            .and_then(|g| {
                                // Dense is exact and cheap for small fleets; above a few
                                // hundred followers the sparse iteration is far faster.
                                if g.n() <= 300 {
                                    shoal_graph::spectrum::extremes(&g).ok()
                                } else {
                                    shoal_graph::spectrum::extremes_iterative(&g).ok()
                                }
                            })
                            .map(|e| e.lambda_min)
                            .unwrap_or(0.0)
                    };
                    conn.lambda_samples += 1;
                    conn.min_lambda_min = Some(conn.min_lambda_min.map_or(lmin, |m| m.min(lmin)));
                    w.last_lambda = Some(lmin);
                    w.record_time += started.elapsed().as_secs_f64();
                }
            }
            TopologyState::Maintained(m) => {
                let radius = m.radius();
                let mut min_slack = f64::INFINITY;
                let broken = &mut w.broken;
                m.for_each_edge(&w.raw, leader, |i, j, d| {
                    min_slack = min_slack.min(radius - d);
                    let key = (i, j);
                    let was = broken.iter().position(|&b| b == key);
                    if d >= radius {
                        if was.is_none() {
                            broken.push(key);
                            conn.breaks.push(Break {
                                t,
                                i,
                                j,
                                distance: d,
                            });
                        }
                    } else if let Some(p) = was {
                        broken.swap_remove(p);
                    }
                });
                if min_slack.is_finite() {
                    conn.min_slack = Some(conn.min_slack.map_or(min_slack, |s| s.min(min_slack)));
                    w.last_slack = Some(min_slack);
                }
            }
        }
    }

    fn record<O: Observer<P>>(&self, w: &mut World<Pl::State, P>, obs: &mut O) {
        if w.last_record_step == Some(w.steps) {
            return;
        }
        w.last_record_step = Some(w.steps);
        let started = Instant::now();
        let leader = self.trajectory.state(w.t);
        let (lp, lv, _) = leader.coords::<P>();
        let form = self.formation.at(&leader);
        let mut sq = 0.0;
        w.points.clear();
        for (i, (slot, rec)) in w.slots.iter().zip(w.records.iter_mut()).enumerate() {
            let (pos, vel) = self.plant.pose(&slot.state);
            let (d, dd, _) = self.offset(i, &form);
            let target: [f64; P] = std::array::from_fn(|c| lp[c] + d[c]);
            let err = rel(&pos, &target);
            let verr: [f64; P] = std::array::from_fn(|c| vel[c] - lv[c] - dd[c]);
            sq += err.iter().chain(&verr).map(|x| x * x).sum::<f64>();
            *rec = AgentRecord {
                pos,
                vel,
                err,
                verr,
                cmd: slot.held,
                force: self.plant.force(&slot.state),
            };
            w.points.push([pos[0], pos[1]]);
        }
        if self.config.min_distance && w.points.len() >= 2 {
            if let Some(d) = w.grid.min_pair_distance(&w.points) {
                w.min_distance = Some(w.min_distance.map_or(d, |m| m.min(d)));
            }
        }
        obs.record(&Frame {
            t: w.t,
            leader_pos: lp,
            leader_vel: lv,
            agents: &w.records,
            norm_x: sq.sqrt(),
            lambda_min: w.last_lambda,
            min_slack: w.last_slack,
        });
        w.record_time += started.elapsed().as_secs_f64();
    }

    /// Advances the world by one plant step `dt` (taking a control sample
    /// first when one is due). Returns `false` once the run has ended
    /// (completed or diverged); the outcome is in [`World::outcome`].
    pub fn step<O: Observer<P>>(&self, w: &mut World<Pl::State, P>, obs: &mut O) -> bool {
        if w.outcome != Outcome::Completed || w.steps >= self.total_steps {
            return false;
        }
        let sample_now = w.steps % self.ratio == 0;
        let record_now = w.steps % self.record_every == 0;
        let next_sample = (w.steps + 1) % self.ratio == 0;
        // A sample's commands and the plant step that follows happen in one
        // pass over the fleet once every input of the commands is settled
        // (broadcasts, links, deliveries, sign terms): nothing in between
        // reads them. Not when a frame is recorded at this step, which must
        // show the new commands. Same arithmetic, same results, one pass
        // fewer.
        let fuse = sample_now && !record_now;
        if sample_now && !fuse {
            self.sample(w, None);
        }
        if record_now {
            self.record(w, obs);
        }
        let dt = self.config.dt;
        let t1 = (w.steps + 1) as f64 * dt;
        let leader = self.trajectory.state(t1);
        let (lp, _, _) = leader.coords::<P>();
        let any_bad = std::sync::atomic::AtomicBool::new(false);
        let consts = StepConsts {
            dt,
            t1,
            lp,
            form: self.formation.at(&leader),
            first_order: self.law.order() == Order::First,
            current: self.config.current,
            band: self.config.settle_band,
            bound: self.config.divergence_bound,
            any_bad: &any_bad,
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
            let par = self.parallel(w.slots.len());
            let World {
                slots, msgs_next, ..
            } = &mut *w;
            self.integrate_all(slots, msgs_next, &(), &consts, next_sample, par);
        }
        w.msgs_fresh = next_sample;
        w.steps += 1;
        w.t = t1;
        let bad = if any_bad.load(std::sync::atomic::Ordering::Relaxed) {
            w.slots
                .iter()
                .position(|s| !is_sound(&s.state, s.acc.last, bound))
        } else {
            None
        };
        if let Some(i) = bad {
            let finite = w.slots[i].state.is_finite();
            let reason = if finite {
                format!(
                    "tracking error {:.3e} m exceeds the divergence bound {:.3e} m",
                    w.slots[i].acc.last, bound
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
        if w.steps == self.total_steps {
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
        if self.parallel(w.slots.len()) {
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
        mut progress: impl FnMut(u64),
    ) -> Summary
    where
        Pl::State: Send,
    {
        let every = every.max(1);
        let started = Instant::now();
        let record_before = w.record_time;
        while self.advance(w, obs, every - w.steps % every) {
            progress(w.steps);
        }
        progress(w.steps);
        let wall = (started.elapsed().as_secs_f64() - (w.record_time - record_before)).max(1e-9);
        self.summary(w, wall)
    }

    /// The summary of a world as it stands, with `wall` seconds of loop time.
    pub fn summary(&self, w: &World<Pl::State, P>, wall: f64) -> Summary {
        let duration = w.t;
        let accs: Vec<AgentAcc> = w.slots.iter().map(|s| s.acc).collect();
        let mut connectivity = w.connectivity.clone();
        if let (Some(c), TopologyState::Maintained(m)) = (connectivity.as_mut(), &w.topology) {
            c.edges_added = m.added_since_start();
        }
        Summary {
            outcome: w.outcome.clone(),
            steps: w.steps,
            samples: w.samples,
            t_end: w.t,
            wall_time_s: wall,
            agent_steps_per_s: (w.slots.len() as f64 * w.steps as f64) / wall,
            overall: metrics::overall(&accs, duration),
            per_agent: accs.iter().map(|a| a.stats(duration)).collect(),
            min_distance: w.min_distance,
            connectivity,
            packets: w.channel.as_ref().map(|c| c.stats()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PointMass2;
    use shoal_consensus::trajectory::ConstantVelocity;
    use shoal_consensus::{LawS, SignFn};

    /// The `M̂ > 0` answer reused while the links stay the same equals a
    /// fresh search at every sample, through links breaking and forming.
    #[test]
    fn reused_connectivity_answers_equal_fresh_searches() {
        // A line of followers near the sensing radius apart, pulled apart
        // and together by a leader passing along it.
        let init: Vec<([f64; 2], [f64; 2])> = (0..24)
            .map(|k| ([k as f64 * 4.6, 0.3 * (k % 3) as f64], [0.0, 0.0]))
            .collect();
        let law = LawS {
            alpha: 0.5,
            beta: 0.4,
            gamma: 0.1,
            sign: SignFn::Exact,
        };
        let cfg = SimConfig {
            duration: 30.0,
            dt: 0.05,
            h: 0.05,
            record_interval: 30.0,
            connectivity_every: 1_000_000,
            ..SimConfig::default()
        };
        let topo = TopologySpec::Radius {
            radius: 5.0,
            b: 1.0,
            b0: 1.0,
        };
        let leader = ConstantVelocity {
            start: [-20.0, 0.0],
            vel: [3.0, 0.0],
        };
        let e = Engine::new(
            law,
            PointMass2::default(),
            Box::new(leader),
            Formation::None,
            topo,
            cfg,
        )
        .unwrap();
        let mut w = e.world(&init).unwrap();
        let (mut reused, mut changes, mut both) = (0, 0, [false; 2]);
        let mut previous: Option<(Vec<usize>, Vec<bool>)> = None;
        while e.step(&mut w, &mut ()) {
            let TopologyState::Radius(r) = &w.topology else {
                unreachable!()
            };
            let (mut bfs, mut stack) = (Vec::new(), Vec::new());
            let fresh = leader_reaches_all(r, &mut bfs, &mut stack);
            assert_eq!(w.last_pd, Some(fresh), "sample {}", w.samples);
            both[usize::from(fresh)] = true;
            let links: (Vec<usize>, Vec<bool>) = (
                (0..r.n())
                    .map(|i| {
                        let mut c = 0;
                        r.for_each_link(i, |_| c += 1);
                        c
                    })
                    .collect(),
                (0..r.n())
                    .map(|i| {
                        let mut l = false;
                        r.for_each_link(i, |k| l |= k.from == LEADER);
                        l
                    })
                    .collect(),
            );
            if previous.as_ref() == Some(&links) {
                reused += 1;
            } else {
                changes += 1;
            }
            previous = Some(links);
        }
        // The case is not trivial: the answer was both true and false, the
        // links changed many times, and most samples reused the answer.
        assert_eq!(both, [true, true]);
        assert!(
            changes > 10 && reused > changes,
            "{changes} changes, {reused} reused"
        );
    }
}
