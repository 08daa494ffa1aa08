//! What decides success beyond the theorems (docs/theory.md §10), as far
//! as the runner computes it: it needs the vessel models and the scenario,
//! which no law sees. Actuator feasibility of the formation, an unknown
//! current against β, and the estimates that say a run will not settle.
//! The sign term's own sampled-data figures (sign band, ZOH inside the
//! boundary layer) live beside each law, in shoal-consensus.

use crate::scenario::Scenario;
use crate::vehicles::{Flight, Knowledge};
use shoal_consensus::{num, Condition, Report};
use shoal_sim::feasibility::{Feasibility, AXES};

/// A gain of the scenario's law by name (`"alpha"`, `"beta"`).
fn gain(sc: &Scenario, name: &str) -> Option<f64> {
    sc.law
        .gains()
        .iter()
        .find(|(n, _)| *n == name)
        .map(|&(_, v)| v)
}

/// Why the run is not expected to settle, from estimates: the sampled sign
/// band or the boundary layer's residual above the settling band, or the
/// linear part's slowest mode (at `λ_min`, without the sign term's help)
/// still above the band at the end.
pub(super) fn settle_warnings(
    sc: &Scenario,
    r: &Report,
    eta: &[Vec<f64>],
    vel: &[Vec<f64>],
) -> Vec<String> {
    let band = sc.config.settle_band;
    let second = sc.law.order() == shoal_consensus::Order::Second;
    // The largest initial planar error; for second-order laws a velocity
    // error adds the slow mode's swing `|ṽ|/√λ_min` (its frequency is
    // about √λ_min when lightly damped).
    let swing = if second && r.lambda_min > 0.0 {
        1.0 / r.lambda_min.sqrt()
    } else {
        0.0
    };
    let e0 = (0..sc.n())
        .map(|i| eta[0][i].hypot(eta[1][i]) + swing * vel[0][i].hypot(vel[1][i]))
        .fold(0.0, f64::max);
    let mut out = Vec::new();
    if let Some(b) = &r.sign_band {
        if b.metres > band {
            out.push(format!(
                "the sampled sign band ({} m) is wider than the settling band ({band} m)",
                shoal_consensus::num_to(b.metres, 3)
            ));
        }
    }
    if let Some(b) = r.layer_band {
        if b > band {
            out.push(format!(
                "inside the boundary layer the linear law holds the leader's motion with a residual error of about {} m, wider than the settling band ({band} m)",
                shoal_consensus::num_to(b, 3)
            ));
        }
    }
    let alpha = gain(sc, "alpha");
    let rate = match (alpha, sc.law.order()) {
        (Some(a), shoal_consensus::Order::Second) if a > 0.0 => {
            shoal_graph::algebra::slowest_rate_second_order(r.lambda_min, a)
        }
        (Some(a), shoal_consensus::Order::First) if a > 0.0 => a * r.lambda_min,
        _ => 0.0,
    };
    if rate > 0.0 && e0 > band {
        let t = (e0 / band).ln() / rate;
        if t > sc.config.duration {
            out.push(format!(
                "the linear part's slowest mode (decay rate {} 1/s at lambda_min) takes about {t:.0} s to bring the initial error ({e0:.3} m, velocity errors counted as the swing they start) into the band, beyond the run's {} s; the sign term may help",
                num(rate),
                sc.config.duration
            ));
        }
    }
    out
}

