//! The sensor error model.

use ema_plant::{SensorParams, SensorsParams};

#[test]
fn measure_adds_bias_drift_noise_then_clips_and_quantises() {
    let s = SensorParams {
        bias: 0.1,
        drift_per_s: 0.01,
        noise_std: 0.5,
        quantum: 0.25,
        range: 10.0,
        wrap: false,
    };
    // 1 + 0.1 + 0.02 + 0.5 * 1 = 1.62 -> 1.5 (nearest count); 1.7 -> 1.75
    assert_eq!(s.measure(1.0, 2.0, 1.0), 1.5);
    assert_eq!(s.measure(1.08, 2.0, 1.0), 1.75);
    assert_eq!(s.measure(100.0, 0.0, 0.0), 10.0);
    assert_eq!(s.measure(-100.0, 0.0, 0.0), -10.0);
    let exact = SensorParams { quantum: 0.0, ..s };
    assert!((exact.measure(1.0, 2.0, -1.0) - 0.62).abs() < 1e-12);
}

#[test]
fn resolver_wraps_the_mechanical_angle() {
    let r = SensorsParams::default().resolver;
    let quiet = SensorParams {
        noise_std: 0.0,
        ..r
    };
    let theta = 42.0; // many turns
    let reading = quiet.measure(theta, 0.0, 0.0);
    let wrapped = theta
        - 2.0
            * std::f64::consts::PI
            * ((theta + std::f64::consts::PI) / (2.0 * std::f64::consts::PI)).floor();
    assert!((-std::f64::consts::PI..=std::f64::consts::PI).contains(&reading));
    assert!((reading - wrapped).abs() <= 0.5 * r.quantum + 1e-12);
}

#[test]
fn default_sensors_are_the_fourteen_named_ones_and_valid() {
    let s = SensorsParams::default();
    let names = [
        "svs", "ts", "cs_a1", "cs_b1", "cs_c1", "cs_a2", "cs_b2", "cs_c2", "vs_a", "vs_b", "vs_c",
        "resolver", "rvdt1", "rvdt2",
    ];
    assert_eq!(SensorsParams::NAMES, names);
    for n in names {
        assert!(s.by_name(n).is_some());
    }
    assert!(s.by_name("rvdt3").is_none());
    s.validate().unwrap();
    // RVDT: 16 bit over +-0.6 rad, 20 urad rms, opposite biases.
    assert!((s.rvdt2.quantum - 1.2 / 65536.0).abs() < 1e-15);
    assert_eq!(s.rvdt1.noise_std, 20e-6);
    assert!(s.rvdt1.bias * s.rvdt2.bias < 0.0);
}

#[test]
fn noise_scales_with_the_draw() {
    let s = SensorsParams::default().rvdt2;
    let quiet = SensorParams { quantum: 0.0, ..s };
    let a = quiet.measure(0.1, 1.0, 0.0);
    let b = quiet.measure(0.1, 1.0, 2.0);
    assert!((b - a - 2.0 * s.noise_std).abs() < 1e-15);
}
