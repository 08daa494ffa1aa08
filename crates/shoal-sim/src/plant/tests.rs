use super::*;
use shoal_hydro::CurrentField;

/// An INFANTE plant whose controller has the true model, these limits
/// and this current estimate; velocity-loop gain 1/s.
fn infante(
    limits: shoal_hydro::ActuatorLimits,
    estimate: [f64; 2],
) -> Marine<shoal_hydro::InfanteParams> {
    let p = shoal_hydro::InfanteParams::default();
    Marine {
        plant: Vessel::new(p).unwrap(),
        controller: ComputedTorque::new(p, limits, estimate).unwrap(),
        k_v: 1.0,
        estimator: None,
        rates: shoal_hydro::RateLimits::unlimited(),
    }
}

#[test]
fn rk4_is_exact_for_a_double_integrator_under_constant_input() {
    let p = PointMass2::default();
    let (x0, v0, a) = ([1.0, -2.0], [0.5, 0.25], [0.3, -0.7]);
    let mut s = p.state_at(x0, v0);
    let dt = 0.01;
    let steps = 1000;
    for _ in 0..steps {
        s = p.step(&s, &a, false, dt, Water::STILL).0;
    }
    let t = dt * steps as f64;
    for k in 0..2 {
        let want = x0[k] + v0[k] * t + 0.5 * a[k] * t * t;
        assert!((s[k] - want).abs() < 1e-12, "{} vs {want}", s[k]);
        assert!((s[2 + k] - (v0[k] + a[k] * t)).abs() < 1e-12);
    }
}

#[test]
fn the_velocity_loop_is_integrated_with_the_plant_not_held() {
    // η̈ = k_v(u − η̇), u held for 1 s, stepped at dt = 0.05 against a
    // fine RK4 of the coupled system (dt = 1e-4). Holding the loop's
    // acceleration over each dt (the old step) is first order in dt and
    // misses by ~1e-2 m here; the closed form agrees to rounding.
    let p = PointMass2 { k_v: 2.0 };
    let (x0, v0, u) = ([1.0, -2.0], [0.5, 0.25], [1.3, -0.7]);
    let coupled = |x: &[f64; 4]| [x[2], x[3], p.k_v * (u[0] - x[2]), p.k_v * (u[1] - x[3])];
    let mut fine = [x0[0], x0[1], v0[0], v0[1]];
    let h = 1e-4;
    for _ in 0..10_000 {
        fine = rk4(&fine, h, |_, x, _| coupled(x));
    }
    let mut s = p.state_at(x0, v0);
    let mut held = s;
    for _ in 0..20 {
        s = p.step(&s, &u, true, 0.05, Water::STILL).0;
        let a = velocity_loop(p.k_v, u, [held[2], held[3]]);
        held = p.step(&held, &a, false, 0.05, Water::STILL).0;
    }
    for k in 0..4 {
        assert!((s[k] - fine[k]).abs() < 1e-10, "{s:?} vs {fine:?}");
    }
    assert!(
        (held[0] - fine[0]).abs() > 1e-3,
        "the held loop is not exact"
    );
}

#[test]
fn double_integrator_step_equals_rk4() {
    // The closed-form step used on the hot path is RK4 with a held input.
    let p = PointMass2::default();
    let s = [1.5, -2.0, 0.3, 0.7];
    let a = [0.2, -0.4];
    let fast = p.step(&s, &a, false, 0.05, Water::STILL).0;
    let slow = rk4(&s, 0.05, |_, x, _| {
        shoal_hydro::DoubleIntegrator.derivative(x, &a, [0.0, 0.0])
    });
    for k in 0..4 {
        assert!((fast[k] - slow[k]).abs() < 1e-15, "{fast:?} vs {slow:?}");
    }
}

#[test]
fn single_integrator_refuses_second_order_laws() {
    assert!(Plant::<2>::accepts(&PointMass1, Order::Second).is_err());
    assert!(Plant::<2>::accepts(&PointMass1, Order::First).is_ok());
}

#[test]
fn marine_pose_round_trip() {
    let m = infante(shoal_hydro::ActuatorLimits::unlimited(), [0.0; 2]);
    let s = m.state_at([1.0, 2.0, 0.7], [1.5, -0.4, 0.1]);
    let (pos, vel) = m.pose(&s);
    assert_eq!(pos, [1.0, 2.0, 0.7]);
    for k in 0..3 {
        assert!((vel[k] - [1.5, -0.4, 0.1][k]).abs() < 1e-12);
    }
}

