//! `model = "remus100"`: the REMUS 100 torpedo AUV in 6-DOF (Fossen's
//! model, always in 3-D `x, y, z`), flown through guidance and autopilots.

use super::vessel::{current_knowledge, params as read_params, EstimatorSpec};
use super::{AnyVehicle, Context, Knowledge, UsePlant, VehicleDecl, VehicleModel};
use crate::input::{pos, InputError};
use serde::Deserialize;
use shoal_hydro::{PilotGains, Remus100Params};
use shoal_sim::Torpedo;

/// REMUS 100's declaration.
#[derive(Debug)]
pub struct Remus100;

/// `[vehicle]` for REMUS 100.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    params: Option<toml::Table>,
    guidance: Option<GuidanceSpec>,
    autopilot: Option<AutopilotSpec>,
    current_estimate: Option<[f64; 2]>,
    estimator: Option<EstimatorSpec>,
    envelope: Option<EnvelopeSpec>,
}

/// `[vehicle.envelope]`: the depths a REMUS 100 may fly between.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvelopeSpec {
    surface_clearance: Option<f64>,
    rated_depth: Option<f64>,
    bottom_clearance: Option<f64>,
}

/// REMUS 100's least depth (m): five hull diameters (0.19 m). Nearer, the
/// free surface (waves, suction, a ventilating propeller; not modelled)
/// would dominate the dynamics the model leaves out.
pub const SURFACE_CLEARANCE: f64 = 1.0;

/// REMUS 100's rated depth (m): the "100" of its name, the manufacturer's
/// depth rating.
pub const RATED_DEPTH: f64 = 100.0;

/// REMUS 100's least height above a seabed (m): five hull diameters, as at
/// the surface; nearer, the bottom's own effects (suction, the wake off the
/// bed; not modelled) and an unsurveyed bump would decide.
pub const BOTTOM_CLEARANCE: f64 = 1.0;

/// `[vehicle.autopilot]`: the torpedo's loop bandwidths.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AutopilotSpec {
    heading_wn: Option<f64>,
    heading_lambda: Option<f64>,
    depth_wn: Option<f64>,
    depth_kp: Option<f64>,
}

/// `[vehicle.guidance]`: what the guidance may ask of a torpedo.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GuidanceSpec {
    u_min: Option<f64>,
    u_max: Option<f64>,
    w_max: Option<f64>,
    a_max: Option<f64>,
    weave_period: Option<f64>,
    lead_max: Option<f64>,
    depth_lead: Option<f64>,
}

/// A fleet of REMUS 100s.
#[derive(Debug, Clone, Copy)]
pub struct Built {
    /// The model's parameters.
    pub params: Remus100Params,
    /// Guidance and autopilot gains and limits.
    pub gains: PilotGains,
    /// The fixed current the guidance compensates (m/s).
    pub current_estimate: [f64; 2],
    /// The on-board current estimator (replaces the fixed estimate).
    pub estimator: Option<shoal_hydro::DvlEstimator>,
    /// The depths it may fly between.
    pub envelope: super::DepthEnvelope,
}

