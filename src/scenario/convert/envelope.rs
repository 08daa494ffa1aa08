//! The depth envelope, checked at load: a vehicle that declares one
//! ([`crate::vehicles::DepthEnvelope`]) must start, and be asked to fly,
//! between its surface clearance and its rated depth. The leader's depth
//! profiles are monotone (constant, ramp, minimum-jerk change), so its
//! depths over the run lie between those at `t = 0` and at the end; a
//! follower's reference adds its offset's `d_z`, constant in both frames.

use super::*;
use crate::vehicles::DepthEnvelope;

/// Refuses a scenario whose starts or references leave `env`, naming the
/// field that puts them there.
pub(super) fn check(
    l: &Locator<'_>,
    env: DepthEnvelope,
    model: &str,
    s: &LeaderSpec,
    leader: &Leader,
    formation: &Formation,
    initial: &[([f64; 3], [f64; 3])],
    duration: f64,
) -> Result<(), InputError> {
    let between = format!(
        "{model} flies between {} m below the surface (its clearance) and {} m (its rated depth); [vehicle.envelope] surface_clearance and rated_depth set them",
        env.surface_clearance, env.rated_depth
    );
    let inside = |z: f64| z >= env.surface_clearance && z <= env.rated_depth;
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