#[test]
fn marine_step_is_computed_torque_then_rk4_and_keeps_its_trig() {
    let m = infante(shoal_hydro::InfanteParams::default_limits(), [0.1, 0.0]);
    let mut s = m.state_at([0.0, 0.0, 0.3], [2.0, 0.5, 0.2]);
    let mut x = *s.coords();
    let (cmd, cur, dt) = ([0.05, -0.02, 0.01], [0.15, -0.05], 0.02);
    for _ in 0..500 {
        s = m.step(&s, &cmd, false, dt, Water::uniform(cur)).0;
        // The same arithmetic from the plain pieces: libm trig, generic RK4.
        let tau = m.controller.forces(&x, cmd).tau;
        x = rk4(&x, dt, |_, y, _| m.plant.derivative(y, &tau, cur));
        let exact = Trig::of(s.coords()[2]);
        assert!((s.trig().sin - exact.sin).abs() < 1e-13);
        assert!((s.trig().cos - exact.cos).abs() < 1e-13);
        // Four side by side, each gets exactly its own step, whether
        // first- or second-order, and whatever the others do.
        let other = m.state_at([5.0, 1.0, -1.0], [0.3, 1.0, -0.1]);
        let still = m.state_at([0.0, 9.0, 2.0], [0.0, 0.0, 0.0]);
        let group = [&s, &other, &still, &s];
        let cmds = [&cmd, &[0.0, 0.01, 0.0], &[5.0, -3.0, 1.0], &[0.0; 3]];
        // (second-order commands by hydro's grouped step, not the fallback)
        let (xs, trigs) = (group.map(|s| s.coords()), group.map(|s| s.trig()));
        let held = m
            .controller
            .held_steps(&m.plant, xs, trigs, cmds, dt, Water::uniform(cur));
        assert!(held.is_some());
        for first in [false, true] {
            let quad = m.step_group(group, cmds, first, dt, Water::uniform(cur));
            for k in 0..4 {
                assert_eq!(
                    quad[k],
                    m.step(group[k], cmds[k], first, dt, Water::uniform(cur))
                );
            }
        }
    }
    for k in 0..6 {
        assert!(
            (s.coords()[k] - x[k]).abs() < 1e-9 * (1.0 + x[k].abs()),
            "{s:?} vs {x:?}"
        );
    }
}

#[test]
fn a_vessels_velocity_loop_is_integrated_with_it() {
    // INFANTE under a first-order command for 20 s at dt = 0.05 against
    // the same coupled system at dt = 0.0005: fourth order, so they
    // agree closely; holding the loop's torque over each dt (what a
    // second-order command does) is first order and misses by far more.
    let m = infante(shoal_hydro::ActuatorLimits::unlimited(), [0.0; 2]);
    let s0 = m.state_at([0.0, 0.0, 0.2], [1.5, 0.1, 0.0]);
    let u = [1.8, 0.6, 0.05];
    let run = |dt: f64, steps: usize, held: bool| {
        let mut s = s0;
        for _ in 0..steps {
            s = if held {
                let (_, eta_dot) = m.pose(&s);
                let a = velocity_loop(m.k_v, u, eta_dot);
                m.step(&s, &a, false, dt, Water::STILL).0
            } else {
                m.step(&s, &u, true, dt, Water::STILL).0
            };
        }
        *s.coords()
    };
    let fine = run(0.0005, 40_000, false);
    let coarse = run(0.05, 400, false);
    let held = run(0.05, 400, true);
    let gap = |a: &[f64; 6]| (0..2).map(|k| (a[k] - fine[k]).abs()).fold(0.0, f64::max);
    assert!(gap(&coarse) < 1e-4, "coupled: {} m", gap(&coarse));
    assert!(gap(&held) > 10.0 * gap(&coarse), "held: {} m", gap(&held));
}

#[test]
fn carried_trig_stays_within_rounding_of_libm() {
    // Spinning at about 1 rad/s for 10⁵ steps: the carried trig never
    // strays from libm's by more than the documented 1e-13, and is exact
    // at every resynchronisation.
    let m = infante(shoal_hydro::ActuatorLimits::unlimited(), [0.0; 2]);
    let mut s = m.state_at([0.0, 0.0, 0.0], [1.0, 0.0, 1.0]);
    let mut worst: f64 = 0.0;
    for k in 1..=100_000u32 {
        s = m.step(&s, &[0.0, 0.0, 0.0], false, 0.01, Water::STILL).0;
        let exact = Trig::of(s.coords()[2]);
        let dev = (s.trig().sin - exact.sin)
            .abs()
            .max((s.trig().cos - exact.cos).abs());
        worst = worst.max(dev);
        if k % VesselState::RESYNC_STEPS == 0 {
            assert_eq!(s.trig(), exact);
        }
    }
    assert!(s.coords()[5] > 0.5, "still turning: {s:?}");
    assert!(worst < 1e-13, "{worst:e}");
}

