//! The laws a scenario file can name: one declaration per law, listed
//! once ([`Builtin`]), and the runner's one static-dispatch point
//! ([`LawSet::with`]), the only place that turns a scenario's law into a
//! concrete type.
//!
//! A law's declaration ([`LawDecl`], one file each: `f.rs`, `a.rs`, …)
//! holds its `[law]` table (a serde struct refusing unknown keys), the
//! ranges of its gains, its construction, the gains `tune` may search and
//! its name. Nothing else in the runner names a law: the scenario keeps
//! the built law type-erased ([`ChosenLaw`]), everything but the engine
//! asks it what it is through [`AnyLaw`] (name, order, neighbourhood,
//! theorem), and the engine gets it back as its concrete type from the
//! set that declared it ([`LawSet`], implemented by every declaration and
//! by tuples of sets), so the simulation loop is monomorphised per law.
//!
//! Adding a law is one file with its `LawDecl` and one entry in
//! [`Builtin`]; a program using the library can instead extend the set
//! (`(Builtin, MyLaw)`), as `examples/saturated_law.rs` does
//! (docs/architecture.md, "How to extend").

use crate::input::{pos, refuse, InputError, Locator};
use serde::de::{DeserializeOwned, IntoDeserializer};
use shoal_consensus::{Law, Neighbourhood, Order, Report, SignFn, Theorem};
use shoal_graph::spectrum::SpectrumError;
use std::any::Any;
use std::fmt::Debug;
use std::sync::Arc;
use toml::de::DeValue;
use toml::Spanned;

mod a;
mod b;
mod c;
mod f;
mod s;

/// The laws every scenario file can name, in the order messages list them.
pub type Builtin = (f::F, a::A, b::B, s::S, c::C);

/// What a law must be for the runner: a law in the plane and in 3-D with
/// its theorem, small and shareable across threads.
pub trait RunnerLaw: Law<2> + Law<3> + Theorem + Copy + Send + Sync + Debug + 'static {}
impl<L: Law<2> + Law<3> + Theorem + Copy + Send + Sync + Debug + 'static> RunnerLaw for L {}

/// A law's declaration: its name in files, its `[law]` table and how to
/// build it from the table (the one required method).
pub trait LawDecl: 'static {
    /// The value of `law.kind` (matched in either case).
    const NAME: &'static str;
    /// The `[law]` table without `kind` (serde, `deny_unknown_fields`).
    type Spec: DeserializeOwned + 'static;
    /// The concrete law.
    type Law: RunnerLaw;
    /// Checks the table's ranges (each error located at its field) and
    /// builds the law.
    fn build(spec: Self::Spec, l: &Locator<'_>) -> Result<LawSetup<Self::Law>, InputError>;
}

/// A built law and what the rest of the scenario needs to know of it.
#[derive(Debug, Clone)]
pub struct LawSetup<L> {
    /// The law.
    pub law: L,
    /// Its gains as files name them (`tune` searches these; `radius` is
    /// reported, never searched).
    pub gains: Vec<(&'static str, f64)>,
    /// The sign function.
    pub sign: SignFn,
    /// Sensing radius (m) of laws that build their graph from positions
    /// (0 otherwise).
    pub radius: f64,
    /// The neighbourhood weights of radius-based laws.
    pub weights: Weights,
    /// Which of `weights` `tune` searches (`"b"`, `"b0"`).
    pub tuned_weights: &'static [&'static str],
}

impl<L> LawSetup<L> {
    /// A law on a fixed graph: no radius, no weights to tune.
    pub fn fixed(law: L, gains: Vec<(&'static str, f64)>, sign: SignFn) -> Self {
        Self {
            law,
            gains,
            sign,
            radius: 0.0,
            weights: Weights::default(),
            tuned_weights: &[],
        }
    }
}

/// The neighbourhood weights of laws whose graph follows the positions
/// (S, C); unused (0) by fixed-graph laws.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Weights {
    /// Follower–follower weight `b`.
    pub b: f64,
    /// Leader weight `b⁰`.
    pub b0: f64,
    /// Connectivity-maintenance hysteresis (m, law C).
    pub hysteresis: f64,
}

