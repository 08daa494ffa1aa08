//! `model = "double_integrator"` (the default): `η̈ = u` in 2 or 3
//! coordinates, with a velocity loop of gain `k_v` for first-order laws.

use super::{dims, AnyVehicle, Context, UsePlant, VehicleDecl, VehicleModel};
use crate::input::{pos, InputError};
use serde::Deserialize;
use shoal_sim::PointMass2;

/// The model's name in files (also the default model).
pub(super) const NAME: &str = "double_integrator";

/// The double integrator's declaration.
#[derive(Debug)]
pub struct DoubleIntegrator;

/// `[vehicle]` for the double integrator.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    k_v: Option<f64>,
    /// 2 (the plane, the default) or 3 (`x, y, z`).
    dims: Option<usize>,
}

/// A fleet of double integrators.
#[derive(Debug, Clone, Copy)]
pub struct Built {
    /// Velocity-loop gain (1/s).
    pub k_v: f64,
    /// Coordinates: 2 (`x, y`) or 3 (`x, y, z`).
    pub dims: usize,
}

impl VehicleDecl for DoubleIntegrator {
    const NAME: &'static str = NAME;
    type Spec = Spec;
    type Vehicle = Built;
    fn build(s: Spec, cx: &Context<'_>) -> Result<Built, InputError> {
        Ok(Built {
            k_v: pos(cx.l, "vehicle.k_v", s.k_v, 1.0)?,
            dims: dims(cx.l, s.dims)?,
        })
    }
}

impl AnyVehicle for Built {
    fn p(&self) -> usize {
        self.dims
    }
    fn point_mass(&self) -> bool {
        true
    }
    fn k_v(&self) -> Option<f64> {
        Some(self.k_v)
    }
}

impl VehicleModel for Built {
    fn with_plant<U: UsePlant>(&self, u: U) -> anyhow::Result<U::Out> {
        let plant = PointMass2 { k_v: self.k_v };
        Ok(match self.dims {
            2 => u.with2(plant),
            _ => u.with3(plant),
        })
    }
}
