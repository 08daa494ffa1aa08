//! `[vehicle]`: the model and how the controller flies it (limits, the
//! velocity loop, REMUS guidance and autopilots, current knowledge).

use super::*;

pub(super) fn vehicle(
    l: &Locator<'_>,
    v: Option<&VehicleSpec>,
    order: Order,
    law: &str,
) -> Result<Vehicle, InputError> {
    let dims = |d: Option<usize>| match d.unwrap_or(2) {
        d @ (2 | 3) => Ok(d),
        other => Err(l.err(
            "vehicle.dims",
            format!("must be 2 (x, y) or 3 (x, y, z), got {other}"),
        )),
    };
    match v {
        None => Ok(Vehicle::DoubleIntegrator { k_v: 1.0, dims: 2 }),
        Some(VehicleSpec::DoubleIntegrator(d)) => Ok(Vehicle::DoubleIntegrator {
            k_v: pos(l, "vehicle.k_v", d.k_v, 1.0)?,
            dims: dims(d.dims)?,
        }),
        Some(VehicleSpec::SingleIntegrator(s)) => {
            // The plant owns the rule; the message is located here.
            Plant::<2>::accepts(&PointMass1, order)
                .map_err(|e| l.err("vehicle.model", format!("law {law}: {e}")))?;
            Ok(Vehicle::SingleIntegrator {
                dims: dims(s.dims)?,
            })
        }
        Some(VehicleSpec::Remus100(s)) => remus(l, s),
        Some(VehicleSpec::Infante(s)) => {
            let vessel = vessel(l, s, InfanteParams::default_limits())?;
            let mut params = InfanteParams::default();
            if let Some(t) = &s.params {
                let given_iz = t.contains_key("iz");
                params = t.clone().try_into().map_err(|e: toml::de::Error| {
                    l.err("vehicle.params", e.message().trim().to_string())
                })?;
                if !given_iz {
                    params.iz = params.m * params.length * params.length / 12.0;
                }
            }
            params
                .validate()
                .map_err(|e| l.err("vehicle.params", e.to_string()))?;
            Ok(Vehicle::Infante { params, vessel })
        }
        Some(VehicleSpec::Fossen(s)) => {
            let vessel = vessel(l, s, ActuatorLimits::unlimited())?;
            let t = s
                .params
                .clone()
                .ok_or_else(|| l.err("vehicle.params", "is required for the fossen model"))?;
            let params: FossenParams = t.try_into().map_err(|e: toml::de::Error| {
                l.err("vehicle.params", e.message().trim().to_string())
            })?;
            params
                .validate()
                .map_err(|e| l.err("vehicle.params", e.to_string()))?;
            shoal_hydro::Vessel::new(params).map_err(|e| l.err("vehicle.params", e.to_string()))?;
            Ok(Vehicle::Fossen { params, vessel })
        }
    }
}

/// REMUS 100: its parameters (`params`, the reference's by default), the
/// guidance limits and the current it knows or estimates.
pub(super) fn remus(l: &Locator<'_>, s: &schema::RemusSpec) -> Result<Vehicle, InputError> {
    let mut params = shoal_hydro::Remus100Params::default();
    if let Some(t) = &s.params {
        params = t.clone().try_into().map_err(|e: toml::de::Error| {
            l.err("vehicle.params", e.message().trim().to_string())
        })?;
    }
    shoal_hydro::Remus100::new(params).map_err(|e| l.err("vehicle.params", e.to_string()))?;
    let mut gains = shoal_hydro::PilotGains {
        n_max: params.n_max,
        ..shoal_hydro::PilotGains::default()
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
    Ok(Vehicle::Remus100 {
        params,
        gains,
        current_estimate,
        estimator,
    })
}

/// What both vessel models share: the current estimate or estimator, the model error,
/// the velocity-loop gain and the thrust limits (`default` unless given).
pub(super) fn vessel(
    l: &Locator<'_>,
    v: &VesselSpec,
    default: ActuatorLimits,
) -> Result<VesselSetup, InputError> {
    let (current_estimate, estimator) =
        current_knowledge(l, v.current_estimate, v.estimator.as_ref())?;
    let model_error = pos(l, "vehicle.model_error", v.model_error, 1.0)?;
    let k_v = pos(l, "vehicle.k_v", v.k_v, 1.0)?;
    let limits = match (v.limits, v.unlimited) {
        (Some(_), Some(true)) => {
            return Err(l.err("vehicle.unlimited", "conflicts with vehicle.limits"))
        }
        (Some(lim), _) => {
            ActuatorLimits::new(lim).map_err(|e| l.err("vehicle.limits", e.to_string()))?
        }
        (None, Some(true)) => ActuatorLimits::unlimited(),
        (None, _) => default,
    };
    Ok(VesselSetup {
        current_estimate,
        estimator,
        model_error,
        k_v,
        limits,
    })
}

/// What a vehicle knows of the current: a fixed estimate
/// (`vehicle.current_estimate`, zero when not given) or an on-board
/// estimator (`[vehicle.estimator]`), not both.
pub(super) fn current_knowledge(
    l: &Locator<'_>,
    fixed: Option<[f64; 2]>,
    estimator: Option<&schema::EstimatorSpec>,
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
