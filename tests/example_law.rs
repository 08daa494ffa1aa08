//! The law of `examples/saturated_law.rs` — defined outside the workspace
//! crates, with public API only — runs through the engine on a bundled
//! scenario and does what its docs say.

#[path = "../examples/saturated_law.rs"]
mod example;

#[test]
fn a_law_defined_outside_the_crates_runs_on_a_bundled_scenario() {
    let law = example::example_law();
    let (s, peak, report) = example::run_on("paper/fig5", law).unwrap();
    assert!(!s.diverged(), "{:?}", s.outcome);
    // Its commands stay within the bound its form guarantees:
    // (kp + kv) * max_i sum_j a_ij = 8 * (2 + 12) on Fig. 5's ring.
    assert!(peak <= 8.0 * 14.0 + 1e-9, "largest command {peak}");
    // It tracks Fig. 5's accelerating leader to a bounded residual.
    assert!(s.overall.final_error < 1.0, "{:?}", s.overall);
    assert!(s.overall.max_error < 320.0, "{:?}", s.overall);
    // Its theorem: M > 0 holds, the constant-velocity condition fails
    // (Fig. 5's leader accelerates), and the ZOH test of its linearisation
    // is law B's at alpha = 0.3 (stable at h = 0.3 s).
    assert!(report.condition("M positive definite").unwrap().holds);
    assert!(!report.condition("leader acceleration zero").unwrap().holds);
    assert!(report.condition("ZOH stable at h").unwrap().holds);
    let hmax = report.zoh.max_stable_h.unwrap();
    assert!(
        (hmax - 2.0 / (0.3 * report.lambda_max)).abs() < 1e-9,
        "{hmax}"
    );
}

/// The law's declaration plus one registry line make it a law scenario
/// files can name: read, checked and run by the runner like a built-in one.
#[test]
fn a_declared_law_is_read_checked_and_run_by_the_runner() {
    let table = r#"kind = "saturated"
kp = 5.0
lp = 5.0
kv = 3.0
lv = 10.0"#;
    let sc = example::with_law("paper/fig5", table).unwrap();
    assert_eq!(sc.law.name(), "saturated");
    assert_eq!(
        sc.law.gains(),
        &[("kp", 5.0), ("lp", 5.0), ("kv", 3.0), ("lv", 10.0)]
    );
    assert_eq!(
        sc.law.get::<example::SaturatedLaw>(),
        Some(&example::example_law())
    );
    // The runner's run equals the engine run by hand, bit for bit.
    let by_runner = shoal::simulate_in::<example::Registry>(&sc).unwrap();
    let (by_hand, _, _) = example::run_on("paper/fig5", example::example_law()).unwrap();
    assert_eq!(
        by_runner.overall.final_error.to_bits(),
        by_hand.overall.final_error.to_bits()
    );
    assert_eq!(
        by_runner.overall.rms_error.to_bits(),
        by_hand.overall.rms_error.to_bits()
    );
    // `check` asks the law's own theorem.
    let c = shoal::check(&sc).unwrap();
    assert!(
        !c.report
            .condition("leader acceleration zero")
            .unwrap()
            .holds
    );
    assert!(c.report.condition("M positive definite").unwrap().holds);
    // The built-in runner does not know it, and says which laws it knows;
    // the registry lists it after them.
    let e = shoal::simulate(&sc).unwrap_err().to_string();
    assert!(e.contains("law `saturated` is not among the laws"), "{e}");
    let path = shoal::resolve("paper/fig5");
    let src = std::fs::read_to_string(&path)
        .unwrap()
        .replace("kind = \"B\"", "kind = \"saturated\"");
    let e = shoal::Scenario::parse(&path, &src, &[]).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("law.kind"));
    assert!(
        e.message
            .contains("`saturated` is not one of: F, A, B, S, C"),
        "{}",
        e.message
    );
    let e = shoal::Scenario::parse_in::<example::Registry>(&path, &src, &[]).unwrap_err();
    assert!(e.message.contains("unknown field `alpha`"), "{}", e.message);
    // Its ranges, located at their fields.
    let e =
        example::with_law("paper/fig5", "kind = \"saturated\"\nkp = -1.0\nkv = 3.0").unwrap_err();
    assert_eq!(e.field.as_deref(), Some("law.kp"));
    assert!(
        e.message.contains("must be finite and > 0, got -1"),
        "{}",
        e.message
    );
}
