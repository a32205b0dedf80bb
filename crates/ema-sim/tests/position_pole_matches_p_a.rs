//! The closed loop on small position steps matches the reduced model of
//! equations (2)-(6): the fitted position pole is within 20 % of
//! `p_a = 41.469 rad/s` (20 %: below).
//!
//! Fit: the equivalent first-order pole `p = step / integral(error dt)`.
//! For the reduced model with ideal current tracking,
//! `theta'' + p_v theta' + p_v p_a theta = p_v p_a theta_d`, the area under
//! the error of a step response is exactly `step / p_a` (the sum of the
//! loop's time constants, `p_v / (p_v p_a)`), whatever `p_v`; the CON
//! lane's sampling and delays add their latency to it. The error is taken
//! to the settled
//! position (the proportional loops leave a small static offset from the
//! motor friction). The demand steps just before a position-loop sample, so
//! the area measures the loop, not the wait for the next sample. The
//! aerodynamic load is off: the reduced model and its pole are defined at
//! zero external torque (eq. 13).

mod common;
use common::*;
use ema_sim::Fidelity;

/// The fitted pole of one step response from `theta0` by `step` at 0.1 s.
fn fitted_pole(theta0: f64, step: f64) -> f64 {
    let mut cfg = config(Fidelity::Averaged);
    cfg.plant.aero.dynamic_pressure_pa = 0.0;
    let t_step = 0.1;
    let t_end = 0.5;
    let prof = step_profile(theta0, theta0 + step, t_step - 2e-9, t_end);
    let r = run(&cfg, &prof, t_end);
    let ts = &r.record;
    let n = ts.len();
    let settled: f64 = ts.samples.theta_lever_rad[n - 25..].iter().sum::<f64>() / 25.0;
    let start: f64 = {
        let k0 = (t_step / 0.004) as usize;
        ts.samples.theta_lever_rad[k0 - 5..k0].iter().sum::<f64>() / 5.0
    };
    let moved = settled - start;
    assert!(
        (moved - step).abs() < 0.1 * step.abs(),
        "moved {moved} for a step {step}"
    );
    // Trapezoidal area of the normalised error from the step instant.
    let mut area = 0.0;
    for k in 0..n - 1 {
        let (t0, t1) = (ts.samples.time_s[k], ts.samples.time_s[k + 1]);
        if t0 < t_step - 1e-9 {
            continue;
        }
        let e0 = (settled - ts.samples.theta_lever_rad[k]) / moved;
        let e1 = (settled - ts.samples.theta_lever_rad[k + 1]) / moved;
        area += 0.5 * (e0 + e1) * (t1 - t0);
    }
    1.0 / area
}

/// Within 20 %: the steps' current demand (about 0.6 A) the
/// high-inductance winding reaches only at its voltage-limited slew `V / L`
/// (100 A/s at 28 V), some 5 ms, as long as the speed loop's own time
/// constant, and the reduced model assumes an ideal current loop (within
/// 10 % with the earlier, 0.12 H winding). Measured: 35.7 rad/s.
#[test]
fn fitted_position_pole_is_within_20_percent_of_p_a() {
    let p_a = 41.469;
    for (theta0, step, bound) in [(0.0, 0.005, 0.20), (0.1, -0.005, 0.20), (-0.2, 0.008, 0.20)] {
        let p = fitted_pole(theta0, step);
        println!("step {step} rad from {theta0} rad: fitted pole {p:.2} rad/s (p_a {p_a})");
        assert!(
            ((p - p_a) / p_a).abs() < bound,
            "step {step}: fitted pole {p} vs p_a {p_a}"
        );
    }
}
