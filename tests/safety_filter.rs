//! End-to-end: the safety filter from a scenario file (`[safety] filter`,
//! docs/theory.md §14): four double integrators swapping across a circle
//! pass within centimetres of each other without it and keep the safety
//! distance with it, reaching their goals; its settings are checked at
//! load.

mod common;
use common::{docs_state, json, shoal, text};
use serde_json::Value;
use std::path::Path;

/// Four double integrators on a 15 m circle (angles slightly jittered, so
/// that nobody meets exactly at the centre), each sent to the antipode of
/// its start; law B on a complete graph, the leader at rest at the centre.
/// `safety` is the `[safety]` table's body.
fn swap(safety: &str) -> String {
    let jitter = [0.013, -0.02, 0.031, 0.013];
    let mut starts = Vec::new();
    let mut goals = Vec::new();
    for (k, j) in jitter.iter().enumerate() {
        let th = std::f64::consts::TAU * k as f64 / 4.0 + j;
        let (x, y) = (15.0 * th.cos(), 15.0 * th.sin());
        starts.push(format!("[{x:.6}, {y:.6}]"));
        goals.push(format!("[{:.6}, {:.6}]", -x, -y));
    }
    format!(
        r#"description = "Four double integrators swap across a 15 m circle"

[time]
duration = 80.0
dt = 0.02
h = 0.1

[followers]
positions = [{}]

[formation]
frame = "earth"
offsets = [{}]

[graph]
kind = "complete"
weight = 0.05
leader = [0.5, 0.5, 0.5, 0.5]

[law]
kind = "B"
alpha = 2.0
beta = 0.05
gamma = 0.3
sign = "boundary_layer"
epsilon = 1.0

[leader]
kind = "constant_velocity"
start = [0.0, 0.0]
velocity = [0.0, 0.0]

[safety]
{safety}
"#,
        starts.join(", "),
        goals.join(", ")
    )
}

fn run(dir: &Path, name: &str, safety: &str) -> (Option<i32>, Value, String) {
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, swap(safety)).unwrap();
    let out = dir.join(name);
    let o = shoal(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
    ]);
    (o.status.code(), json(&out.join("summary.json")), text(&o))
}

#[test]
fn a_swap_collides_without_the_filter_and_keeps_its_distance_with_it() {
    let tmp = tempfile::tempdir().unwrap();
    let (code, plain, _) = run(tmp.path(), "plain", "distance = 2.0");
    assert_eq!(code, Some(1), "{plain}");
    assert_eq!(plain["outcome"]["status"], "violated");
    let closest = plain["safety"]["min_separation"]["distance"]
        .as_f64()
        .unwrap();
    assert!(closest < 0.5, "{closest}");
    assert!(plain.get("filter").is_none(), "no filter, no figures");

    let (code, kept, said) = run(
        tmp.path(),
        "kept",
        "distance = 2.0\nfilter = true\nlimit = 1.0\nrate = 1.0",
    );
    assert_eq!(code, Some(0), "{said}");
    assert_eq!(
        kept["outcome"]["status"], "completed",
        "{}",
        kept["outcome"]
    );
    let least = kept["safety"]["min_separation"]["distance"]
        .as_f64()
        .unwrap();
    // The documented sampled-data margin: d_s - 2 limit h^2 between
    // samples; at the samples the filter keeps d_s itself.
    assert!(least >= 2.0, "{least}");
    let f = &kept["filter"];
    assert_eq!(f["kind"], "barrier");
    assert_eq!(f["braking"], 0.25, "{f}");
    assert!((f["margin"].as_f64().unwrap() - 0.01).abs() < 1e-15, "{f}");
    assert_eq!(f["infeasible"], 0, "{f}");
    let changed = f["changed_fraction"].as_f64().unwrap();
    assert!(changed > 0.0 && changed < 1.0, "{f}");
    // Every follower reaches its antipode: no deadlock.
    assert_eq!(f["stopped_short"], serde_json::json!([]), "{f}");
    assert!(kept["metrics"]["final_error"].as_f64().unwrap() < 0.5);
    assert!(
        said.contains("filter     barrier at 2 m: changed"),
        "{said}"
    );
}

