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
