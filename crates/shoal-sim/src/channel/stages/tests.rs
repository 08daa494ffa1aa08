use super::*;

fn packet(from: u32, sent: u64) -> Packet {
    Packet {
        route: Route {
            from,
            to: 0,
            range: 10.0,
            sample: sent,
        },
        sent,
    }
}

/// Drives one link's chain over `n` packets: the losses, in order.
fn losses(ge: &GilbertElliott, n: u64, seed: u128) -> Vec<bool> {
    let mut rng = StageRng::new(seed, 7);
    let mut link = ChainState::default();
    (0..n)
        .map(|k| Stage::drops(ge, &packet(3, k), &mut link, &mut rng))
        .collect()
}

#[test]
fn gilbert_elliott_loses_its_stationary_fraction_in_bursts_of_its_mean_length() {
    // π_B = 0.02 / (0.02 + 0.2) = 1/11; Gilbert's model: loss = π_B.
    let ge = GilbertElliott::gilbert(0.02, 0.2);
    assert!((ge.mean_loss() - 1.0 / 11.0).abs() < 1e-15);
    assert_eq!(ge.mean_burst(), 5.0);
    let n = 400_000;
    let lost = losses(&ge, n, 11);
    let rate = lost.iter().filter(|&&l| l).count() as f64 / n as f64;
    // Correlated draws: the spread is that of ~n/(1/p + 1/r) independent
    // spells, about 4e-3 at 3σ here; 0.01 is generous and still fails a
    // Bernoulli stage of another rate.
    assert!((rate - ge.mean_loss()).abs() < 0.01, "rate {rate}");
    // Bursts: runs of consecutive losses average 1/p_bg packets.
    let mut runs = Vec::new();
    let mut run = 0u64;
    for &l in &lost {
        if l {
            run += 1;
        } else if run > 0 {
            runs.push(run);
            run = 0;
        }
    }
    let mean_run = runs.iter().sum::<u64>() as f64 / runs.len() as f64;
    assert!((mean_run - 5.0).abs() < 0.3, "mean burst {mean_run}");
    // Independent losses at the same rate would give runs of 1/(1-π_B) ≈ 1.1.
    assert!(mean_run > 3.0);
}

#[test]
fn gilbert_elliott_with_partial_losses_matches_its_mean() {
    let ge = GilbertElliott {
        p_gb: 0.1,
        p_bg: 0.3,
        loss_good: 0.05,
        loss_bad: 0.6,
    };
    // π_B = 0.25: 0.75 * 0.05 + 0.25 * 0.6 = 0.1875.
    assert!((ge.mean_loss() - 0.1875).abs() < 1e-15);
    let n = 200_000;
    let rate = losses(&ge, n, 5).iter().filter(|&&l| l).count() as f64 / n as f64;
    assert!((rate - 0.1875).abs() < 0.01, "rate {rate}");
}

#[test]
fn gilbert_elliott_draws_the_same_values_on_every_run() {
    let ge = GilbertElliott::gilbert(0.05, 0.25);
    assert_eq!(losses(&ge, 1000, 3), losses(&ge, 1000, 3));
    assert_ne!(losses(&ge, 1000, 3), losses(&ge, 1000, 4));
}

#[test]
fn a_stateful_stage_keeps_one_state_per_sender() {
    // Through the erased view the channel uses: two senders' chains at one
    // receiver move independently, each created at its first packet.
    let ge = GilbertElliott::gilbert(0.5, 0.5);
    let mut mem = Erased::memory(&ge);
    assert!(mem.is_some());
    let mut rng = StageRng::new(1, 1);
    for k in 0..10 {
        Erased::drops(&ge, &packet(2, k), mem.as_mut(), &mut rng);
    }
    Erased::drops(&ge, &packet(0, 10), mem.as_mut(), &mut rng);
    let links = mem
        .as_mut()
        .unwrap()
        .as_any()
        .downcast_mut::<Links<ChainState>>()
        .unwrap();
    let senders: Vec<u32> = links.by_sender.iter().map(|(s, _)| *s).collect();
    assert_eq!(senders, vec![0, 2]);
    assert!(links.by_sender.iter().all(|(_, c)| *c != ChainState::Unset));
    // Stateless stages keep nothing.
    assert!(Erased::memory(&Loss(0.1)).is_none());
}

#[test]
fn stages_refuse_bad_settings_by_their_keys() {
    let field = |s: &dyn Erased| s.validate().unwrap_err().field;
    assert_eq!(field(&Loss(1.0)), "loss");
    assert_eq!(field(&Latency(-1.0)), "latency");
    assert_eq!(field(&Propagation { sound_speed: 0.0 }), "sound_speed");
    assert_eq!(field(&PositionNoise(f64::NAN)), "noise_pos");
    assert_eq!(field(&VelocityNoise(-0.1)), "noise_vel");
    assert_eq!(field(&GilbertElliott::gilbert(1.5, 0.5)), "p_gb");
    assert_eq!(field(&GilbertElliott::gilbert(0.1, 0.0)), "p_bg");
    let mut ge = GilbertElliott::gilbert(0.1, 0.2);
    ge.loss_good = f64::NAN;
    assert_eq!(field(&ge), "loss_good");
    ge.loss_good = 1.0;
    assert_eq!(field(&ge), "loss_bad");
    assert!(Stage::validate(&GilbertElliott::gilbert(0.1, 0.2)).is_ok());
    assert_eq!(
        Stage::validate(&Loss(1.5)).unwrap_err().to_string(),
        "loss: 1.5 must be in [0, 1)"
    );
}
