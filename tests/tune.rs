//! End-to-end tests of `shoal tune` (docs/theory.md §11, docs/tuning.md): the fig7
//! retune, determinism over seeds and threads, the outputs, Ctrl-C, and
//! bad requests.

mod common;

use common::{docs_state, json, max_error_after, shoal, stderr, text};
use std::process::Command;

#[test]
fn tune_finds_fig7_gains_that_track_and_pass_every_condition() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("tune");
    let o = shoal(&[
        "tune",
        "paper/fig7-paper-gains",
        "--budget",
        "300",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let table = text(&o);
    assert!(
        table.contains("before") && table.contains("after"),
        "{table}"
    );
    // The history: the file, then 296 candidates (37 generations of 8).
    let hist = std::fs::read_to_string(out.join("history.csv")).unwrap();
    assert_eq!(hist.lines().count(), 1 + 1 + 296, "{hist}");
    assert!(hist.starts_with("evaluation,generation,alpha,beta,epsilon,b,status,"));
    assert!(out.join("convergence.png").exists() && out.join("convergence.svg").exists());
    let j = json(&out.join("tune.json"));
    assert_eq!(j["evaluations"], 296);
    assert_eq!(j["before"]["check_holds"], true);
    assert!(j["rejected_by_check"].as_u64().unwrap() > 0);
    let before = j["before"]["metrics"]["rms_error"].as_f64().unwrap();
    let after = j["after"]["metrics"]["rms_error"].as_f64().unwrap();
    assert!(before > 40.0 && after < 8.0, "{before} -> {after}");
    // tuned.toml keeps the original's comments and layout, says where its
    // gains came from, and holds a boundary layer.
    let tuned = std::fs::read_to_string(out.join("tuned.toml")).unwrap();
    let original = std::fs::read_to_string("scenarios/paper/fig7-paper-gains.toml").unwrap();
    for line in original.lines().filter(|l| l.starts_with('#')) {
        assert!(tuned.contains(line), "comment lost: {line}");
    }
    assert!(tuned.contains("# Gains from `shoal tune`"), "{tuned}");
    assert!(tuned.contains("sign = \"boundary_layer\""), "{tuned}");
    // The written file: every check condition holds, and its run tracks as
    // the issue asks (final <= 5 m, <= 8 m over the last 72 s, no break).
    let tuned_path = out.join("tuned.toml");
    // Every condition holds; it ends about 5 m off, outside the file's 1 m
    // band, which check's boundary-layer estimate says (exit 1).
    let c = shoal(&["check", tuned_path.to_str().unwrap(), "--json"]);
    let cj: serde_json::Value = serde_json::from_slice(&c.stdout).unwrap();
    assert_eq!(cj["all_hold"], true, "{cj}");
    assert_eq!(cj["verdict"], "not_expected", "{cj}");
    assert_eq!(c.status.code(), Some(1), "{}", text(&c));
    let run = tmp.path().join("run");
    let r = shoal(&[
        "run",
        tuned_path.to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
        "--quiet",
        "--no-plots",
    ]);
    assert!(r.status.success(), "{}", text(&r));
    let s = json(&run.join("summary.json"));
    let final_error = s["metrics"]["final_error"].as_f64().unwrap();
    assert!(final_error <= 5.0, "final {final_error}");
    assert_eq!(s["connectivity"]["breaks"].as_array().unwrap().len(), 0);
    let late = max_error_after(&run, 300.0 - 72.0);
    assert!(late <= 8.0, "last 72 s: {late}");
    // tune.json's "after" is that file's run.
    assert_eq!(
        j["after"]["metrics"]["final_error"].as_f64(),
        Some(final_error)
    );
    // The figures docs/tuning.md gives for this command.
    let metric = |side: &str, k: &str| j[side]["metrics"][k].as_f64().unwrap();
    let gain = |i: usize| j["gains"][i]["tuned"].as_f64().unwrap();
    for quote in [
        format!(
            "(296 candidates, {} rejected by `check`",
            j["rejected_by_check"]
        ),
        format!(
            "exact sgn (rms {:.1} m, final {:.1} m)",
            metric("before", "rms_error"),
            metric("before", "final_error")
        ),
        format!(
            "α = {}, β = {}, ε = {}, b = {:e} (rms {:.2} m, final {:.2} m, at most {late:.2} m over the last 72 s",
            gain(0),
            gain(1),
            gain(2),
            gain(3),
            metric("after", "rms_error"),
            metric("after", "final_error"),
        ),
    ] {
        docs_state("docs/tuning.md", &quote);
    }
    let (first, free) = (
        metric("before", "final_error"),
        metric("after", "final_error"),
    );
    docs_state(
        "README.md",
        &format!("band of tens of metres (final error {first:.0} m)"),
    );
    docs_state(
        "README.md",
        &format!(
            "reaches a final {free:.1} m by cutting the follower weight to {:e} of the leader's",
            gain(3)
        ),
    );
    docs_state(
        "docs/theory.md",
        &format!("from {first:.0} m with the paper's gains); free, it reaches {free:.1} m"),
    );
    // Over optimiser seeds 0-3.
    let spread = rms_over_seeds("300", &[]);
    docs_state(
        "docs/tuning.md",
        &format!(
            "Over optimiser seeds 0–3 the tuned rms lies in {:.2}–{:.2} m",
            spread.0, spread.1
        ),
    );
}

/// The lowest and highest tuned rms of `tune paper/fig7-paper-gains` over
/// optimiser seeds 0–3 with `--budget budget` and `extra` arguments.
fn rms_over_seeds(budget: &str, extra: &[&str]) -> (f64, f64) {
    let tmp = tempfile::tempdir().unwrap();
    let mut range = (f64::MAX, 0.0_f64);
    for seed in ["0", "1", "2", "3"] {
        let out = tmp.path().join(seed);
        let mut args = vec![
            "tune",
            "paper/fig7-paper-gains",
            "--budget",
            budget,
            "--seed",
            seed,
            "--quiet",
            "--no-plots",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = shoal(&args);
        assert!(o.status.success(), "seed {seed}: {}", text(&o));
        let rms = json(&out.join("tune.json"))["after"]["metrics"]["rms_error"]
            .as_f64()
            .unwrap();
        range = (range.0.min(rms), range.1.max(rms));
    }
    range
}

/// What tune does for fig6 and fig5 (docs/tuning.md): fig6 settles, by
/// leader tracking, which tune says; fig5 barely moves.
#[test]
fn tune_on_fig6_and_fig5_gives_the_documented_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let result = |sc: &str| {
        let out = tmp.path().join(sc.replace('/', "_"));
        let o = shoal(&["tune", sc, "--no-plots", "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{sc}: {}", text(&o));
        (json(&out.join("tune.json")), text(&o))
    };
    let (j, t) = result("paper/fig6");
    let m = |side: &str, k: &str| j[side]["metrics"][k].as_f64();
    assert!(m("before", "settling_time").is_none());
    docs_state(
        "docs/tuning.md",
        &format!("it ends {:.2} m off", m("before", "final_error").unwrap()),
    );
    assert!(t.contains("leader tracking"), "{t}");
    let (b, b0) = (
        j["gains"][4]["tuned"].as_f64().unwrap(),
        j["gains"][5]["tuned"].as_f64().unwrap(),
    );
    assert_eq!(
        (&j["gains"][4]["name"], &j["gains"][5]["name"]),
        (&"b".into(), &"b0".into())
    );
    docs_state(
        "docs/tuning.md",
        &format!(
            "takes the rms from {:.2} m to {:.2} m and makes the run settle ({} s) — by leader tracking, which it warns of (b/b⁰ = {:.1e})",
            m("before", "rms_error").unwrap(),
            m("after", "rms_error").unwrap(),
            m("after", "settling_time").unwrap(),
            b / b0
        ),
    );
    let (j, _) = result("paper/fig5");
    let m = |side: &str| j[side]["metrics"]["rms_error"].as_f64().unwrap();
    docs_state(
        "docs/tuning.md",
        &format!("file's gains ({:.2} → {:.2} m)", m("before"), m("after")),
    );
}

#[test]
fn check_points_at_tune_when_a_run_is_not_expected_to_settle() {
    let o = shoal(&["check", "paper/fig7-paper-gains"]);
    assert!(
        text(&o).contains("hint      `shoal tune scenarios/paper/fig7-paper-gains.toml`"),
        "{}",
        text(&o)
    );
    // fig5 passes and settles: no hint.
    let o = shoal(&["check", "paper/fig5"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(!text(&o).contains("shoal tune"), "{}", text(&o));
}

#[test]
fn the_bundled_fig7_holds_the_tuned_gains() {
    // The figures scenarios/paper/fig7.toml, README.md and docs/tuning.md
    // give for it.
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("fig7");
    // Every condition holds, and check says it will not reach the 5 m band
    // (it ends 7.40 m off): exit 1.
    let c = shoal(&["check", "paper/fig7"]);
    assert_eq!(c.status.code(), Some(1), "{}", text(&c));
    assert!(
        text(&c).contains("all conditions hold, but the run is NOT EXPECTED"),
        "{}",
        text(&c)
    );
    let r = shoal(&[
        "run",
        "paper/fig7",
        "--out",
        run.to_str().unwrap(),
        "--quiet",
        "--no-plots",
    ]);
    assert!(r.status.success());
    let s = json(&run.join("summary.json"));
    let m = |k: &str| s["metrics"][k].as_f64().unwrap();
    assert!((m("rms_error") - 10.4).abs() < 0.05, "{}", m("rms_error"));
    assert!(
        (m("final_error") - 7.40).abs() < 0.005,
        "{}",
        m("final_error")
    );
    let late = max_error_after(&run, 228.0);
    assert!((late - 12.9).abs() < 0.05, "last 72 s: {late}");
    assert_eq!(s["connectivity"]["breaks"].as_array().unwrap().len(), 0);
    assert!((s["connectivity"]["min_slack"].as_f64().unwrap() - 245.0).abs() < 0.5);
    let (rms, fin) = (m("rms_error"), m("final_error"));
    docs_state(
        "docs/tuning.md",
        &format!("b = 0.1 (rms {rms:.1} m, final {fin:.2} m, no edge break"),
    );
    docs_state(
        "docs/theory.md",
        &format!("(final error {fin:.1} m at h = 0.3 s"),
    );
    docs_state(
        "README.md",
        &format!("rms {rms:.1} m, final error {fin:.1} m, no edge break"),
    );
    docs_state("README.md", &format!("rms_error (m) 45.197 {rms:.3}"));
    docs_state("README.md", &format!("final_error (m) 59.310 {fin:.3}"));
    // Over optimiser seeds 0-3 at four times the budget the bounded retune
    // lands within a few centimetres of the bundled gains.
    let spread = rms_over_seeds("1200", &["--bounds", "b=0.1:10"]);
    docs_state(
        "docs/tuning.md",
        &format!(
            "`--budget 1200` the rms lies in {:.2}–{:.2} m",
            spread.0, spread.1
        ),
    );
}

#[test]
fn tune_warns_of_leader_tracking_and_bounds_keep_the_coupling() {
    // The fig7 retune: left free, b falls to ~1e-4 of b0 and tune says the
    // law became leader tracking; with --bounds b=0.1:10 it stays in its box
    // and reproduces the bundled paper/fig7 (same gains, bit for bit).
    let tmp = tempfile::tempdir().unwrap();
    let free = tmp.path().join("free");
    let o = shoal(&[
        "tune",
        "paper/fig7-paper-gains",
        "--budget",
        "96",
        "--out",
        free.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let j = json(&free.join("tune.json"));
    let b = j["gains"][3]["tuned"].as_f64().unwrap();
    assert_eq!(j["gains"][3]["name"], "b");
    assert!(b < 1e-3, "b = {b}");
    assert!(text(&o).contains("leader tracking"), "{}", text(&o));
    assert!(j["warnings"][0].as_str().unwrap().contains("b/b0"));
    // One unit per field: beta's box is absolute, its multiples apart.
    let beta = &j["gains"][1];
    assert_eq!(beta["name"], "beta");
    let bmin = beta["relative"]["bound_of_file"].as_f64().unwrap();
    for k in ["lo", "hi", "start"] {
        let (abs, rel) = (
            beta[k].as_f64().unwrap(),
            beta["relative"][k].as_f64().unwrap(),
        );
        assert!(
            (abs - rel * bmin).abs() < 1e-9 * abs,
            "{k}: {abs} vs {rel} x {bmin}"
        );
    }
    assert!(beta["file"].as_f64().unwrap() == 20.0 && bmin > 10.0 && bmin < 12.0);
    // The header is rewritten, the original's kept below it.
    let tuned = std::fs::read_to_string(free.join("tuned.toml")).unwrap();
    assert!(tuned.starts_with("# Gains from `shoal tune`"), "{tuned}");
    assert!(tuned.contains("# The original file's header follows"));
    assert!(tuned.contains("description = \"Tuned by shoal tune (rms_error 45.1970 -> "));
    assert!(tuned.contains("# Its description: \"Fig. 7 with the paper's gains"));
    let kept = tmp.path().join("kept");
    let o = shoal(&[
        "tune",
        "paper/fig7-paper-gains",
        "--budget",
        "600",
        "--bounds",
        "b=0.1:10",
        "--out",
        kept.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let j = json(&kept.join("tune.json"));
    assert!(
        j["warnings"].as_array().unwrap().is_empty(),
        "{}",
        j["warnings"]
    );
    let tuned: Vec<f64> = j["gains"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["tuned"].as_f64().unwrap())
        .collect();
    assert_eq!(tuned, [1.39, 12.8, 2170.0, 0.1], "paper/fig7's gains");
    let file = std::fs::read_to_string(kept.join("tuned.toml")).unwrap();
    let after = j["after"]["metrics"]["rms_error"].as_f64().unwrap();
    let described = format!("Tuned by shoal tune (rms_error 45.1970 -> {after:.4})");
    assert!(file.contains(&described), "{file}");
    docs_state("docs/tuning.md", &described);
    assert_eq!(
        (j["gains"][3]["lo"].as_f64(), j["gains"][3]["hi"].as_f64()),
        (Some(0.1), Some(10.0))
    );
    // Bad bounds name the option.
    for bad in ["b=1", "b=2:1", "zeta=1:2"] {
        let o = shoal(&[
            "tune",
            "paper/fig7-paper-gains",
            "--bounds",
            bad,
            "--out",
            tmp.path().join("x").to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", text(&o));
        assert!(stderr(&o).contains("--bounds"), "{bad}: {}", stderr(&o));
    }
}

/// fig5 with a lossy, noisy channel: every candidate's runs are random.
const RANDOM_CHANNEL: &str = r#"
# A lossy, noisy variant of fig5 for the determinism test.
description = "fig5 under loss and noise"
seed = 7

[time]
duration = 60.0
dt = 0.01
h = 0.3


[followers]
positions = [[-70.0, -200.0], [-25.0, -250.0], [-20.0, 270.0], [-50.0, 124.0], [-100.0, 300.0]]

[graph]
kind = "ring"
leader = [4.0, 6.0, 8.0, 10.0, 12.0]
weight = 1.0

[law]
kind = "B"   # law B
alpha = 0.3
beta = 2.0
gamma = 0.7

[leader]
kind = "paper_45_46"

[channel]
loss = 0.2
noise_pos = 0.5
"#;

#[test]
fn tune_with_seeds_is_bit_identical_on_a_rerun_and_any_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = tmp.path().join("lossy.toml");
    std::fs::write(&sc, RANDOM_CHANNEL).unwrap();
    // The file must be valid and random (its runs differ by seed).
    let c = shoal(&["check", sc.to_str().unwrap()]);
    assert!(c.status.code().is_some_and(|x| x <= 1), "{}", text(&c));
    let outs: Vec<_> = ["1", "2", "2"]
        .iter()
        .enumerate()
        .map(|(k, jobs)| {
            let out = tmp.path().join(format!("t{k}"));
            let o = shoal(&[
                "tune",
                sc.to_str().unwrap(),
                "--budget",
                "24",
                "--seeds",
                "4",
                "--jobs",
                jobs,
                "--seed",
                "3",
                "--quiet",
                "--no-plots",
                "--out",
                out.to_str().unwrap(),
            ]);
            assert!(o.status.success(), "{}", text(&o));
            out
        })
        .collect();
    for f in ["tuned.toml", "history.csv", "tune.json"] {
        let first = std::fs::read(outs[0].join(f)).unwrap();
        for o in &outs[1..] {
            assert!(first == std::fs::read(o.join(f)).unwrap(), "{f} differs");
        }
    }
    let j = json(&outs[0].join("tune.json"));
    assert_eq!(j["seeds"].as_array().unwrap().len(), 4);
    // The seeds matter: the same candidate scores differently with one.
    let one = tmp.path().join("one");
    let o = shoal(&[
        "tune",
        sc.to_str().unwrap(),
        "--budget",
        "24",
        "--seed",
        "3",
        "--quiet",
        "--no-plots",
        "--out",
        one.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let (a, b) = (
        json(&one.join("tune.json"))["before"]["objective"].as_f64(),
        j["before"]["objective"].as_f64(),
    );
    assert!(a.is_some() && b.is_some() && a != b, "{a:?} vs {b:?}");
    // The comment in the law table survived.
    let tuned = std::fs::read_to_string(outs[0].join("tuned.toml")).unwrap();
    assert!(tuned.contains("kind = \"B\"   # law B"), "{tuned}");
}

#[test]
fn bad_tune_requests_exit_2_naming_the_option() {
    for (args, needle) in [
        (vec!["--budget", "3"], "less than one CMA-ES generation"),
        (
            vec!["--gains", "alpha,zeta"],
            "`zeta` is not a gain of law C",
        ),
        (
            vec!["--objective", "rms"],
            "--objective: `rms` is not one of",
        ),
        (vec!["--objective", "0*rms_error"], "must be finite and > 0"),
        (vec!["--seeds", "0"], "--seeds must be at least 1"),
        // Once an allocation of 8 GB and an abort (exit 134).
        (
            vec!["--seeds", "1000000000"],
            "--seeds 1000000000 is more than 10000",
        ),
    ] {
        let mut a = vec!["tune", "paper/fig7", "--quiet"];
        a.extend(args);
        let o = shoal(&a);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {}", text(&o));
        assert!(text(&o).contains(needle), "{a:?}: {}", text(&o));
    }
    let o = shoal(&["tune", "paper/nope"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("not a bundled scenario"));
}

#[test]
fn a_scenario_no_gain_can_fix_says_which_condition_every_candidate_failed() {
    // Fig. 4: law A's theorem needs a leader without acceleration.
    let tmp = tempfile::tempdir().unwrap();
    let o = shoal(&[
        "tune",
        "paper/fig4",
        "--budget",
        "12",
        "--no-plots",
        "--out",
        tmp.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains("every candidate failed: leader acceleration zero"),
        "{}",
        text(&o)
    );
    assert!(!tmp.path().join("tuned.toml").exists());
    assert!(tmp.path().join("history.csv").exists());
    // A directory that held a tuning's tuned.toml does not keep it.
    let out = tmp.path().join("reused");
    let dir = out.to_str().unwrap();
    let args = |sc: &'static str| {
        [
            "tune",
            sc,
            "--budget",
            "12",
            "--no-plots",
            "--quiet",
            "--out",
            dir,
        ]
    };
    assert!(shoal(&args("paper/fig7")).status.success());
    assert!(out.join("tuned.toml").exists());
    let o = shoal(&args("paper/fig4"));
    assert_eq!(o.status.code(), Some(1));
    assert!(!out.join("tuned.toml").exists());
    // --quiet silences a success, not the reason for a failure.
    assert!(
        stderr(&o).contains("every candidate failed: leader acceleration zero"),
        "{}",
        text(&o)
    );
    // A search that finds nothing better says so and keeps the file's gains
    // (with --seed 0, none of law-s-1000's first generation beats it).
    let o = shoal(&[
        "tune",
        "swarm/law-s-1000",
        "--budget",
        "9",
        "--no-plots",
        "--out",
        dir,
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("no candidate beat the file's own gains"),
        "{}",
        text(&o)
    );
    let tuned = std::fs::read_to_string(out.join("tuned.toml")).unwrap();
    let original = std::fs::read_to_string("scenarios/swarm/law-s-1000.toml").unwrap();
    let law = |t: &str| {
        t[t.find("[law]").unwrap()..]
            .lines()
            .take(6)
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(law(&tuned), law(&original));
    assert!(tuned.contains("no candidate beat the file's own gains; they are kept"));
}

#[cfg(unix)]
#[test]
fn ctrl_c_keeps_the_best_so_far() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("t");
    // A budget far beyond what runs before the interrupt.
    let mut child = Command::new(env!("CARGO_BIN_EXE_shoal"))
        .args([
            "tune",
            "paper/fig7-paper-gains",
            "--budget",
            "2000000",
            "--quiet",
            "--no-plots",
            "--out",
            out.to_str().unwrap(),
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .spawn()
        .unwrap();
    // The staging directory exists once the handler is installed and the
    // file's own gains are being evaluated; give the search a moment.
    let staging = tmp.path().join("t.incomplete");
    let start = std::time::Instant::now();
    while !staging.exists() && start.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert!(status.success(), "{status:?}");
    let j = json(&out.join("tune.json"));
    assert!(
        j["stopped"].as_str().unwrap().starts_with("interrupted"),
        "{}",
        j["stopped"]
    );
    let n = j["evaluations"].as_u64().unwrap();
    assert!(n > 0 && n < 2_000_000, "{n}");
    assert!(out.join("tuned.toml").exists());
    assert!(!staging.exists());
}