/// What the runner asks of a built law without knowing its type.
pub trait AnyLaw: Debug + Send + Sync {
    /// [`Law::name`].
    fn name(&self) -> &'static str;
    /// [`Law::order`].
    fn order(&self) -> Order;
    /// [`Law::neighbourhood`].
    fn neighbourhood(&self) -> Neighbourhood;
    /// [`Theorem::check`].
    fn check(&self, input: &shoal_consensus::CheckInput<'_>) -> Result<Report, SpectrumError>;
    /// [`Theorem::linear_part`].
    fn linear_part(&self) -> Option<shoal_consensus::held::LinearPart>;
    /// The law itself, for [`LawSet::with`]'s downcast.
    fn as_any(&self) -> &dyn Any;
}

impl<L: RunnerLaw> AnyLaw for L {
    fn name(&self) -> &'static str {
        Law::<2>::name(self)
    }
    fn order(&self) -> Order {
        Law::<2>::order(self)
    }
    fn neighbourhood(&self) -> Neighbourhood {
        Law::<2>::neighbourhood(self)
    }
    fn check(&self, input: &shoal_consensus::CheckInput<'_>) -> Result<Report, SpectrumError> {
        Theorem::check(self, input)
    }
    fn linear_part(&self) -> Option<shoal_consensus::held::LinearPart> {
        Theorem::linear_part(self)
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// The law of a scenario, as built by its declaration.
#[derive(Debug, Clone)]
pub struct ChosenLaw {
    law: Arc<dyn AnyLaw>,
    /// The declaration's name (`law.kind` as the registry spells it).
    pub kind: &'static str,
    /// The gains as files name them ([`LawSetup::gains`]).
    pub gains: Vec<(&'static str, f64)>,
    /// The sign function.
    pub sign: SignFn,
    /// Sensing radius (m; 0 for fixed-graph laws).
    pub radius: f64,
    /// Neighbourhood weights ([`LawSetup::weights`]).
    pub weights: Weights,
    tuned_weights: &'static [&'static str],
}

impl ChosenLaw {
    fn new<L: RunnerLaw>(kind: &'static str, s: LawSetup<L>) -> Self {
        Self {
            law: Arc::new(s.law),
            kind,
            gains: s.gains,
            sign: s.sign,
            radius: s.radius,
            weights: s.weights,
            tuned_weights: s.tuned_weights,
        }
    }

    /// The law's name ([`Law::name`]).
    pub fn name(&self) -> &'static str {
        self.law.name()
    }

    /// The law's order ([`Law::order`]).
    pub fn order(&self) -> Order {
        self.law.order()
    }

    /// The law's neighbourhood rule ([`Law::neighbourhood`]).
    pub fn neighbourhood(&self) -> Neighbourhood {
        self.law.neighbourhood()
    }

    /// The law's theorem ([`Theorem::check`]).
    pub fn check(&self, input: &shoal_consensus::CheckInput<'_>) -> Result<Report, SpectrumError> {
        self.law.check(input)
    }

    /// The law's linear part for the held-copy test
    /// ([`Theorem::linear_part`]; `None` unless it has that form).
    pub fn linear_part(&self) -> Option<shoal_consensus::held::LinearPart> {
        self.law.linear_part()
    }

    /// The gains as files name them.
    pub fn gains(&self) -> &[(&'static str, f64)] {
        &self.gains
    }

    /// Whether `tune` searches the neighbourhood weight `name` (`b`, `b0`).
    pub fn tunes_weight(&self, name: &str) -> bool {
        self.tuned_weights.contains(&name)
    }

    /// The neighbourhood weights `tune` searches.
    pub fn tuned_weights(&self) -> &'static [&'static str] {
        self.tuned_weights
    }

    /// The law as its concrete type, if it is an `L` (e.g. `LawB` for a
    /// program that runs the scenario's gains through an engine of its own).
    pub fn get<L: 'static>(&self) -> Option<&L> {
        self.law.as_any().downcast_ref()
    }
}

/// What to do with a concrete law: [`LawSet::with`] calls [`UseLaw::with`]
/// with the law the scenario names.
pub trait UseLaw {
    /// What the use returns.
    type Out;
    /// Uses the concrete law.
    fn with<L: RunnerLaw>(self, law: L) -> Self::Out;
}

