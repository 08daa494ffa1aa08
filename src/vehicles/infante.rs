//! `model = "infante"`: the INFANTE AUV of the paper's Table 1 (Fossen
//! 3-DOF, `x, y, ψ`) with computed torque; unset `params` keep Table 1.

use super::vessel::{params, VesselSetup, VesselSpec};
use super::{AnyVehicle, Context, Flight, Knowledge, UsePlant, VehicleDecl, VehicleModel};
use crate::input::InputError;
use shoal_consensus::Third;
use shoal_hydro::InfanteParams;
use shoal_sim::feasibility::Feasibility;

/// INFANTE's declaration.
#[derive(Debug)]
pub struct Infante;

/// A fleet of INFANTEs.
#[derive(Debug, Clone, Copy)]
pub struct Built {
    /// Plant parameters.
    pub params: InfanteParams,
    /// How the controller flies it.
    pub vessel: VesselSetup,
}

impl VehicleDecl for Infante {
    const NAME: &'static str = "infante";
    type Spec = VesselSpec;
    type Vehicle = Built;
    fn build(s: VesselSpec, cx: &Context<'_>) -> Result<Built, InputError> {
        let l = cx.l;
        let vessel = VesselSetup::read(l, &s, InfanteParams::default_limits())?;
        let mut p = InfanteParams::default();
        if let Some(t) = &s.params {
            let given_iz = t.contains_key("iz");
            p = params(l, t)?;
            if !given_iz {
                p.iz = p.m * p.length * p.length / 12.0;
            }
        }
        p.validate()
            .map_err(|e| l.err("vehicle.params", e.to_string()))?;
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
