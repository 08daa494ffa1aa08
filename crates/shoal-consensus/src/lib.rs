//! # shoal-consensus
//!
//! The distributed consensus-tracking control laws of docs/theory.md §2 — F
//! (first-order, fixed graph), A (eq. 15), B (eq. 22), S (eqs. 31–33) and C
//! (eqs. 35–42), each with its theorem beside it ([`theorems`]) — with exact `sgn` or the boundary-layer `sat(x/ε)`
//! ([`sign`]), formation offsets ([`formation`]) and virtual-leader
//! trajectories ([`trajectory`]).
//!
//! Invariants:
//! * built on shoal-graph only; nothing here knows vehicles, the engine,
//!   files or the terminal;
//! * a law sees only what a follower has *received* ([`inbox::Inbox`]); it
//!   never reads another agent's true state, so the engine can feed it
//!   stale, lost or noisy neighbour data;
//! * law-specific state (law C's edge set, law S's neighbour sets) is
//!   explicit, owned by the caller ([`topology`]);
//! * for `p = 3` the third coordinate is the heading ψ (every difference
//!   wrapped to `(−π, π]`) or the depth z (never wrapped), as the inbox's
//!   [`Third`] says.

pub mod depth;
pub mod formation;
pub mod held;
pub mod inbox;
pub mod laws;
pub mod sign;
pub mod theorems;
pub mod topology;
pub mod trajectory;
mod weight;

#[cfg(test)]
pub(crate) mod test_support;

pub use depth::{AtDepth, DepthProfile};
pub use formation::{position_error, tracking_error, Formation, FormationAt, Offset, OffsetFrame};
pub use inbox::{rel, wrap_angle, Heard, Inbox, Message, SnapshotInbox, Third};
pub use laws::{connectivity_weight, Law, LawA, LawB, LawC, LawF, LawS, Neighbourhood, Order};
pub use sign::{sgn, SignFn};
pub use theorems::{
    num, num_to, short, CheckInput, Condition, Ends, InitialError, Report, SignBand, Theorem, Zoh,
    ZohVerdict,
};
pub use topology::{Link, MaintainedEdges, RadiusNeighbours, Reach, Topology, LEADER};
pub use trajectory::{Bounds, LeaderState, Trajectory};
