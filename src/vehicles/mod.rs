//! The vehicle models a scenario file can name: one declaration per model,
//! listed once ([`Builtin`]), and the runner's one dispatch point from a
//! scenario's vehicle to a concrete plant ([`VehicleSet::with`]).
//!
//! A model's declaration ([`VehicleDecl`], one file each) holds its
//! `[vehicle]` table (a serde struct refusing unknown keys), its ranges,
//! its construction and its name; the built vehicle answers what the rest
//! of the runner asks of it ([`AnyVehicle`]: coordinates, the velocity
//! loop `tune` may search, the current it knows, its actuator feasibility
//! and notes for `check`) and builds its plant for the engine
//! ([`VehicleModel::with_plant`]). Nothing else in the runner names a
//! model.
//!
//! Adding a model is one file with its `VehicleDecl` and one entry in
//! [`Builtin`]; a program using the library can instead extend the set
//! (`(Builtin, MyVehicle)`), as `examples/drag_vehicle.rs` does
//! (docs/architecture.md, "How to extend").

use crate::input::{InputError, Locator};
use serde::de::{DeserializeOwned, IntoDeserializer};
use shoal_consensus::{Formation, Order, Third, Trajectory};
use shoal_hydro::{Current, DvlEstimator};
use shoal_sim::feasibility::Feasibility;
use shoal_sim::Plant;
use std::any::Any;
use std::fmt::Debug;
use std::sync::Arc;
use toml::de::DeValue;
use toml::Spanned;

mod double_integrator;
mod fossen;
mod infante;
mod remus100;
mod single_integrator;
mod vessel;

pub use vessel::{Fleet, VesselSetup, DVL_TIME_CONSTANT};

/// The models every scenario file can name, in the order messages list
/// them.
pub type Builtin = (
    single_integrator::SingleIntegrator,
    double_integrator::DoubleIntegrator,
    infante::Infante,
    fossen::Fossen,
    remus100::Remus100,
);

/// The model of a file without a `[vehicle]` table (or without `model`).
pub const DEFAULT: &str = double_integrator::NAME;

/// What a model's construction may ask of the rest of the scenario.
#[derive(Debug, Clone, Copy)]
pub struct Context<'a> {
    /// Where errors are located.
    pub l: &'a Locator<'a>,
    /// The law's order (a model may refuse one).
    pub order: Order,
    /// The law's name (for messages).
    pub law: &'static str,
}

/// A model's declaration: its name in files, its `[vehicle]` table and how
/// to build it (the one required method).
pub trait VehicleDecl: 'static {
    /// The value of `vehicle.model`.
    const NAME: &'static str;
    /// The `[vehicle]` table without `model` (serde,
    /// `deny_unknown_fields`).
    type Spec: DeserializeOwned + 'static;
    /// The built vehicle.
    type Vehicle: VehicleModel;
    /// Checks the table's ranges (each error located at its field) and
    /// builds the vehicle.
    fn build(spec: Self::Spec, cx: &Context<'_>) -> Result<Self::Vehicle, InputError>;
}

/// What the vehicles know of the current.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Knowledge {
    /// A fixed estimate (m/s, earth frame; zero when unknown).
    pub fixed: [f64; 2],
    /// The on-board estimator (replaces the fixed estimate).
    pub estimator: Option<DvlEstimator>,
}

/// The default safety distance, in hull lengths: two hulls whose centres
/// are one length apart touch when they lie nose to tail, and half a hull
/// more leaves room for navigation error and for what happens between two
/// control samples (INFANTE, 4.215 m: 6.3 m; REMUS 100, 1.6 m: 2.4 m).
/// `[safety] distance` sets another (0: not watched).
pub const SAFETY_DISTANCE_HULLS: f64 = 1.5;

/// The default largest fraction of the control samples in which an
/// actuator may reverse across more than half its range
/// (`shoal_sim::actuators`): one full swing back every 20 samples. Exact
/// `sgn` at the sampling rate scores near 1, a smooth controller near 0;
/// `[safety] chatter` sets another (1: never a violation).
pub const CHATTER_FRACTION: f64 = 0.05;

/// The depths a vehicle may be asked to fly between (m, positive down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthEnvelope {
    /// The least depth: nearer the surface the model's dynamics no longer
    /// hold (the free surface is not modelled).
    pub surface_clearance: f64,
    /// The greatest depth the hull is rated for.
    pub rated_depth: f64,
    /// The least height above a seabed (m; a seabed is `[environment]
    /// seabed`, none by default).
    pub bottom_clearance: f64,
}

