//! Shared helpers of the integration tests: manoeuvres generated in the
//! test, and small fits.
#![allow(dead_code)]

use ema_sim::{CommandProfile, FaultSchedule, Fidelity, SimConfig, SimResult, simulate};

/// Full stroke of the lever, rad (`2 theta_sat`).
pub const FULL_STROKE_RAD: f64 = 1.048;

/// A sequence of position steps (`levels`, rad, each held `hold_s`), shaped
/// by a second-order filter (`f_n_hz`, damping `zeta`) as a flight control
/// law shapes the pilot's input; sampled every millisecond. The first level
/// is the initial position. Manoeuvre starts are the step instants.
pub fn smooth_steps(levels: &[f64], hold_s: f64, f_n_hz: f64, zeta: f64) -> CommandProfile {
    let dt = 1e-3;
    let wn = 2.0 * std::f64::consts::PI * f_n_hz;
    let total = hold_s * levels.len() as f64;
    let n = (total / dt).round() as usize;
    let (mut x, mut v) = (levels[0], 0.0);
    let mut time_s = Vec::with_capacity(n + 1);
    let mut theta = Vec::with_capacity(n + 1);
    let sub = 10;
    let h = dt / sub as f64;
    for k in 0..=n {
        let t = k as f64 * dt;
        time_s.push(t);
        theta.push(x);
        let idx = ((t / hold_s) as usize).min(levels.len() - 1);
        let r = levels[idx];
        for _ in 0..sub {
            // Semi-implicit Euler on x'' = wn^2 (r - x) - 2 zeta wn x'.
            v += h * (wn * wn * (r - x) - 2.0 * zeta * wn * v);
            x += h * v;
        }
    }
    CommandProfile {
        time_s,
        theta_demand_rad: theta,
        manoeuvre_starts_s: (0..levels.len()).map(|i| i as f64 * hold_s).collect(),
    }
}

/// The normal test manoeuvre: steps of 10-12.5 % of the full stroke about
/// a few set points, 2.5 Hz / 0.8 shaping, 0.6 s each (4.2 s).
pub fn normal_manoeuvre() -> CommandProfile {
    smooth_steps(&[0.0, 0.12, 0.0, -0.11, 0.02, 0.13, 0.03], 0.6, 2.5, 0.8)
}

/// A step profile: `theta0` until `t_step`, then `theta1` (a sharp step).
pub fn step_profile(theta0: f64, theta1: f64, t_step: f64, t_end: f64) -> CommandProfile {
    CommandProfile {
        time_s: vec![0.0, t_step, t_step + 1e-9, t_end],
        theta_demand_rad: vec![theta0, theta0, theta1, theta1],
        manoeuvre_starts_s: vec![0.0, t_step],
    }
}

/// Reference configuration of the given fidelity with seed 1, the PTMs'
/// flags not engaging the fail-safe mode: these tests characterise the
/// plant and the CON lane (large steps the PTMs flag, on purpose), so the
/// actuator must keep running after a flag (`tests/modes.rs` tests the
/// engagement).
pub fn config(fidelity: Fidelity) -> SimConfig {
    let mut c = SimConfig::reference(fidelity, 1);
    c.fail_safe_on_detection = false;
    c
}

/// Runs without faults.
pub fn run(cfg: &SimConfig, profile: &CommandProfile, duration_s: f64) -> SimResult {
    run_with(cfg, profile, &FaultSchedule::new(), duration_s)
}

/// Runs with faults.
pub fn run_with(
    cfg: &SimConfig,
    profile: &CommandProfile,
    faults: &FaultSchedule,
    duration_s: f64,
) -> SimResult {
    simulate(cfg, profile, faults, duration_s, &mut |_| {}).expect("valid run")
}

/// Root-mean-square of the differences.
pub fn rms_diff(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    (a.iter()
        .zip(b)
        .take(n)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        / n as f64)
        .sqrt()
}
