//! The vehicle model of `examples/drag_vehicle.rs` — defined outside the
//! workspace crates, with public API only, added by one registry line — is
//! read, checked and run by the runner like a built-in model.

#[path = "../examples/drag_vehicle.rs"]
mod example;

use example::{DragPoint, Registry};

#[test]
fn a_declared_vehicle_is_read_and_run_by_the_runner() {
    let sc = example::with_vehicle("paper/fig5", "drag = 0.0\na_max = 1e9").unwrap();
    assert_eq!(sc.vehicle.name(), "drag_point");
    assert_eq!(
        sc.vehicle.get::<DragPoint>(),
        Some(&DragPoint {
            drag: 0.0,
            a_max: 1e9,
            k_v: 1.0
        })
    );
    assert_eq!(sc.vehicle.p(), 2);
    // Without drag and thrust bound it is the built-in double integrator:
    // RK4 of a held acceleration is exact, so the two agree to rounding.
    let free = shoal::simulate_in::<Registry>(&sc).unwrap();
    let builtin =
        shoal::simulate(&shoal::Scenario::load(&shoal::resolve("paper/fig5"), &[]).unwrap())
            .unwrap();
    let (a, b) = (free.overall, builtin.overall);
    assert!(
        (a.rms_error - b.rms_error).abs() < 1e-6 * b.rms_error,
        "{a:?} vs {b:?}"
    );
    assert!(
        (a.final_error - b.final_error).abs() < 1e-6,
        "{a:?} vs {b:?}"
    );
    assert_eq!(a.saturation_time, 0.0);
    // Bounded thrust and drag: slower, saturated at the start (the paper's
    // followers start 300 m off), yet bounded.
    let sc = example::with_vehicle("paper/fig5", "drag = 0.01\na_max = 5.0").unwrap();
    let s = shoal::simulate_in::<Registry>(&sc).unwrap();
    assert!(!s.diverged(), "{:?}", s.outcome);
    assert!(s.overall.saturation_time > 1.0, "{:?}", s.overall);
    assert!(
        s.overall.rms_error > b.rms_error,
        "{:?} vs {b:?}",
        s.overall
    );
    // `check` works on it (the theorem is the law's, unchanged).
    let c = shoal::check(&sc).unwrap();
    assert!(c.report.condition("M positive definite").unwrap().holds);
    assert!(c.feasibility.is_none());
}

#[test]
fn its_table_is_checked_field_by_field() {
    let e = example::with_vehicle("paper/fig5", "a_max = -1.0").unwrap_err();
    assert_eq!(e.field.as_deref(), Some("vehicle.a_max"));
    assert!(
        e.message.contains("must be finite and > 0, got -1"),
        "{}",
        e.message
    );
    let e = example::with_vehicle("paper/fig5", "mass = 3.0").unwrap_err();
    assert!(e.message.contains("unknown field `mass`"), "{}", e.message);
    assert!(
        e.message.contains("with model = \"drag_point\""),
        "{}",
        e.message
    );
    // Only the registry that declares it knows it.
    let path = shoal::resolve("paper/fig5");
    let src = std::fs::read_to_string(&path).unwrap() + "\n[vehicle]\nmodel = \"drag_point\"\n";
    let e = shoal::Scenario::parse(&path, &src, &[]).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("vehicle.model"));
    assert!(
        e.message.contains(
            "is not one of: single_integrator, double_integrator, infante, fossen, remus100"
        ),
        "{}",
        e.message
    );
}
