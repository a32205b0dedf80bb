//! The optional low-pass on the measured speed (`control.speed_filter_hz`):
//! off by default; at 200 Hz it removes most of the phase-voltage chatter
//! that resolver quantisation causes at standstill (docs/control.md,
//! "Behaviours to know") and leaves the position hold as it was.

mod common;
use common::*;
use ema_sim::Fidelity;

/// Standard deviation of `x`.
fn std_dev(x: &[f64]) -> f64 {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / x.len() as f64).sqrt()
}

#[test]
fn a_speed_filter_quiets_the_standstill_voltages() {
    let prof = step_profile(0.05, 0.05, 0.1, 2.0);
    let mut cfg = config(Fidelity::Averaged);
    assert_eq!(cfg.control.speed_filter_hz, 0.0, "off by default");
    let plain = run(&cfg, &prof, 2.0);
    cfg.control.speed_filter_hz = 200.0;
    cfg.control.validate().expect("a valid filter");
    let filtered = run(&cfg, &prof, 2.0);
    // The second half: the hold has settled.
    let half = plain.record.len() / 2;
    let vs = |r: &ema_sim::SimResult| std_dev(&r.record.samples.vs_b_v[half..]);
    let lever_err = |r: &ema_sim::SimResult| {
        r.record.samples.theta_lever_rad[half..]
            .iter()
            .map(|t| (t - 0.05).abs())
            .fold(0.0, f64::max)
    };
    println!(
        "standstill vs_b std: {:.2} V plain, {:.2} V filtered; lever error {:.2e} / {:.2e} rad",
        vs(&plain),
        vs(&filtered),
        lever_err(&plain),
        lever_err(&filtered)
    );
    assert!(vs(&plain) > 1.0, "the chatter to remove");
    assert!(vs(&filtered) < 0.5 * vs(&plain));
    assert!(lever_err(&filtered) < 1.5 * lever_err(&plain).max(1e-4));
    // A negative corner frequency is refused, naming the key.
    cfg.control.speed_filter_hz = -1.0;
    let e = cfg.control.validate().unwrap_err();
    assert!(e.to_string().contains("speed_filter_hz"), "{e}");
}
