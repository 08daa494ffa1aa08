use super::*;
use rand::{Rng, SeedableRng};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn thorp_absorption_at_1_10_and_25_khz() {
    // Hand evaluation of the formula (dB/km):
    // f = 1:  0.11/2 + 44/4101 + 2.75e-4 + 0.003            = 0.069004
    // f = 10: 11/101 + 4400/4200 + 0.0275 + 0.003          = 1.187030
    // f = 25: 68.75/626 + 27500/4725 + 0.171875 + 0.003    = 6.104805
    assert!(close(
        thorp(1.0),
        0.055 + 44.0 / 4101.0 + 2.75e-4 + 0.003,
        1e-12
    ));
    assert!(close(thorp(1.0), 0.069004, 1e-6), "{}", thorp(1.0));
    assert!(close(thorp(10.0), 1.187_030, 1e-6), "{}", thorp(10.0));
    assert!(close(thorp(25.0), 6.104_805, 1e-6), "{}", thorp(25.0));
    // Absorption rises with frequency.
    let mut last = 0.0;
    for f in [0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0] {
        assert!(thorp(f) > last);
        last = thorp(f);
    }
}

#[test]
fn transmission_loss_spreads_and_absorbs() {
    // 1 km at 10 kHz, practical spreading: 1.5·30 dB + 1.187 dB.
    assert!(close(
        transmission_loss(1000.0, 10.0, 1.5),
        45.0 + thorp(10.0),
        1e-12
    ));
    // Spherical spreading over 100 m: 40 dB plus 0.1 km of absorption.
    assert!(close(
        transmission_loss(100.0, 25.0, 2.0),
        40.0 + 0.1 * thorp(25.0),
        1e-12
    ));
    // Within the first metre, the loss at 1 m (no gain from nearness).
    assert_eq!(
        transmission_loss(0.0, 25.0, 1.5),
        transmission_loss(1.0, 25.0, 1.5)
    );
}

#[test]
fn noise_terms_at_reference_points() {
    let a = Ambient {
        shipping: 0.5,
        wind: 0.0,
    };
    let [t, s, w, th] = noise_terms(10.0, a);
    assert!(close(t, 17.0 - 30.0, 1e-12));
    assert!(close(s, 40.0 + 26.0 - 60.0 * 10.03f64.log10(), 1e-12));
    assert!(close(w, 50.0 + 20.0 - 40.0 * 10.4f64.log10(), 1e-12));
    assert!(close(th, -15.0 + 20.0, 1e-12));
    // More shipping and wind, more noise; the sum in power exceeds every
    // term and is at most 6.03 dB (four equal terms) above the largest.
    let busy = Ambient {
        shipping: 1.0,
        wind: 10.0,
    };
    for f in [0.1, 1.0, 10.0, 25.0, 100.0] {
        let n = noise_psd(f, a);
        let terms = noise_terms(f, a);
        let top = terms.iter().cloned().fold(f64::MIN, f64::max);
        assert!(n >= top && n <= top + 10.0 * 4f64.log10() + 1e-12);
        assert!(noise_psd(f, busy) > n);
    }
    // Thermal noise takes over at high frequency, turbulence at low.
    let hi = noise_terms(500.0, a);
    assert!(hi[3] > hi[0] && hi[3] > hi[1] && hi[3] > hi[2]);
    let lo = noise_terms(0.005, a);
    assert!(lo[0] > lo[1] && lo[0] > lo[2] && lo[0] > lo[3]);
}

#[test]
fn bit_error_formulas() {
    // Eb/N0 = 0: a coin toss for the coherent and non-coherent formulas.
    assert!(close(Modulation::Psk.ber(0.0, false), 0.5, 1e-15));
    assert!(close(Modulation::Fsk.ber(0.0, false), 0.5, 1e-15));
    // BPSK at Eb/N0 = 9.6 dB gives 1e-5 (the textbook point);
    // erfc(1) = 0.157299207050285.
    let g = 10f64.powf(0.96);
    assert!(close(Modulation::Psk.ber(g, false), 1.0e-5, 0.1e-5));
    assert!(close(
        Modulation::Psk.ber(1.0, false),
        0.5 * 0.157_299_207_050_285,
        1e-15
    ));
    // Non-coherent FSK: ½e^{−5} at Eb/N0 = 10.
    assert!(close(
        Modulation::Fsk.ber(10.0, false),
        0.5 * (-5.0f64).exp(),
        1e-15
    ));
    // Fading costs: the mean over a Rayleigh fade is worse at high SNR.
    for g in [1.0, 10.0, 100.0] {
        assert!(Modulation::Psk.ber(g, true) > Modulation::Psk.ber(g, false));
        assert!(Modulation::Fsk.ber(g, true) > Modulation::Fsk.ber(g, false));
    }
    assert!(close(Modulation::Fsk.ber(98.0, true), 0.01, 1e-15));
    assert!(close(
        Modulation::Psk.ber(1.0, true),
        0.5 * (1.0 - 0.5f64.sqrt()),
        1e-15
    ));
}

