//! `[leader]`: the virtual leader's trajectory and depth profile.

use super::*;

pub(super) fn speed_profile(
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

pub(super) fn leader(l: &Locator<'_>, s: &LeaderSpec) -> Result<Leader, InputError> {
    Ok(Leader {
        path: leader_path(l, s)?,
        depth: s.depth().map(|d| depth(l, d)).transpose()?,
    })
}

/// `[leader.depth]`: each kind takes its own fields and refuses the rest.
pub(super) fn depth(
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

pub(super) fn leader_path(l: &Locator<'_>, s: &LeaderSpec) -> Result<LeaderPath, InputError> {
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
