//! The stage of `examples/shadowing_stage.rs` — a channel effect with
//! per-link state, defined outside the workspace crates with public API
//! only — runs through the engine on a bundled scenario and does what its
//! docs say.

#[path = "../examples/shadowing_stage.rs"]
mod example;

use shoal_sim::channel::stages::Stage;

#[test]
fn a_stateful_stage_defined_outside_the_crates_runs_on_a_bundled_scenario() {
    let stage = example::example_stage();
    let s = example::run_on("paper/fig5", stage).unwrap();
    let p = s.packets.unwrap();
    assert_eq!(p.sent, p.delivered + p.lost);
    let rate = p.lost as f64 / p.sent as f64;
    // Fig. 5's fleet starts hundreds of metres out (spreading beyond the
    // 6 dB margin: lost) and closes to a few metres (within it: 4 dB of
    // shadowing loses about 7 % there).
    assert!(rate > 0.02 && rate < 0.5, "loss rate {rate}");
    assert!(!s.diverged(), "{:?}", s.outcome);
    assert!(s.overall.final_error < 5.0, "{:?}", s.overall);
    // Same scenario and seed: the same run.
    let again = example::run_on("paper/fig5", stage).unwrap();
    assert_eq!(s.packets, again.packets);
    assert_eq!(s.overall, again.overall);
}

#[test]
fn its_correlation_changes_the_bursts_not_the_loss_rate() {
    let loss = |rho: f64| {
        let s = example::run_on(
            "paper/fig5",
            example::Shadowing {
                rho,
                ..example::example_stage()
            },
        )
        .unwrap();
        let p = s.packets.unwrap();
        p.lost as f64 / p.sent as f64
    };
    let (independent, correlated) = (loss(0.0), loss(0.95));
    assert!(
        (independent - correlated).abs() < 0.05,
        "{independent} vs {correlated}"
    );
}

#[test]
fn its_settings_are_checked_by_the_engine() {
    let bad = example::Shadowing {
        rho: 1.0,
        ..example::example_stage()
    };
    assert_eq!(bad.validate().unwrap_err().field, "rho");
    let err = example::run_on("paper/fig5", bad).unwrap_err().to_string();
    assert!(err.contains("rho: 1 must be in [0, 1)"), "{err}");
}
