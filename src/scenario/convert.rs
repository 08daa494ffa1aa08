//! From the file's schema to the libraries' types: every range and
//! cross-field rule of a scenario, each error located at its field.
//!
//! Rules that belong to a library are the library's: the runner asks it
//! (e.g. whether a plant takes a law's commands) and only adds the
//! location.

use super::current::current;
use super::schema::{self, FileSpec, FollowersSpec, GraphSpec, LeaderSpec, Tag};
use super::{Leader, LeaderPath, Scenario};
use crate::input::{finite2, locate, nonneg, pos, refuse, InputError, Locator};
use crate::registry::Readers;
use serde::de::IntoDeserializer;
use serde::Deserialize;
use shoal_consensus::trajectory::{
    self, Circle, ConstantVelocity, Sinusoid, SpeedProfile, WaypointPath,
};
use shoal_consensus::Formation;
use shoal_graph::{generators, Edge, Graph};
use shoal_sim::{SimConfig, SimError};
use toml::de::{DeTable, DeValue};
use toml::Spanned;

mod envelope;
mod fleet;
mod leader;

use fleet::{followers, formation, graph};
use leader::leader;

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
/// are the file's own), with the laws and vehicles of `readers`.
pub(super) fn build(
    l: &Locator<'_>,
    doc: &DeTable<'_>,
    spans: bool,
    readers: &Readers,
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
        &readers.laws,
        true,
    )?
    .expect("required");
    let vehicle_spec = table(
        l,
        doc,
        spans,
        tag("vehicle", "model", Some(crate::vehicles::DEFAULT), false),
        &readers.vehicles,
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
    let law = law_spec.build(l)?;
    let vehicle_spec = match vehicle_spec {
        Some(v) => v,
        // No [vehicle] table: the default model with its defaults.
        None => default_vehicle(l, readers)?,
    };
    let vehicle = vehicle_spec.build(&crate::vehicles::Context {
        l,
        order: law.order(),
        law: law.name(),
    })?;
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
    let rule = crate::neighbourhoods::of(law.neighbourhood());
    let seed = f.seed.unwrap_or(0);
    let (topology, graph) = rule.start(&crate::neighbourhoods::Start {
        l,
        law: &law,
        raw: &raw,
        leader: l0,
        has_graph: graph_spec.is_some(),
        graph: &|| graph_spec.as_ref().map(|g| graph(l, g, &raw, l0, seed)),
    })?;
    let cwl = graph.components_without_leader();
    if !cwl.is_empty() {
        return Err(l.err(
            rule.graph_field(),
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
    let seabed = envelope::seabed(l, &f.environment, &*vehicle)?;
    if let Some(env) = vehicle.envelope() {
        envelope::check(
            l,
            (env, seabed),
            vehicle.name(),
            &leader_spec,
            &leader,
            &formation,
            &initial,
            duration,
        )?;
    }
    let channel = super::channel::channel(l, &f.channel, &readers.stages)?;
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
        // The transient ends with the leader's first leg (a path of legs);
        // a first leg longer than the run leaves none.
        settle_after: m
            .settle_after
            .or_else(|| traj.first_leg_end().filter(|t| *t < duration)),
        current: match &f.environment.current {
            None => shoal_hydro::Current::still(),
            Some(v) => current(l, v, &readers.currents)?,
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
        safety: shoal_sim::Safety {
            separation: match f.safety.distance {
                Some(0.0) => None,
                Some(d) => Some(d),
                None => vehicle
                    .hull_length()
                    // To the millimetre: a rule of thumb, not a measurement.
                    .map(|l| (crate::vehicles::SAFETY_DISTANCE_HULLS * l * 1e3).round() / 1e3),
            },
            depth: vehicle
                .envelope()
                .map(|e| (e.surface_clearance, e.deepest(seabed))),
            chatter: Some(
                f.safety
                    .chatter
                    .unwrap_or(crate::vehicles::CHATTER_FRACTION),
            ),
        },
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
            Some("settle_after") => "metrics.settle_after",
            Some("depth") => "environment.depth",
            Some("connectivity_every") => "metrics.connectivity_every",
            Some("safety.depth") => "vehicle.envelope",
            Some(other) => other,
            None => "time",
        };
        let why = match &e {
            SimError::OutOfRange { why, .. } => why.clone(),
            other => other.to_string(),
        };
        l.err(field, why)
    })?;
    let filter = safety_filter(l, &f.safety, &config, law.order(), vehicle.guidance())?;
    Ok(Scenario {
        name,
        description: f.description.unwrap_or_default(),
        path: l.file.to_path_buf(),
        filter,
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

/// `[safety] filter`: the barrier filter (docs/theory.md §14), for point
/// masses, keeping the watched distance; its rules are
/// [`shoal_sim::Barrier::validate`]'s.
fn safety_filter(
    l: &Locator<'_>,
    s: &super::schema::SafetySpec,
    config: &SimConfig,
    order: shoal_consensus::Order,
    guidance: Option<shoal_hydro::guidance::GuidanceLimits>,
) -> Result<Option<shoal_sim::Barrier>, InputError> {
    // With `filter = false` said outright, the filter's settings may stay
    // (a scenario compared with and without it); with no `filter` at all
    // a setting of it is most likely a forgotten switch.
    if s.filter.is_none() {
        for (field, set) in [
            ("safety.rate", s.rate.is_some()),
            ("safety.limit", s.limit.is_some()),
            ("safety.crowd", s.crowd.is_some()),
        ] {
            if set {
                return Err(l.err(
                    field,
                    "is a setting of the safety filter, which is off: add `filter = true` (or `filter = false` to keep it off)",
                ));
            }
        }
    }
    if s.filter != Some(true) {
        return Ok(None);
    }
    if guidance.is_some() && order == shoal_consensus::Order::First {
        return Err(l.err(
            "safety.filter",
            "on a vehicle flown through guidance (REMUS 100) the safety filter needs a second-order law (A, B or S): it steers the acceleration the guidance integrates, keeping the speed at least u_min",
        ));
    }
    let Some(distance) = config.safety.separation else {
        return Err(l.err(
            "safety.filter",
            "needs a safety distance to keep: set `safety.distance` (m, > 0)",
        ));
    };
    let second = order == shoal_consensus::Order::Second;
    let limit = match s.limit {
        Some(v) => v,
        None if second => return Err(l.err(
            "safety.limit",
            "is needed with an acceleration-command law (m/s²: the braking the barrier counts on)",
        )),
        None => f64::INFINITY,
    };
    if let Some(g) = guidance {
        if limit > g.a_max {
            return Err(l.err(
                "safety.limit",
                format!(
                    "is {limit} m/s², more than the guidance passes (vehicle.guidance.a_max = {} m/s²): the barrier would count on braking the vehicle cannot do",
                    g.a_max
                ),
            ));
        }
    }
    let b = shoal_sim::Barrier {
        distance,
        rate: s.rate.unwrap_or_else(|| (1.0_f64).min(1.0 / config.h)),
        limit,
        h: config.h,
        order,
        crowd: match s.crowd.as_deref() {
            None => shoal_sim::Crowd::None,
            Some(name) => shoal_sim::Crowd::from_name(name).ok_or_else(|| {
                let names: Vec<&str> = shoal_sim::Crowd::ALL.iter().map(|(_, n)| *n).collect();
                l.err(
                    "safety.crowd",
                    format!("`{name}` is not one of: {}", names.join(", ")),
                )
            })?,
        },
        min_speed: guidance.map_or(0.0, |g| g.u_min),
    };
    b.validate().map_err(|e| {
        let field = match e.setting {
            "distance" => "safety.distance",
            "rate" => "safety.rate",
            "min_speed" => "vehicle.guidance.u_min",
            _ => "safety.limit",
        };
        l.err(field, e.why)
    })?;
    Ok(Some(b))
}

/// The default model read from an empty table (every field its default).
fn default_vehicle(
    l: &Locator<'_>,
    readers: &Readers,
) -> Result<crate::vehicles::Pending, InputError> {
    let default = crate::vehicles::DEFAULT;
    let missing = || {
        InputError {
        file: l.file.to_path_buf(),
        at: None,
        field: Some("vehicle".into()),
        message: format!(
            "the [vehicle] table is required: the default model `{default}` is not among the models this program knows"
        ),
    }
    };
    let (_, read) = readers
        .vehicles
        .iter()
        .find(|(n, _)| *n == default)
        .ok_or_else(missing)?;
    let empty = Spanned::new(0..0, DeValue::Table(DeTable::default()));
    read(empty).map_err(|e| l.toml_error(&e))
}
