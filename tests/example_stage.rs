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

/// Declared to the runner, a scenario file lists it in `[[channel.stages]]`:
/// the same run as the stage composed by hand, its settings located at
/// their keys.
#[test]
fn a_declared_stage_is_listed_by_scenario_files() {
    let path = shoal::resolve("paper/fig5");
    let src = std::fs::read_to_string(&path).unwrap();
    let listed = format!(
        "{src}\n[[channel.stages]]\nkind = \"shadowing\"\nmargin_db = 6.0\nsigma_db = 4.0\nrho = 0.95\nreference = 100.0\n"
    );
    let sc = shoal::Scenario::parse_in::<example::Registry>(&path, &listed, &[]).unwrap();
    let by_file = shoal::simulate_in::<example::Registry>(&sc).unwrap();
    let by_hand = example::run_on("paper/fig5", example::example_stage()).unwrap();
    assert_eq!(by_file.packets, by_hand.packets);
    assert_eq!(by_file.overall, by_hand.overall);
    // Its range, refused by the stage and located at its key.
    let bad = listed.replace("rho = 0.95", "rho = 1.5");
    let e = shoal::Scenario::parse_in::<example::Registry>(&path, &bad, &[]).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("channel.stages.0.rho"));
    assert!(e.message.contains("must be in [0, 1)"), "{}", e.message);
    assert!(e.at.is_some(), "located at a line");
    // The built-in runner does not know it, and lists the kinds it knows.
    let e = shoal::Scenario::parse(&path, &listed, &[]).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("channel.stages.0.kind"));
    assert!(
        e.message
            .contains("`shadowing` is not one of: latency, propagation, loss, gilbert_elliott"),
        "{}",
        e.message
    );
}