/// The reader of one declaration's table: its name and how to turn the
/// table into a built law.
pub type Reader = (&'static str, ReadFn);

/// Reads a `[law]` table (without `kind`) into a law still to be checked.
pub type ReadFn = fn(Spanned<DeValue<'_>>) -> Result<Pending, toml::de::Error>;

/// A `[law]` table read by its declaration's schema, whose ranges are
/// checked by [`Pending::build`].
pub struct Pending(Box<dyn FnOnce(&Locator<'_>) -> Result<ChosenLaw, InputError>>);

impl Pending {
    /// Checks the ranges and builds the law.
    pub fn build(self, l: &Locator<'_>) -> Result<ChosenLaw, InputError> {
        (self.0)(l)
    }
}

impl Debug for Pending {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Pending")
    }
}

fn read<D: LawDecl>(v: Spanned<DeValue<'_>>) -> Result<Pending, toml::de::Error> {
    let spec = <D::Spec as serde::Deserialize>::deserialize(v.into_deserializer())?;
    Ok(Pending(Box::new(move |l| {
        D::build(spec, l).map(|s| ChosenLaw::new(D::NAME, s))
    })))
}

/// A set of law declarations: a declaration alone, or a tuple of sets.
pub trait LawSet: 'static {
    /// Appends each law's reader (name and table reader), in order.
    fn readers(out: &mut Vec<Reader>);
    /// Calls `u` with `law` as its concrete type when this set declared
    /// it; gives `u` back otherwise.
    fn with<U: UseLaw>(law: &ChosenLaw, u: U) -> Result<U::Out, U>;
}

impl<D: LawDecl> LawSet for D {
    fn readers(out: &mut Vec<Reader>) {
        out.push((D::NAME, read::<D>));
    }
    fn with<U: UseLaw>(law: &ChosenLaw, u: U) -> Result<U::Out, U> {
        match law.get::<D::Law>() {
            Some(l) if law.kind == D::NAME => Ok(u.with(*l)),
            _ => Err(u),
        }
    }
}

macro_rules! tuple_set {
    ($($t:ident),+) => {
        impl<$($t: LawSet),+> LawSet for ($($t,)+) {
            fn readers(out: &mut Vec<Reader>) {
                $($t::readers(out);)+
            }
            fn with<U: UseLaw>(law: &ChosenLaw, u: U) -> Result<U::Out, U> {
                $(let u = match $t::with(law, u) {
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

/// The gains every law checks the same way, each located at its field.
pub mod gain {
    use super::*;

    /// `law.beta`: finite and > 0.
    pub fn beta(l: &Locator<'_>, beta: f64) -> Result<f64, InputError> {
        positive(l, "law.beta", beta)
    }

    /// `law.alpha`: finite and >= 0.
    pub fn alpha(l: &Locator<'_>, alpha: f64) -> Result<f64, InputError> {
        if alpha.is_finite() && alpha >= 0.0 {
            Ok(alpha)
        } else {
            Err(l.err("law.alpha", format!("must be finite and >= 0, got {alpha}")))
        }
    }

    /// `law.gamma`: finite and > 0.
    pub fn gamma(l: &Locator<'_>, gamma: f64) -> Result<f64, InputError> {
        positive(l, "law.gamma", gamma)
    }

    /// `law.radius`: finite and > 0.
    pub fn radius(l: &Locator<'_>, radius: f64) -> Result<f64, InputError> {
        positive(l, "law.radius", radius)
    }

    /// `law.b` and `law.b0` (default 1 each).
    pub fn weights(
        l: &Locator<'_>,
        b: Option<f64>,
        b0: Option<f64>,
    ) -> Result<(f64, f64), InputError> {
        Ok((pos(l, "law.b", b, 1.0)?, pos(l, "law.b0", b0, 1.0)?))
    }

    fn positive(l: &Locator<'_>, field: &str, x: f64) -> Result<f64, InputError> {
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(l.err(field, format!("must be finite and > 0, got {x}")))
        }
    }

    /// `law.sign` (`exact`, the default, or `boundary_layer`) and the
    /// layer's `law.epsilon`.
    pub fn sign(
        l: &Locator<'_>,
        sign: Option<&str>,
        epsilon: Option<f64>,
    ) -> Result<SignFn, InputError> {
        match sign.unwrap_or("exact") {
            "exact" => {
                refuse(l, "law.epsilon", &epsilon, "with sign = \"exact\"")?;
                Ok(SignFn::Exact)
            }
            "boundary_layer" => {
                let eps = epsilon.ok_or_else(|| {
                    l.err("law.epsilon", "is required with sign = \"boundary_layer\"")
                })?;
                Ok(SignFn::BoundaryLayer {
                    eps: pos(l, "law.epsilon", Some(eps), 0.0)?,
                })
            }
            other => Err(l.err(
                "law.sign",
                format!("`{other}` is not one of: exact, boundary_layer"),
            )),
        }
    }
}
