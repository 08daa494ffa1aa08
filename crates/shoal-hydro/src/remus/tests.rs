use super::*;
use proptest::prelude::*;

struct Case {
    x: [f64; 15],
    u: [f64; 3],
    current: [f64; 2],
    xdot: [f64; 15],
}

/// States, commands and currents drawn at random (seeded) and the
/// derivative Fossen's `remus100.py` computed for them (Python
/// Vehicle Simulator at commit c717e07: `dynamics` with a unit step,
/// `ν̇ = ν(1) − ν(0)`, and `Rzyx`, `Tzyx` for `η̇`). The last two run the
/// propeller astern (its braking branch); the last one also goes astern.
const REFERENCE: [Case; 8] = [
    Case {
        x: [
            15.093447303985371,
            -42.756371333245724,
            21.435280172267568,
            -0.08058664985244868,
            -0.35360086018023457,
            0.04461439913652132,
            0.2862400144165652,
            -0.039812589802568465,
            -0.2580867458552286,
            -0.24557219199368097,
            -0.04528848651449163,
            0.19611127480322282,
            -0.1880990194251772,
            -0.13838051769649273,
            941.1498336083839,
        ],
        u: [0.2686253654742034, 0.04626176917049918, 604.9377238424397],
        current: [-0.09447179438612038, -0.13149903026387363],
        xdot: [
            0.3588425816963982,
            -0.044499269834721765,
            -0.13920838010610137,
            -0.31907047322231524,
            -0.029354659155667158,
            0.21225216240391168,
            1.020167964586805,
            0.03969446692184177,
            0.10823516673138184,
            4.4681817675081925,
            0.22960086449950745,
            -0.44738236146485283,
            4.567243848993805,
            1.8464228686699191,
            -336.2121097659442,
        ],
    },
    Case {
        x: [
            35.84684590486795,
            -21.039071366832374,
            5.770203334297501,
            -0.22932465715297898,
            -0.15321454071845253,
            1.8967581547201888,
            0.6156706738250561,
            0.04896009819747976,
            0.08334808135571042,
            -0.07656147436456126,
            0.028646679425734678,
            -0.2623266150160061,
            -0.22019941501688367,
            -0.14702064359033673,
            1020.5999597726789,
        ],
        u: [-0.0434446165983583, -0.11151169777392508, 892.9818418491491],
        current: [-0.46736840872456775, -0.14083777307713405],
        xdot: [
            -0.2545346576785283,
            0.5449584605878829,
            0.16317707180711064,
            -0.03610667191735224,
            -0.03173535004006398,
            -0.26507610942284865,
            1.008498660022792,
            0.8922332085376634,
            -0.06964391258536319,
            12.394872495240307,
            0.04514424195070717,
            1.6417730814993703,
            1.7675479841852537,
            0.35508945816411647,
            -127.61811792352978,
        ],
    },
    Case {
        x: [
            29.43794815224912,
            19.899443372957123,
            9.763860428886115,
            0.04465422615520259,
            0.020157203049161132,
            2.250824973440573,
            1.8777241657102004,
            -0.12723734106588808,
            0.2881049084955492,
            -0.22916053304702272,
            -0.04912630692886366,
            0.15428455773914962,
            -0.17400773266974762,
            -0.0055184497620971995,
            58.81088557115649,
        ],
        u: [0.10092951392063709, 0.15874251972768788, 873.8645589230106],
        current: [0.06970526671651278, -0.21560425677296344],
        xdot: [
            -1.0752423465037122,
            1.5521745122107966,
            0.24423349827814533,
            -0.22609747723149792,
            -0.055964504306616994,
            0.15196866571065754,
            -0.9050159373481973,
            0.00942931090120383,
            -0.47110517265635177,
            0.5440849124865857,
            0.10732084062919418,
            -0.8436368785405447,
            2.7493724659038468,
            1.6426096948978508,
            815.0536733518541,
        ],
    },
    Case {
        x: [
            19.52953662736593,
            9.436987710501846,
            23.19580817129969,
            -0.026276801219152157,
            0.27197422441003316,
            2.668086570647624,
            1.290426176065182,
            0.0984913232848047,
            -0.26359834344166816,
            0.12089521278265436,
            0.08827731271660127,
            0.29585756367998045,
            0.16096239330485745,
            -0.10770223395292539,
            578.6871636700662,
        ],
        u: [0.10119162953051292, -0.28646224316664687, 704.0853116071429],
        current: [0.17068022023669294, -0.4030925603034668],
        xdot: [
            -1.0843548633123254,
            0.452759281057803,
            -0.6029659253463008,
            0.202730049723786,
            0.09602013381928177,
            0.30463364286570044,
            -0.3849424768755333,
            -0.008329390208810558,
            0.3897831613848116,
            2.1703654498117704,
            -0.1257047695290468,
            -0.8226660501091749,
            -0.5977076377434454,
            -1.7876000921372148,
            125.39814793707671,
        ],
    },
    Case {
        x: [
            -44.10455806686896,
            26.823298847252076,
            5.173608880747369,
            -0.15143109978185143,
            -0.08724023749341836,
            2.2285318447577964,
            0.38533699276031885,
            -0.030487559430401434,
            0.029663945486422427,
            0.23003029586490747,
            0.1915679027014448,
            0.2183906818191091,
            -0.11078946774305143,
            -0.04235174139415071,
            538.1567479974372,
        ],
        u: [0.23051569631893015, 0.27463872237839476, 230.15438133144116],
        current: [-0.06229032090238923, -0.05639131435918802],
        xdot: [
            -0.2125541088231952,
            0.317137549169719,
            0.06736887011380752,
            0.21367548110104692,
            0.2223205303167655,
            0.18770672075468667,
            0.25308556921328174,
            0.10278993650556785,
            0.05739769145654386,
            5.791985072392909,
            -0.17535331293736267,
            -0.58828950324277,
            3.4130516406198157,
            3.1699046377254545,
            -308.00236666599596,
        ],
    },
    Case {
        x: [
            -26.66639163191389,
            -1.5037269658643382,
            23.564940149290226,
            -0.14235202842087724,
            -0.39672511729194887,
            -0.48632099324803235,
            1.0492832176578684,
            0.03980473422383518,
            0.27185875531505715,
            0.11429619428158672,
            0.00929485984246703,
            0.07055564964547661,
            0.08810004122475068,
            -0.2230035533881049,
            1349.2995150869283,
        ],
        u: [0.1679816944236437, 0.2247079104806859, 1216.7565098247633],
        current: [-0.009967373689955364, -0.08754326599060178],
        xdot: [
            0.8020233435605615,
            -0.33581015177023815,
            0.6484419549339161,
            0.08558916017278877,
            0.019210695754478705,
            0.07429358715487423,
            1.6019445174114486,
            -0.007411652745739461,
            -0.17520506298042993,
            5.655019452519952,
            0.3028965841300112,
            -0.14391669482005795,
            0.7988165319889301,
            4.477114638687907,
            -132.54300526216502,
        ],
    },
    Case {
        x: [
            -39.64629062896758,
            13.428956568570904,
            2.4899128647475033,
            -0.2595914304941851,
            -0.23298945164306845,
            -2.026180873367416,
            0.9821234001343897,
            -0.2684546376658398,
            -0.299860030859186,
            -0.20924104063234322,
            -0.23912137918644208,
            -0.0818340467792574,
            -0.23724955666692715,
            0.18716618868690982,
            342.2069633654362,
        ],
        u: [
            -0.21086970880146513,
            -0.14864534606575364,
            529.7690577318948,
        ],
        current: [0.15797744297297348, -0.11633326761944596],
        xdot: [
            -0.7448514095587642,
            -0.7560468771049891,
            0.011823746479843833,
            -0.2050377281148747,
            -0.2521152303011096,
            -0.018205045526828157,
            -0.28435501665281304,
            0.9563000585170371,
            0.00534958529666818,
            13.591471543531792,
            0.4754406673259254,
            0.40272957963829137,
            0.2637984786546202,
            -3.3581153475266348,
            187.5620943664586,
        ],
    },
    Case {
        x: [
            34.893692648461496,
            49.31027217047139,
            18.639578366397348,
            -0.009699206150238338,
            -0.33129227075506756,
            -2.386874299510989,
            -0.3,
            -0.14114586496969195,
            0.1973132268729363,
            -0.2031368336841411,
            -0.2861425673728511,
            0.27059134372482124,
            0.014128697521062383,
            -0.17669873055045465,
            129.51727764634302,
        ],
        u: [
            -0.2837745051466989,
            0.016865664562983884,
            1492.2143951464334,
        ],
        current: [-0.13048489834463245, -0.12699387377451793],
        xdot: [
            0.15834912434757079,
            0.3400410630495129,
            0.09029006011498743,
            -0.29716221814106986,
            -0.2835046280292699,
            0.2890729025173227,
            1.6706732406318867,
            0.11445529486658747,
            0.09572851230649065,
            1.3917284815890247,
            0.5121042755802893,
            -0.824813668494565,
            -2.979032026677613,
            1.9356439511343853,
            1362.6971175000904,
        ],
    },
];

