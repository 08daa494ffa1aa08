//! `model = "fossen"`: a generic Fossen 3-DOF vessel (`x, y, ψ`) with
//! computed torque; `params` required.

use super::vessel::{params, Fleet, VesselSetup, VesselSpec};
use super::{Context, VehicleDecl};
use crate::input::InputError;
use shoal_hydro::{ActuatorLimits, FossenParams, RateLimits};

/// The generic vessel's declaration.
#[derive(Debug)]
pub struct Fossen;

/// A fleet of them: the plant's parameters and how the controller flies it.
pub type Built = Fleet<FossenParams>;

impl VehicleDecl for Fossen {
    const NAME: &'static str = "fossen";
    type Spec = VesselSpec;
    type Vehicle = Built;
    fn build(s: VesselSpec, cx: &Context<'_>) -> Result<Built, InputError> {
        let l = cx.l;
        let vessel = VesselSetup::read(
            l,
            &s,
            (ActuatorLimits::unlimited(), RateLimits::unlimited()),
        )?;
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