impl DepthEnvelope {
    /// The greatest depth over a flat seabed at `seabed` m (or none): the
    /// rated depth, or the seabed less the bottom clearance if shallower.
    pub fn deepest(&self, seabed: Option<f64>) -> f64 {
        seabed.map_or(self.rated_depth, |b| {
            self.rated_depth.min(b - self.bottom_clearance)
        })
    }
}

/// The water a feasibility estimate flies through.
#[derive(Debug, Clone, Copy)]
pub struct Flight<'a> {
    /// The leader.
    pub leader: &'a dyn Trajectory,
    /// The formation.
    pub formation: &'a Formation,
    /// Followers.
    pub n: usize,
    /// The run's length (s).
    pub duration: f64,
    /// The current.
    pub current: &'a Current,
    /// The water depth (m).
    pub depth: f64,
    /// The law's sign-term amplitude β on each coordinate (m/s², rad/s²;
    /// 0 when the law has none).
    pub beta: f64,
}

/// What the runner asks of a built vehicle without knowing its type.
pub trait AnyVehicle: AsAny + Debug + Send + Sync {
    /// Coordinates per agent: 2 for planar point masses, 3 for vessels
    /// (`x, y, ψ`) and for vehicles in 3-D (`x, y, z`).
    fn p(&self) -> usize;
    /// What the third coordinate is (when `p() = 3`).
    fn third(&self) -> Third {
        Third::Depth
    }
    /// Whether the vehicle is a point mass (no actuators of its own).
    fn point_mass(&self) -> bool {
        false
    }
    /// The velocity-loop gain `k_v` (1/s) that turns a first-order law's
    /// command into the vehicle's input, when the model has one to tune.
    fn k_v(&self) -> Option<f64> {
        None
    }
    /// What the vehicles know of the current (`None`: the model has no
    /// notion of it).
    fn knowledge(&self) -> Option<Knowledge> {
        None
    }
    /// Whether the current is compensated by guidance (speed and course
    /// references) rather than by force controllers.
    fn guided(&self) -> bool {
        false
    }
    /// The depths it may fly between, for vehicles that have one (checked
    /// at load: the starts and the references must stay inside).
    fn envelope(&self) -> Option<DepthEnvelope> {
        None
    }
    /// The hull's length (m), for vehicles that have one: the default
    /// safety distance is [`SAFETY_DISTANCE_HULLS`] of it.
    fn hull_length(&self) -> Option<f64> {
        None
    }
    /// The actuators' limits `[δ_r, δ_s, n]` (rad, rad, rpm) of vehicles
    /// whose time series carry fins and a propeller (drawn on their plot).
    fn actuator_limits(&self) -> Option<[f64; 3]> {
        None
    }
    /// What the guidance may ask of the vehicle, for vehicles flown through
    /// guidance ([`AnyVehicle::guided`]).
    fn guidance(&self) -> Option<shoal_hydro::guidance::GuidanceLimits> {
        None
    }
    /// The formation's feed-forward forces against the thrust limits
    /// (docs/theory.md §10), for models with forces.
    fn feasibility(&self, _flight: &Flight<'_>) -> Option<Feasibility> {
        None
    }
    /// What `check` says the conditions are about, for models flown
    /// through guidance and autopilots.
    fn note(&self) -> Option<String> {
        None
    }
}

/// A built vehicle that can build its plant.
pub trait VehicleModel: AnyVehicle + 'static {
    /// Calls `u` with the plant (the one required method).
    fn with_plant<U: UsePlant>(&self, u: U) -> anyhow::Result<U::Out>;
}

/// What to do with a concrete plant, per coordinate count.
pub trait UsePlant {
    /// What the use returns.
    type Out;
    /// A plant in 2 coordinates.
    fn with2<Pl: Plant<2> + 'static>(self, plant: Pl) -> Self::Out;
    /// A plant in 3 coordinates.
    fn with3<Pl: Plant<3> + 'static>(self, plant: Pl) -> Self::Out;
}

/// `Any` for trait objects of [`AnyVehicle`].
pub trait AsAny {
    /// Self as `Any`.
    fn as_any(&self) -> &dyn Any;
}

