//! Each fault does what it should in closed loop: an open coil carries no
//! current; a shorted coil carries a current driven by its back-EMF and
//! brakes the motor; a jam holds the lever; a degraded magnet gives a
//! slower acceleration.

mod common;
use common::*;
use ema_sim::{Fault, FaultKind, FaultSchedule, Fidelity, Phase, SimResult};

fn one(time_s: f64, kind: FaultKind) -> FaultSchedule {
    [Fault { time_s, kind }].into_iter().collect()
}

fn rows_after(r: &SimResult, t: f64) -> impl Iterator<Item = usize> + '_ {
    (0..r.record.len()).filter(move |&k| r.record.samples.time_s[k] >= t)
}

#[test]
fn open_coil_carries_no_current() {
    let prof = normal_manoeuvre();
    for fid in [Fidelity::Averaged, Fidelity::Switching] {
        let t_f = 0.75; // during the first move
        let r = run_with(
            &config(fid),
            &prof,
            &one(t_f, FaultKind::OpenCoil { phase: Phase::A }),
            2.0,
        );
        let ts = &r.record;
        let before = (0..ts.len())
            .filter(|&k| ts.samples.time_s[k] < t_f)
            .map(|k| ts.samples.i_a_a[k].abs())
            .fold(0.0, f64::max);
        assert!(before > 0.05, "phase a carried current before the fault");
        for k in rows_after(&r, t_f) {
            assert_eq!(
                ts.samples.i_a_a[k],
                0.0,
                "{}: open coil current at {}",
                fid.as_str(),
                ts.samples.time_s[k]
            );
        }
        // The other two coils still move the actuator.
        let moved = rows_after(&r, t_f)
            .map(|k| ts.samples.i_b_a[k].abs())
            .fold(0.0, f64::max);
        assert!(moved > 0.05);
    }
}

#[test]
fn shorted_coil_carries_current_and_brakes() {
    let mut cfg = config(Fidelity::Averaged);
    cfg.plant.aero.dynamic_pressure_pa = 0.0;
    let prof = step_profile(-0.45, 0.45, 0.05, 1.6);
    let healthy = run(&cfg, &prof, 1.6);
    let shorted = run_with(
        &cfg,
        &prof,
        &one(0.0, FaultKind::ShortCoil { phase: Phase::B }),
        1.6,
    );
    let cruise = |r: &SimResult| {
        let ts = &r.record;
        let v: Vec<f64> = (0..ts.len())
            .filter(|&k| ts.samples.theta_lever_rad[k].abs() < 0.15)
            .map(|k| ts.samples.motor_speed_rad_s[k])
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    // The same phase open: the same loss of a torque-producing coil, but no
    // circulating current. The difference is the short's braking torque.
    let open = run_with(
        &cfg,
        &prof,
        &one(0.0, FaultKind::OpenCoil { phase: Phase::B }),
        1.6,
    );
    let (w_h, w_s, w_o) = (cruise(&healthy), cruise(&shorted), cruise(&open));
    let i_short = (0..shorted.record.len())
        .filter(|&k| shorted.record.samples.theta_lever_rad[k].abs() < 0.15)
        .map(|k| shorted.record.samples.i_b_a[k].abs())
        .fold(0.0, f64::max);
    println!(
        "cruise motor speed healthy {w_h:.2} rad/s, one coil open {w_o:.2} rad/s, one coil shorted {w_s:.2} rad/s; shorted-coil current peak {i_short:.3} A"
    );
    // Closed form of the steady short-circuit current at the cruise speed,
    // |e| / |R + j omega_e L| (it tends to lambda / L at high speed).
    let i_sc = cfg.plant.short_circuit_current_a(w_s);
    println!("short-circuit current, closed form at the shorted cruise speed: {i_sc:.3} A");
    assert!(
        i_short > 0.8 * i_sc,
        "the shorted coil carries its back-EMF-driven current: {i_short} vs {i_sc}"
    );
    // Against the open coil (the same two coils left, reconfigured by the
    // same drive): the difference is the short's braking torque, which the
    // drive's compensation of the modelled drag cannot cancel at the
    // voltage limit of the cruise. (Against the healthy drive no longer:
    // the per-coil regulation of two coils cruises faster than the
    // three-phase FOC at i_d = 0, as its voltage-limited currents shift
    // towards field weakening.)
    assert!(
        w_s < w_o - 0.1,
        "the short brakes the motor: {w_s} vs {w_o}"
    );
    assert!(w_h > 0.0);
}

#[test]
fn jam_holds_the_lever() {
    let prof = normal_manoeuvre();
    let t_jam = 0.75; // during the first move
    let r = run_with(
        &config(Fidelity::Averaged),
        &prof,
        &one(t_jam, FaultKind::Jam),
        2.0,
    );
    let ts = &r.record;
    let held: Vec<f64> = rows_after(&r, t_jam + 0.004)
        .map(|k| ts.samples.theta_lever_rad[k])
        .collect();
    let spread = held.iter().cloned().fold(f64::MIN, f64::max)
        - held.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread < 1e-9, "lever moved by {spread} rad while jammed");
    // ... while the demand moved on.
    let k_end = ts.len() - 1;
    assert!((ts.samples.theta_demand_rad[k_end] - held[0]).abs() > 0.01);
}

#[test]
fn degraded_magnet_accelerates_slower() {
    let mut cfg = config(Fidelity::Averaged);
    cfg.plant.aero.dynamic_pressure_pa = 0.0;
    let prof = step_profile(-0.2, 0.2, 0.1 - 2e-9, 0.3);
    let healthy = run(&cfg, &prof, 0.3);
    let magnet = run_with(
        &cfg,
        &prof,
        &one(0.0, FaultKind::Magnet { remaining: 0.6 }),
        0.3,
    );
    // Motor speed 4 ms into the move: still accelerating at the current limit.
    let k = (0.104 / 0.004_f64).round() as usize;
    let (w_h, w_m) = (
        healthy.record.samples.motor_speed_rad_s[k],
        magnet.record.samples.motor_speed_rad_s[k],
    );
    println!(
        "motor speed 4 ms into the move: healthy {w_h:.2} rad/s, magnet at 60 % {w_m:.2} rad/s"
    );
    assert!(
        w_m < 0.75 * w_h && w_m > 0.4 * w_h,
        "acceleration should scale about with the flux: {w_m} vs {w_h}"
    );
}
