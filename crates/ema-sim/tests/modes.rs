//! The MON lane's modes in closed loop: a coil fault isolated and the drive
//! reconfigured (fail-operative), a PTM flag engaging the fail-safe mode
//! (every bridge shorting its coil, the surface damped), and a normal run
//! that stays normal.

mod common;
use common::*;
use ema_monitor::Mode;
use ema_sim::{Fault, FaultKind, FaultSchedule, Fidelity, Phase, SimConfig, SimResult};

fn engaged(fidelity: Fidelity) -> SimConfig {
    let mut c = config(fidelity);
    c.fail_safe_on_detection = true;
    c
}

fn with_fault(cfg: &SimConfig, t_s: f64, kind: FaultKind) -> SimResult {
    let mut f = FaultSchedule::new();
    f.push(Fault { time_s: t_s, kind });
    run_with(cfg, &normal_manoeuvre(), &f, 4.0)
}

#[test]
fn a_normal_run_stays_normal() {
    for fid in [Fidelity::Averaged, Fidelity::Switching] {
        let r = run(&engaged(fid), &normal_manoeuvre(), 4.0);
        assert!(r.mode_changes.is_empty(), "{fid:?}: {:?}", r.mode_changes);
        assert!(
            r.record
                .modes()
                .iter()
                .all(|(m, i)| *m == Mode::Normal && i.is_none())
        );
    }
}

#[test]
fn a_coil_fault_is_isolated_and_the_drive_reconfigured() {
    for (kind, spec) in [
        (FaultKind::OpenCoil { phase: Phase::B }, "open_coil:b"),
        (FaultKind::ShortCoil { phase: Phase::B }, "short_coil:b"),
        (FaultKind::OpenCoil { phase: Phase::C }, "open_coil:c"),
    ] {
        let r = with_fault(&engaged(Fidelity::Averaged), 0.5, kind);
        let first = r.mode_changes.first().expect("a mode change");
        assert_eq!(first.mode, Mode::FailOperative, "{spec}");
        assert_eq!(first.isolation_spec(), spec);
        assert!(
            first.time_s > 0.5 && first.time_s < 2.0,
            "{spec} at {}",
            first.time_s
        );
        // The faulty coil's bridge is off: no current is demanded of it,
        // and the actuator still tracks (no PTM flag).
        let ts = &r.record;
        let k = if spec.ends_with('b') { 1 } else { 2 };
        for j in (0..ts.len()).filter(|&j| ts.samples.time_s[j] > first.time_s + 0.01) {
            let d = [
                ts.samples.i_a_demand_a[j],
                ts.samples.i_b_demand_a[j],
                ts.samples.i_c_demand_a[j],
            ];
            assert_eq!(d[k], 0.0, "{spec}");
        }
        // An open coil, reconfigured, leaves the actuator tracking (a
        // short's drag is a matter of the winding: the PTMs may see it).
        if spec.starts_with("open") {
            assert_eq!(r.first_flag_s("olm"), None, "{spec}");
            assert_eq!(r.first_flag_s("ilm"), None, "{spec}");
        }
    }
}

#[test]
fn a_ptm_flag_engages_the_fail_safe_mode_and_the_motor_damps_the_surface() {
    // A jam in the first move: the jam isolator names it (the current at
    // its limit, the output still) and the PTMs flag; the first of them
    // engages the fail-safe mode, and the bridges short every coil.
    // After the jam clears nothing drives the lever: it stays where the
    // shorted motor's braking holds it.
    let cfg = engaged(Fidelity::Averaged);
    let r = with_fault(&cfg, 0.75, FaultKind::Jam);
    let safe = r
        .mode_changes
        .iter()
        .find(|c| c.mode == Mode::FailSafe)
        .expect("fail-safe engaged");
    let flag = r
        .first_flag_s("olm")
        .into_iter()
        .chain(r.first_flag_s("ilm"))
        .chain(r.first_flag_s("jam"))
        .fold(f64::INFINITY, f64::min);
    assert_eq!(
        safe.time_s, flag,
        "the first PTM flag or the jam's isolation engages it"
    );
    assert!(r.first_flag_s("jam").is_some(), "the jam is named");
    let ts = &r.record;
    for j in (0..ts.len()).filter(|&j| ts.samples.time_s[j] > safe.time_s + 0.001) {
        // Every bridge off the PWM: no current or voltage demanded.
        assert_eq!(ts.samples.i_a_demand_a[j], 0.0);
        assert_eq!(ts.samples.v_b_demand_v[j], 0.0);
    }
    // Latched: the mode never leaves fail-safe.
    assert_eq!(r.mode_changes.last().unwrap().mode, Mode::FailSafe);
    // Without a jam, a large step the PTMs flag: after the engagement the
    // motor, braked by its shorted coils, comes to rest within 0.5 s (the
    // high-inductance winding brakes little at speed, so it coasts first),
    // and then the surface floats towards the aerodynamic neutral, slowly
    // (damped); the same run without the engagement reaches the demand.
    let prof = step_profile(-0.3, 0.3, 0.05, 3.0);
    let with = run(&cfg, &prof, 3.0);
    let without = run(&config(Fidelity::Averaged), &prof, 3.0);
    let t_safe = with
        .mode_changes
        .iter()
        .find(|c| c.mode == Mode::FailSafe)
        .expect("the step is flagged")
        .time_s;
    let at = |r: &SimResult, t: f64| {
        let ts = &r.record;
        let j = ts.samples.time_s.iter().position(|&x| x >= t).unwrap();
        (
            ts.samples.motor_speed_rad_s[j],
            ts.samples.theta_lever_rad[j],
        )
    };
    assert!(at(&with, t_safe).0.abs() > 20.0, "moving at the engagement");
    let (w_rest, th_rest) = at(&with, t_safe + 0.5);
    let (w_end, th_end) = at(&with, 2.99);
    assert!(
        w_rest.abs() < 3.0 && w_end.abs() < 3.0,
        "at rest: {w_rest}, {w_end}"
    );
    assert!(
        th_end.abs() < th_rest.abs(),
        "floats towards neutral: {th_rest} -> {th_end}"
    );
    // Damped: less than 0.05 rad/s at the output.
    assert!(w_end.abs() / cfg.plant.gearbox.ratio < 0.05);
    assert!(
        (at(&without, 2.99).1 - 0.3).abs() < 0.01,
        "without: at the demand"
    );
    // The shorted coils carry the braking current.
    let j = with
        .record
        .samples
        .time_s
        .iter()
        .position(|&x| x >= t_safe + 0.01)
        .unwrap();
    let s = &with.record.samples;
    assert!(s.i_a_a[j].abs() + s.i_b_a[j].abs() + s.i_c_a[j].abs() > 0.05);
}