impl VehicleDecl for Remus100 {
    const NAME: &'static str = "remus100";
    type Spec = Spec;
    type Vehicle = Built;
    /// Its parameters (`params`, the reference's by default), the guidance
    /// limits and the current it knows or estimates.
    fn build(s: Spec, cx: &Context<'_>) -> Result<Built, InputError> {
        let l = cx.l;
        let mut params = Remus100Params::default();
        if let Some(t) = &s.params {
            params = read_params(l, t)?;
        }
        shoal_hydro::Remus100::new(params).map_err(|e| l.err("vehicle.params", e.to_string()))?;
        let mut gains = PilotGains {
            n_max: params.n_max,
            ..PilotGains::default()
        };
        gains.heading.delta_max = params.delta_max;
        gains.depth.delta_max = params.delta_max;
        if let Some(g) = &s.guidance {
            let d = gains.limits;
            let lim = &mut gains.limits;
            lim.u_min = pos(l, "vehicle.guidance.u_min", g.u_min, d.u_min)?;
            lim.u_max = pos(l, "vehicle.guidance.u_max", g.u_max, d.u_max)?;
            lim.w_max = pos(l, "vehicle.guidance.w_max", g.w_max, d.w_max)?;
            lim.a_max = pos(l, "vehicle.guidance.a_max", g.a_max, d.a_max)?;
            lim.weave_period = pos(
                l,
                "vehicle.guidance.weave_period",
                g.weave_period,
                d.weave_period,
            )?;
            lim.lead_max = pos(l, "vehicle.guidance.lead_max", g.lead_max, d.lead_max)?;
            lim.depth_lead = pos(l, "vehicle.guidance.depth_lead", g.depth_lead, d.depth_lead)?;
            if lim.u_min >= lim.u_max {
                return Err(l.err(
                    "vehicle.guidance.u_min",
                    format!(
                        "must be below vehicle.guidance.u_max ({} m/s), got {} m/s",
                        lim.u_max, lim.u_min
                    ),
                ));
            }
        }
        if let Some(a) = &s.autopilot {
            let (h, d) = (&mut gains.heading, &mut gains.depth);
            h.wn_d = pos(l, "vehicle.autopilot.heading_wn", a.heading_wn, h.wn_d)?;
            h.lambda = pos(
                l,
                "vehicle.autopilot.heading_lambda",
                a.heading_lambda,
                h.lambda,
            )?;
            d.wn_z = pos(l, "vehicle.autopilot.depth_wn", a.depth_wn, d.wn_z)?;
            d.kp_z = pos(l, "vehicle.autopilot.depth_kp", a.depth_kp, d.kp_z)?;
        }
        let (current_estimate, estimator) =
            current_knowledge(l, s.current_estimate, s.estimator.as_ref())?;
        let e = s.envelope.as_ref();
        let envelope = super::DepthEnvelope {
            surface_clearance: pos(
                l,
                "vehicle.envelope.surface_clearance",
                e.and_then(|e| e.surface_clearance),
                SURFACE_CLEARANCE,
            )?,
            rated_depth: pos(
                l,
                "vehicle.envelope.rated_depth",
                e.and_then(|e| e.rated_depth),
                RATED_DEPTH,
            )?,
            bottom_clearance: pos(
                l,
                "vehicle.envelope.bottom_clearance",
                e.and_then(|e| e.bottom_clearance),
                BOTTOM_CLEARANCE,
            )?,
        };
        if envelope.surface_clearance >= envelope.rated_depth {
            return Err(l.err(
                "vehicle.envelope.surface_clearance",
                format!(
                    "must be shallower than the rated depth ({} m), got {} m",
                    envelope.rated_depth, envelope.surface_clearance
                ),
            ));
        }
        Ok(Built {
            params,
            gains,
            current_estimate,
            estimator,
            envelope,
        })
    }
}

impl AnyVehicle for Built {
    fn p(&self) -> usize {
        3
    }
    fn knowledge(&self) -> Option<Knowledge> {
        Some(Knowledge {
            fixed: self.current_estimate,
            estimator: self.estimator,
        })
    }
    fn guided(&self) -> bool {
        true
    }
    fn envelope(&self) -> Option<super::DepthEnvelope> {
        Some(self.envelope)
    }
    fn hull_length(&self) -> Option<f64> {
        Some(self.params.length)
    }
    fn guidance(&self) -> Option<shoal_hydro::guidance::GuidanceLimits> {
        Some(self.gains.limits)
    }
    fn actuator_limits(&self) -> Option<[f64; 3]> {
        let g = &self.gains;
        Some([g.heading.delta_max, g.depth.delta_max, g.n_max])
    }
    fn note(&self) -> Option<String> {
        let g = &self.gains;
        Some(format!(
            "remus100 (6-DOF, underactuated: one propeller, rudder, stern planes) through guidance and autopilots: the conditions above hold for each follower's guidance reference (the commanded double integrator), not for the vehicle; how closely the vehicles follow it (autopilot bandwidth, fins within +-{:.0} deg, rpm within 0..{:.0}, at least {} m/s through the water) is what the run measures",
            g.heading.delta_max.to_degrees(),
            g.n_max,
            g.limits.u_min
        ))
    }
}

impl VehicleModel for Built {
    fn with_plant<U: UsePlant>(&self, u: U) -> anyhow::Result<U::Out> {
        Ok(u.with3(Torpedo {
            model: shoal_hydro::Remus100::new(self.params)?,
            gains: self.gains,
            estimator: self.estimator,
            known_current: self.current_estimate,
        }))
    }
}
