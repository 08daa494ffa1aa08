//! `model = "infante"`: the INFANTE AUV of the paper's Table 1 (Fossen
//! 3-DOF, `x, y, ψ`) with computed torque; unset `params` keep Table 1.

use super::vessel::{params, Fleet, VesselSetup, VesselSpec};
use super::{Context, VehicleDecl};
use crate::input::InputError;
use shoal_hydro::InfanteParams;

/// INFANTE's declaration.
#[derive(Debug)]
pub struct Infante;

/// A fleet of them: the plant's parameters and how the controller flies it.
pub type Built = Fleet<InfanteParams>;

impl VehicleDecl for Infante {
    const NAME: &'static str = "infante";
    type Spec = VesselSpec;
    type Vehicle = Built;
    fn build(s: VesselSpec, cx: &Context<'_>) -> Result<Built, InputError> {
        let l = cx.l;
        let vessel = VesselSetup::read(
            l,
            &s,
            (
                InfanteParams::default_limits(),
                InfanteParams::default_rate_limits(),
            ),
        )?;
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
