use super::*;
use crate::channel::modems::preset;
use proptest::prelude::*;

fn net() -> Network {
    Network::tdma(preset("whoi-psk-500").unwrap().modem())
}

#[test]
fn slot_and_cycle() {
    let n = net();
    // T_f = 0.5 + 256/500 = 1.012 s; guard 0.1 s; 3000 m at 1500 m/s: 2 s.
    assert!((n.airtime() - 1.012).abs() < 1e-12);
    assert!((n.slot() - 3.112).abs() < 1e-12);
    assert!((n.cycle(5) - 5.0 * 3.112).abs() < 1e-12);
    let b = Network {
        leader: LeaderLink::Broadcast,
        ..n
    };
    assert_eq!(b.slots(5), 6);
    assert_eq!(b.slot_of(None), 0);
    assert_eq!(b.slot_of(Some(0)), 1);
    assert_eq!(n.slot_of(Some(0)), 0);
}

#[test]
fn every_frame_arrives_in_exactly_one_window() {
    let n = net();
    let h = 0.1;
    let slots = 5;
    for slot in 0..slots {
        for d in [0.0, 100.0, 1234.5, 2999.0] {
            let mut total = 0;
            let mut last_start = -1.0;
            for k in 1..=2000u64 {
                let (t0, t1) = ((k - 1) as f64 * h, k as f64 * h);
                if let Some(a) = n.arrivals(slot, slots, d, t0, t1) {
                    assert_eq!(a.count, 1);
                    // Its arrival ends in the window; it started in its slot.
                    let end = a.start + n.airtime() + d / n.sound_speed;
                    assert!(end > t0 && end <= t1 + 1e-9, "{end} in ({t0}, {t1}]");
                    let phase = (a.start / n.slot()).round() as usize % slots;
                    assert_eq!(phase, slot);
                    assert!(a.start > last_start);
                    last_start = a.start;
                    total += 1;
                }
            }
            // 200 s: the frames whose arrival ended by then.
            let first_end = slot as f64 * n.slot() + n.airtime() + d / n.sound_speed;
            let expected = ((200.0 - first_end) / n.cycle(slots)).floor() as u64 + 1;
            assert_eq!(total, expected, "slot {slot}, d {d}");
        }
    }
}

#[test]
fn a_window_longer_than_the_cycle_counts_every_frame_and_keeps_the_newest() {
    let n = net();
    let a = n.arrivals(2, 3, 10.0, 0.0, 100.0).unwrap();
    let c = n.cycle(3);
    let first_end = 2.0 * n.slot() + n.airtime() + 10.0 / 1500.0;
    assert_eq!(a.count, ((100.0 - first_end) / c).floor() as u64 + 1);
    assert!(a.start + n.airtime() <= 100.0 && a.start + c + n.airtime() > 100.0);
}

#[test]
fn sending_is_the_senders_own_airtime() {
    let n = net();
    let s = n.slot();
    // Slot 1 of 4 sends over [s, s + T_f], [5s, 5s + T_f], …
    assert!(n.sending(1, 4, s + 0.5, s + 0.6));
    assert!(!n.sending(1, 4, s + n.airtime() + 0.01, 2.0 * s));
    assert!(n.sending(1, 4, 0.0, s + 0.01));
    assert!(!n.sending(1, 4, 0.0, s));
    assert!(n.sending(1, 4, 5.0 * s - 0.1, 5.0 * s + 0.1));
}

#[test]
fn bad_settings_name_their_field() {
    let mut n = net();
    n.modem.budget.bit_rate = -5.0;
    assert_eq!(n.validate().unwrap_err().field, "bit_rate");
    let mut n = net();
    n.max_range = 0.0;
    assert_eq!(n.validate().unwrap_err().field, "max_range");
    let mut n = net();
    n.modem.frame_bytes = 0;
    assert_eq!(n.validate().unwrap_err().field, "frame_bytes");
    let mut n = net();
    n.access = Access::Tdma { guard: f64::NAN };
    assert_eq!(n.validate().unwrap_err().field, "guard");
    let mut n = net();
    n.modem.budget.ambient.shipping = 2.0;
    assert_eq!(n.validate().unwrap_err().field, "shipping");
    assert!(net().validate().is_ok());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Within R_max, no two TDMA frames overlap at a receiver, and no
    /// receiver is sending while a frame arrives.
    #[test]
    fn tdma_never_collides_nor_receives_while_sending(
        slots in 2usize..12,
        ranges in proptest::collection::vec(0.0f64..1.0, 12),
        guard in 0.0f64..0.5,
        cycles in 1u64..4,
    ) {
        let n = Network { access: Access::Tdma { guard }, ..net() };
        for rx in 0..slots {
            let mut spans = Vec::new();
            for tx in (0..slots).filter(|&t| t != rx) {
                let d = ranges[tx] * n.max_range;
                for c in 0..cycles {
                    let start = (c as f64 * slots as f64 + tx as f64) * n.slot();
                    let a0 = start + d / n.sound_speed;
                    let a1 = a0 + n.airtime();
                    prop_assert!(!n.sending(rx, slots, a0, a1), "rx {rx} sends during {a0}..{a1}");
                    spans.push((a0, a1));
                }
            }
            spans.sort_by(|a, b| a.0.total_cmp(&b.0));
            for w in spans.windows(2) {
                prop_assert!(w[0].1 <= w[1].0, "{:?} overlaps {:?}", w[0], w[1]);
            }
        }
    }
}