impl<T: Any> AsAny for T {
    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// The vehicle of a scenario, as built by its declaration.
#[derive(Debug, Clone)]
pub struct ChosenVehicle {
    vehicle: Arc<dyn AnyVehicle>,
    /// The declaration's name (`vehicle.model`).
    pub name: &'static str,
}

impl ChosenVehicle {
    /// The name used in files.
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// The vehicle as its concrete type, if it is a `V`.
    pub fn get<V: 'static>(&self) -> Option<&V> {
        self.vehicle.as_ref().as_any().downcast_ref()
    }

    /// Whether agents move in 3-D (`x, y, z`).
    pub fn spatial(&self) -> bool {
        self.p() == 3 && self.third() == Third::Depth
    }

    /// The on-board current estimator, if the vehicles run one.
    pub fn estimator(&self) -> Option<DvlEstimator> {
        self.knowledge().and_then(|k| k.estimator)
    }
}

impl std::ops::Deref for ChosenVehicle {
    type Target = dyn AnyVehicle;
    fn deref(&self) -> &Self::Target {
        self.vehicle.as_ref()
    }
}

/// The reader of one declaration's table: its name and how to turn the
/// table into a vehicle still to be checked.
pub type Reader = (&'static str, ReadFn);

/// Reads a `[vehicle]` table (without `model`).
pub type ReadFn = fn(Spanned<DeValue<'_>>) -> Result<Pending, toml::de::Error>;

/// A `[vehicle]` table read by its declaration's schema, whose ranges are
/// checked by [`Pending::build`].
pub struct Pending(Box<dyn FnOnce(&Context<'_>) -> Result<ChosenVehicle, InputError>>);

impl Pending {
    /// Checks the ranges and builds the vehicle.
    pub fn build(self, cx: &Context<'_>) -> Result<ChosenVehicle, InputError> {
        (self.0)(cx)
    }
}

impl Debug for Pending {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Pending")
    }
}

fn read<D: VehicleDecl>(v: Spanned<DeValue<'_>>) -> Result<Pending, toml::de::Error> {
    let spec = <D::Spec as serde::Deserialize>::deserialize(v.into_deserializer())?;
    Ok(Pending(Box::new(move |cx| {
        D::build(spec, cx).map(|v| ChosenVehicle {
            vehicle: Arc::new(v),
            name: D::NAME,
        })
    })))
}

/// A set of vehicle declarations: a declaration alone, or a tuple of sets.
pub trait VehicleSet: 'static {
    /// Appends each model's reader (name and table reader), in order.
    fn readers(out: &mut Vec<Reader>);
    /// Calls `u` with the vehicle's plant when this set declared it; gives
    /// `u` back otherwise.
    fn with<U: UsePlant>(v: &ChosenVehicle, u: U) -> Result<anyhow::Result<U::Out>, U>;
}

impl<D: VehicleDecl> VehicleSet for D {
    fn readers(out: &mut Vec<Reader>) {
        out.push((D::NAME, read::<D>));
    }
    fn with<U: UsePlant>(v: &ChosenVehicle, u: U) -> Result<anyhow::Result<U::Out>, U> {
        match v.get::<D::Vehicle>() {
            Some(x) if v.name == D::NAME => Ok(x.with_plant(u)),
            _ => Err(u),
        }
    }
}

macro_rules! tuple_set {
    ($($t:ident),+) => {
        impl<$($t: VehicleSet),+> VehicleSet for ($($t,)+) {
            fn readers(out: &mut Vec<Reader>) {
                $($t::readers(out);)+
            }
            fn with<U: UsePlant>(v: &ChosenVehicle, u: U) -> Result<anyhow::Result<U::Out>, U> {
                $(let u = match $t::with(v, u) {
                    Ok(out) => return Ok(out),
                    Err(u) => u,
                };)+
                Err(u)
            }
        }
    };
}

tuple_set!(A);
tuple_set!(A, B);
tuple_set!(A, B, C);
tuple_set!(A, B, C, D);
tuple_set!(A, B, C, D, E);
tuple_set!(A, B, C, D, E, F);
tuple_set!(A, B, C, D, E, F, G);
tuple_set!(A, B, C, D, E, F, G, H);

/// `vehicle.dims`: 2 (the plane, the default) or 3 (`x, y, z`).
pub(crate) fn dims(l: &Locator<'_>, d: Option<usize>) -> Result<usize, InputError> {
    match d.unwrap_or(2) {
        d @ (2 | 3) => Ok(d),
        other => Err(l.err(
            "vehicle.dims",
            format!("must be 2 (x, y) or 3 (x, y, z), got {other}"),
        )),
    }
}
