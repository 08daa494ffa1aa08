//! What the vessel models (INFANTE, the generic Fossen 3-DOF one) share:
//! how the controller flies the plant (computed torque, thrust limits, the
//! velocity loop), and what a vehicle knows of the current (shared with
//! REMUS 100).

use super::{AnyVehicle, Flight, Knowledge, UsePlant, VehicleModel};
use crate::input::{finite2, pos, InputError, Locator};
use serde::Deserialize;
use shoal_consensus::Third;
use shoal_hydro::{ActuatorLimits, ComputedTorque, Hydrodynamics, RateLimits, Vessel};
use shoal_sim::feasibility::{feedforward_peaks, Assumed, Feasibility, Water};
use shoal_sim::Marine;

/// The `[vehicle]` fields of both vessel models.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VesselSpec {
    pub(super) k_v: Option<f64>,
    pub(super) params: Option<toml::Table>,
    pub(super) limits: Option<[f64; 3]>,
    pub(super) rate_limits: Option<[f64; 3]>,
    pub(super) unlimited: Option<bool>,
    pub(super) model_error: Option<f64>,
    pub(super) current_estimate: Option<[f64; 2]>,
    pub(super) estimator: Option<EstimatorSpec>,
}

/// `[vehicle.estimator]`: the on-board current estimator.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimatorSpec {
    kind: String,
    time_constant: Option<f64>,
}

/// What both vessel models share: how the controller flies the plant.
#[derive(Debug, Clone, Copy)]
pub struct VesselSetup {
    /// Controller-side coefficient scale.
    pub model_error: f64,
    /// Thrust limits.
    pub limits: ActuatorLimits,
    /// Thruster slew rates.
    pub rates: RateLimits,
    /// Velocity-loop gain (1/s).
    pub k_v: f64,
    /// The controller's fixed estimate of the current (m/s).
    pub current_estimate: [f64; 2],
    /// The on-board current estimator (replaces the fixed estimate).
    pub estimator: Option<shoal_hydro::DvlEstimator>,
}

impl VesselSetup {
    /// Reads the current estimate or estimator, the model error, the
    /// velocity-loop gain, the thrust limits and the thrusters' slew rates
    /// (the model's `default`s unless given; `unlimited = true` lifts
    /// both).
    pub(super) fn read(
        l: &Locator<'_>,
        v: &VesselSpec,
        default: (ActuatorLimits, RateLimits),
    ) -> Result<Self, InputError> {
        let (current_estimate, estimator) =
            current_knowledge(l, v.current_estimate, v.estimator.as_ref())?;
        let model_error = pos(l, "vehicle.model_error", v.model_error, 1.0)?;
        let k_v = pos(l, "vehicle.k_v", v.k_v, 1.0)?;
        // A given value, or none with `unlimited = true`, or the default.
        fn read<T>(
            l: &Locator<'_>,
            (field, given, unlimited): (&str, Option<[f64; 3]>, Option<bool>),
            new: impl Fn([f64; 3]) -> Result<T, shoal_hydro::HydroError>,
            none: T,
            default: T,
        ) -> Result<T, InputError> {
            match (given, unlimited) {
                (Some(_), Some(true)) => Err(l.err(
                    "vehicle.unlimited",
                    format!("conflicts with vehicle.{field}"),
                )),
                (Some(v), _) => {
                    new(v).map_err(|e| l.err(&format!("vehicle.{field}"), e.to_string()))
                }
                (None, Some(true)) => Ok(none),
                (None, _) => Ok(default),
            }
        }
        let limits = read(
            l,
            ("limits", v.limits, v.unlimited),
            ActuatorLimits::new,
            ActuatorLimits::unlimited(),
            default.0,
        )?;
        let rates = read(
            l,
            ("rate_limits", v.rate_limits, v.unlimited),
            RateLimits::new,
            RateLimits::unlimited(),
            default.1,
        )?;
        Ok(Self {
            current_estimate,
            estimator,
            model_error,
            k_v,
            limits,
            rates,
        })
    }

    /// What the controllers know of the current.
    pub fn knowledge(&self) -> Knowledge {
        Knowledge {
            fixed: self.current_estimate,
            estimator: self.estimator,
        }
    }

    /// The plant `plant` flown by computed torque on `controller` (the
    /// plant's model, scaled by the model error).
    pub(super) fn marine<H: Hydrodynamics>(
        &self,
        plant: H,
        controller: H,
    ) -> anyhow::Result<Marine<H>> {
        Ok(Marine {
            plant: Vessel::new(plant)?,
            controller: ComputedTorque::new(controller, self.limits, self.current_estimate)?,
            k_v: self.k_v,
            estimator: self.estimator,
            rates: self.rates,
        })
    }

