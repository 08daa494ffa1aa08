//! # shoal-sim
//!
//! The sampled-data simulation engine of shoal (docs/theory.md §5, §7): it composes
//! a follower graph or sensing rule (shoal-graph, shoal-consensus), a
//! control law (shoal-consensus), vehicle models (shoal-hydro) and a
//! virtual-leader trajectory, under acoustic-channel effects, and reports
//! the metrics of docs/theory.md §7.
//!
//! * [`engine`]: explicit [`World`] state, [`Engine::step`] and the run loop;
//!   [`Observer`]s receive decimated frames (the no-op `()` records nothing);
//! * [`plant`]: how commands reach point masses and 3-DOF vessels; RK4;
//! * [`channel`]: the acoustic channel as composable stages (loss, bursts,
//!   delay, noise), each with state per link if it needs it;
//! * [`filter`]: the command-filter step between a law's output and the
//!   plant's input (safety filters, actuator models; none by default);
//! * [`barrier`]: the safety filter (control barrier functions between
//!   followers), on the exact small QP of [`projection`];
//! * [`metrics`]: online accumulators and the run [`Summary`];
//! * [`safety`]: separation and the depth envelope, watched every sample;
//! * [`actuators`]: how often each actuator swings back across most of its
//!   range (chatter), counted at every plant step.
//!
//! Invariant: no files, no TOML, no terminal — the runner owns those.
//!
//! Not guaranteed: the theorems are continuous-time; with `h > dt` the
//! sampled loop can diverge where the continuous one converges (see
//! `shoal_graph::analysis` for the ZOH check). Exact `sgn` chatters at the
//! sampling rate; the chattering band is a property of `β`, `dt` and `h`.

pub mod actuators;
pub mod barrier;
pub mod channel;
pub mod engine;
pub mod external;
pub mod feasibility;
pub mod filter;
pub mod metrics;
mod parallel;
pub mod plant;
pub mod projection;
pub mod safety;

pub use barrier::{Barrier, BarrierError, Crowd};
pub use channel::{Channel, ChannelConfig, PacketStats};
pub use engine::{
    AgentRecord, Body, Engine, Frame, Observer, SimConfig, TopologySpec, TopologyState, World,
    STOP_LATENCY,
};
pub use external::{External, ExternalCommands};
pub use filter::{CommandFilter, FilterInput, FilterStats, Filtered, RateLimit};
pub use metrics::{Break, Connectivity, ErrorStats, Outcome, Summary, Tracking};
pub use plant::{
    Actuation, Marine, Plant, PlantState, PointMass1, PointMass2, Torpedo, TorpedoState,
    VesselState,
};
pub use safety::{Closest, Excursion, Safety, SafetyStats, Violation};

/// Why a simulation cannot be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// `h` is not a whole multiple of `dt`.
    #[error("dt = {dt} s does not divide h = {h} s (h/dt must be a whole number)")]
    DtDoesNotDivideH {
        /// Plant step.
        dt: f64,
        /// Control period.
        h: f64,
    },
    /// The plant cannot take the law's commands.
    #[error("incompatible law and vehicle: {0}")]
    Incompatible(String),
    /// A setting is out of range.
    #[error("{setting}: {why}")]
    OutOfRange {
        /// The setting, as named in [`SimConfig`] (`dt`, `channel.loss`, …).
        setting: &'static str,
        /// What is wrong with it.
        why: String,
    },
    /// A channel stage refused its settings.
    #[error(transparent)]
    Channel(#[from] channel::stages::ChannelError),
    /// Something else about the inputs is wrong.
    #[error("{0}")]
    Invalid(String),
}

impl SimError {
    /// The [`SimConfig`] setting at fault, if one is (the runner locates it
    /// in the scenario file).
    pub fn setting(&self) -> Option<&'static str> {
        match self {
            SimError::DtDoesNotDivideH { .. } => Some("dt"),
            SimError::OutOfRange { setting, .. } => Some(setting),
            _ => None,
        }
    }
}