fn budget() -> Budget {
    Budget {
        source_level: 185.0,
        carrier_khz: 25.0,
        bandwidth_hz: 5000.0,
        bit_rate: 500.0,
        modulation: Modulation::Psk,
        spreading: 1.5,
        margin_db: 0.0,
        fading: false,
        ambient: Ambient::default(),
    }
}

#[test]
fn the_bare_sonar_equation_is_optimistic() {
    // The module docs' claim: 40–90 dB at 0.1–2 km for a 185 dB source at
    // 25 kHz.
    let b = budget();
    assert!(
        b.snr_db(100.0) < 90.0 && b.snr_db(100.0) > 60.0,
        "{}",
        b.snr_db(100.0)
    );
    assert!(
        b.snr_db(2000.0) > 40.0 && b.snr_db(2000.0) < 60.0,
        "{}",
        b.snr_db(2000.0)
    );
}

#[test]
fn frame_error_falls_with_snr_and_rises_with_range() {
    let b = budget();
    let mut last = 0.0;
    for d in [10.0, 100.0, 500.0, 1000.0, 2000.0, 4000.0, 8000.0, 16000.0] {
        let fer = b.frame_error(d, 32);
        assert!((0.0..=1.0).contains(&fer) && fer >= last, "{d}: {fer}");
        last = fer;
    }
    // The cancellation-free form is the plain one.
    let snr = 3.0;
    let p = b.ber_at_snr(snr);
    assert!(close(
        b.frame_error_at_snr(snr, 32),
        1.0 - (1.0 - p).powi(256),
        1e-12
    ));
}

#[test]
fn a_calibrated_margin_puts_ten_percent_frame_error_at_the_rated_range() {
    for modulation in [Modulation::Psk, Modulation::Fsk] {
        for fading in [false, true] {
            let mut b = Budget {
                modulation,
                fading,
                ..budget()
            };
            b.margin_db = b.margin_for(2000.0, 32, 0.1);
            assert!(close(b.frame_error(2000.0, 32), 0.1, 1e-9), "{b:?}");
            assert!(b.frame_error(1000.0, 32) < 0.1 && b.frame_error(3000.0, 32) > 0.1);
        }
    }
}

#[test]
fn monte_carlo_frame_errors_match_the_formula() {
    // Bits drawn one by one at the formula's BER: the frame error rate of
    // 20 000 frames lies within the 99 % binomial interval of the formula.
    let b = budget();
    let snr = -3.7; // a BER near 2e-3: a FER of some 40 % for 32 B
    let ber = b.ber_at_snr(snr);
    let fer = b.frame_error_at_snr(snr, 32);
    assert!(fer > 0.2 && fer < 0.8, "{fer}");
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    let n = 20_000;
    let lost = (0..n)
        .filter(|_| (0..256).any(|_| rng.random::<f64>() < ber))
        .count();
    let rate = lost as f64 / n as f64;
    let sd = (fer * (1.0 - fer) / n as f64).sqrt();
    assert!(
        (rate - fer).abs() < 2.576 * sd,
        "{rate} vs {fer} ± {}",
        2.576 * sd
    );
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(128))]

    /// Whatever the modem and water, a frame is never likelier to arrive
    /// from farther away.
    #[test]
    fn delivery_never_rises_with_range(
        sl in 150.0f64..200.0,
        fc in 1.0f64..40.0,
        b in 500.0f64..20000.0,
        r in 50.0f64..15000.0,
        psk in proptest::bool::ANY,
        fading in proptest::bool::ANY,
        margin in 0.0f64..60.0,
        d in 1.0f64..10000.0,
        dd in 0.0f64..5000.0,
    ) {
        let budget = Budget {
            source_level: sl,
            carrier_khz: fc,
            bandwidth_hz: b,
            bit_rate: r,
            modulation: if psk { Modulation::Psk } else { Modulation::Fsk },
            spreading: 1.5,
            margin_db: margin,
            fading,
            ambient: Ambient::default(),
        };
        let near = budget.frame_error(d, 32);
        let far = budget.frame_error(d + dd, 32);
        proptest::prop_assert!(far >= near, "{near} at {d} m, {far} at {} m", d + dd);
    }
}