/// Why a guided vehicle's formation is not expected to hold in a current
/// its guidance does not know (docs/theory.md §12, "An unknown current,
/// before running"): on each horizontal axis, the rate at which the
/// guidance can turn the velocity over ground against the current's
/// unknown part ([`GuidanceLimits::authority_against`]) against the
/// largest acceleration the formation points ask along that axis. Only
/// for second-order laws: their acceleration goes through the reference
/// model and its anti-windup; a first-order law's command is the desired
/// velocity itself. The references are sampled every second (more coarsely
/// beyond 4·10⁶ follower-samples), the current at each formation point.
///
/// [`GuidanceLimits::authority_against`]: shoal_hydro::guidance::GuidanceLimits::authority_against
pub(super) fn hold_warnings(sc: &Scenario) -> Vec<String> {
    use shoal_hydro::CurrentField;
    let (Some(limits), Some(known)) = (sc.vehicle.guidance(), sc.vehicle.knowledge()) else {
        return Vec::new();
    };
    let second = sc.law.order() == shoal_consensus::Order::Second;
    if !second || known.estimator.is_some() || sc.config.current.is_still() {
        return Vec::new();
    }
    let traj = sc.leader.boxed();
    let n = sc.n();
    let steps = (sc.config.duration.ceil() as usize)
        .min(shoal_sim::feasibility::MAX_EVALUATIONS / n.max(1))
        .max(1);
    let spacing = sc.config.duration / steps as f64;
    // Per axis: the largest unknown current, and the largest acceleration
    // of a formation point with its follower and time.
    let mut current = [0.0f64; 2];
    let mut need = [(0.0f64, 0usize, 0.0f64); 2];
    for k in 0..=steps {
        let t = spacing * k as f64;
        let l = traj.state(t);
        let at = sc.formation.at(&l);
        for i in 0..n {
            let o = at.offset(i);
            let z = l.depth[0] + o.dz;
            let c = sc
                .config
                .current
                .velocity(l.pos[0] + o.d[0], l.pos[1] + o.d[1], z, t);
            for ax in 0..2 {
                current[ax] = current[ax].max((c[ax] - known.fixed[ax]).abs());
                let a = (l.acc[ax] + o.d_ddot[ax]).abs();
                if a > need[ax].0 {
                    need[ax] = (a, i, t);
                }
            }
        }
    }
    let mut out = Vec::new();
    for ax in 0..2 {
        let authority = limits.authority_against(current[ax]);
        let (a, i, t) = need[ax];
        if authority < a {
            out.push(format!(
                "the guidance does not know the current, {} m/s of it along {}: its reference stays within vehicle.guidance.lead_max = {} m/s of the velocity over ground, so it can turn a vehicle against the current at about ({} - {}) m/s / {} s = {} m/s^2, below the {} m/s^2 the formation asks along {} (follower {}, t = {t:.0} s); the followers will be carried off at the turns (an estimate; estimate the current on board: [vehicle.estimator] kind = \"dvl\")",
                num(current[ax]),
                ["x", "y"][ax],
                limits.lead_max,
                limits.lead_max,
                num(current[ax]),
                shoal_hydro::autopilot::SpeedLoop::TIME_CONSTANT,
                num(authority),
                num(a),
                ["x", "y"][ax],
                i + 1,
            ));
        }
    }
    out
}

/// The vehicles' own (plant) model flying the formation with no error
/// (models with forces; `None` for the others).
pub(super) fn feasibility(
    sc: &Scenario,
    traj: &dyn shoal_consensus::Trajectory,
) -> Option<Feasibility> {
    sc.vehicle.feasibility(&Flight {
        leader: traj,
        formation: &sc.formation,
        n: sc.n(),
        duration: sc.config.duration,
        current: &sc.config.current,
        depth: sc.config.depth,
        beta: gain(sc, "beta").unwrap_or(0.0),
    })
}

/// An unknown current against the sign term's authority β (docs/theory.md §10): for
/// second-order laws the disturbance acceleration it causes along the
/// references (an estimate), for first-order laws its speed (the command is
/// a velocity). None when the controller knows the current.
pub(super) fn current_condition(sc: &Scenario, f: &Feasibility) -> Option<Condition> {
    if f.unknown_current == 0.0 {
        return None;
    }
    let beta = gain(sc, "beta").unwrap_or(0.0);
    let (what, value, unit) = match sc.law.order() {
        shoal_consensus::Order::Second => (
            "disturbance acceleration (estimate)",
            f.current_disturbance,
            "m/s^2",
        ),
        shoal_consensus::Order::First => ("unknown current speed", f.unknown_current, "m/s"),
    };
    let mut c = Condition::new(
        "beta > unknown current's disturbance",
        beta > value,
        format!(
            "beta = {}, {what} = {} {unit} (unknown current {} m/s)",
            shoal_consensus::short(beta),
            num(value),
            num(f.unknown_current)
        ),
    );
    // The comparison assumes the sign term delivers its amplitude: where
    // the feed-forward's peak and the amplitude exceed a thrust limit, it
    // does not, and whether the disturbance is rejected is the run's to say.
    if let Some(&k) = f.sign_saturates().first() {
        if c.holds {
            let p = f.with_sign[k];
            c.holds = false;
            c.undecided = true;
            c.detail.push_str(&format!(
                "; undecided: the {} feed-forward and the sign term's amplitude need {:.0} > limit {} (follower {}, t = {:.1} s), so the sign term cannot deliver beta there: the run decides",
                AXES[k],
                p.tau,
                f.limits[k],
                p.follower + 1,
                p.t,
            ));
        }
    }
    Some(c)
}

