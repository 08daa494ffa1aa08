//! The depth envelope, checked at load: a vehicle that declares one
//! ([`crate::vehicles::DepthEnvelope`]) must start, and be asked to fly,
//! between its surface clearance and its rated depth, or its bottom
//! clearance above a seabed (`[environment] seabed`) if that is shallower.
//! A planar fleet must fly above the seabed. The leader's depth
//! profiles are monotone (constant, ramp, minimum-jerk change), so its
//! depths over the run lie between those at `t = 0` and at the end; a
//! follower's reference adds its offset's `d_z`, constant in both frames.

use super::*;
use crate::scenario::schema::EnvironmentSpec;
use crate::vehicles::{AnyVehicle, DepthEnvelope};

/// `[environment] seabed`, refused unless finite and > 0, for vehicles with
/// a depth envelope (whose deepest point it may raise) and planar vessels
/// (which must fly above it); point masses have no hull to keep off it.
pub(super) fn seabed(
    l: &Locator<'_>,
    e: &EnvironmentSpec,
    vehicle: &dyn AnyVehicle,
) -> Result<Option<f64>, InputError> {
    let Some(b) = e.seabed else {
        return Ok(None);
    };
    let b = pos(l, "environment.seabed", Some(b), 0.0)?;
    if vehicle.point_mass() {
        return Err(l.err(
            "environment.seabed",
            "bounds vehicles with a hull (INFANTE, Fossen, REMUS 100); point masses have none to keep off it",
        ));
    }
    let depth = e.depth.unwrap_or(0.0);
    if vehicle.envelope().is_none() && depth >= b {
        return Err(l.err(
            "environment.depth",
            format!("the fleet flies at {depth} m, at or below the seabed at {b} m"),
        ));
    }
    if let Some(env) = vehicle.envelope() {
        if env.deepest(Some(b)) <= env.surface_clearance {
            return Err(l.err(
                "environment.seabed",
                format!(
                    "at {b} m it leaves no water between {} m below the surface and {} m above the seabed ([vehicle.envelope] surface_clearance and bottom_clearance)",
                    env.surface_clearance, env.bottom_clearance
                ),
            ));
        }
    }
    Ok(Some(b))
}

/// Refuses a scenario whose starts or references leave `env` over the
/// seabed (if any), naming the field that puts them there.
pub(super) fn check(
    l: &Locator<'_>,
    (env, seabed): (DepthEnvelope, Option<f64>),
    model: &str,
    s: &LeaderSpec,
    leader: &Leader,
    formation: &Formation,
    initial: &[([f64; 3], [f64; 3])],
    duration: f64,
) -> Result<(), InputError> {
    let deepest = env.deepest(seabed);
    let (bottom, set) = match seabed {
        Some(b) if deepest < env.rated_depth => (
            format!("{} m above the seabed at {b} m", env.bottom_clearance),
            "[vehicle.envelope] surface_clearance and bottom_clearance, [environment] seabed",
        ),
        _ => (
            "its rated depth".into(),
            "[vehicle.envelope] surface_clearance and rated_depth",
        ),
    };
    let between = format!(
        "{model} flies between {} m below the surface (its clearance) and {deepest} m ({bottom}); {set} set them",
        env.surface_clearance
    );
    let inside = |z: f64| z >= env.surface_clearance && z <= deepest;
    for (i, (q, _)) in initial.iter().enumerate() {
        if !inside(q[2]) {
            return Err(l.err(
                "followers.positions",
                format!("follower {} starts at depth {} m; {between}", i + 1, q[2]),
            ));
        }
    }
    let traj = leader.boxed();
    let ends = [(0.0, traj.state(0.0)), (duration, traj.state(duration))];
    let spec = s.depth();
    for (t, st) in &ends {
        let z = st.depth[0];
        if !inside(z) {
            // The field that sets the depth at that end.
            let field = match spec.map(|d| d.kind.as_str()) {
                None => "leader.depth",
                Some("constant") => "leader.depth.z",
                Some(_) if *t == 0.0 => "leader.depth.z0",
                Some("ramp") => "leader.depth.rate",
                Some(_) => "leader.depth.z1",
            };
            return Err(l.err(
                field,
                format!("the leader is at depth {z} m at t = {t} s; {between}"),
            ));
        }
    }
    for i in 0..initial.len() {
        for (t, st) in &ends {
            let z = st.depth[0] + formation.offset(i, st).dz;
            if !inside(z) {
                return Err(l.err(
                    "formation.offsets",
                    format!(
                        "follower {}'s formation point is at depth {z} m at t = {t} s (the leader's depth plus its offset's d_z); {between}",
                        i + 1
                    ),
                ));
            }
        }
    }
    Ok(())
}
