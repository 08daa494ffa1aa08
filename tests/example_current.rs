//! The current field of `examples/eddy_current.rs` — defined outside the
//! workspace crates, with public API only, added by one registry line — is
//! read, checked and flown through by the runner like a built-in field.

#[path = "../examples/eddy_current.rs"]
mod example;

use shoal_hydro::CurrentField;

#[test]
fn the_eddy_is_a_lamb_oseen_vortex() {
    let e = example::Eddy {
        center: [10.0, -5.0],
        circulation: 100.0,
        core_radius: 20.0,
    };
    // Counter-clockwise, tangential, v_θ from the formula.
    let r = 30.0;
    let v = e.velocity(10.0 + r, -5.0, 0.0, 0.0);
    assert_eq!(v[0], 0.0);
    let want = 100.0 / (2.0 * std::f64::consts::PI * r) * (1.0 - (-(r * r) / 400.0).exp());
    assert!((v[1] - want).abs() < 1e-12, "{v:?} vs {want}");
    // Finite and still at the centre; the bound holds and is reached.
    assert_eq!(e.velocity(10.0, -5.0, 0.0, 0.0), [0.0, 0.0]);
    let peak = (1..4000)
        .map(|k| {
            let v = e.velocity(10.0 + k as f64 * 0.01, -5.0, 0.0, 0.0);
            v[0].hypot(v[1])
        })
        .fold(0.0, f64::max);
    assert!(
        peak <= e.max_speed() * (1.0 + 1e-9),
        "{peak} > {}",
        e.max_speed()
    );
    assert!(
        peak >= e.max_speed() * (1.0 - 1e-6),
        "{peak} < {}",
        e.max_speed()
    );
}

#[test]
fn a_declared_current_field_is_read_checked_and_flown_through() {
    let sc = example::with_current("infante/survey-gyre-dvl", example::EXAMPLE).unwrap();
    let want = example::Eddy {
        center: [400.0, 0.0],
        circulation: 1200.0,
        core_radius: 480.0,
    };
    // The scenario's current is the eddy.
    for (x, y) in [(0.0, 0.0), (400.0, 300.0), (-200.0, 50.0)] {
        assert_eq!(
            sc.config.current.velocity(x, y, 20.0, 7.0),
            want.velocity(x, y, 20.0, 7.0)
        );
    }
    assert_eq!(sc.config.current.max_speed(), want.max_speed());
    // `check` reports it like any field.
    let c = shoal::check(&sc).unwrap();
    let line = c.current.0.expect("a current line");
    assert!(line.contains("estimated on board"), "{line}");
    // The vessels fly through it with their DVL estimator and keep the
    // formation (0.25 m/s of current against INFANTE's 2 m/s survey).
    let s = shoal::simulate_in::<example::Registry>(&sc).unwrap();
    assert!(!s.diverged(), "{:?}", s.outcome);
    assert!(s.overall.final_error < 5.0, "{:?}", s.overall);
    // Still water gives another run: the eddy was felt.
    let still = example::with_current(
        "infante/survey-gyre-dvl",
        "kind = \"eddy\"\ncirculation = 0.0\ncore_radius = 480.0",
    )
    .unwrap();
    let s0 = shoal::simulate_in::<example::Registry>(&still).unwrap();
    assert_ne!(s0.overall.rms_error, s.overall.rms_error);
}

#[test]
fn its_table_is_checked_field_by_field() {
    let e = example::with_current(
        "infante/survey-gyre-dvl",
        "kind = \"eddy\"\ncirculation = 1.0\ncore_radius = 0.0",
    )
    .unwrap_err();
    assert_eq!(e.field.as_deref(), Some("environment.current.core_radius"));
    assert!(
        e.message.contains("must be > 0 (m), got 0"),
        "{}",
        e.message
    );
    let e = example::with_current(
        "infante/survey-gyre-dvl",
        "kind = \"eddy\"\ncirculation = 1.0\ncore_radius = 5.0\nspin = 2.0",
    )
    .unwrap_err();
    assert_eq!(e.field.as_deref(), Some("environment.current.spin"));
    // Only the registry that declares it knows it.
    let path = shoal::resolve("infante/survey-gyre-dvl");
    let src = std::fs::read_to_string(&path)
        .unwrap()
        .replace("kind = \"double_gyre\"", "kind = \"eddy\"");
    let e = shoal::Scenario::parse(&path, &src, &[]).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("environment.current.kind"));
    assert!(
        e.message
            .contains("`eddy` is not one of: constant, shear, tidal, double_gyre"),
        "{}",
        e.message
    );
}
