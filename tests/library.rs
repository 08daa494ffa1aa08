//! The library facade (`shoal::load`, `shoal::check`, `shoal::record`)
//! gives what the command line writes: the time series held as contiguous
//! columns equal `timeseries.csv` bit for bit, the summary equals
//! `summary.json`, the check equals `check --json`.

mod common;

use common::shoal;
use serde_json::Value;

/// `summary.json` without the fields that time the run.
fn untimed(mut v: Value) -> Value {
    let o = v.as_object_mut().unwrap();
    for k in [
        "loop_wall_time_s",
        "wall_time_s",
        "run_wall_time_s",
        "agent_steps_per_s",
    ] {
        o.remove(k);
    }
    v
}

fn same_as_the_cli(name: &str) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = shoal(&[
        "run",
        name,
        "--no-plots",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        o.status.code().is_some_and(|c| c <= 1),
        "{}",
        common::text(&o)
    );
    let sc = shoal::load(name, &[]).unwrap();
    let r = shoal::record(&sc).unwrap();
    let s = &r.series;
    // The CSV's header, then its rows: (frame, agent) in order.
    let mut csv = csv::Reader::from_path(out.join("timeseries.csv")).unwrap();
    let header: Vec<String> = csv.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(&header[..2], ["t", "agent"]);
    assert_eq!(header[2..], s.columns);
    let (frames, agents, width) = s.shape();
    assert_eq!(agents, sc.n() + 1);
    assert_eq!(s.values.len(), frames * agents * width);
    let mut rows = 0;
    for (k, row) in csv.records().enumerate() {
        let row = row.unwrap();
        let (frame, agent) = (k / agents, k % agents);
        assert_eq!(
            row[0].parse::<f64>().unwrap(),
            s.t[frame],
            "{name}: t of row {k}"
        );
        assert_eq!(row[1].parse::<usize>().unwrap(), agent);
        for (c, &v) in s.row(frame, agent).iter().enumerate() {
            let written: f64 = row[c + 2].parse().unwrap();
            // The CSV writes -0 as 0 and NaN as NaN; every other value
            // reads back to the same bits.
            let same = written.to_bits() == v.to_bits()
                || (v == 0.0 && written == 0.0)
                || (v.is_nan() && written.is_nan());
            assert!(same, "{name}: row {k}, {}: {written} vs {v}", s.columns[c]);
        }
        rows += 1;
    }
    assert_eq!(rows, frames * agents, "{name}: rows");
    let written = untimed(common::json(&out.join("summary.json")));
    assert_eq!(untimed(r.json.clone()), written, "{name}: summary");
    // `check` gives `check --json` (its run-time estimate, a timing, is
    // `shoal::estimate`'s and only the command line asks for it).
    let o = shoal(&["check", name, "--json"]);
    let mut cli: Value = serde_json::from_slice(&o.stdout).unwrap();
    let e = cli.as_object_mut().unwrap().remove("run_time_estimate");
    let steps = (sc.config.duration / sc.config.dt).round() as u64;
    assert!(e.is_some_and(|e| e["total_steps"] == steps), "{name}");
    assert_eq!(shoal::check(&sc).unwrap().json(&sc), cli, "{name}: check");
}

#[test]
fn recorded_runs_equal_the_command_line_s_files() {
    for name in ["paper/fig5", "remus/survey", "infante/survey-gyre-dvl"] {
        same_as_the_cli(name);
    }
}

#[test]
fn load_applies_overrides_and_reports_mistakes() {
    let sc = shoal::load("paper/fig5", &["law.beta=3.5".into()]).unwrap();
    assert_eq!(sc.law.gains()[1], ("beta", 3.5));
    let e = shoal::load("paper/fig5", &["law.beta=-1".into()]).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("law.beta"));
    assert!(
        e.message.contains("must be finite and > 0"),
        "{}",
        e.message
    );
    let e = shoal::load("no/such/scenario", &[]).unwrap_err();
    assert!(e.message.contains("cannot read"), "{}", e.message);
}

/// INFANTE's `params` keep Table 1 for every key a file leaves out (as
/// docs/scenarios.md says), `iz` following the given mass and length.
#[test]
fn infante_params_given_in_part_keep_table_1() {
    let sc = shoal::load("infante/survey-law-b", &["vehicle.params.m=2000.0".into()]).unwrap();
    let table = shoal_hydro::InfanteParams::default();
    let got = sc
        .vehicle
        .get::<shoal::vehicles::Fleet<shoal_hydro::InfanteParams>>()
        .expect("an INFANTE fleet")
        .params;
    assert_eq!(got.m, 2000.0);
    assert_eq!(got.length, table.length);
    assert_eq!(got.x_uu, table.x_uu);
    assert_eq!(got.iz, 2000.0 * table.length * table.length / 12.0);
    let e = shoal::load(
        "infante/survey-law-b",
        &["vehicle.params.mass=2000.0".into()],
    )
    .unwrap_err();
    assert_eq!(e.field.as_deref(), Some("vehicle.params"));
    assert!(e.message.contains("unknown field `mass`"), "{}", e.message);
}
