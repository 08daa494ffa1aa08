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

mod fleet;
mod law;
mod leader;
mod vehicle;

use fleet::{followers, formation, graph};
use law::law_choice;
use leader::leader;
use vehicle::vehicle;

pub(super) fn pos(
    l: &Locator<'_>,
    field: &str,
    v: Option<f64>,
    default: f64,
) -> Result<f64, InputError> {
    let x = v.unwrap_or(default);
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(l.err(field, format!("must be finite and > 0, got {x}")))
    }
}

pub(super) fn nonneg(
    l: &Locator<'_>,
    field: &str,
    v: Option<f64>,
    default: f64,
) -> Result<f64, InputError> {
    let x = v.unwrap_or(default);
    if x.is_finite() && x >= 0.0 {
        Ok(x)
    } else {
        Err(l.err(field, format!("must be finite and >= 0, got {x}")))
    }
}

pub(super) fn finite2(l: &Locator<'_>, field: &str, v: [f64; 2]) -> Result<[f64; 2], InputError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(l.err(field, format!("must be finite, got {v:?}")))
    }
}

pub(super) fn refuse<T>(
    l: &Locator<'_>,
    field: &str,
    v: &Option<T>,
    why: &str,
) -> Result<(), InputError> {
    if v.is_some() {
        Err(l.err(field, format!("is not used {why}; remove it")))
    } else {
        Ok(())
    }
}

/// Reads a tagged table, refusing its absence when `required`.
pub(super) fn table<T>(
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
    // Unset keys take the library's defaults (one value each).
    let d = SimConfig::default();
    let config = SimConfig {
        duration,
        dt,
        h,
        record_interval,
        divergence_bound: m.divergence_bound.unwrap_or(d.divergence_bound),
        settle_band: m.settle_band.unwrap_or(d.settle_band),
        current: match &f.environment.current {
            None => shoal_hydro::Current::still(),
            Some(v) => current(l, v)?,
        },
        depth: f.environment.depth.unwrap_or(d.depth),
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
        min_distance: m.min_distance.unwrap_or(d.min_distance),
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