#[test]
fn the_derivative_matches_fossen_s_reference_implementation() {
    let m = Remus100::new(Remus100Params::default()).unwrap();
    for (k, c) in REFERENCE.iter().enumerate() {
        let got = m.derivative(&c.x, &c.u, c.current);
        for i in 0..15 {
            let (a, b) = (got[i], c.xdot[i]);
            assert!(
                (a - b).abs() <= 1e-9 * b.abs().max(1e-3),
                "case {k}, state {i}: {a} vs {b}"
            );
        }
    }
}

fn rk4(m: &Remus100, x: [f64; 15], u: [f64; 3], dt: f64) -> [f64; 15] {
    crate::plain_rk4(m, x, u, dt, [0.0, 0.0])
}

#[test]
fn full_rpm_flies_it_at_about_two_and_a_half_metres_per_second() {
    // Fossen sizes the propeller map for 2.5 m/s at 1525 rpm.
    let m = Remus100::new(Remus100Params::default()).unwrap();
    let mut x = [0.0; 15];
    x[2] = 20.0;
    for _ in 0..6000 {
        x = rk4(&m, x, [0.0, 0.0, 1525.0], 0.05);
    }
    let u = x[6];
    assert!((u - 2.5).abs() < 0.1, "steady surge {u} m/s");
    assert!((x[14] - 1525.0).abs() < 1e-6);
    // Straight and level but for the propeller's torque, which the
    // restoring moment balances at a small roll (about 1 degree) that
    // barely couples into sway and yaw.
    assert!(x[3].abs() < 2f64.to_radians(), "roll {}", x[3]);
    assert!(
        x[7].abs() < 1e-3 && x[8].abs() < 1e-9 && x[11].abs() < 1e-6,
        "{x:?}"
    );
}