#[test]
fn the_filter_is_deterministic_across_thread_counts() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("swap.toml");
    std::fs::write(&file, swap("distance = 2.0\nfilter = true\nlimit = 1.0")).unwrap();
    let [one, two] = common::series_on_one_and_two_threads(&file, tmp.path());
    assert_eq!(one, two);
}

#[test]
fn bad_filter_settings_name_their_field() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, safety, field, why) in [
        (
            "no-distance",
            "filter = true\nlimit = 1.0",
            "safety.filter",
            "needs a safety distance",
        ),
        (
            "no-limit",
            "distance = 2.0\nfilter = true",
            "safety.limit",
            "acceleration-command law",
        ),
        (
            "fast",
            "distance = 2.0\nfilter = true\nlimit = 1.0\nrate = 20.0",
            "safety.rate",
            "at most 10",
        ),
        (
            "negative",
            "distance = 2.0\nfilter = true\nlimit = -1.0",
            "safety.limit",
            "> 0",
        ),
        (
            "off",
            "distance = 2.0\nrate = 1.0",
            "safety.rate",
            "add `filter = true`",
        ),
        (
            "crowd",
            "distance = 2.0\nfilter = true\nlimit = 1.0\ncrowd = \"left_hand\"",
            "safety.crowd",
            "`left_hand` is not one of: none, right_hand",
        ),
        (
            "crowd-off",
            "distance = 2.0\ncrowd = \"right_hand\"",
            "safety.crowd",
            "add `filter = true`",
        ),
        (
            "typo",
            "distance = 2.0\nfilter = true\nlimt = 1.0",
            "limt",
            "unknown field",
        ),
    ] {
        let file = tmp.path().join(format!("{name}.toml"));
        std::fs::write(&file, swap(safety)).unwrap();
        let o = shoal(&["check", file.to_str().unwrap()]);
        let err = text(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(&format!("{name}.toml:")), "{name}: {err}");
        assert!(err.contains(field) && err.contains(why), "{name}: {err}");
    }
    // On a vessel it needs the acceleration it may count on; on REMUS 100
    // (flown through guidance) it is not built, said so.
    let o = shoal(&[
        "check",
        "infante/survey-law-b",
        "--set",
        "safety.filter=true",
    ]);
    let err = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("safety.limit"), "{err}");
    // On REMUS 100 the braking must be what the guidance passes, and the
    // law a second-order one.
    for (set, field, why) in [(
        vec!["safety.filter=true", "safety.limit=0.5"],
        "safety.limit",
        "vehicle.guidance.a_max = 0.1",
    )] {
        let mut args = vec!["check", "remus/survey"];
        for s in &set {
            args.extend(["--set", s]);
        }
        let o = shoal(&args);
        let err = text(&o);
        assert_eq!(o.status.code(), Some(2), "{set:?}: {err}");
        assert!(err.contains(field) && err.contains(why), "{set:?}: {err}");
    }
    let first = std::fs::read_to_string("scenarios/remus/crossing-law-b.toml")
        .unwrap()
        .replace("kind = \"B\"", "kind = \"F\"")
        .replace("gamma = 0.01\n", "");
    let file = tmp.path().join("remus-law-f.toml");
    std::fs::write(&file, first).unwrap();
    let o = shoal(&["check", file.to_str().unwrap()]);
    let err = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("remus-law-f.toml:")
            && err.contains("safety.filter")
            && err.contains("needs a second-order law"),
        "{err}"
    );
}

