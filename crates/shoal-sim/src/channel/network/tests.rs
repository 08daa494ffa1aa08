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
fn every_frame_is_read_once_even_as_the_range_changes() {
    // A receiver reads a frame the first sample `latest` returns it: with
    // the range moving by up to 30 m a sample (20 ms of travel), no frame
    // is skipped and none is read twice.
    let n = net();
    let h = 0.1;
    let slots = 5;
    for slot in 0..slots {
        let mut next = 0u64;
        let mut read = Vec::new();
        for k in 0..=3000u64 {
            let d = 1500.0 + 1400.0 * (k as f64 * 0.37).sin();
            if let Some(f) = n.latest(slot, slots, d, k as f64 * h) {
                if f.index >= next {
                    // The frame started in its own slot, and has arrived.
                    let phase = (f.start / n.slot()).round() as usize % slots;
                    assert_eq!(phase, slot);
                    assert!(f.start + n.airtime() + d / n.sound_speed <= k as f64 * h + 1e-9);
                    read.push(f.index);
                    next = f.index + 1;
                }
            }
        }
        // 300 s: one frame per cycle, every index once, in order.
        let expected: Vec<u64> = (0..read.len() as u64).collect();
        assert_eq!(read, expected, "slot {slot}");
        let last_end = 300.0 - n.airtime() - 2900.0 / n.sound_speed;
        assert!(read.len() as f64 >= (last_end - slot as f64 * n.slot()) / n.cycle(slots));
    }
}

#[test]
fn latest_is_the_newest_frame_when_the_cycle_is_shorter_than_the_window() {
    let n = net();
    let f = n.latest(2, 3, 10.0, 100.0).unwrap();
    let c = n.cycle(3);
    assert!(f.start + n.airtime() <= 100.0 && f.start + c + n.airtime() > 100.0);
    assert!(n.latest(2, 3, 10.0, 2.0 * n.slot()).is_none());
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