#[test]
fn the_on_board_estimate_follows_a_current_step_with_its_time_constant() {
    // INFANTE holding station-keeping commands (zero acceleration) in a
    // 0.3 m/s current it starts not knowing: after T the estimate has
    // covered 1 − e^{−1} of the way, as the filter alone would.
    let mut m = infante(shoal_hydro::ActuatorLimits::unlimited(), [0.0; 2]);
    let t_c = 20.0;
    m.estimator = Some(DvlEstimator::new(t_c).unwrap());
    let field = shoal_hydro::Current::constant([0.3, -0.1]);
    let dt = 0.05;
    let mut s = m.state_at(
        [0.0, 0.0, 0.3],
        [1.5 * 0.3f64.cos(), 1.5 * 0.3f64.sin(), 0.0],
    );
    for k in 0..400 {
        let w = Water::of(&field, k as f64 * dt, 0.0);
        s = m.step(&s, &[0.0, 0.0, 0.0], false, dt, w).0;
    }
    let want = 1.0 - (-1.0f64).exp();
    let e = s.estimate();
    assert!((e[0] / 0.3 - want).abs() < 1e-9, "{e:?}");
    assert!((e[1] / -0.1 - want).abs() < 1e-9, "{e:?}");
    // Without the estimator the state carries no estimate.
    let plain = infante(shoal_hydro::ActuatorLimits::unlimited(), [0.0; 2]);
    let w = Water::of(&field, 0.0, 0.0);
    let p = plain.step(
        &plain.state_at([0.0; 3], [1.5, 0.0, 0.0]),
        &[0.0; 3],
        false,
        dt,
        w,
    );
    assert_eq!(p.0.estimate(), [0.0, 0.0]);
}

#[test]
fn rk4_stages_see_the_current_where_and_when_they_are() {
    // A single integrator drifting in the unsteady double gyre with no
    // command: dη/dt = V_c(η, t). RK4 at dt = 2 s against the same RK4
    // at 0.01 s over 200 s: fourth order, so within 1e-6 m; a current
    // frozen at the step's start would be first order (metres off).
    let gyre = shoal_hydro::current::DoubleGyre {
        speed: 0.3,
        scale: 200.0,
        epsilon: 0.25,
        period: 300.0,
        origin: [0.0, 0.0],
    };
    let field =
        shoal_hydro::Current::new(vec![shoal_hydro::current::Part::DoubleGyre(gyre)]).unwrap();
    let run = |dt: f64| {
        let mut s = PointMass1.state_at([130.0, 60.0], [0.0, 0.0]);
        let steps = (200.0 / dt).round() as usize;
        for k in 0..steps {
            s = PointMass1
                .step(
                    &s,
                    &[0.0, 0.0],
                    true,
                    dt,
                    Water::of(&field, k as f64 * dt, 0.0),
                )
                .0;
        }
        s
    };
    let (coarse, fine) = (run(2.0), run(0.01));
    let moved = (fine[0] - 130.0).hypot(fine[1] - 60.0);
    assert!(moved > 20.0, "the gyre moves it: {moved}");
    let err = (coarse[0] - fine[0]).hypot(coarse[1] - fine[1]);
    assert!(err < 1e-3, "{err}");
    let frozen = {
        let mut s = [130.0, 60.0];
        for k in 0..100 {
            let c = field.velocity(s[0], s[1], 0.0, k as f64 * 2.0);
            s = [s[0] + 2.0 * c[0], s[1] + 2.0 * c[1]];
        }
        s
    };
    assert!((frozen[0] - fine[0]).hypot(frozen[1] - fine[1]) > 100.0 * err);
}

#[test]
fn thruster_slew_rates_hold_each_force_back_step_by_step() {
    let mut m = infante(shoal_hydro::InfanteParams::default_limits(), [0.0; 2]);
    m.rates = shoal_hydro::InfanteParams::default_rate_limits();
    let rho = m.rates.per_s();
    let dt = 0.05;
    for first in [false, true] {
        // From rest, a command far beyond the limits, then its opposite.
        let mut s = m.state_at([0.0, 0.0, 0.0], [1.5, 0.0, 0.0]);
        let (mut slewed, mut steps) = (0, 0);
        // (No yaw acceleration: the heading stays, and with it the axes.)
        for cmd in [[3.0, -3.0, 0.0], [-3.0, 3.0, 0.0]] {
            for _ in 0..100 {
                let (next, act) = m.step(&s, &cmd, first, dt, Water::STILL);
                for k in 0..3 {
                    let moved = (next.tau[k] - s.tau[k]).abs();
                    assert!(moved <= rho[k] * dt * (1.0 + 1e-12), "{k}: {moved}");
                }
                slewed += act.rate_limited as u32;
                steps += 1;
                s = next;
            }
        }
        // Full range in 2 s: 0 to the limit in 20 steps, across to the
        // other in 40; the accelerations end with their forces there.
        assert!((50..100).contains(&slewed), "{slewed} of {steps}");
        if !first {
            assert_eq!([s.tau[0], s.tau[1]], [-800.0, 800.0]);
        }
        // Rate-limited vessels take the one-at-a-time step in groups.
        let cmds = [&[3.0, -3.0, 1.0]; 4];
        let quad = m.step_group([&s; 4], cmds, first, dt, Water::STILL);
        assert_eq!(quad[0], m.step(&s, cmds[0], first, dt, Water::STILL));
    }
}
