//! `model = "fossen"`: a generic Fossen 3-DOF vessel (`x, y, ψ`) with
//! computed torque; `params` required.

use super::vessel::{params, VesselSetup, VesselSpec};
use super::{AnyVehicle, Context, Flight, Knowledge, UsePlant, VehicleDecl, VehicleModel};
use crate::input::InputError;
use shoal_consensus::Third;
use shoal_hydro::{ActuatorLimits, FossenParams};
use shoal_sim::feasibility::Feasibility;

/// The generic vessel's declaration.
#[derive(Debug)]
pub struct Fossen;

/// A fleet of generic Fossen vessels.
#[derive(Debug, Clone, Copy)]
pub struct Built {
    /// Plant parameters.
    pub params: FossenParams,
    /// How the controller flies it.
    pub vessel: VesselSetup,
}

impl VehicleDecl for Fossen {
    const NAME: &'static str = "fossen";
    type Spec = VesselSpec;
    type Vehicle = Built;
    fn build(s: VesselSpec, cx: &Context<'_>) -> Result<Built, InputError> {
        let l = cx.l;
        let vessel = VesselSetup::read(l, &s, ActuatorLimits::unlimited())?;
        let t = s
            .params
            .as_ref()
            .ok_or_else(|| l.err("vehicle.params", "is required for the fossen model"))?;
        let p: FossenParams = params(l, t)?;
        p.validate()
            .map_err(|e| l.err("vehicle.params", e.to_string()))?;
        shoal_hydro::Vessel::new(p).map_err(|e| l.err("vehicle.params", e.to_string()))?;
        Ok(Built { params: p, vessel })
    }
}

impl AnyVehicle for Built {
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
}

impl VehicleModel for Built {
    fn with_plant<U: UsePlant>(&self, u: U) -> anyhow::Result<U::Out> {
        let p = self.params;
        Ok(u.with3(self.vessel.marine(p, p.scaled(self.vessel.model_error))?))
    }
}
