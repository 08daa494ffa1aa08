//! Which laws and vehicle models a scenario may name: the built-in ones
//! ([`Builtin`]) or a set a program extends with its own ([`With`]).
//!
//! A registry is a type: parsing a scenario lists its declarations' names
//! and tables, running it dispatches to the concrete law and plant by
//! downcasting through the same sets, so the engine is monomorphised per
//! law and plant whatever the registry.

use crate::laws::{self, LawSet};
use crate::table::Kind;
use crate::vehicles::{self, VehicleSet};
use shoal_hydro::current::Part;
use shoal_sim::Channel;
use std::marker::PhantomData;

/// The laws, vehicle models, current fields and channel stages a scenario
/// may name.
pub trait Registry: 'static {
    /// The law declarations.
    type Laws: LawSet;
    /// The vehicle declarations.
    type Vehicles: VehicleSet;
    /// Appends the current fields `[environment] current` may sum (the
    /// built-in ones unless a registry adds its own).
    fn currents(out: &mut Vec<Kind<Part>>) {
        out.extend_from_slice(crate::currents::BUILTIN);
    }
    /// Appends the stages `[[channel.stages]]` may list (the built-in ones
    /// unless a registry adds its own).
    fn stages(out: &mut Vec<Kind<Channel>>) {
        out.extend_from_slice(crate::stages::BUILTIN);
    }
}

/// The laws and vehicles of `shoal` itself.
#[derive(Debug, Clone, Copy)]
pub struct Builtin;

impl Registry for Builtin {
    type Laws = laws::Builtin;
    type Vehicles = vehicles::Builtin;
}

/// A registry of the sets `L` and `V`, e.g. the built-in laws and one of a
/// program's own: `With<(laws::Builtin, MyLaw), vehicles::Builtin>`.
#[derive(Debug, Clone, Copy)]
pub struct With<L, V>(PhantomData<(L, V)>);

impl<L: LawSet, V: VehicleSet> Registry for With<L, V> {
    type Laws = L;
    type Vehicles = V;
}

/// The readers of a registry's tables, in order.
#[derive(Debug)]
pub(crate) struct Readers {
    pub laws: Vec<laws::Reader>,
    pub vehicles: Vec<vehicles::Reader>,
    pub currents: Vec<Kind<Part>>,
    pub stages: Vec<Kind<Channel>>,
}

impl Readers {
    pub fn of<R: Registry>() -> Self {
        let mut laws = Vec::new();
        R::Laws::readers(&mut laws);
        let mut vehicles = Vec::new();
        R::Vehicles::readers(&mut vehicles);
        let mut currents = Vec::new();
        R::currents(&mut currents);
        let mut stages = Vec::new();
        R::stages(&mut stages);
        Self {
            laws,
            vehicles,
            currents,
            stages,
        }
    }
}