/// Runs bundled scenario `name` with overrides `set` into `dir/tag`: exit
/// code, summary.json, terminal text.
fn bundled(dir: &Path, name: &str, tag: &str, set: &[&str]) -> (Option<i32>, Value, String) {
    let out = dir.join(tag);
    let mut args = vec!["run", name, "--out", out.to_str().unwrap(), "--no-plots"];
    for s in set {
        args.extend(["--set", s]);
    }
    let o = shoal(&args);
    (o.status.code(), json(&out.join("summary.json")), text(&o))
}

/// The least separation a summary reports (m).
fn least(s: &Value) -> f64 {
    s["safety"]["min_separation"]["distance"].as_f64().unwrap()
}

/// `swarm/circle-swap` as shipped (filter and right-hand rule), without
/// the filter, and with the filter but no crowd rule; the figures
/// docs/theory.md §14 and the scenario's file quote.
#[test]
fn the_circle_swap_keeps_its_distance_with_the_filter_and_the_right_hand_rule() {
    let tmp = tempfile::tempdir().unwrap();
    let go = |tag: &str, set: &[&str]| bundled(tmp.path(), "swarm/circle-swap", tag, set);

    let (code, kept, said) = go("kept", &[]);
    assert_eq!(code, Some(0), "{said}");
    assert_eq!(kept["outcome"]["status"], "completed");
    let f = &kept["filter"];
    assert_eq!(f["crowd"], "right_hand", "{f}");
    assert_eq!(f["infeasible"], 0, "{f}");
    assert_eq!(f["stopped_short"], serde_json::json!([]), "{f}");
    assert!(least(&kept) >= 2.0, "{}", least(&kept));
    let settled = kept["metrics"]["settling_time"].as_f64().unwrap();
    assert!(kept["metrics"]["final_error"].as_f64().unwrap() < 0.5);
    assert!(said.contains("barrier at 2 m, right-hand rule"), "{said}");

    let (code, plain, said) = go("plain", &["safety.filter=false"]);
    assert_eq!(code, Some(1), "{said}");
    assert_eq!(plain["outcome"]["violations"][0]["kind"], "separation");
    assert!(least(&plain) < 0.1, "{}", least(&plain));
    let plain_settled = plain["metrics"]["settling_time"].as_f64().unwrap();
    // Its file says the law's commands stay near the filter's limit even
    // without the filter: the same authority with and without it.
    let mut r = csv::Reader::from_path(tmp.path().join("plain/timeseries.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (agent, ux, uy) = (col("agent"), col("ux"), col("uy"));
    let peak = r
        .records()
        .map(|x| x.unwrap())
        .filter(|x| &x[agent] != "0")
        .map(|x| {
            x[ux]
                .parse::<f64>()
                .unwrap()
                .abs()
                .max(x[uy].parse::<f64>().unwrap().abs())
        })
        .fold(0.0, f64::max);
    docs_state(
        "scenarios/swarm/circle-swap.toml",
        &format!("(at most {peak:.1} m/s² without the filter)"),
    );

    let (code, jammed, said) = go("jammed", &["safety.crowd=none"]);
    assert_eq!(code, Some(1), "{said}");
    let f = &jammed["filter"];
    assert!(f["infeasible"].as_u64().unwrap() > 1000, "{f}");
    assert_eq!(f["stopped_short"].as_array().unwrap().len(), 20, "{f}");
    assert!(least(&jammed) < 2.0, "{}", least(&jammed));
    assert!(
        said.contains("try [safety] crowd = \"right_hand\""),
        "{said}"
    );

    for page in ["docs/theory.md", "scenarios/swarm/circle-swap.toml"] {
        docs_state(page, &format!("keep {:.3} m", least(&kept)));
    }
    docs_state(
        "docs/theory.md",
        &format!(
            "settle by {settled:.1} s (without the filter {plain_settled:.1} s, passing {:.3} m apart)",
            least(&plain)
        ),
    );
    docs_state(
        "docs/theory.md",
        &format!(
            "{} infeasible samples, {:.3} m, and all twenty stop short",
            f["infeasible"],
            least(&jammed)
        ),
    );
}

/// `infante/crossing-law-b`: five INFANTE swap sides on the move; the
/// filter acts on their desired accelerations. As shipped, without the
/// filter, without the crowd rule; the figures its file and
/// docs/theory.md §14 quote.
#[test]
fn infante_crossing_keeps_its_distance_with_the_filter() {
    let tmp = tempfile::tempdir().unwrap();
    let go = |tag: &str, set: &[&str]| bundled(tmp.path(), "infante/crossing-law-b", tag, set);
    let file = "scenarios/infante/crossing-law-b.toml";

    let (code, kept, said) = go("kept", &[]);
    assert_eq!(code, Some(0), "{said}");
    assert_eq!(
        kept["outcome"]["status"], "completed",
        "{}",
        kept["outcome"]
    );
    assert_eq!(kept["filter"]["infeasible"], 0, "{}", kept["filter"]);
    // 1.5 hull lengths of 4.215 m, as the summary rounds it.
    assert_eq!(kept["safety"]["distance"], 6.323, "{}", kept["safety"]);
    assert!(least(&kept) > 2.0 * 6.323 * 0.9, "{}", least(&kept));
    let settled = kept["metrics"]["settling_time"].as_f64().unwrap();
    // The thrusters do not chatter under the filter.
    let worst = kept["actuators"]["tau_v"]["worst"]["fraction"]
        .as_f64()
        .unwrap();
    assert!(worst < 0.05, "{}", kept["actuators"]);

    let (code, plain, said) = go("plain", &["safety.filter=false"]);
    assert_eq!(code, Some(1), "{said}");
    assert_eq!(plain["outcome"]["violations"][0]["kind"], "separation");
    assert!(least(&plain) < 0.5, "{}", least(&plain));

    let (code, plainer, said) = go("no-rule", &["safety.crowd=none"]);
    assert_eq!(code, Some(0), "{said}");
    let f = &plainer["filter"];
    assert!(f["infeasible"].as_u64().unwrap() > 0, "{f}");
    let squeezed = least(&plainer);
    assert!((6.323..least(&kept)).contains(&squeezed), "{squeezed}");
    let later = plainer["metrics"]["settling_time"].as_f64().unwrap();
    assert!(later > settled, "{later} vs {settled}");

    // The filter sees only linked pairs: on a ring, 2 and 4 are not.
    let (_, ring, _) = go(
        "ring",
        &[
            "graph.kind=\"ring\"",
            "graph.weight=0.02",
            "safety.crowd=none",
        ],
    );
    let pair = &ring["safety"]["min_separation"]["agents"];
    assert_eq!(pair, &serde_json::json!([2, 4]), "{}", ring["safety"]);
    docs_state(
        "docs/theory.md",
        &format!(
            "followers 2 and 4, not linked, passed {:.3} m apart",
            least(&ring)
        ),
    );
    // `check` says so before the run: on the ring, not on the shipped
    // complete graph.
    let mut args = vec!["check", "infante/crossing-law-b"];
    for a in ["graph.kind=\"ring\"", "graph.weight=0.02"] {
        args.extend(["--set", a]);
    }
    let said = text(&shoal(&args));
    assert!(
        said.contains("warning   the safety filter keeps apart only followers that hear each other: 5 of 10 pairs are not linked both ways on this graph (the first: followers 1 and 3)"),
        "{said}"
    );
    args.push("--json");
    let o = shoal(&args);
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        j["filter_warning"].as_str().unwrap().contains("5 of 10"),
        "{j}"
    );
    let said = text(&shoal(&["check", "infante/crossing-law-b"]));
    assert!(!said.contains("hear each other"), "{said}");

    for page in [file, "docs/theory.md"] {
        docs_state(
            page,
            &format!(
                "keep {:.3} m against the 6.323 m safety distance",
                least(&kept)
            ),
        );
        docs_state(page, &format!("settle by {settled:.1} s"));
        docs_state(
            page,
            &format!(
                "keep {squeezed:.3} m, just, through {} infeasible samples",
                f["infeasible"]
            ),
        );
    }
    docs_state(
        file,
        &format!(
            "followers {} and {} meet ({:.3} m, exit 1)",
            plain["safety"]["min_separation"]["agents"][0],
            plain["safety"]["min_separation"]["agents"][1],
            least(&plain)
        ),
    );
}

/// `remus/crossing-law-b`: five REMUS 100 swap sides at 1.5 m/s; the
/// filter steers the guidance's acceleration without slowing below u_min.
/// As shipped, without the filter, without the crowd rule, and started
/// ahead of their points (they must slow and weave: not covered); the
/// figures its file quotes.
#[test]
fn remus_crossing_keeps_its_distance_by_turning() {
    let tmp = tempfile::tempdir().unwrap();
    let go = |tag: &str, set: &[&str]| bundled(tmp.path(), "remus/crossing-law-b", tag, set);
    let file = "scenarios/remus/crossing-law-b.toml";

    let (code, kept, said) = go("kept", &[]);
    assert_eq!(code, Some(0), "{said}");
    assert_eq!(
        kept["outcome"]["status"], "completed",
        "{}",
        kept["outcome"]
    );
    assert_eq!(kept["safety"]["distance"], 2.4, "{}", kept["safety"]);
    assert!(least(&kept) > 2.0 * 2.4, "{}", least(&kept));
    assert!(kept["metrics"]["settling_time"].as_f64().is_some());
    for a in ["rudder", "stern", "rpm"] {
        let worst = kept["actuators"][a]["worst"]["fraction"].as_f64().unwrap();
        assert!(worst < 0.05, "{a}: {}", kept["actuators"]);
    }
    // The barrier is 3-D: it climbs and dives them too, within a few
    // metres of the planned 20 m.
    let depth = &kept["safety"]["depth"];
    let (top, bottom) = (
        depth["shallowest"]["z"].as_f64().unwrap(),
        depth["deepest"]["z"].as_f64().unwrap(),
    );
    assert!(top > 15.0 && bottom < 25.0 && top < 20.0, "{depth}");

    let (code, plain, said) = go("plain", &["safety.filter=false"]);
    assert_eq!(code, Some(1), "{said}");
    assert_eq!(plain["outcome"]["violations"][0]["kind"], "separation");
    let (code, plainer, said) = go("no-rule", &["safety.crowd=none"]);
    assert_eq!(code, Some(0), "{said}");
    let squeezed = least(&plainer);
    assert!((2.4..least(&kept)).contains(&squeezed), "{squeezed}");

    let ahead = "followers.positions=[[0.0, 20.0, 20.0], [0.0, 10.0, 20.0], [0.0, 0.0, 20.0], [0.0, -10.0, 20.0], [0.0, -20.0, 20.0]]";
    let (code, weaving, said) = go("ahead", &[ahead]);
    assert_eq!(code, Some(1), "{said}");
    assert!(least(&weaving) < 2.4, "{}", least(&weaving));

    docs_state(
        file,
        &format!(
            "keep {:.3} m against the 2.4 m safety distance",
            least(&kept)
        ),
    );
    docs_state(
        file,
        &format!(
            "followers {} and {} pass {:.3} m apart (exit 1)",
            plain["safety"]["min_separation"]["agents"][0],
            plain["safety"]["min_separation"]["agents"][1],
            least(&plain)
        ),
    );
    docs_state(file, &format!("keep {squeezed:.3} m. Measured"));
    docs_state(file, &format!("they pass {:.3} m apart", least(&weaving)));
    for quote in [
        format!(
            "keep {:.3} m against the 2.4 m safety distance",
            least(&kept)
        ),
        format!("ahead of their points pass {:.3} m apart", least(&weaving)),
    ] {
        docs_state("docs/theory.md", &quote);
    }
}
