//! Helpers the end-to-end tests share: the binary, its output, and the
//! tracking errors of a run's time series.

#![allow(dead_code)] // each test crate uses its own subset

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `shoal` binary in the workspace root.
pub fn shoal(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shoal"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the shoal binary runs")
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Both, for assertion messages.
pub fn text(o: &Output) -> String {
    format!("{}{}", stdout(o), stderr(o))
}

/// A JSON file.
pub fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The largest follower position error (m; planar, or 3-D where the time
/// series has a `z` column) at or after `from` (s) in a run's
/// `timeseries.csv`; `from` as a fraction of the run's end with
/// [`late_band`].
pub fn max_error_after(dir: &Path, from: f64) -> f64 {
    errors(dir, |_| from)
}

/// Largest position error over the last fifth of a run.
pub fn late_band(dir: &Path) -> f64 {
    errors(dir, |t_end| 0.8 * t_end)
}

fn errors(dir: &Path, from: impl Fn(f64) -> f64) -> f64 {
    let mut r = csv::Reader::from_path(dir.join("timeseries.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (t, agent, ex, ey) = (col("t"), col("agent"), col("ex"), col("ey"));
    let ez = h.iter().position(|c| c == "ez");
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    let t_end: f64 = rows.last().unwrap()[t].parse().unwrap();
    let from = from(t_end);
    rows.iter()
        .filter(|x| &x[agent] != "0" && x[t].parse::<f64>().unwrap() >= from)
        .map(|x| {
            let f = |k: usize| x[k].parse::<f64>().unwrap();
            let z = ez.map_or(0.0, f);
            (f(ex).powi(2) + f(ey).powi(2) + z * z).sqrt()
        })
        .fold(0.0, f64::max)
}

/// The time series of `file` run on one thread and on two (no plots), to
/// compare byte for byte: `[one, two]`.
pub fn series_on_one_and_two_threads(file: &Path, dir: &Path) -> [Vec<u8>; 2] {
    ["1", "2"].map(|threads| {
        let out = dir.join(format!("t{threads}"));
        let o = Command::new(env!("CARGO_BIN_EXE_shoal"))
            .args([
                "run",
                file.to_str().unwrap(),
                "--no-plots",
                "--quiet",
                "--out",
            ])
            .arg(&out)
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o));
        std::fs::read(out.join("timeseries.csv")).unwrap()
    })
}

// ---- the runs and files the CLI tests share ----------------------------

/// Runs `shoal run scenario --quiet` into `dir/<scenario>` with `extra`
/// arguments: the process output and the summary, if one was written.
pub fn run_into(scenario: &str, dir: &Path, extra: &[&str]) -> (Output, Option<Value>) {
    let out = dir.join(scenario.replace('/', "_"));
    let mut args = vec!["run", scenario, "--out", out.to_str().unwrap(), "--quiet"];
    args.extend_from_slice(extra);
    let o = shoal(&args);
    let summary = std::fs::read_to_string(out.join("summary.json"))
        .ok()
        .map(|s| serde_json::from_str(&s).unwrap());
    (o, summary)
}

/// A copy in `dir` of bundled `scenario` with an exact sign term (its
/// boundary layer's `sign` and `epsilon` lines left out of `[law]`), for what the
/// exact `sgn` does on a scenario that ships with a layer; the copy's path.
pub fn with_exact_sign(scenario: &str, dir: &Path) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let text = std::fs::read_to_string(root.join(format!("{scenario}.toml"))).unwrap();
    let mut table = "";
    let kept: Vec<&str> = text
        .lines()
        .filter(|l| {
            if l.starts_with('[') {
                table = l;
            }
            !(table == "[law]" && (l.starts_with("sign = ") || l.starts_with("epsilon = ")))
        })
        .collect();
    assert!(
        kept.len() + 2 == text.lines().count(),
        "{scenario} has no layer"
    );
    let path = dir.join(format!("{}-exact.toml", scenario.replace('/', "_")));
    std::fs::write(&path, kept.join("\n")).unwrap();
    path.to_string_lossy().into_owned()
}

/// The output directory `run_into` uses for `scenario`.
pub fn out_dir(dir: &Path, scenario: &str) -> PathBuf {
    dir.join(scenario.replace('/', "_"))
}

/// Every bundled scenario (sweeps included) by name, sorted.
pub fn bundled() -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut out = Vec::new();
    let mut stack = vec![root.clone()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "toml") {
                let rel = p.strip_prefix(&root).unwrap().with_extension("");
                out.push(rel.to_string_lossy().replace('\\', "/"));
            }
        }
    }
    out.sort();
    out
}

/// A small valid scenario that the input tests take apart.
pub const GOOD: &str = r#"
[time]
duration = 10.0
dt = 0.01
h = 0.1

[followers]
positions = [[0.0, 1.0], [1.0, 0.0], [2.0, 2.0]]

[graph]
kind = "ring"
leader = [1.0, 1.0, 1.0]

[law]
kind = "B"
alpha = 1.0
beta = 1.0
gamma = 0.1

[leader]
kind = "constant_velocity"
velocity = [1.0, 0.0]
"#;

/// The JSON object a `replay.html` page embeds (its data element).
pub fn replay_data(page: &str) -> Value {
    let open = r#"<script type="application/json" id="shoal-data">"#;
    let start = page.find(open).expect("data element") + open.len();
    let len = page[start..].find("</script>").expect("closed");
    serde_json::from_str(&page[start..start + len]).expect("valid JSON")
}

/// Asserts that `file` (README.md or a page under docs/, from the repository
/// root) prints `quote`, ignoring line breaks and repeated spaces: a test
/// that measures a figure the docs give also checks that the docs give what
/// it measured (docs/architecture.md, "Figures in the docs").
pub fn docs_state(file: &str, quote: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let page = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{file}: {e}"));
    let squash = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        squash(&page).contains(&squash(quote)),
        "{file} does not say \"{quote}\": the figure measured and the docs differ"
    );
}
