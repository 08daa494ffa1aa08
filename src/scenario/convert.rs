//! From the file's schema to the libraries' types: every range and
//! cross-field rule of a scenario, each error located at its field.
//!
//! Rules that belong to a library are the library's: the runner asks it
//! (e.g. whether a plant takes a law's commands) and only adds the
//! location.

use super::current::current;
use super::schema::{
    self, FileSpec, FollowersSpec, GraphSpec, LawSpec, LeaderSpec, Tag, VehicleSpec, VesselSpec,
};
use super::{Leader, LeaderPath, Scenario, Vehicle, VesselSetup};
use crate::input::{locate, InputError, Locator};
use crate::laws::{LawChoice, LawKind};
use serde::de::IntoDeserializer;
use serde::Deserialize;
use shoal_consensus::trajectory::{
    self, Circle, ConstantVelocity, Sinusoid, SpeedProfile, WaypointPath,
};
use shoal_consensus::{Formation, Neighbourhood, Order, SignFn};
use shoal_graph::{generators, Edge, Graph};
use shoal_hydro::{ActuatorLimits, FossenParams, InfanteParams};
use shoal_sim::{Plant, PointMass1, SimConfig, SimError, TopologySpec};
use toml::de::{DeTable, DeValue};
use toml::Spanned;

fn pos(l: &Locator<'_>, field: &str, v: Option<f64>, default: f64) -> Result<f64, InputError> {
    let x = v.unwrap_or(default);
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(l.err(field, format!("must be finite and > 0, got {x}")))
    }
}

fn nonneg(l: &Locator<'_>, field: &str, v: Option<f64>, default: f64) -> Result<f64, InputError> {
    let x = v.unwrap_or(default);
    if x.is_finite() && x >= 0.0 {
        Ok(x)
    } else {
        Err(l.err(field, format!("must be finite and >= 0, got {x}")))
    }
}

fn finite2(l: &Locator<'_>, field: &str, v: [f64; 2]) -> Result<[f64; 2], InputError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(l.err(field, format!("must be finite, got {v:?}")))
    }
}

fn refuse<T>(l: &Locator<'_>, field: &str, v: &Option<T>, why: &str) -> Result<(), InputError> {
    if v.is_some() {
        Err(l.err(field, format!("is not used {why}; remove it")))
    } else {
        Ok(())
    }
}