    /// The vessel's own (plant) model flying the formation with no error.
    pub(super) fn feasibility<H: Hydrodynamics>(&self, model: &H, f: &Flight<'_>) -> Feasibility {
        let water = Water {
            current: f.current,
            depth: f.depth,
            assumed: match self.estimator {
                Some(_) => Assumed::Tracked,
                None => Assumed::Fixed(self.current_estimate),
            },
        };
        feedforward_peaks(
            model,
            &self.limits,
            f.leader,
            f.formation,
            f.n,
            f.duration,
            water,
            f.beta,
        )
    }
}

/// A vessel model's parameters as the controller sees them: the plant's,
/// every coefficient scaled by the model error.
pub trait Scaled: Hydrodynamics + Copy + 'static {
    /// The parameters with every coefficient times `k`.
    fn scaled_by(&self, k: f64) -> Self;
    /// The hull's length (m), when the parameters give one.
    fn length(&self) -> Option<f64> {
        None
    }
}

impl Scaled for shoal_hydro::InfanteParams {
    fn scaled_by(&self, k: f64) -> Self {
        self.scaled(k)
    }
    fn length(&self) -> Option<f64> {
        Some(self.length)
    }
}

impl Scaled for shoal_hydro::FossenParams {
    fn scaled_by(&self, k: f64) -> Self {
        self.scaled(k)
    }
}

/// A fleet of vessels of parameters `H`, flown by computed torque.
#[derive(Debug, Clone, Copy)]
pub struct Fleet<H> {
    /// Plant parameters.
    pub params: H,
    /// How the controller flies it.
    pub vessel: VesselSetup,
}

impl<H: Scaled> AnyVehicle for Fleet<H> {
    fn p(&self) -> usize {
        3
    }
    fn third(&self) -> Third {
        Third::Heading
    }
    fn k_v(&self) -> Option<f64> {
        Some(self.vessel.k_v)
    }
    fn knowledge(&self) -> Option<Knowledge> {
        Some(self.vessel.knowledge())
    }
    fn feasibility(&self, f: &Flight<'_>) -> Option<Feasibility> {
        Some(self.vessel.feasibility(&self.params, f))
    }
    fn hull_length(&self) -> Option<f64> {
        self.params.length()
    }
}

impl<H: Scaled> VehicleModel for Fleet<H> {
    fn with_plant<U: UsePlant>(&self, u: U) -> anyhow::Result<U::Out> {
        let p = self.params;
        Ok(u.with3(
            self.vessel
                .marine(p, p.scaled_by(self.vessel.model_error))?,
        ))
    }
}

/// Reads `vehicle.params` into `T`, the message located at the field.
pub(super) fn params<T: serde::de::DeserializeOwned>(
    l: &Locator<'_>,
    t: &toml::Table,
) -> Result<T, InputError> {
    t.clone()
        .try_into()
        .map_err(|e: toml::de::Error| l.err("vehicle.params", e.message().trim().to_string()))
}

/// What a vehicle knows of the current: a fixed estimate
/// (`vehicle.current_estimate`, zero when not given) or an on-board
/// estimator (`[vehicle.estimator]`), not both.
pub(super) fn current_knowledge(
    l: &Locator<'_>,
    fixed: Option<[f64; 2]>,
    estimator: Option<&EstimatorSpec>,
) -> Result<([f64; 2], Option<shoal_hydro::DvlEstimator>), InputError> {
    let current_estimate = finite2(l, "vehicle.current_estimate", fixed.unwrap_or([0.0, 0.0]))?;
    let estimator = match estimator {
        None => None,
        Some(e) => {
            if fixed.is_some() {
                return Err(l.err(
                    "vehicle.current_estimate",
                    "conflicts with vehicle.estimator (the estimator's estimate replaces a fixed one)",
                ));
            }
            if e.kind != "dvl" {
                return Err(l.err(
                    "vehicle.estimator.kind",
                    format!("`{}` is not one of: dvl", e.kind),
                ));
            }
            let t = pos(
                l,
                "vehicle.estimator.time_constant",
                e.time_constant,
                DVL_TIME_CONSTANT,
            )?;
            Some(
                shoal_hydro::DvlEstimator::new(t)
                    .map_err(|err| l.err("vehicle.estimator.time_constant", err.to_string()))?,
            )
        }
    };
    Ok((current_estimate, estimator))
}

/// The default time constant of the DVL current estimator (s): short
/// enough that the start, with the estimate at zero, does not break a
/// formation (the INFANTE survey in a 0.3 m/s tide strays 50 m with 30 s,
/// 29 m with 10 s), long against the control period and short against a
/// tide's hours (docs/theory.md §4, "Currents").
pub const DVL_TIME_CONSTANT: f64 = 10.0;
