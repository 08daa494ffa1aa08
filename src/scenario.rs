//! Scenario files: TOML in, validated library objects out.
//!
//! The schema is documented field by field in `docs/scenarios.md`. Every
//! table refuses unknown keys; every cross-field rule is checked here with
//! the location of the offending field. Follower indices in files are
//! 1-based (the paper's numbering); the libraries are 0-based.

use crate::input::{InputError, Locator};
use crate::laws::{LawChoice, LawKind};
use serde::Deserialize;
use shoal_consensus::trajectory::{
    self, Circle, ConstantVelocity, Sinusoid, SpeedProfile, WaypointPath,
};
use shoal_consensus::{Formation, Neighbourhood, Order, SignFn, Trajectory};
use shoal_graph::{generators, Edge, Graph};
use shoal_hydro::{ActuatorLimits, FossenParams, InfanteParams};
use shoal_sim::{ChannelConfig, Plant, PointMass1, SimConfig, TopologySpec};
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSpec {
    name: Option<String>,
    description: Option<String>,
    seed: Option<u64>,
    time: TimeSpec,
    #[serde(default)]
    vehicle: VehicleSpec,
    followers: FollowersSpec,
    graph: Option<GraphSpec>,
    law: LawSpec,
    leader: LeaderSpec,
    formation: Option<FormationSpec>,
    #[serde(default)]
    channel: ChannelSpec,
    #[serde(default)]
    environment: EnvironmentSpec,
    #[serde(default)]
    metrics: MetricsSpec,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TimeSpec {
    duration: f64,
    dt: f64,
    h: f64,
    record_interval: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct VehicleSpec {
    model: Option<String>,
    k_v: Option<f64>,
    params: Option<toml::Table>,
    limits: Option<[f64; 3]>,
    unlimited: Option<bool>,
    model_error: Option<f64>,
    current_estimate: Option<[f64; 2]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FollowersSpec {
    n: Option<usize>,
    positions: Option<Vec<Vec<f64>>>,
    velocities: Option<Vec<Vec<f64>>>,
    layout: Option<String>,
    spacing: Option<f64>,
    origin: Option<[f64; 2]>,
    width: Option<f64>,
    height: Option<f64>,
    seed: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GraphSpec {
    kind: String,
    weight: Option<f64>,
    leader: Option<Vec<f64>>,
    leader_all: Option<f64>,
    leader_nearest: Option<usize>,
    leader_weight: Option<f64>,
    edges: Option<Vec<Vec<f64>>>,
    k: Option<usize>,
    radius: Option<f64>,
    center: Option<usize>,
    extra: Option<usize>,
    weight_min: Option<f64>,
    weight_max: Option<f64>,
    seed: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LawSpec {
    kind: String,
    alpha: Option<f64>,
    beta: Option<f64>,
    gamma: Option<f64>,
    sign: Option<String>,
    epsilon: Option<f64>,
    radius: Option<f64>,
    hysteresis: Option<f64>,
    b: Option<f64>,
    b0: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LeaderSpec {
    kind: String,
    start: Option<[f64; 2]>,
    drift: Option<[f64; 2]>,
    amplitude: Option<f64>,
    period: Option<f64>,
    velocity: Option<[f64; 2]>,
    center: Option<[f64; 2]>,
    radius: Option<f64>,
    speed: Option<f64>,
    phase: Option<f64>,
    points: Option<Vec<[f64; 2]>>,
    origin: Option<[f64; 2]>,
    length: Option<f64>,
    spacing: Option<f64>,
    legs: Option<usize>,
    turn_radius: Option<f64>,
    speed_min: Option<f64>,
    speed_max: Option<f64>,
    speed_period: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FormationSpec {
    frame: String,
    offsets: Option<Vec<[f64; 2]>>,
    from_initial: Option<bool>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ChannelSpec {
    loss: Option<f64>,
    latency: Option<f64>,
    propagation: Option<bool>,
    sound_speed: Option<f64>,
    noise_pos: Option<f64>,
    noise_vel: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvironmentSpec {
    current: Option<[f64; 2]>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct MetricsSpec {
    settle_band: Option<f64>,
    divergence_bound: Option<f64>,
    tolerance: Option<f64>,
    min_distance: Option<bool>,
    connectivity_every: Option<u64>,
}

/// The vehicle model of a scenario.
#[derive(Debug, Clone)]
pub enum Vehicle {
    /// `η̇ = u` (first-order laws).
    SingleIntegrator,
    /// `η̈ = u`, velocity-loop gain for first-order laws.
    DoubleIntegrator {
        /// Velocity-loop gain (1/s).
        k_v: f64,
    },
    /// INFANTE (Table 1) with computed torque.
    Infante {
        /// Plant parameters.
        params: InfanteParams,
        /// Controller-side coefficient scale.
        model_error: f64,
        /// Thrust limits.
        limits: ActuatorLimits,
        /// Velocity-loop gain (1/s).
        k_v: f64,
        /// The controller's estimate of the current (m/s).
        current_estimate: [f64; 2],
    },
    /// A generic Fossen 3-DOF vehicle with computed torque.
    Fossen {
        /// Plant parameters.
        params: FossenParams,
        /// Controller-side coefficient scale.
        model_error: f64,
        /// Thrust limits.
        limits: ActuatorLimits,
        /// Velocity-loop gain (1/s).
        k_v: f64,
        /// The controller's estimate of the current (m/s).
        current_estimate: [f64; 2],
    },
}

impl Vehicle {
    /// Coordinates per agent: 2 for point masses, 3 for vessels.
    pub fn p(&self) -> usize {
        match self {
            Vehicle::SingleIntegrator | Vehicle::DoubleIntegrator { .. } => 2,
            _ => 3,
        }
    }

    /// The name used in files.
    pub fn name(&self) -> &'static str {
        match self {
            Vehicle::SingleIntegrator => "single_integrator",
            Vehicle::DoubleIntegrator { .. } => "double_integrator",
            Vehicle::Infante { .. } => "infante",
            Vehicle::Fossen { .. } => "fossen",
        }
    }
}

/// The leader trajectory, rebuildable.
#[derive(Debug, Clone)]
pub enum Leader {
    /// Constant velocity.
    Constant(ConstantVelocity),
    /// Sinusoid family.
    Sinusoid(Sinusoid),
    /// Circle.
    Circle(Circle),
    /// Waypoints.
    Waypoints(WaypointPath),
}

impl Leader {
    /// A boxed trajectory for the engine.
    pub fn boxed(&self) -> Box<dyn Trajectory> {
        match self {
            Leader::Constant(t) => Box::new(*t),
            Leader::Sinusoid(t) => Box::new(*t),
            Leader::Circle(t) => Box::new(*t),
            Leader::Waypoints(t) => Box::new(t.clone()),
        }
    }

    /// The kind's name.
    pub fn name(&self) -> &'static str {
        match self {
            Leader::Constant(_) => "constant_velocity",
            Leader::Sinusoid(_) => "sinusoid",
            Leader::Circle(_) => "circle",
            Leader::Waypoints(_) => "waypoints",
        }
    }
}

/// A validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name (file stem unless given).
    pub name: String,
    /// One-line description.
    pub description: String,
    /// Source file.
    pub path: PathBuf,
    /// Law and gains.
    pub law: LawChoice,
    /// Vehicle model.
    pub vehicle: Vehicle,
    /// Initial poses and velocities, padded to 3 coordinates.
    pub initial: Vec<([f64; 3], [f64; 3])>,
    /// Who hears whom.
    pub topology: TopologySpec,
    /// The graph the theorem checks use (for S and C: at t = 0).
    pub graph: Graph,
    /// Leader trajectory.
    pub leader: Leader,
    /// Formation offsets.
    pub formation: Formation,
    /// Engine configuration.
    pub config: SimConfig,
    /// `check`'s tolerance on ‖x‖ for the predicted convergence time.
    pub tolerance: f64,
}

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

fn need<T>(l: &Locator<'_>, field: &str, v: Option<T>, why: &str) -> Result<T, InputError> {
    v.ok_or_else(|| l.err(field, format!("is required {why}")))
}

fn refuse<T>(l: &Locator<'_>, field: &str, v: &Option<T>, why: &str) -> Result<(), InputError> {
    if v.is_some() {
        Err(l.err(field, format!("is not used {why}; remove it")))
    } else {
        Ok(())
    }
}

impl Scenario {
    /// Reads and validates a scenario file, with `overrides` (`key=value`,
    /// dotted keys) applied first.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self, InputError> {
        let src = std::fs::read_to_string(path).map_err(|e| InputError {
            file: path.to_path_buf(),
            at: None,
            field: None,
            message: format!("cannot read: {e}"),
        })?;
        Self::parse(path, &src, overrides)
    }

    /// Validates scenario text (`path` names it in errors).
    pub fn parse(path: &Path, src: &str, overrides: &[String]) -> Result<Self, InputError> {
        let l = Locator { file: path, src };
        let spec: FileSpec = if overrides.is_empty() {
            toml::from_str(src).map_err(|e| l.toml_error(&e))?
        } else {
            let mut table: toml::Table = toml::from_str(src).map_err(|e| l.toml_error(&e))?;
            for o in overrides {
                crate::overrides::apply(&mut table, o).map_err(|m| InputError {
                    file: path.to_path_buf(),
                    at: None,
                    field: o.split('=').next().map(|k| k.trim().to_string()),
                    message: format!("--set {o}: {m}"),
                })?;
            }
            table.try_into().map_err(|e: toml::de::Error| {
                let mut err = l.toml_error(&e);
                err.message = format!("{} (after --set overrides)", err.message);
                err
            })?
        };
        build(&l, spec)
    }

    /// Initial states in `P` coordinates.
    pub fn initial_p<const P: usize>(&self) -> Vec<([f64; P], [f64; P])> {
        self.initial
            .iter()
            .map(|(p, v)| (std::array::from_fn(|k| p[k]), std::array::from_fn(|k| v[k])))
            .collect()
    }

    /// Number of followers.
    pub fn n(&self) -> usize {
        self.initial.len()
    }
}

fn build(l: &Locator<'_>, f: FileSpec) -> Result<Scenario, InputError> {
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
    // Time.
    let t = &f.time;
    let duration = pos(l, "time.duration", Some(t.duration), 0.0)?;
    let dt = pos(l, "time.dt", Some(t.dt), 0.0)?;
    let h = pos(l, "time.h", Some(t.h), 0.0)?;
    let ratio = h / dt;
    if (ratio - ratio.round()).abs() > 1e-9 * ratio || ratio.round() < 1.0 {
        return Err(l.err(
            "time.dt",
            format!(
                "dt = {dt} s does not divide h = {h} s (h/dt = {ratio:.6} must be a whole number)"
            ),
        ));
    }
    if dt > duration {
        return Err(l.err(
            "time.dt",
            format!("dt = {dt} s is longer than the duration {duration} s"),
        ));
    }
    let record_interval = pos(l, "time.record_interval", t.record_interval, h)?;
    if record_interval < dt * (1.0 - 1e-9) {
        return Err(l.err(
            "time.record_interval",
            format!("{record_interval} s is shorter than dt = {dt} s"),
        ));
    }
    // Law.
    let law = law_choice(l, &f.law)?;
    // Vehicle.
    let vehicle = vehicle(l, &f.vehicle, law.order(), law.name())?;
    let p = vehicle.p();
    // Leader.
    let leader = leader(l, &f.leader)?;
    let traj = leader.boxed();
    // Followers.
    let initial = followers(l, &f.followers, p, traj.state(0.0).heading())?;
    let n = initial.len();
    let raw: Vec<[f64; 2]> = initial.iter().map(|(p, _)| [p[0], p[1]]).collect();
    let l0 = traj.state(0.0).pos;
    // Graph / topology.
    let (topology, graph) = match law.neighbourhood() {
        Neighbourhood::Radius | Neighbourhood::Maintained => {
            if f.graph.is_some() {
                return Err(l.err(
                    "graph",
                    format!(
                        "law {} builds its graph from law.radius (sensing radius); remove the [graph] table",
                        law.name()
                    ),
                ));
            }
            let b = pos(l, "law.b", f.law.b, 1.0)?;
            let b0 = pos(l, "law.b0", f.law.b0, 1.0)?;
            if law.neighbourhood() == Neighbourhood::Radius {
                refuse(l, "law.hysteresis", &f.law.hysteresis, "by law S")?;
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
                let hysteresis = nonneg(l, "law.hysteresis", f.law.hysteresis, 0.1 * law.radius)?;
                if hysteresis >= law.radius {
                    return Err(l.err(
                        "law.hysteresis",
                        format!("{hysteresis} must be below law.radius = {}", law.radius),
                    ));
                }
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
        _ => {
            refuse(
                l,
                "law.b",
                &f.law.b,
                "by fixed-graph laws (use graph.weight)",
            )?;
            refuse(
                l,
                "law.b0",
                &f.law.b0,
                "by fixed-graph laws (use graph.leader)",
            )?;
            let g = f.graph.as_ref().ok_or_else(|| {
                l.err("graph", format!("law {} needs a [graph] table", law.name()))
            })?;
            let g = graph(l, g, &raw, l0)?;
            (TopologySpec::Fixed(g.clone()), g)
        }
    };
    let cwl = graph.components_without_leader();
    if !cwl.is_empty() {
        let list: Vec<String> = cwl
            .iter()
            .map(|c| {
                format!(
                    "{{{}}}",
                    c.iter()
                        .map(|i| (i + 1).to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
            .collect();
        let field = if law.neighbourhood().is_switching() {
            "law.radius"
        } else {
            "graph"
        };
        return Err(l.err(
            field,
            format!(
                "followers (1-based) in components that cannot reach the leader: {}; M is singular and no theorem applies",
                list.join(" ")
            ),
        ));
    }
    // Formation.
    let formation = match &f.formation {
        None => Formation::None,
        Some(fs) => {
            let offsets = match (&fs.offsets, fs.from_initial.unwrap_or(false)) {
                (Some(_), true) => {
                    return Err(l.err("formation.from_initial", "conflicts with formation.offsets"))
                }
                (None, false) => {
                    return Err(l.err("formation", "needs `offsets` or `from_initial = true`"))
                }
                (Some(o), false) => o.clone(),
                (None, true) => {
                    // The initial shape relative to the leader, in the chosen frame.
                    let (sn, cs) = traj.state(0.0).heading().sin_cos();
                    raw.iter()
                        .map(|p| {
                            let d = [p[0] - l0[0], p[1] - l0[1]];
                            if fs.frame == "leader" {
                                [cs * d[0] + sn * d[1], -sn * d[0] + cs * d[1]]
                            } else {
                                d
                            }
                        })
                        .collect()
                }
            };
            if offsets.len() != n {
                return Err(l.err(
                    "formation.offsets",
                    format!("{} offsets for {n} followers", offsets.len()),
                ));
            }
            for (k, o) in offsets.iter().enumerate() {
                finite2(l, &format!("formation.offsets.{k}"), *o)?;
            }
            match fs.frame.as_str() {
                "earth" => Formation::Earth(offsets),
                "leader" => Formation::LeaderFrame(offsets),
                other => {
                    return Err(l.err(
                        "formation.frame",
                        format!("`{other}` is not one of: earth, leader"),
                    ))
                }
            }
        }
    };
    // Channel, environment, metrics.
    let c = &f.channel;
    let loss = nonneg(l, "channel.loss", c.loss, 0.0)?;
    if loss >= 1.0 {
        return Err(l.err("channel.loss", format!("{loss} must be below 1")));
    }
    let channel = ChannelConfig {
        loss,
        latency: nonneg(l, "channel.latency", c.latency, 0.0)?,
        propagation: c.propagation.unwrap_or(false),
        sound_speed: pos(l, "channel.sound_speed", c.sound_speed, 1500.0)?,
        noise_pos: nonneg(l, "channel.noise_pos", c.noise_pos, 0.0)?,
        noise_vel: nonneg(l, "channel.noise_vel", c.noise_vel, 0.0)?,
    };
    let current = finite2(
        l,
        "environment.current",
        f.environment.current.unwrap_or([0.0, 0.0]),
    )?;
    let m = &f.metrics;
    let config = SimConfig {
        duration,
        dt,
        h,
        record_interval,
        divergence_bound: pos(l, "metrics.divergence_bound", m.divergence_bound, 1e5)?,
        settle_band: pos(l, "metrics.settle_band", m.settle_band, 1.0)?,
        current,
        channel: channel.into(),
        seed: f.seed.unwrap_or(0),
        parallel: true,
        connectivity_every: match m.connectivity_every {
            Some(0) => return Err(l.err("metrics.connectivity_every", "must be >= 1")),
            Some(k) => k,
            None => {
                if n <= 50 {
                    1
                } else {
                    ((record_interval / h).round() as u64).max(1)
                }
            }
        },
        min_distance: m.min_distance.unwrap_or(true),
    };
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

fn law_choice(l: &Locator<'_>, s: &LawSpec) -> Result<LawChoice, InputError> {
    let Some(kind) = LawKind::parse(&s.kind) else {
        let names: Vec<&str> = LawKind::ALL.iter().map(|(n, _)| *n).collect();
        return Err(l.err(
            "law.kind",
            format!("`{}` is not one of: {}", s.kind, names.join(", ")),
        ));
    };
    let name = LawKind::ALL
        .iter()
        .find(|(_, k)| *k == kind)
        .map_or("?", |(n, _)| *n);
    let why = format!("by law {name}");
    let for_law = format!("for law {name}");
    let (alpha, gamma, radius) = match kind {
        LawKind::A => {
            refuse(l, "law.alpha", &s.alpha, &why)?;
            refuse(l, "law.gamma", &s.gamma, &why)?;
            refuse(l, "law.radius", &s.radius, &why)?;
            (0.0, 0.0, 0.0)
        }
        LawKind::B => {
            refuse(l, "law.radius", &s.radius, &why)?;
            (
                need(l, "law.alpha", s.alpha, &for_law)?,
                need(l, "law.gamma", s.gamma, &for_law)?,
                0.0,
            )
        }
        LawKind::F => {
            refuse(l, "law.gamma", &s.gamma, &why)?;
            refuse(l, "law.radius", &s.radius, &why)?;
            (need(l, "law.alpha", s.alpha, &for_law)?, 0.0, 0.0)
        }
        LawKind::S => (
            need(l, "law.alpha", s.alpha, &for_law)?,
            need(l, "law.gamma", s.gamma, &for_law)?,
            need(l, "law.radius", s.radius, &for_law)?,
        ),
        LawKind::C => {
            refuse(l, "law.gamma", &s.gamma, &why)?;
            (
                need(l, "law.alpha", s.alpha, &for_law)?,
                0.0,
                need(l, "law.radius", s.radius, &for_law)?,
            )
        }
    };
    let beta = need(l, "law.beta", s.beta, &for_law)?;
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
    let sign = match s.sign.as_deref().unwrap_or("exact") {
        "exact" => {
            refuse(l, "law.epsilon", &s.epsilon, "with sign = \"exact\"")?;
            SignFn::Exact
        }
        "boundary_layer" => {
            let eps = need(
                l,
                "law.epsilon",
                s.epsilon,
                "with sign = \"boundary_layer\"",
            )?;
            SignFn::BoundaryLayer {
                eps: pos(l, "law.epsilon", Some(eps), 0.0)?,
            }
        }
        other => {
            return Err(l.err(
                "law.sign",
                format!("`{other}` is not one of: exact, boundary_layer"),
            ))
        }
    };
    Ok(LawChoice {
        kind,
        alpha,
        beta,
        gamma,
        sign,
        radius,
    })
}

fn vehicle(
    l: &Locator<'_>,
    v: &VehicleSpec,
    order: Order,
    law: &str,
) -> Result<Vehicle, InputError> {
    let model = v.model.as_deref().unwrap_or("double_integrator");
    let k_v = pos(l, "vehicle.k_v", v.k_v, 1.0)?;
    let point = |name: &str| -> Result<(), InputError> {
        let why = format!("by the {name} model");
        refuse(l, "vehicle.params", &v.params, &why)?;
        refuse(l, "vehicle.limits", &v.limits, &why)?;
        refuse(l, "vehicle.unlimited", &v.unlimited, &why)?;
        refuse(l, "vehicle.model_error", &v.model_error, &why)?;
        refuse(l, "vehicle.current_estimate", &v.current_estimate, &why)
    };
    let current_estimate = finite2(
        l,
        "vehicle.current_estimate",
        v.current_estimate.unwrap_or([0.0, 0.0]),
    )?;
    let model_error = pos(l, "vehicle.model_error", v.model_error, 1.0)?;
    let limits = |default: ActuatorLimits| -> Result<ActuatorLimits, InputError> {
        match (v.limits, v.unlimited) {
            (Some(_), Some(true)) => {
                Err(l.err("vehicle.unlimited", "conflicts with vehicle.limits"))
            }
            (Some(lim), _) => {
                ActuatorLimits::new(lim).map_err(|e| l.err("vehicle.limits", e.to_string()))
            }
            (None, Some(true)) => Ok(ActuatorLimits::unlimited()),
            (None, _) => Ok(default),
        }
    };
    match model {
        "single_integrator" => {
            point(model)?;
            refuse(l, "vehicle.k_v", &v.k_v, "by the single_integrator model")?;
            // The plant owns the rule; the message is located here.
            PointMass1
                .accepts(order)
                .map_err(|e| l.err("vehicle.model", format!("law {law}: {e}")))?;
            Ok(Vehicle::SingleIntegrator)
        }
        "double_integrator" => {
            point(model)?;
            Ok(Vehicle::DoubleIntegrator { k_v })
        }
        "infante" => {
            let mut params = InfanteParams::default();
            if let Some(t) = &v.params {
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
            Ok(Vehicle::Infante {
                params,
                model_error,
                limits: limits(InfanteParams::default_limits())?,
                k_v,
                current_estimate,
            })
        }
        "fossen" => {
            let t = need(
                l,
                "vehicle.params",
                v.params.clone(),
                "for the fossen model",
            )?;
            let params: FossenParams = t.try_into().map_err(|e: toml::de::Error| {
                l.err("vehicle.params", e.message().trim().to_string())
            })?;
            params
                .validate()
                .map_err(|e| l.err("vehicle.params", e.to_string()))?;
            shoal_hydro::Vessel::new(params).map_err(|e| l.err("vehicle.params", e.to_string()))?;
            Ok(Vehicle::Fossen {
                params,
                model_error,
                limits: limits(ActuatorLimits::unlimited())?,
                k_v,
                current_estimate,
            })
        }
        other => Err(l.err(
            "vehicle.model",
            format!(
                "`{other}` is not one of: single_integrator, double_integrator, infante, fossen"
            ),
        )),
    }
}

fn leader(l: &Locator<'_>, s: &LeaderSpec) -> Result<Leader, InputError> {
    let all: [(&str, bool); 18] = [
        ("start", s.start.is_some()),
        ("drift", s.drift.is_some()),
        ("amplitude", s.amplitude.is_some()),
        ("period", s.period.is_some()),
        ("velocity", s.velocity.is_some()),
        ("center", s.center.is_some()),
        ("radius", s.radius.is_some()),
        ("speed", s.speed.is_some()),
        ("phase", s.phase.is_some()),
        ("points", s.points.is_some()),
        ("origin", s.origin.is_some()),
        ("length", s.length.is_some()),
        ("spacing", s.spacing.is_some()),
        ("legs", s.legs.is_some()),
        ("turn_radius", s.turn_radius.is_some()),
        ("speed_min", s.speed_min.is_some()),
        ("speed_max", s.speed_max.is_some()),
        ("speed_period", s.speed_period.is_some()),
    ];
    let allowed: &[&str] = match s.kind.as_str() {
        "paper_43_44" | "paper_45_46" => &["start"],
        "sinusoid" => &["start", "drift", "amplitude", "period"],
        "constant_velocity" => &["start", "velocity"],
        "circle" => &["center", "radius", "speed", "phase"],
        "waypoints" => &["points", "turn_radius", "speed_min", "speed_max", "speed_period"],
        "lawnmower" => &["origin", "length", "spacing", "legs", "turn_radius", "speed_min", "speed_max", "speed_period"],
        other => {
            return Err(l.err(
                "leader.kind",
                format!("`{other}` is not one of: paper_43_44, paper_45_46, sinusoid, constant_velocity, circle, waypoints, lawnmower"),
            ))
        }
    };
    for (name, given) in all {
        if given && !allowed.contains(&name) {
            return Err(l.err(
                &format!("leader.{name}"),
                format!(
                    "is not used by leader kind `{}` (it takes: {})",
                    s.kind,
                    allowed.join(", ")
                ),
            ));
        }
    }
    let start = finite2(l, "leader.start", s.start.unwrap_or([0.0, 0.0]))?;
    let profile = |l: &Locator<'_>| -> Result<SpeedProfile, InputError> {
        let lo = pos(l, "leader.speed_min", s.speed_min, 1.5)?;
        let hi = pos(l, "leader.speed_max", s.speed_max, 2.2)?;
        if hi < lo {
            return Err(l.err(
                "leader.speed_max",
                format!("{hi} is below speed_min = {lo}"),
            ));
        }
        Ok(SpeedProfile::between(
            lo,
            hi,
            pos(l, "leader.speed_period", s.speed_period, 120.0)?,
        ))
    };
    let wp_err = |e: trajectory::TrajectoryError| l.err("leader", e.to_string());
    Ok(match s.kind.as_str() {
        "paper_43_44" => Leader::Sinusoid(Sinusoid {
            start,
            ..Sinusoid::paper_43_44()
        }),
        "paper_45_46" => Leader::Sinusoid(Sinusoid {
            start,
            ..Sinusoid::paper_45_46()
        }),
        "sinusoid" => Leader::Sinusoid(Sinusoid {
            start,
            drift: finite2(l, "leader.drift", s.drift.unwrap_or([1.0, 0.0]))?,
            amplitude: nonneg(l, "leader.amplitude", s.amplitude, 0.0)?,
            period: pos(l, "leader.period", s.period, 72.0)?,
        }),
        "constant_velocity" => Leader::Constant(ConstantVelocity {
            start,
            vel: finite2(
                l,
                "leader.velocity",
                need(l, "leader.velocity", s.velocity, "for constant_velocity")?,
            )?,
        }),
        "circle" => Leader::Circle(Circle {
            center: finite2(l, "leader.center", s.center.unwrap_or([0.0, 0.0]))?,
            radius: pos(l, "leader.radius", s.radius, 0.0)?,
            speed: {
                let v = need(l, "leader.speed", s.speed, "for circle")?;
                if !(v.is_finite() && v != 0.0) {
                    return Err(l.err("leader.speed", "must be finite and non-zero"));
                }
                v
            },
            phase: s.phase.unwrap_or(0.0),
        }),
        "waypoints" => {
            let pts = need(l, "leader.points", s.points.clone(), "for waypoints")?;
            Leader::Waypoints(
                WaypointPath::new(
                    &pts,
                    pos(l, "leader.turn_radius", s.turn_radius, 20.0)?,
                    profile(l)?,
                )
                .map_err(wp_err)?,
            )
        }
        _ => {
            let legs = need(l, "leader.legs", s.legs, "for lawnmower")?;
            let pts = trajectory::lawnmower(
                finite2(l, "leader.origin", s.origin.unwrap_or([0.0, 0.0]))?,
                pos(l, "leader.length", s.length, 0.0)?,
                pos(l, "leader.spacing", s.spacing, 0.0)?,
                legs,
            );
            let rho = pos(
                l,
                "leader.turn_radius",
                s.turn_radius,
                0.5 * s.spacing.unwrap_or(40.0),
            )?;
            Leader::Waypoints(WaypointPath::new(&pts, rho, profile(l)?).map_err(wp_err)?)
        }
    })
}

fn followers(
    l: &Locator<'_>,
    s: &FollowersSpec,
    p: usize,
    psi0: f64,
) -> Result<Vec<([f64; 3], [f64; 3])>, InputError> {
    let points: Vec<Vec<f64>> = match (&s.positions, &s.layout) {
        (Some(_), Some(_)) => {
            return Err(l.err(
                "followers.layout",
                "give either followers.positions or followers.layout, not both",
            ))
        }
        (None, None) => return Err(l.err("followers", "needs `positions` or a `layout`")),
        (Some(pts), None) => {
            for f in ["spacing", "origin", "width", "height", "seed"] {
                let given = match f {
                    "spacing" => s.spacing.is_some(),
                    "origin" => s.origin.is_some(),
                    "width" => s.width.is_some(),
                    "height" => s.height.is_some(),
                    _ => s.seed.is_some(),
                };
                if given {
                    return Err(l.err(
                        &format!("followers.{f}"),
                        "is only used with followers.layout",
                    ));
                }
            }
            if let Some(n) = s.n {
                if n != pts.len() {
                    return Err(l.err(
                        "followers.n",
                        format!("n = {n} but {} positions are given", pts.len()),
                    ));
                }
            }
            pts.clone()
        }
        (None, Some(layout)) => {
            let n = need(l, "followers.n", s.n, "with a layout")?;
            if n == 0 {
                return Err(l.err("followers.n", "must be at least 1"));
            }
            let origin = finite2(l, "followers.origin", s.origin.unwrap_or([0.0, 0.0]))?;
            match layout.as_str() {
                "grid" => {
                    let sp = pos(l, "followers.spacing", s.spacing, 0.0)?;
                    let side = (n as f64).sqrt().ceil() as usize;
                    (0..n)
                        .map(|k| {
                            vec![
                                origin[0] + sp * (k % side) as f64,
                                origin[1] + sp * (k / side) as f64,
                            ]
                        })
                        .collect()
                }
                "random" => {
                    use rand::{Rng, SeedableRng};
                    let w = pos(l, "followers.width", s.width, 0.0)?;
                    let hgt = pos(l, "followers.height", s.height, 0.0)?;
                    let mut rng = rand_pcg::Pcg64::seed_from_u64(s.seed.unwrap_or(0));
                    (0..n)
                        .map(|_| {
                            vec![
                                origin[0] + w * rng.random::<f64>(),
                                origin[1] + hgt * rng.random::<f64>(),
                            ]
                        })
                        .collect()
                }
                other => {
                    return Err(l.err(
                        "followers.layout",
                        format!("`{other}` is not one of: grid, random"),
                    ))
                }
            }
        }
    };
    if points.is_empty() {
        return Err(l.err("followers.positions", "needs at least one follower"));
    }
    let vels = match &s.velocities {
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
            let want = if p == 3 {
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
        let psi = if q.len() == 3 { q[2] } else { psi0 };
        out.push((
            [q[0], q[1], psi],
            [v[0], v[1], if v.len() == 3 { v[2] } else { 0.0 }],
        ));
    }
    Ok(out)
}

fn graph(
    l: &Locator<'_>,
    g: &GraphSpec,
    raw: &[[f64; 2]],
    leader_pos: [f64; 2],
) -> Result<Graph, InputError> {
    let n = raw.len();
    let w = pos(l, "graph.weight", g.weight, 1.0)?;
    let gen = |e: shoal_graph::GraphError| l.err("graph", e.to_string());
    // Leader links.
    let given = [
        g.leader.is_some(),
        g.leader_all.is_some(),
        g.leader_nearest.is_some(),
    ];
    if given.iter().filter(|&&b| b).count() != 1 {
        return Err(l.err("graph.leader", "give exactly one of graph.leader (one a_i0 per follower), graph.leader_all, graph.leader_nearest"));
    }
    let leader: Vec<f64> = if let Some(v) = &g.leader {
        refuse(
            l,
            "graph.leader_weight",
            &g.leader_weight,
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
        v.clone()
    } else if let Some(a) = g.leader_all {
        refuse(
            l,
            "graph.leader_weight",
            &g.leader_weight,
            "with graph.leader_all",
        )?;
        vec![pos(l, "graph.leader_all", Some(a), 0.0)?; n]
    } else {
        let k = g.leader_nearest.unwrap_or(0);
        if k == 0 || k > n {
            return Err(l.err("graph.leader_nearest", format!("must be in 1..={n}")));
        }
        let a = pos(l, "graph.leader_weight", g.leader_weight, 1.0)?;
        let mut order: Vec<usize> = (0..n).collect();
        let d =
            |i: usize| (raw[i][0] - leader_pos[0]).powi(2) + (raw[i][1] - leader_pos[1]).powi(2);
        order.sort_by(|&i, &j| d(i).total_cmp(&d(j)).then(i.cmp(&j)));
        let mut v = vec![0.0; n];
        for &i in &order[..k] {
            v[i] = a;
        }
        v
    };
    let only = |names: &[&str]| -> Result<(), InputError> {
        let fields: [(&str, bool); 8] = [
            ("edges", g.edges.is_some()),
            ("k", g.k.is_some()),
            ("radius", g.radius.is_some()),
            ("center", g.center.is_some()),
            ("extra", g.extra.is_some()),
            ("weight_min", g.weight_min.is_some()),
            ("weight_max", g.weight_max.is_some()),
            ("seed", g.seed.is_some()),
        ];
        for (f, given) in fields {
            if given && !names.contains(&f) {
                return Err(l.err(
                    &format!("graph.{f}"),
                    format!("is not used by graph kind `{}`", g.kind),
                ));
            }
        }
        Ok(())
    };
    match g.kind.as_str() {
        "ring" => {
            only(&[])?;
            generators::ring(n, w, leader).map_err(gen)
        }
        "path" => {
            only(&[])?;
            generators::path(n, w, leader).map_err(gen)
        }
        "complete" => {
            only(&[])?;
            generators::complete(n, w, leader).map_err(gen)
        }
        "star" => {
            only(&["center"])?;
            let c = g.center.unwrap_or(1);
            if c == 0 || c > n {
                return Err(l.err(
                    "graph.center",
                    format!("follower {c} does not exist (1..={n})"),
                ));
            }
            generators::star(n, c - 1, w, leader).map_err(gen)
        }
        "knn" => {
            only(&["k"])?;
            let k = need(l, "graph.k", g.k, "for kind = \"knn\"")?;
            generators::knn(raw, k, w, leader).map_err(|e| l.err("graph.k", e.to_string()))
        }
        "radius" => {
            only(&["radius"])?;
            let r = pos(l, "graph.radius", g.radius, 0.0)?;
            generators::radius(raw, r, w, leader).map_err(|e| l.err("graph.radius", e.to_string()))
        }
        "random" => {
            only(&["extra", "weight_min", "weight_max", "seed"])?;
            let lo = pos(l, "graph.weight_min", g.weight_min, w)?;
            let hi = pos(l, "graph.weight_max", g.weight_max, lo)?;
            generators::random_connected(
                n,
                g.extra.unwrap_or(0),
                (lo, hi),
                g.seed.unwrap_or(0),
                leader,
            )
            .map_err(gen)
        }
        "edges" => {
            only(&["edges"])?;
            let list = need(l, "graph.edges", g.edges.as_ref(), "for kind = \"edges\"")?;
            let mut edges = Vec::with_capacity(list.len());
            for (k, e) in list.iter().enumerate() {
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
        other => Err(l.err(
            "graph.kind",
            format!(
                "`{other}` is not one of: ring, path, star, complete, knn, radius, random, edges"
            ),
        )),
    }
}
