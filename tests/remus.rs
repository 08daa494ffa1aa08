//! End-to-end: REMUS 100 torpedo AUVs in 3-D (docs/theory.md
//! §12): the bundled surveys, the depth change and the law-S fleet, what
//! `check` says of them, determinism over threads, point masses in 3-D, and
//! the messages for mistakes in the 3-D and REMUS tables.

mod common;
use common::{
    docs_state, json, max_error_after, series_on_one_and_two_threads, shoal, stderr, text,
};
use std::path::Path;

/// The end of the surveys' first leg (600 m at 1.5 m/s) (s).
const FIRST_LEG: f64 = 400.0;

fn run(scenario: &str, out: &Path) {
    let o = shoal(&[
        "run",
        scenario,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", text(&o));
}

/// The named columns of every follower row, as numbers.
fn columns(dir: &Path, names: &[&str]) -> Vec<(f64, Vec<f64>)> {
    let mut r = csv::Reader::from_path(dir.join("timeseries.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).expect(name);
    let (t, agent) = (col("t"), col("agent"));
    let idx: Vec<usize> = names.iter().map(|n| col(n)).collect();
    r.records()
        .map(|x| x.unwrap())
        .filter(|x| &x[agent] != "0")
        .map(|x| {
            let f = |k: usize| x[k].parse::<f64>().unwrap();
            (f(t), idx.iter().map(|&k| f(k)).collect())
        })
        .collect()
}

/// The largest follower depth error |ez| at or after `from` (s).
fn max_depth_error_after(dir: &Path, from: f64) -> f64 {
    columns(dir, &["ez"])
        .iter()
        .filter(|(t, _)| *t >= from)
        .map(|(_, v)| v[0].abs())
        .fold(0.0, f64::max)
}

/// Fins within ±15° and the propeller within 0..1525 rpm in every row,
/// commanded and actual.
fn assert_actuators_within_limits(dir: &Path) {
    let lim = 15f64.to_radians() + 1e-12;
    for names in [
        ["delta_r", "delta_s", "rpm"],
        ["delta_r_actual", "delta_s_actual", "rpm_actual"],
    ] {
        for (t, v) in columns(dir, &names) {
            assert!(
                v[0].abs() <= lim && v[1].abs() <= lim,
                "{names:?} {v:?} at {t}"
            );
            assert!(
                (0.0..=1525.0).contains(&v[2]),
                "{} {} at {t}",
                names[2],
                v[2]
            );
        }
    }
}

fn check_json(scenario: &str) -> serde_json::Value {
    let o = shoal(&["check", scenario, "--json"]);
    serde_json::from_slice(&o.stdout).unwrap_or_else(|_| panic!("{}", text(&o)))
}

#[test]
fn the_remus_survey_keeps_every_follower_within_five_metres_after_the_first_leg() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("survey");
    run("remus/survey", &out);
    let late = max_error_after(&out, FIRST_LEG);
    assert!(late <= 5.0, "{late} m after the first leg");
    // The figure README.md and docs/theory.md §12 give.
    docs_state(
        "README.md",
        &format!("at 22–30 m within {late:.1} m of their formation points"),
    );
    docs_state(
        "docs/theory.md",
        &format!("leader frame, 22–30 m, 1.5 m/s) {late:.1} m at most after the first leg"),
    );
    assert_actuators_within_limits(&out);
    // What docs/theory.md §12 says of its attitude and actuators: the
    // rudder at its 15° limit in the turns, a steady roll of about 0.35°
    // on the straight legs (the last 500 s fly straight).
    let body = columns(&out, &["phi", "delta_r_actual"]);
    let rudder = body.iter().map(|(_, v)| v[1].abs()).fold(0.0, f64::max);
    assert!(
        rudder > 15f64.to_radians() - 1e-6,
        "rudder at most {} deg",
        rudder.to_degrees()
    );
    for (t, v) in body.iter().filter(|(t, _)| *t > 2000.0) {
        assert!(
            (v[0].to_degrees() - 0.35).abs() < 0.05,
            "roll {} deg at t = {t}",
            v[0].to_degrees()
        );
    }
    docs_state(
        "docs/theory.md",
        "the rudder reaches its limit in the turns; the steady roll of about 0.35°",
    );
    // With exact sgn the sign term chatters through the vehicles' lag, in
    // depth as much as anywhere (docs/theory.md §12); the layer is why the
    // bundled REMUS scenarios use one.
    let layer = max_depth_error_after(&out, FIRST_LEG);
    let file = std::fs::read_to_string("scenarios/remus/survey.toml").unwrap();
    let exact = file.replace(
        "sign = \"boundary_layer\"\nepsilon = 1.0\n",
        "sign = \"exact\"\n",
    );
    assert_ne!(exact, file);
    std::fs::write(tmp.path().join("exact.toml"), exact).unwrap();
    let chatter = tmp.path().join("exact");
    let o = shoal(&[
        "run",
        tmp.path().join("exact.toml").to_str().unwrap(),
        "--out",
        chatter.to_str().unwrap(),
        "--quiet",
        "--no-plots",
    ]);
    // And the rudder swings back across half its range too often: a
    // chatter violation, exit 1.
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let v = &json(&chatter.join("summary.json"))["outcome"]["violations"];
    assert_eq!(v[0]["kind"], "chatter", "{v}");
    assert_eq!(v[0]["actuator"], "rudder", "{v}");
    let sgn = max_depth_error_after(&chatter, FIRST_LEG);
    assert!(sgn > 10.0 * layer, "exact sgn {sgn} m, layer {layer} m");
    docs_state(
        "docs/theory.md",
        &format!("chatters through the vehicles' lag ({sgn:.1} m in depth after the first leg of `remus/survey`, {layer:.2} m with ε = 1)"),
    );
    let s = json(&out.join("summary.json"));
    assert_eq!(s["diverged"], false);
    assert_eq!(s["vehicle"], "remus100");
    // The formation is stacked in depth: the time series has z columns and
    // the followers fly 22-30 m deep.
    for (t, v) in columns(&out, &["z"]) {
        assert!((21.0..=31.0).contains(&v[0]), "z = {} at {t}", v[0]);
    }
    // check: what applies, and what the theorems are about.
    let j = check_json("remus/survey");
    assert_eq!(j["all_hold"], true, "{j}");
    let note = j["vehicle_note"].as_str().unwrap();
    assert!(
        note.contains("guidance reference") && note.contains("not for the vehicle"),
        "{note}"
    );
    let names: Vec<&str> = j["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert!(names.contains(&"ZOH stable at h"), "{names:?}");
    assert!(!names.contains(&"feed-forward within thrust limits"));
}

#[test]
fn the_fleet_goes_through_a_ten_metre_depth_change_without_overshoot() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("dc");
    run("remus/depth-change", &out);
    // Overshoot: how far below its final depth a follower ever went, over
    // the whole run (the descent included).
    let rows = columns(&out, &["z", "ez"]);
    let t_end = rows.last().unwrap().0;
    let finals: Vec<f64> = rows
        .iter()
        .filter(|(t, _)| *t == t_end)
        .map(|(_, v)| v[0])
        .collect();
    // Rows are whole frames of the followers (the leader's left out).
    let n = finals.len();
    let over = rows
        .iter()
        .enumerate()
        .map(|(k, (_, v))| v[0] - finals[k % n])
        .fold(f64::MIN, f64::max);
    assert!(over < 1.0, "overshoot {over} m");
    // The figure docs/theory.md §12 gives.
    docs_state(
        "docs/theory.md",
        &format!("`remus/depth-change` {over:.3} m overshoot"),
    );
    // Every follower descended the full 10 m.
    for (_, v) in rows.iter().filter(|(t, _)| *t == t_end) {
        assert!(v[1].abs() < 0.05, "ends {} m off its depth", v[1]);
    }
    let first: Vec<f64> = rows.iter().take(5).map(|(_, v)| v[0]).collect();
    let last: Vec<f64> = rows.iter().rev().take(5).map(|(_, v)| v[0]).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!((mean(&last) - mean(&first) - 10.0).abs() < 0.1);
    assert!(max_error_after(&out, 60.0) <= 5.0);
    assert_actuators_within_limits(&out);
    assert_eq!(check_json("remus/depth-change")["all_hold"], true);
}

#[test]
fn twenty_remus_under_law_s_and_packet_loss_hold_the_block() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("fleet");
    run("remus/fleet-law-s", &out);
    let late = max_error_after(&out, FIRST_LEG);
    assert!(late <= 5.0, "{late} m after the first leg");
    docs_state(
        "docs/theory.md",
        &format!("20 % loss, earth frame) {late:.1} m"),
    );
    let s = json(&out.join("summary.json"));
    assert_eq!(s["n_followers"], 20);
    assert!(s["metrics"]["min_distance"].as_f64().unwrap() > 10.0);
    let c = &s["connectivity"];
    assert!(c["min_lambda_min"].as_f64().unwrap() > 0.0, "{c}");
    let lost = s["packets"]["lost"].as_f64().unwrap();
    let sent = s["packets"]["sent"].as_f64().unwrap();
    assert!((lost / sent - 0.2).abs() < 0.01, "loss {}", lost / sent);
    assert_actuators_within_limits(&out);
    // check fails exactly the rigorous sign-term bound (documented in the
    // scenario: sufficient, not necessary).
    let j = check_json("remus/fleet-law-s");
    let failing: Vec<&str> = j["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["verdict"] == "fails")
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(failing, ["beta > phi_a * max_i (M^-1 1)_i"], "{j}");
}

#[test]
fn a_remus_swarm_is_bit_identical_on_one_and_two_threads() {
    // 5000 vehicles: above the engine's parallel threshold.
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("swarm.toml");
    std::fs::write(
        &file,
        r#"
seed = 3
[time]
duration = 10.0
dt = 0.05
h = 1.0
record_interval = 5.0
[vehicle]
model = "remus100"
[vehicle.estimator]
kind = "dvl"
[environment.current]
kind = "double_gyre"
speed = 0.2
scale = 2000.0
epsilon = 0.1
period = 600.0
[followers]
layout = "grid"
n = 5000
spacing = 20.0
origin = [-1400.0, -700.0]
[graph]
kind = "knn"
k = 4
leader_nearest = 20
leader_weight = 0.04
weight = 0.005
[law]
kind = "B"
alpha = 10.0
beta = 0.05
gamma = 0.01
[leader]
kind = "constant_velocity"
velocity = [1.5, 0.0]
[leader.depth]
kind = "constant"
z = 25.0
# Ten samples of start-up: one swing back is 10 % of them.
[safety]
chatter = 1.0
"#,
    )
    .unwrap();
    let [one, two] = series_on_one_and_two_threads(&file, tmp.path());
    assert!(one == two, "time series differ between 1 and 2 threads");
    let csv = String::from_utf8(one).unwrap();
    assert!(csv.lines().next().unwrap().ends_with(concat!(
        ",ux,uy,uz,delta_r,delta_s,rpm,phi,theta,psi,u,v,w,p,q,r,",
        "delta_r_actual,delta_s_actual,rpm_actual,cx,cy,cx_est,cy_est"
    )));
}

#[test]
fn the_time_series_carries_the_attitude_a_depth_change_needs() {
    // remus/depth-change: the leader goes from 20 m to 30 m in 60 s heading
    // east (+x) at 1.5 m/s. The followers pitch nose down to follow
    // (theta < 0 in NED), keep their heading and barely roll.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("depth");
    run("remus/depth-change", &out);
    let rows = columns(&out, &["phi", "theta", "psi", "vz"]);
    let descending: Vec<&(f64, Vec<f64>)> = rows.iter().filter(|(_, v)| v[3] > 0.1).collect();
    assert!(!descending.is_empty(), "nobody descends");
    for (t, v) in &descending {
        assert!(
            v[1] < -0.02,
            "pitch {} at t = {t} while sinking at {} m/s",
            v[1],
            v[3]
        );
    }
    let late: Vec<&(f64, Vec<f64>)> = rows.iter().filter(|(t, _)| *t > 300.0).collect();
    assert!(!late.is_empty());
    for (t, v) in late {
        assert!(v[0].abs() < 0.05, "roll {} at t = {t}", v[0]);
        assert!(v[2].abs() < 0.1, "heading {} at t = {t} (east is 0)", v[2]);
    }
    // The body velocities: surging at about the leader's 1.5 m/s, little
    // sway or heave through the water, and in steady flight the fins'
    // actual angles are their commands (the fin servo has caught up).
    let body = columns(
        &out,
        &[
            "u",
            "v",
            "w",
            "q",
            "delta_s",
            "delta_s_actual",
            "rpm",
            "rpm_actual",
        ],
    );
    let steady: Vec<&(f64, Vec<f64>)> = body.iter().filter(|(t, _)| *t > 300.0).collect();
    for (t, v) in &steady {
        assert!((v[0] - 1.5).abs() < 0.2, "surge {} at t = {t}", v[0]);
        assert!(
            v[1].abs() < 0.05 && v[2].abs() < 0.1,
            "sway {} heave {} at t = {t}",
            v[1],
            v[2]
        );
        assert!(
            (v[4] - v[5]).abs() < 0.5f64.to_radians(),
            "stern plane {v:?} at t = {t}"
        );
    }
    // Pitching down into the descent and back up out of it.
    let q: Vec<f64> = body.iter().map(|(_, v)| v[3]).collect();
    assert!(
        q.iter().any(|&q| q < -0.005) && q.iter().any(|&q| q > 0.005),
        "pitch rate never moves"
    );
}

#[test]
fn point_masses_in_3d_track_a_depth_change_exactly() {
    // Double integrators under law B: the theorems hold for the vehicle
    // itself, so the error decays to nothing in all three coordinates.
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("pm3.toml");
    std::fs::write(
        &file,
        r#"
[time]
duration = 300.0
dt = 0.05
h = 0.2
[vehicle]
model = "double_integrator"
dims = 3
[followers]
positions = [[-5.0, 3.0, 12.0], [-8.0, -2.0], [-12.0, 0.0, 9.0]]
[formation]
offsets = [[-5.0, 5.0, -2.0], [-5.0, -5.0, 2.0], [-10.0, 0.0, 0.0]]
[graph]
kind = "ring"
weight = 0.2
leader_all = 0.5
[law]
kind = "B"
alpha = 2.0
beta = 0.1
gamma = 0.1
sign = "boundary_layer"
epsilon = 0.01
[leader]
kind = "constant_velocity"
velocity = [1.0, 0.5]
[leader.depth]
kind = "change"
start = 50.0
z0 = 10.0
z1 = 20.0
duration = 40.0
"#,
    )
    .unwrap();
    let out = tmp.path().join("pm3");
    let o = shoal(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    // The follower given [x, y] started at the leader's depth (10 m).
    let first = columns(&out, &["z"]);
    assert_eq!(first[1].1[0], 10.0);
    let late = max_error_after(&out, 250.0);
    assert!(late < 1e-3, "{late} m");
    let header = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert!(header.starts_with("t,agent,x,y,z,vx,vy,vz,ex,ey,ez,evx,evy,evz,ux,uy,uz\n"));
    assert!(out.join("depth.png").exists());
    assert!(
        !out.join("forces.png").exists(),
        "point masses have no forces"
    );
}

/// Writes `body` to a scenario file and runs `check` on it: the message.
fn mistake(body: &str) -> (i32, String) {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("bad.toml");
    std::fs::write(&file, body).unwrap();
    let o = shoal(&["check", file.to_str().unwrap()]);
    (o.status.code().unwrap_or(-1), stderr(&o))
}

const GOOD: &str = r#"[time]
duration = 100.0
dt = 0.05
h = 1.0
[followers]
positions = [[-10.0, 0.0, 20.0]]
[graph]
kind = "path"
leader_all = 0.04
[law]
kind = "B"
alpha = 10.0
beta = 0.05
gamma = 0.01
[leader]
kind = "constant_velocity"
velocity = [1.5, 0.0]
"#;

#[test]
fn mistakes_in_the_3d_and_remus_tables_name_their_file_line_and_field() {
    let remus = "[vehicle]\nmodel = \"remus100\"\n";
    let depth = "[leader.depth]\nkind = \"constant\"\nz = 20.0\n";
    for (extra, field, says) in [
        (
            format!("{remus}[vehicle.guidance]\nu_mn = 0.5\n{depth}"),
            "u_mn",
            "unknown field",
        ),
        (
            format!("{remus}[vehicle.guidance]\nu_min = 3.0\n{depth}"),
            "vehicle.guidance.u_min",
            "below vehicle.guidance.u_max",
        ),
        (
            format!("{remus}[vehicle.autopilot]\nheading_wn = -1.0\n{depth}"),
            "vehicle.autopilot.heading_wn",
            "> 0",
        ),
        (
            format!("{remus}[vehicle.params]\nlenght = 1.6\n{depth}"),
            "vehicle.params",
            "lenght",
        ),
        (
            format!("{remus}[leader.depth]\nkind = \"dive\"\nz = 20.0\n"),
            "leader.depth.kind",
            "not one of: constant, ramp, change",
        ),
        (
            format!("{remus}[leader.depth]\nkind = \"change\"\nz0 = 20.0\nz1 = 30.0\n"),
            "leader.depth.duration",
            "required by depth kind `change`",
        ),
        (
            format!("{remus}[leader.depth]\nkind = \"constant\"\nz = 20.0\nrate = 0.1\n"),
            "leader.depth.rate",
            "not a field of depth kind `constant`",
        ),
        (
            format!(
                "{remus}[leader.depth]\nkind = \"change\"\nz0 = 20.0\nz1 = 30.0\nduration = 0.0\n"
            ),
            "leader.depth.duration",
            "must be > 0",
        ),
        (
            "[vehicle]\nmodel = \"double_integrator\"\ndims = 4\n".to_string(),
            "vehicle.dims",
            "must be 2 (x, y) or 3 (x, y, z)",
        ),
    ] {
        let (code, msg) = mistake(&format!("{GOOD}{extra}"));
        assert_eq!(code, 2, "{extra}: {msg}");
        assert!(msg.contains("bad.toml:"), "{extra}: {msg}");
        assert!(msg.contains(field) && msg.contains(says), "{extra}: {msg}");
    }
    // A z offset for a planar vehicle.
    let (code, msg) = mistake(&format!(
        "{}[formation]\noffsets = [[-5.0, 0.0, 2.0]]\n",
        GOOD.replace("[[-10.0, 0.0, 20.0]]", "[[-10.0, 0.0]]")
    ));
    assert_eq!(code, 2, "{msg}");
    assert!(
        msg.contains("formation.offsets.0") && msg.contains("needs a vehicle in 3-D"),
        "{msg}"
    );
}

/// The depth envelope at load (docs/scenarios.md, `[vehicle.envelope]`): a
/// REMUS 100 asked to fly above the sea, below its 100 m rating, or through
/// the surface because of an offset is refused with the field that puts it
/// there; `[vehicle.envelope]` moves the limits.
#[test]
fn a_remus_outside_its_depth_envelope_is_refused_naming_the_field() {
    let remus = "[vehicle]\nmodel = \"remus100\"\n";
    let at = |z: &str| format!("[leader.depth]\nkind = \"constant\"\nz = {z}\n");
    for (extra, field, says) in [
        (
            format!("{remus}{}", at("-10.0")),
            "leader.depth.z",
            "depth -10 m",
        ),
        (
            format!("{remus}{}", at("5000.0")),
            "leader.depth.z",
            "100 m (its rated depth)",
        ),
        (
            format!(
                "{remus}[leader.depth]\nkind = \"change\"\nz0 = 20.0\nz1 = 120.0\nduration = 50.0\n"
            ),
            "leader.depth.z1",
            "depth 120 m at t = 100 s",
        ),
        (
            format!(
                "{remus}{}[formation]\nframe = \"leader\"\noffsets = [[-10.0, 0.0, -19.5]]\n",
                at("20.0")
            ),
            "formation.offsets",
            "follower 1's formation point is at depth 0.5 m",
        ),
        (
            format!(
                "{remus}[vehicle.envelope]\nsurface_clearance = 30.0\n{}",
                at("20.0")
            ),
            "followers.positions",
            "follower 1 starts at depth 20 m",
        ),
        (
            format!(
                "{remus}[vehicle.envelope]\nrated_depth = 0.5\n{}",
                at("20.0")
            ),
            "vehicle.envelope.surface_clearance",
            "shallower than the rated depth",
        ),
    ] {
        let (code, msg) = mistake(&format!("{GOOD}{extra}"));
        assert_eq!(code, 2, "{extra}: {msg}");
        assert!(msg.contains("bad.toml:"), "{extra}: {msg}");
        assert!(msg.contains(field) && msg.contains(says), "{extra}: {msg}");
    }
    // Inside, and a raised rating admits a deeper survey.
    let (code, msg) = mistake(&format!("{GOOD}{remus}{}", at("20.0")));
    assert!(code == 0 || code == 1, "{msg}");
    let deep = format!(
        "{GOOD}{remus}[vehicle.envelope]\nrated_depth = 300.0\n{}",
        at("150.0")
    )
    .replace("[[-10.0, 0.0, 20.0]]", "[[-10.0, 0.0, 150.0]]");
    let (code, msg) = mistake(&deep);
    assert!(code == 0 || code == 1, "{msg}");
}