#[test]
fn the_rudder_turns_it_to_starboard_for_a_positive_angle() {
    // Y_r = −q A C_L δ_r acts at x_r = −L/2: a positive angle pushes the
    // stern to port and yaws the bow to starboard (r > 0, NED).
    let m = Remus100::new(Remus100Params::default()).unwrap();
    let turn = |delta: f64| {
        let mut x = [0.0; 15];
        x[2] = 20.0;
        x[6] = 1.5;
        for _ in 0..400 {
            x = rk4(&m, x, [delta, 0.0, 1000.0], 0.05);
        }
        x[11]
    };
    let (right, left) = (turn(0.1), turn(-0.1));
    assert!(right > 0.01 && left < -0.01, "{right} {left}");
    // Mirror images but for the propeller torque's small roll.
    assert!((right + left).abs() < 0.05 * right, "{right} {left}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]
    /// The mass matrices have the pattern `coupled_mul` assumes, for
    /// any CG depth.
    #[test]
    fn mass_matrices_couple_only_surge_pitch_and_sway_roll(z_g in 0.001f64..0.1) {
        let m = Remus100::new(Remus100Params { z_g, ..Remus100Params::default() }).unwrap();
        let on = |i: usize, j: usize| i == j || matches!((i, j), (0, 4) | (4, 0) | (1, 3) | (3, 1));
        for mat in [m.m_rb, m.m_inv, m.mass()] {
            for i in 0..6 {
                for j in 0..6 {
                    prop_assert!(on(i, j) || mat[(i, j)] == 0.0, "({i}, {j}) = {}", mat[(i, j)]);
                }
            }
        }
    }

    /// The fast `atan2` is libm's within a few ulps.
    #[test]
    fn fast_atan2_is_libm_s(y in -10.0f64..10.0, x in -10.0f64..10.0) {
        let (a, b) = (atan2(y, x), y.atan2(x));
        prop_assert!((a - b).abs() <= 4.0 * f64::EPSILON * b.abs().max(1e-300), "{a} vs {b}");
    }

    /// Four states in SIMD lanes give each state's one-vehicle
    /// derivative bit for bit: every branch of the model (fins and
    /// propeller at and past their limits, ahead and astern, every
    /// quadrant of the angle of attack, the cross-flow sign change
    /// anywhere along the hull, a vehicle at rest) in one lane or
    /// another.
    #[test]
    fn four_derivatives_in_lanes_are_four_derivatives(
        nu in proptest::array::uniform4(proptest::array::uniform6(-2.0f64..2.0)),
        ang in proptest::array::uniform4(proptest::array::uniform3(-1.2f64..1.2)),
        act in proptest::array::uniform4(proptest::array::uniform3(-1.5f64..1.5)),
        u in proptest::array::uniform4(proptest::array::uniform3(-1.5f64..1.5)),
        current in proptest::array::uniform2(-0.5f64..0.5),
        rest in 0usize..5,
    ) {
        let m = Remus100::new(Remus100Params::default()).unwrap();
        let dmax = m.p.delta_max;
        let state = |k: usize| {
            let mut x = [0.0; 15];
            x[2] = 20.0;
            x[3..6].copy_from_slice(&ang[k]);
            if k != rest {
                x[6..12].copy_from_slice(&nu[k]);
            }
            // Fins to ±1.5 δ_max and the propeller to ±1.5 n_max.
            x[12] = act[k][0] * dmax;
            x[13] = act[k][1] * dmax;
            x[14] = act[k][2] * m.p.n_max;
            x
        };
        let cmd = |k: usize| [u[k][0] * dmax, u[k][1] * dmax, u[k][2] * m.p.n_max];
        let xs = [state(0), state(1), state(2), state(3)];
        let us = [cmd(0), cmd(1), cmd(2), cmd(3)];
        let att = xs.map(|x| Attitude::of_state(&x));
        let lanes = m.derivative_lanes(
            &crate::lanes::pack([&xs[0], &xs[1], &xs[2], &xs[3]]),
            &crate::lanes::pack([&us[0], &us[1], &us[2], &us[3]]),
            current.map(f64x4::splat),
            &Attitude::pack([&att[0], &att[1], &att[2], &att[3]]),
        );
        let got = crate::lanes::unpack(&lanes);
        for k in 0..4 {
            let one = m.derivative_at(&xs[k], &us[k], current, &att[k]);
            for i in 0..15 {
                prop_assert_eq!(got[k][i].to_bits(), one[i].to_bits(), "lane {}, state {}", k, i);
            }
        }
    }

    /// The closed-form cross-flow sums equal the reference's strip by
    /// strip sum.
    #[test]
    fn cross_flow_in_closed_form_is_the_strip_sum(
        v in -2.0f64..2.0,
        r in prop_oneof![Just(0.0), -1.0f64..1.0],
    ) {
        let m = Remus100::new(Remus100Params::default()).unwrap();
        let nu = Vec6::from([1.0, v, 0.0, 0.0, 0.0, r]);
        let (l, t) = (1.6, 0.19);
        let dx = l / 20.0;
        let (mut yh, mut nh, mut x) = (0.0, 0.0, -l / 2.0);
        for _ in 0..=20 {
            let a = v + x * r;
            yh -= 0.5 * RHO * t * m.cd_2d * a.abs() * a * dx;
            nh -= 0.5 * RHO * t * m.cd_2d * x * a.abs() * a * dx;
            x += dx;
        }
        let f = m.cross_flow(nu[1], nu[5]);
        let scale = 1.0 + yh.abs() + nh.abs();
        prop_assert!((f.0 - yh).abs() < 1e-12 * scale, "{} vs {yh}", f.0);
        prop_assert!((f.1 - nh).abs() < 1e-12 * scale, "{} vs {nh}", f.1);
    }

    /// `C(ν)` is skew-symmetric, so it does no work; the damping and the
    /// cross-flow drag only take energy out.
    #[test]
    fn coriolis_is_skew_and_damping_dissipates(
        nu in proptest::array::uniform6(-2.0f64..2.0),
    ) {
        let m = Remus100::new(Remus100Params::default()).unwrap();
        let nu = Vec6::from(nu);
        let c = m.coriolis(&nu);
        prop_assert!((c + c.transpose()).abs().max() < 1e-12);
        prop_assert!(nu.dot(&(c * nu)).abs() < 1e-9 * (1.0 + nu.norm_squared()));
        // The derivative's matrix-free C(ν)ν is the matrix's.
        let fast = Vec6::from(m.coriolis_force(&nu.into()));
        prop_assert!((fast - c * nu).abs().max() < 1e-12 * (1.0 + (c * nu).abs().max()), "{fast} vs {}", c * nu);
        let u_r = nu.fixed_rows::<3>(0).norm();
        prop_assert!(nu.dot(&(m.damping(u_r) * nu)) >= 0.0);
        let (y, n) = m.cross_flow(nu[1], nu[5]);
        prop_assert!(nu[1] * y + nu[5] * n <= 0.0);
        let alpha = nu[2].atan2(nu[0]);
        let (x, z) = m.lift_drag(alpha, u_r, (nu[0], nu[2]));
        prop_assert!(nu[0] * x + nu[2] * z <= 1e-9 * (1.0 + nu.norm_squared()));
    }
}

#[test]
fn with_no_thrust_its_energy_only_falls() {
    // E = ½ νᵀMν + z_g W (1 − cos φ cos θ): kinetic plus the restoring
    // potential; with no thrust, fins at zero and still water nothing
    // feeds it.
    let m = Remus100::new(Remus100Params::default()).unwrap();
    let mass = m.mass();
    let energy = |x: &[f64; 15]| {
        let nu = Vec6::from_column_slice(&x[6..12]);
        0.5 * nu.dot(&(mass * nu)) + 0.02 * m.weight * (1.0 - x[3].cos() * x[4].cos())
    };
    let mut x = [0.0; 15];
    x[3..12].copy_from_slice(&[0.3, -0.2, 0.5, 1.8, 0.2, -0.1, 0.3, 0.2, -0.2]);
    let mut e = energy(&x);
    for _ in 0..2000 {
        x = rk4(&m, x, [0.0, 0.0, 0.0], 0.01);
        let next = energy(&x);
        assert!(next <= e * (1.0 + 1e-9), "{next} > {e}");
        e = next;
    }
    assert!(
        e < 0.5
            * energy(&{
                let mut s = [0.0; 15];
                s[3..12].copy_from_slice(&[0.3, -0.2, 0.5, 1.8, 0.2, -0.1, 0.3, 0.2, -0.2]);
                s
            })
    );
}

#[test]
fn parameters_that_cannot_make_a_vehicle_are_refused() {
    let bad = Remus100Params {
        length: 0.0,
        ..Remus100Params::default()
    };
    assert!(matches!(
        Remus100::new(bad),
        Err(HydroError::NotPositive { name: "length", .. })
    ));
    let unstable = Remus100Params {
        z_g: -0.01,
        ..Remus100Params::default()
    };
    assert!(Remus100::new(unstable).is_err());
}

/// `rk4_group` equals `rk4_at` vehicle by vehicle, bit for bit, in SIMD
/// lanes (`G = GROUP`) and one at a time (`G = 2`), on the common path and
/// when one vehicle turns beyond the Taylor range (the group then falls
/// back), in a current that varies with depth (each lane its own).
#[test]
fn grouped_rk4_is_each_vehicle_s_own_step() {
    use crate::current::{Current, Part, Profile, Shear};
    use crate::Water;
    let m = Remus100::new(Remus100Params::default()).unwrap();
    let field = Current::new(vec![Part::Shear(Shear {
        surface: [0.3, -0.1],
        water_depth: 80.0,
        profile: Profile::Linear,
    })])
    .unwrap();
    let mut x = [[0.0; 15]; 4];
    for (k, s) in x.iter_mut().enumerate() {
        s[0] = 10.0 * k as f64;
        s[2] = 20.0 + 3.0 * k as f64;
        s[5] = 0.7 * k as f64;
        s[6] = 1.5;
        s[11] = 0.1;
        s[14] = 1200.0;
    }
    let u = [
        [0.1, 0.0, 1300.0],
        [-0.2, 0.1, 1000.0],
        [0.0, -0.1, 1500.0],
        [0.3, 0.3, 0.0],
    ];
    let dt = 0.05;
    for turn in [0.1, 4.0] {
        x[1][11] = turn;
        let a = x.map(|s| Attitude::of_state(&s));
        let w = Water::of(&field, 12.0, 0.0);
        let four = m.rk4_group(
            [&x[0], &x[1], &x[2], &x[3]],
            [&u[0], &u[1], &u[2], &u[3]],
            [&a[0], &a[1], &a[2], &a[3]],
            dt,
            w,
        );
        let two = m.rk4_group([&x[2], &x[1]], [&u[2], &u[1]], [&a[2], &a[1]], dt, w);
        for k in 0..4 {
            assert_eq!(
                four[k],
                m.rk4_at(&x[k], &u[k], &a[k], dt, w),
                "vehicle {k}, r = {turn}"
            );
        }
        assert_eq!(two, [four[2], four[1]]);
    }
}
