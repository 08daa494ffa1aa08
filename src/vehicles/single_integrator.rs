//! `model = "single_integrator"`: `η̇ = u` in 2 or 3 coordinates, for
//! first-order laws only.

use super::{dims, AnyVehicle, Context, UsePlant, VehicleDecl, VehicleModel};
use crate::input::InputError;
use serde::Deserialize;
use shoal_consensus::Third;
use shoal_sim::{Plant, PointMass1};

/// The single integrator's declaration.
#[derive(Debug)]
pub struct SingleIntegrator;

/// `[vehicle]` for the single integrator.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// 2 (the plane, the default) or 3 (`x, y, z`).
    dims: Option<usize>,
}

/// A fleet of single integrators.
#[derive(Debug, Clone, Copy)]
pub struct Built {
    /// Coordinates: 2 (`x, y`) or 3 (`x, y, z`).
    pub dims: usize,
}

impl VehicleDecl for SingleIntegrator {
    const NAME: &'static str = "single_integrator";
    type Spec = Spec;
    type Vehicle = Built;
    fn build(s: Spec, cx: &Context<'_>) -> Result<Built, InputError> {
        // The plant owns the rule; the message is located here.
        Plant::<2>::accepts(&PointMass1, cx.order)
            .map_err(|e| cx.l.err("vehicle.model", format!("law {}: {e}", cx.law)))?;
        Ok(Built {
            dims: dims(cx.l, s.dims)?,
        })
    }
}

impl AnyVehicle for Built {
    fn p(&self) -> usize {
        self.dims
    }
    fn third(&self) -> Third {
        Third::Depth
    }
    fn point_mass(&self) -> bool {
        true
    }
}

impl VehicleModel for Built {
    fn with_plant<U: UsePlant>(&self, u: U) -> anyhow::Result<U::Out> {
        Ok(match self.dims {
            2 => u.with2(PointMass1),
            _ => u.with3(PointMass1),
        })
    }
}