/// What `check` says of the current (docs/theory.md §10): its largest speed along the
/// references against the leader's, and what the controllers know of it;
/// and, when some of it is unknown, the warning that the disturbance
/// estimate is not a promise (the sign term rejects the disturbance only
/// with the thrust the feed-forward leaves: an INFANTE survey whose estimate
/// is half of β still fails in an unknown 0.3 m/s tide, its sway thruster
/// pinned at the limit).
pub(super) fn current_report(sc: &Scenario, f: &Feasibility) -> (Option<String>, Option<String>) {
    if sc.config.current.is_still() {
        return (None, None);
    }
    let known = match sc.vehicle.knowledge() {
        Some(Knowledge {
            estimator: Some(e), ..
        }) => format!(
            "estimated on board (DVL, time constant {} s)",
            num(e.time_constant())
        ),
        Some(k) if k.fixed != [0.0, 0.0] => {
            let c = k.fixed;
            format!("a fixed estimate [{}, {}] m/s", num(c[0]), num(c[1]))
        }
        _ => "unknown to the controllers".to_string(),
    };
    let line = format!(
        "up to {} m/s along the references (the leader flies at up to {} m/s); {known}",
        num(f.current_speed),
        num(f.leader_speed)
    );
    let warning = (f.unknown_current > 0.0).then(|| {
        let margins = f.margins();
        format!(
            "the controllers do not know up to {} m/s of the current; the disturbance estimate ({} m/s^2 against beta = {}) does not count the thrust the sign term needs to reject it, which is what the feed-forward leaves (surge {:.0} %, sway {:.0} %, yaw {:.0} %): run it, or estimate the current on board ([vehicle.estimator] kind = \"dvl\")",
            num(f.unknown_current),
            num(f.current_disturbance),
            num(gain(sc, "beta").unwrap_or(0.0)),
            100.0 * margins[0],
            100.0 * margins[1],
            100.0 * margins[2],
        )
    });
    (Some(line), warning)
}

/// A guided vehicle's current report (no thrust feasibility: its guidance
/// asks for speed, course and depth, never for forces): the current's
/// largest speed, what the guidance knows of it, and the warning when some
/// of it is unknown.
pub(super) fn guided_current_report(sc: &Scenario) -> (Option<String>, Option<String>) {
    let Some(Knowledge {
        fixed: current_estimate,
        estimator,
    }) = sc.vehicle.knowledge().filter(|_| sc.vehicle.guided())
    else {
        return (None, None);
    };
    if sc.config.current.is_still() {
        return (None, None);
    }
    use shoal_hydro::CurrentField;
    let speed = sc.config.current.max_speed();
    // The leader's largest speed, sampled every second.
    let traj = sc.leader.boxed();
    let lead = (0..=sc.config.duration.ceil() as usize)
        .map(|k| {
            let v = traj.state(k as f64).vel;
            v[0].hypot(v[1])
        })
        .fold(0.0, f64::max);
    let known = match estimator {
        Some(e) => format!(
            "estimated on board (DVL, time constant {} s) and subtracted by the guidance",
            num(e.time_constant())
        ),
        None if current_estimate != [0.0, 0.0] => format!(
            "a fixed estimate [{}, {}] m/s subtracted by the guidance",
            num(current_estimate[0]),
            num(current_estimate[1])
        ),
        None => "unknown to the guidance".to_string(),
    };
    let line = format!("up to {speed} m/s; {known}");
    let warning = estimator.is_none().then(|| {
        format!(
            "the guidance does not know the current (up to {speed} m/s, {:.0} % of the leader's {lead:.2} m/s): only the formation's position feedback rejects it, through autopilots slower than the drift; run it, or estimate it on board ([vehicle.estimator] kind = \"dvl\")",
            100.0 * speed / lead.max(f64::MIN_POSITIVE),
        )
    });
    (Some(line), warning)
}

pub(super) fn feasibility_condition(f: &Feasibility) -> Condition {
    let over = f.exceeded();
    let detail = match over.first() {
        Some(&k) => {
            let p = f.peaks[k];
            format!(
                "{} needs {:.1} > limit {} at t = {:.1} s (follower {}): no feedback can track",
                AXES[k],
                p.tau,
                f.limits[k],
                p.t,
                p.follower + 1
            )
        }
        None => {
            let m = f.margins();
            format!(
                "margin left for feedback: surge {:.0} %, sway {:.0} %, yaw {:.0} %",
                100.0 * m[0],
                100.0 * m[1],
                100.0 * m[2]
            )
        }
    };
    Condition::new("feed-forward within thrust limits", over.is_empty(), detail)
}
