use super::*;

#[test]
fn wall_times_read_in_seconds_minutes_hours() {
    assert_eq!(duration_text(0.00314), "0.00314 s");
    assert_eq!(duration_text(12.34), "12.3 s");
    assert_eq!(duration_text(600.0), "10.0 min");
    assert_eq!(duration_text(9000.0), "2.50 h");
}

#[test]
fn stats_of_a_sample() {
    let s = stats(&[1.0, 2.0, 3.0, 4.0]);
    assert_eq!(s[0], Some(2.5));
    assert!((s[1].unwrap() - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
    assert_eq!((s[2], s[3]), (Some(1.0), Some(4.0)));
    assert!(s[4].unwrap() < 2.5 && s[5].unwrap() > 2.5);
    assert_eq!(stats(&[]), [None; 6]);
}