/// Reads a tagged table, refusing its absence when `required`.
fn table<T>(
    l: &Locator<'_>,
    doc: &DeTable<'_>,
    spans: bool,
    tag: Tag,
    variants: &[(
        &'static str,
        fn(Spanned<DeValue<'_>>) -> Result<T, toml::de::Error>,
    )],
    required: bool,
) -> Result<Option<T>, InputError> {
    let name = tag.table;
    let t = schema::tagged(l, doc, spans, &tag, variants)?;
    if t.is_none() && required {
        return Err(InputError {
            file: l.file.to_path_buf(),
            at: None,
            field: Some(name.into()),
            message: format!("the [{name}] table is required"),
        });
    }
    Ok(t)
}

/// Builds the scenario from a parsed document (`spans`: whether its spans
/// are the file's own).
pub(super) fn build(
    l: &Locator<'_>,
    doc: &DeTable<'_>,
    spans: bool,
) -> Result<Scenario, InputError> {
    let whole = Spanned::new(0..l.src.len(), DeValue::Table(doc.clone()));
    let f = FileSpec::deserialize(whole.into_deserializer()).map_err(|e| {
        let mut err = l.toml_error(&e);
        if !spans {
            err.at = err.field.as_deref().and_then(|f| locate(l.src, f));
        }
        err
    })?;
    let tag = |table, key, default, any_case| Tag {
        table,
        key,
        default,
        any_case,
    };
    let law_spec = table(
        l,
        doc,
        spans,
        tag("law", "kind", None, true),
        schema::LAWS,
        true,
    )?
    .expect("required");
    let vehicle_spec = table(
        l,
        doc,
        spans,
        tag("vehicle", "model", Some("double_integrator"), false),
        schema::VEHICLES,
        false,
    )?;
    let followers_spec = table(
        l,
        doc,
        spans,
        tag("followers", "layout", Some("positions"), false),
        schema::FOLLOWERS,
        true,
    )?
    .expect("required");
    let graph_spec = table(
        l,
        doc,
        spans,
        tag("graph", "kind", None, false),
        schema::GRAPHS,
        false,
    )?;
    let leader_spec = table(
        l,
        doc,
        spans,
        tag("leader", "kind", None, false),
        schema::LEADERS,
        true,
    )?
    .expect("required");

    let name = match f.name {
        Some(n) if !n.trim().is_empty() => n,
        Some(_) => return Err(l.err("name", "must not be empty")),
        None => l
            .file
            .file_stem()
            .map_or("scenario".into(), |s| s.to_string_lossy().into_owned()),
    };
    if name.contains(['/', '\\']) || name == "." || name == ".." {
        return Err(l.err(
            "name",
            format!("`{name}` cannot be used as a directory name"),
        ));
    }
    // Time: the engine's rules (SimConfig::validate), checked with the rest
    // of the configuration below.
    let t = &f.time;
    let (duration, dt, h) = (t.duration, t.dt, t.h);
    let record_interval = t.record_interval.unwrap_or(h);
    let (law, topology_params) = law_choice(l, &law_spec)?;
    let vehicle = vehicle(l, vehicle_spec.as_ref(), law.order(), law.name())?;
    let p = vehicle.p();
    let leader = leader(l, &leader_spec)?;
    let traj = leader.boxed();
    let l0_state = traj.state(0.0);
    // A follower given `[x, y]` only starts on the leader's heading (a
    // vessel) or at its depth (in 3-D).
    let third0 = match vehicle.third() {
        shoal_consensus::Third::Heading => l0_state.heading(),
        shoal_consensus::Third::Depth => l0_state.depth[0],
    };
    let initial = followers(
        l,
        &followers_spec,
        p,
        vehicle.spatial(),
        third0,
        f.seed.unwrap_or(0),
    )?;
    let n = initial.len();
    let raw: Vec<[f64; 2]> = initial.iter().map(|(p, _)| [p[0], p[1]]).collect();
    let l0 = l0_state.pos;
    // Graph / topology: the law's neighbourhood rule decides.
    let (topology, graph) = match law.neighbourhood() {
        Neighbourhood::Radius | Neighbourhood::Maintained => {
            if graph_spec.is_some() {
                return Err(l.err(
                    "graph",
                    format!(
                        "law {} builds its graph from law.radius (sensing radius); remove the [graph] table",
                        law.name()
                    ),
                ));
            }
            let TopologyParams { b, b0, hysteresis } = topology_params;
            if law.neighbourhood() == Neighbourhood::Radius {
                let mut rn = shoal_consensus::RadiusNeighbours::new(law.radius, b, b0);
                rn.update(&raw, l0);
                let g = rn.graph().map_err(|e| l.err("law.radius", e.to_string()))?;
                (
                    TopologySpec::Radius {
                        radius: law.radius,
                        b,
                        b0,
                    },
                    g,
                )
            } else {
                let me = shoal_consensus::MaintainedEdges::initial(
                    &raw, l0, law.radius, hysteresis, b, b0,
                );
                let g = me
                    .graph(&raw, l0)
                    .map_err(|e| l.err("law.radius", e.to_string()))?;
                (
                    TopologySpec::Maintained {
                        radius: law.radius,
                        hysteresis,
                        b0: b,
                        b0_leader: b0,
                    },
                    g,
                )
            }
        }
        Neighbourhood::Fixed => {
            let g = graph_spec.as_ref().ok_or_else(|| {
                l.err("graph", format!("law {} needs a [graph] table", law.name()))
            })?;
            let g = graph(l, g, &raw, l0, f.seed.unwrap_or(0))?;
            (TopologySpec::Fixed(g.clone()), g)
        }
    };
    let cwl = graph.components_without_leader();
    if !cwl.is_empty() {
        let field = if law.neighbourhood().is_switching() {
            "law.radius"
        } else {
            "graph"
        };
        return Err(l.err(
            field,
            format!(
                "followers (1-based) in components that cannot reach the leader: {}; M is singular and no theorem applies",
                shoal_graph::format_components(&cwl)
            ),
        ));
    }
    let formation = formation(
        l,
        f.formation.as_ref(),
        &initial,
        vehicle.spatial(),
        &l0_state,
    )?;
    let channel = super::channel::channel(l, &f.channel)?;
    let m = &f.metrics;
    let config = SimConfig {
        duration,
        dt,
        h,
        record_interval,
        divergence_bound: m.divergence_bound.unwrap_or(1e5),
        settle_band: m.settle_band.unwrap_or(1.0),
        current: match &f.environment.current {
            None => shoal_hydro::Current::still(),
            Some(v) => current(l, v)?,
        },
        depth: f.environment.depth.unwrap_or(0.0),
        channel: channel.channel.clone(),
        seed: f.seed.unwrap_or(0),
        parallel: true,
        connectivity_every: m.connectivity_every.unwrap_or_else(|| {
            if n <= 50 {
                1
            } else {
                ((record_interval / h).round() as u64).max(1)
            }
        }),
        min_distance: m.min_distance.unwrap_or(true),
    };
    config.validate().map_err(|e| {
        if let SimError::Channel(c) = &e {
            return l.err(&channel.field(c), c.error.why.clone());
        }
        let field = match e.setting() {
            Some("duration") => "time.duration",
            Some("dt") => "time.dt",
            Some("h") => "time.h",
            Some("record_interval") => "time.record_interval",
            Some("divergence_bound") => "metrics.divergence_bound",
            Some("settle_band") => "metrics.settle_band",
            Some("depth") => "environment.depth",
            Some("connectivity_every") => "metrics.connectivity_every",
            Some(other) => other,
            None => "time",
        };
        let why = match &e {
            SimError::OutOfRange { why, .. } => why.clone(),
            other => other.to_string(),
        };
        l.err(field, why)
    })?;
    Ok(Scenario {
        name,
        description: f.description.unwrap_or_default(),
        path: l.file.to_path_buf(),
        law,
        vehicle,
        initial,
        topology,
        graph,
        leader,
        formation,
        config,
        tolerance: pos(l, "metrics.tolerance", m.tolerance, 1.0)?,
    })
}

/// Law S's and C's neighbourhood weights (unused by fixed-graph laws).
#[derive(Debug, Clone, Copy)]
struct TopologyParams {
    b: f64,
    b0: f64,
    hysteresis: f64,
}

fn sign(l: &Locator<'_>, sign: Option<&str>, epsilon: Option<f64>) -> Result<SignFn, InputError> {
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

fn law_choice(l: &Locator<'_>, s: &LawSpec) -> Result<(LawChoice, TopologyParams), InputError> {
    let none = TopologyParams {
        b: 0.0,
        b0: 0.0,
        hysteresis: 0.0,
    };
    // (kind, alpha, beta, gamma, radius, sign, epsilon, topology)
    let (kind, alpha, beta, gamma, radius, sg, eps, topo) = match s {
        LawSpec::F(x) => (
            LawKind::F,
            x.alpha,
            x.beta,
            0.0,
            0.0,
            &x.sign,
            x.epsilon,
            none,
        ),
        LawSpec::A(x) => (LawKind::A, 0.0, x.beta, 0.0, 0.0, &x.sign, x.epsilon, none),
        LawSpec::B(x) => (
            LawKind::B,
            x.alpha,
            x.beta,
            x.gamma,
            0.0,
            &x.sign,
            x.epsilon,
            none,
        ),
        LawSpec::S(x) => (
            LawKind::S,
            x.alpha,
            x.beta,
            x.gamma,
            x.radius,
            &x.sign,
            x.epsilon,
            TopologyParams {
                b: pos(l, "law.b", x.b, 1.0)?,
                b0: pos(l, "law.b0", x.b0, 1.0)?,
                hysteresis: 0.0,
            },
        ),
        LawSpec::C(x) => (
            LawKind::C,
            x.alpha,
            x.beta,
            0.0,
            x.radius,
            &x.sign,
            x.epsilon,
            TopologyParams {
                b: pos(l, "law.b", x.b, 1.0)?,
                b0: pos(l, "law.b0", x.b0, 1.0)?,
                hysteresis: nonneg(l, "law.hysteresis", x.hysteresis, 0.1 * x.radius)?,
            },
        ),
    };
    if !(beta.is_finite() && beta > 0.0) {
        return Err(l.err("law.beta", format!("must be finite and > 0, got {beta}")));
    }
    if !(alpha.is_finite() && alpha >= 0.0) {
        return Err(l.err("law.alpha", format!("must be finite and >= 0, got {alpha}")));
    }
    if matches!(kind, LawKind::B | LawKind::S) && !(gamma.is_finite() && gamma > 0.0) {
        return Err(l.err("law.gamma", format!("must be finite and > 0, got {gamma}")));
    }
    if matches!(kind, LawKind::S | LawKind::C) && !(radius.is_finite() && radius > 0.0) {
        return Err(l.err(
            "law.radius",
            format!("must be finite and > 0, got {radius}"),
        ));
    }
    if kind == LawKind::C && topo.hysteresis >= radius {
        return Err(l.err(
            "law.hysteresis",
            format!("{} must be below law.radius = {radius}", topo.hysteresis),
        ));
    }
    let choice = LawChoice {
        kind,
        alpha,
        beta,
        gamma,
        sign: sign(l, sg.as_deref(), eps)?,
        radius,
    };
    Ok((choice, topo))
}

fn vehicle(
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
fn remus(l: &Locator<'_>, s: &schema::RemusSpec) -> Result<Vehicle, InputError> {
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
fn vessel(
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
fn current_knowledge(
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

fn speed_profile(
    l: &Locator<'_>,
    lo: Option<f64>,
    hi: Option<f64>,
    period: Option<f64>,
) -> Result<SpeedProfile, InputError> {
    let lo = pos(l, "leader.speed_min", lo, 1.5)?;
    let hi = pos(l, "leader.speed_max", hi, 2.2)?;
    if hi < lo {
        return Err(l.err(
            "leader.speed_max",
            format!("{hi} is below speed_min = {lo}"),
        ));
    }
    Ok(SpeedProfile::between(
        lo,
        hi,
        pos(l, "leader.speed_period", period, 120.0)?,
    ))
}

fn leader(l: &Locator<'_>, s: &LeaderSpec) -> Result<Leader, InputError> {
    Ok(Leader {
        path: leader_path(l, s)?,
        depth: s.depth().map(|d| depth(l, d)).transpose()?,
    })
}

/// `[leader.depth]`: each kind takes its own fields and refuses the rest.
fn depth(
    l: &Locator<'_>,
    d: &schema::DepthSpec,
) -> Result<shoal_consensus::DepthProfile, InputError> {
    use shoal_consensus::DepthProfile;
    let given = [
        ("z", d.z),
        ("z0", d.z0),
        ("z1", d.z1),
        ("rate", d.rate),
        ("start", d.start),
        ("until", d.until),
        ("duration", d.duration),
    ];
    let (takes, needs): (&[&str], &[&str]) = match d.kind.as_str() {
        "constant" => (&["z"], &["z"]),
        "ramp" => (&["z0", "rate", "start", "until"], &["z0", "rate", "until"]),
        "change" => (
            &["z0", "z1", "start", "duration"],
            &["z0", "z1", "duration"],
        ),
        other => {
            return Err(l.err(
                "leader.depth.kind",
                format!("`{other}` is not one of: constant, ramp, change"),
            ))
        }
    };
    for (name, v) in given {
        let field = format!("leader.depth.{name}");
        match v {
            Some(_) if !takes.contains(&name) => {
                return Err(l.err(
                    &field,
                    format!(
                        "is not a field of depth kind `{}` (it takes: {})",
                        d.kind,
                        takes.join(", ")
                    ),
                ));
            }
            Some(x) if !x.is_finite() => {
                return Err(l.err(&field, format!("must be finite, got {x}")))
            }
            None if needs.contains(&name) => {
                return Err(l.err(&field, format!("is required by depth kind `{}`", d.kind)))
            }
            _ => {}
        }
    }
    let get = |v: Option<f64>| v.unwrap_or(0.0);
    let profile = match d.kind.as_str() {
        "constant" => DepthProfile::Constant { z: get(d.z) },
        "ramp" => DepthProfile::Ramp {
            start: get(d.start),
            z0: get(d.z0),
            rate: get(d.rate),
            until: get(d.until),
        },
        _ => DepthProfile::Change {
            start: get(d.start),
            z0: get(d.z0),
            z1: get(d.z1),
            duration: get(d.duration),
        },
    };
    profile.validate().map_err(|e| {
        let field = match d.kind.as_str() {
            "ramp" => "leader.depth.until",
            "change" => "leader.depth.duration",
            _ => "leader.depth",
        };
        l.err(field, e.to_string())
    })?;
    Ok(profile)
}

fn leader_path(l: &Locator<'_>, s: &LeaderSpec) -> Result<LeaderPath, InputError> {
    let start = |v: Option<[f64; 2]>| finite2(l, "leader.start", v.unwrap_or([0.0, 0.0]));
    let wp_err = |e: trajectory::TrajectoryError| l.err("leader", e.to_string());
    Ok(match s {
        LeaderSpec::Paper4344(p) => LeaderPath::Sinusoid(Sinusoid {
            start: start(p.start)?,
            ..Sinusoid::paper_43_44()
        }),
        LeaderSpec::Paper4546(p) => LeaderPath::Sinusoid(Sinusoid {
            start: start(p.start)?,
            ..Sinusoid::paper_45_46()
        }),
        LeaderSpec::Sinusoid(p) => LeaderPath::Sinusoid(Sinusoid {
            start: start(p.start)?,
            drift: finite2(l, "leader.drift", p.drift.unwrap_or([1.0, 0.0]))?,
            amplitude: nonneg(l, "leader.amplitude", p.amplitude, 0.0)?,
            period: pos(l, "leader.period", p.period, 72.0)?,
        }),
        LeaderSpec::ConstantVelocity(p) => LeaderPath::Constant(ConstantVelocity {
            start: start(p.start)?,
            vel: finite2(l, "leader.velocity", p.velocity)?,
        }),
        LeaderSpec::Circle(p) => LeaderPath::Circle(Circle {
            center: finite2(l, "leader.center", p.center.unwrap_or([0.0, 0.0]))?,
            radius: pos(l, "leader.radius", Some(p.radius), 0.0)?,
            speed: {
                if !(p.speed.is_finite() && p.speed != 0.0) {
                    return Err(l.err("leader.speed", "must be finite and non-zero"));
                }
                p.speed
            },
            phase: p.phase.unwrap_or(0.0),
        }),
        LeaderSpec::Waypoints(p) => LeaderPath::Waypoints(
            WaypointPath::new(
                &p.points,
                pos(l, "leader.turn_radius", p.turn_radius, 20.0)?,
                speed_profile(l, p.speed_min, p.speed_max, p.speed_period)?,
            )
            .map_err(wp_err)?,
        ),
        LeaderSpec::Lawnmower(p) => {
            let pts = trajectory::lawnmower(
                finite2(l, "leader.origin", p.origin.unwrap_or([0.0, 0.0]))?,
                pos(l, "leader.length", Some(p.length), 0.0)?,
                pos(l, "leader.spacing", Some(p.spacing), 0.0)?,
                p.legs,
            );
            let rho = pos(l, "leader.turn_radius", p.turn_radius, 0.5 * p.spacing)?;
            let profile = speed_profile(l, p.speed_min, p.speed_max, p.speed_period)?;
            LeaderPath::Waypoints(WaypointPath::new(&pts, rho, profile).map_err(wp_err)?)
        }
    })
}

/// The followers' initial states; a random layout without its own seed
/// uses the scenario's `seed`. A third coordinate not given is `third0`
/// (the leader's heading for vessels, its depth in 3-D).
fn followers(
    l: &Locator<'_>,
    s: &FollowersSpec,
    p: usize,
    spatial: bool,
    third0: f64,
    seed: u64,
) -> Result<Vec<([f64; 3], [f64; 3])>, InputError> {
    let at_least_one = |n: usize| {
        if n == 0 {
            return Err(l.err("followers.n", "must be at least 1"));
        }
        crate::limits::fleet_fits(n, crate::limits::memory_total())
            .map_err(|why| l.err("followers.n", why))?;
        Ok(n)
    };
    let (points, velocities): (Vec<Vec<f64>>, _) = match s {
        FollowersSpec::Positions(f) => {
            if let Some(n) = f.n {
                if n != f.positions.len() {
                    return Err(l.err(
                        "followers.n",
                        format!("n = {n} but {} positions are given", f.positions.len()),
                    ));
                }
            }
            (f.positions.clone(), &f.velocities)
        }
        FollowersSpec::Grid(f) => {
            let n = at_least_one(f.n)?;
            let origin = finite2(l, "followers.origin", f.origin.unwrap_or([0.0, 0.0]))?;
            let sp = pos(l, "followers.spacing", Some(f.spacing), 0.0)?;
            let pts = generators::grid_layout(n, sp, origin);
            (pts.iter().map(|q| q.to_vec()).collect(), &f.velocities)
        }
        FollowersSpec::Random(f) => {
            let n = at_least_one(f.n)?;
            let origin = finite2(l, "followers.origin", f.origin.unwrap_or([0.0, 0.0]))?;
            let w = pos(l, "followers.width", Some(f.width), 0.0)?;
            let hgt = pos(l, "followers.height", Some(f.height), 0.0)?;
            let pts = generators::random_layout(n, w, hgt, origin, f.seed.unwrap_or(seed));
            (pts.iter().map(|q| q.to_vec()).collect(), &f.velocities)
        }
    };
    if points.is_empty() {
        return Err(l.err("followers.positions", "needs at least one follower"));
    }
    let vels = match velocities {
        None => vec![vec![0.0; p]; points.len()],
        Some(v) => {
            if v.len() != points.len() {
                return Err(l.err(
                    "followers.velocities",
                    format!("{} velocities for {} followers", v.len(), points.len()),
                ));
            }
            v.clone()
        }
    };
    let mut out = Vec::with_capacity(points.len());
    for (k, (q, v)) in points.iter().zip(&vels).enumerate() {
        let field = format!("followers.positions.{k}");
        if !(q.len() == 2 || (q.len() == 3 && p == 3)) {
            let want = if spatial {
                "[x, y] or [x, y, z]"
            } else if p == 3 {
                "[x, y] or [x, y, psi]"
            } else {
                "[x, y]"
            };
            return Err(l.err(
                &field,
                format!("follower {} needs {want}, got {} numbers", k + 1, q.len()),
            ));
        }
        if q.iter().any(|x| !x.is_finite()) {
            return Err(l.err(&field, format!("follower {} position is not finite", k + 1)));
        }
        let vfield = format!("followers.velocities.{k}");
        if !(v.len() == 2 || (v.len() == 3 && p == 3)) || v.iter().any(|x| !x.is_finite()) {
            return Err(l.err(
                &vfield,
                format!("follower {} velocity must be {} finite numbers", k + 1, p),
            ));
        }
        let third = if q.len() == 3 { q[2] } else { third0 };
        out.push((
            [q[0], q[1], third],
            [v[0], v[1], if v.len() == 3 { v[2] } else { 0.0 }],
        ));
    }
    Ok(out)
}

fn leader_links(
    l: &Locator<'_>,
    g: &GraphSpec,
    raw: &[[f64; 2]],
    leader_pos: [f64; 2],
) -> Result<Vec<f64>, InputError> {
    let n = raw.len();
    let s = g.links();
    let given = [
        s.leader.is_some(),
        s.leader_all.is_some(),
        s.leader_nearest.is_some(),
    ];
    if given.iter().filter(|&&b| b).count() != 1 {
        return Err(l.err("graph.leader", "give exactly one of graph.leader (one a_i0 per follower), graph.leader_all, graph.leader_nearest"));
    }
    if let Some(v) = s.leader {
        refuse(
            l,
            "graph.leader_weight",
            &s.leader_weight,
            "with graph.leader",
        )?;
        if v.len() != n {
            return Err(l.err(
                "graph.leader",
                format!("{} leader links for {n} followers", v.len()),
            ));
        }
        for (i, &a) in v.iter().enumerate() {
            if !(a.is_finite() && a >= 0.0) {
                return Err(l.err(
                    &format!("graph.leader.{i}"),
                    format!("a_{}0 = {a} must be finite and >= 0", i + 1),
                ));
            }
        }
        Ok(v.to_vec())
    } else if let Some(a) = s.leader_all {
        refuse(
            l,
            "graph.leader_weight",
            &s.leader_weight,
            "with graph.leader_all",
        )?;
        Ok(vec![pos(l, "graph.leader_all", Some(a), 0.0)?; n])
    } else {
        let k = s.leader_nearest.unwrap_or(0);
        if k == 0 || k > n {
            return Err(l.err("graph.leader_nearest", format!("must be in 1..={n}")));
        }
        let a = pos(l, "graph.leader_weight", s.leader_weight, 1.0)?;
        let mut order: Vec<usize> = (0..n).collect();
        let d =
            |i: usize| (raw[i][0] - leader_pos[0]).powi(2) + (raw[i][1] - leader_pos[1]).powi(2);
        order.sort_by(|&i, &j| d(i).total_cmp(&d(j)).then(i.cmp(&j)));
        let mut v = vec![0.0; n];
        for &i in &order[..k] {
            v[i] = a;
        }
        Ok(v)
    }
}

/// The fixed graph; a random graph without its own seed uses the
/// scenario's `seed`.
fn graph(
    l: &Locator<'_>,
    g: &GraphSpec,
    raw: &[[f64; 2]],
    leader_pos: [f64; 2],
    seed: u64,
) -> Result<Graph, InputError> {
    let n = raw.len();
    let w = pos(l, "graph.weight", g.links().weight, 1.0)?;
    let leader = leader_links(l, g, raw, leader_pos)?;
    let gen = |e: shoal_graph::GraphError| l.err("graph", e.to_string());
    match g {
        GraphSpec::Ring(_) => generators::ring(n, w, leader).map_err(gen),
        GraphSpec::Path(_) => generators::path(n, w, leader).map_err(gen),
        GraphSpec::Complete(_) => generators::complete(n, w, leader).map_err(gen),
        GraphSpec::Star(s) => {
            let c = s.center.unwrap_or(1);
            if c == 0 || c > n {
                return Err(l.err(
                    "graph.center",
                    format!("follower {c} does not exist (1..={n})"),
                ));
            }
            generators::star(n, c - 1, w, leader).map_err(gen)
        }
        GraphSpec::Knn(s) => {
            generators::knn(raw, s.k, w, leader).map_err(|e| l.err("graph.k", e.to_string()))
        }
        GraphSpec::Radius(s) => {
            let r = pos(l, "graph.radius", Some(s.radius), 0.0)?;
            generators::radius(raw, r, w, leader).map_err(|e| l.err("graph.radius", e.to_string()))
        }
        GraphSpec::Random(s) => {
            let lo = pos(l, "graph.weight_min", s.weight_min, w)?;
            let hi = pos(l, "graph.weight_max", s.weight_max, lo)?;
            generators::random_connected(
                n,
                s.extra.unwrap_or(0),
                (lo, hi),
                s.seed.unwrap_or(seed),
                leader,
            )
            .map_err(gen)
        }
        GraphSpec::Edges(s) => {
            let mut edges = Vec::with_capacity(s.edges.len());
            for (k, e) in s.edges.iter().enumerate() {
                let field = format!("graph.edges.{k}");
                if !(e.len() == 2 || e.len() == 3) {
                    return Err(l.err(
                        &field,
                        "an edge is [i, j] or [i, j, weight] with 1-based followers",
                    ));
                }
                let idx = |x: f64| -> Result<usize, InputError> {
                    if x.fract() != 0.0 || x < 1.0 || x > n as f64 {
                        Err(l.err(&field, format!("follower {x} is not in 1..={n}")))
                    } else {
                        Ok(x as usize - 1)
                    }
                };
                edges.push(Edge::new(
                    idx(e[0])?,
                    idx(e[1])?,
                    if e.len() == 3 { e[2] } else { w },
                ));
            }
            Graph::from_edges(n, &edges, leader).map_err(|e| match e {
                shoal_graph::GraphError::SelfLoop { index, .. }
                | shoal_graph::GraphError::BadWeight { index, .. }
                | shoal_graph::GraphError::Duplicate { index, .. }
                | shoal_graph::GraphError::OutOfRange { index, .. } => {
                    l.err(&format!("graph.edges.{index}"), e.to_string())
                }
                other => l.err("graph", other.to_string()),
            })
        }
    }
}

fn formation(
    l: &Locator<'_>,
    f: Option<&schema::FormationSpec>,
    initial: &[([f64; 3], [f64; 3])],
    spatial: bool,
    leader0: &shoal_consensus::LeaderState,
) -> Result<Formation, InputError> {
    let Some(fs) = f else {
        return Ok(Formation::None);
    };
    let n = initial.len();
    let frame = match fs.frame.as_deref().unwrap_or("earth") {
        "earth" => shoal_consensus::OffsetFrame::Earth,
        "leader" => shoal_consensus::OffsetFrame::Leader,
        other => {
            return Err(l.err(
                "formation.frame",
                format!("`{other}` is not one of: earth, leader"),
            ))
        }
    };
    let formation = match (&fs.offsets, fs.from_initial.unwrap_or(false)) {
        (Some(_), true) => {
            return Err(l.err("formation.from_initial", "conflicts with formation.offsets"))
        }
        (None, false) => return Err(l.err("formation", "needs `offsets` or `from_initial = true`")),
        (Some(o), false) => {
            if o.len() != n {
                return Err(l.err(
                    "formation.offsets",
                    format!("{} offsets for {n} followers", o.len()),
                ));
            }
            let mut offsets = Vec::with_capacity(n);
            for (k, d) in o.iter().enumerate() {
                let field = format!("formation.offsets.{k}");
                if !(d.len() == 2 || (d.len() == 3 && spatial)) {
                    let want = if spatial {
                        "[x, y] or [x, y, z]"
                    } else {
                        "[x, y] (a z offset needs a vehicle in 3-D)"
                    };
                    return Err(l.err(
                        &field,
                        format!("offset {} needs {want}, got {} numbers", k + 1, d.len()),
                    ));
                }
                if d.iter().any(|x| !x.is_finite()) {
                    return Err(l.err(&field, format!("must be finite, got {d:?}")));
                }
                offsets.push([d[0], d[1], d.get(2).copied().unwrap_or(0.0)]);
            }
            Formation::new_3d(frame, offsets)
        }
        // The initial shape relative to the leader, in the chosen frame.
        (None, true) => {
            let at: Vec<[f64; 3]> = initial
                .iter()
                .map(|(p, _)| [p[0], p[1], if spatial { p[2] } else { leader0.depth[0] }])
                .collect();
            Formation::from_initial(frame, &at, leader0)
        }
    };
    Ok(formation)
}
