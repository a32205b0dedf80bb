//! No-load speed: 1.047 rad/s at 28 V within 0.5 % (a large step demand, no
//! aerodynamic load), and it drops in proportion to the supply with a
//! supply-decrease fault. Both also match the plant's closed form
//! (`PlantParams::no_load_speed_estimate_rad_s`) evaluated at the CON
//! lane's modulation limit `m_max * V` within 1 %: the closed form assumes
//! full modulation, the CON lane stops at `m_max` (0.98).

mod common;
use common::*;
use ema_sim::{Fault, FaultKind, FaultSchedule, Fidelity};

/// Mean lever speed over the middle of a large travel, rad/s.
fn cruise_speed(supply_fraction: Option<f64>) -> f64 {
    let mut cfg = config(Fidelity::Averaged);
    cfg.plant.aero.dynamic_pressure_pa = 0.0;
    let (t_step, t_end) = (0.05, 1.6);
    let prof = step_profile(-0.45, 0.45, t_step, t_end);
    let mut faults = FaultSchedule::new();
    if let Some(f) = supply_fraction {
        faults.push(Fault {
            time_s: 0.0,
            kind: FaultKind::Supply { remaining: f },
        });
    }
    let r = run_with(&cfg, &prof, &faults, t_end);
    let ts = &r.record;
    // The lever crosses the middle third of the travel at its top speed.
    let ratio = cfg.plant.gearbox.ratio;
    let v: Vec<f64> = (0..ts.len())
        .filter(|&k| ts.samples.theta_lever_rad[k].abs() < 0.15)
        .map(|k| ts.samples.motor_speed_rad_s[k] / ratio)
        .collect();
    assert!(v.len() > 20, "too few samples in the middle of the travel");
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn no_load_speed_at_28_v_is_1_047_rad_s() {
    let w = cruise_speed(None);
    let cfg = config(Fidelity::Averaged);
    let closed_form = cfg
        .plant
        .no_load_speed_estimate_rad_s(cfg.control.m_max * 28.0);
    println!("no-load speed at 28 V: {w:.4} rad/s (closed form at m_max: {closed_form:.4})");
    assert!(((w - 1.047) / 1.047).abs() < 0.005, "no-load speed {w}");
    assert!(((w - closed_form) / closed_form).abs() < 0.01);
}

#[test]
fn no_load_speed_drops_in_proportion_with_a_supply_fault() {
    let w = cruise_speed(None);
    let w70 = cruise_speed(Some(0.7));
    let cfg = config(Fidelity::Averaged);
    let closed_form = cfg
        .plant
        .no_load_speed_estimate_rad_s(cfg.control.m_max * 0.7 * 28.0);
    println!(
        "no-load speed at 70 % supply: {w70:.4} rad/s ({:.3} of nominal; closed form {closed_form:.4})",
        w70 / w
    );
    assert!((w70 / w - 0.7).abs() < 0.02, "ratio {}", w70 / w);
    assert!(((w70 - closed_form) / closed_form).abs() < 0.01);
}
