//! End-to-end: how much unknown current the INFANTE survey holds
//! (docs/theory.md §4's table, what `sweeps/current-infante-*.toml` map)
//! and why it loses more (§10: thrust authority, not sampling).

mod common;
use common::{docs_state, json, max_error_after, shoal, text};
use std::path::Path;

/// The end of the surveys' first leg (600 m at 1.5–2.2 m/s) (s).
const FIRST_LEG: f64 = 330.0;

fn run(scenario: &str, out: &Path, extra: &[&str]) {
    let mut args = vec!["run", scenario, "--out", out.to_str().unwrap(), "--quiet"];
    args.extend_from_slice(extra);
    let o = shoal(&args);
    assert!(o.status.success(), "{}", text(&o));
}

/// Why the INFANTE survey loses an unknown current (docs/theory.md §10): at
/// 0.1 m/s it strays 50 m after the first leg, and holds with unlimited
/// thrust or a steady leader speed but not with a shorter period — thrust
/// authority, not sampling, and not a lack of β.
#[test]
fn the_infante_survey_loses_an_unknown_current_to_thrust_clipping() {
    let tmp = tempfile::tempdir().unwrap();
    let tide = "environment.current.amplitude=0.1";
    // Measured, and found in docs/theory.md §10 as printed; whether it
    // holds (within 5 m after the first leg).
    for (extra, quote, holds) in [
        (None, "at 0.1 m/s it strays {:.0} m", false),
        (
            Some("vehicle.unlimited=true"),
            "(`vehicle.unlimited = true`, {:.1} m)",
            true,
        ),
        (
            Some("leader.speed_max=1.5"),
            "a steady leader speed ({:.1} m)",
            true,
        ),
        (Some("time.h=0.1"), "not with `h` = 0.1 s ({:.0} m)", false),
    ] {
        let out = tmp.path().join(extra.unwrap_or("plain").replace('=', "-"));
        let mut args = vec!["--no-plots", "--set", tide];
        if let Some(e) = extra {
            args.extend(["--set", e]);
        }
        run("infante/survey-tidal-unknown", &out, &args);
        let late = max_error_after(&out, 330.0);
        assert_eq!(late <= 5.0, holds, "{extra:?}: {late} m");
        let printed = if quote.contains("{:.0}") {
            format!("{late:.0}")
        } else {
            format!("{late:.1}")
        };
        docs_state(
            "docs/theory.md",
            &quote.replace("{:.0}", &printed).replace("{:.1}", &printed),
        );
    }
}

/// The eight directions the current sweeps step through (degrees).
const DIRECTIONS: [u32; 8] = [0, 45, 90, 135, 180, 225, 270, 315];

/// The directions towards which the INFANTE survey (`scenario` with
/// `extra`) holds a tide of `speed` m/s: back within 5 m by the end of the
/// first leg.
fn held_towards(tmp: &Path, scenario: &str, speed: f64, extra: &[&str]) -> Vec<u32> {
    let mut held = Vec::new();
    for d in DIRECTIONS {
        let out = tmp.join(format!(
            "{}-{speed}-{d}-{}",
            scenario.replace('/', "_"),
            extra.len()
        ));
        let (a, b) = (
            format!("environment.current.amplitude={speed}"),
            format!("environment.current.direction={d}"),
        );
        let mut args = vec![
            "--no-plots",
            "--set",
            &a,
            "--set",
            &b,
            "--set",
            "metrics.settle_band=5.0",
        ];
        for e in extra {
            args.extend(["--set", e]);
        }
        run(scenario, &out, &args);
        let s = json(&out.join("summary.json"));
        if s["metrics"]["settling_time"]
            .as_f64()
            .is_some_and(|t| t <= FIRST_LEG)
        {
            held.push(d);
        }
        std::fs::remove_dir_all(&out).unwrap();
    }
    held
}

/// "0°, 45° and 90°".
fn towards(dirs: &[u32]) -> String {
    let d: Vec<String> = dirs.iter().map(|d| format!("{d}°")).collect();
    match d.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
        None => String::new(),
    }
}

/// docs/theory.md §4's table of how much current the INFANTE survey holds
/// (what `sweeps/current-infante-*.toml` map): for each design the fastest
/// tide held from every direction, and the directions held at the speeds
/// above it, measured here and found in the table as printed.
#[test]
fn the_table_of_currents_the_infante_survey_holds_is_what_it_measures() {
    let tmp = tempfile::tempdir().unwrap();
    let t30 = ["vehicle.estimator.time_constant=30"];
    for (row, scenario, extra, speeds) in [
        (
            "no estimate (`survey-tidal-unknown`)",
            "infante/survey-tidal-unknown",
            &[][..],
            &[0.05, 0.075][..],
        ),
        (
            "DVL estimate, T = 10 s (`survey-tidal-dvl`)",
            "infante/survey-tidal-dvl",
            &[][..],
            &[0.6, 0.7, 0.8][..],
        ),
        (
            "DVL estimate, T = 30 s",
            "infante/survey-tidal-dvl",
            &t30[..],
            &[0.5, 0.6][..],
        ),
    ] {
        let all = held_towards(tmp.path(), scenario, speeds[0], extra);
        assert_eq!(all, DIRECTIONS, "{row}: {} m/s", speeds[0]);
        let some: Vec<String> = speeds[1..]
            .iter()
            .map(|&v| {
                let h = held_towards(tmp.path(), scenario, v, extra);
                assert!(
                    !h.is_empty() && h.len() < 8,
                    "{row}: {v} m/s held towards {h:?}"
                );
                format!("{v} m/s towards {}", towards(&h))
            })
            .collect();
        docs_state(
            "docs/theory.md",
            &format!("| {row} | {} m/s | {} |", speeds[0], some.join("; ")),
        );
    }
    docs_state("README.md", "without the estimate it holds 0.05 m/s");
}
