//! The rate requirement in closed loop (docs/actuator.md): the actuator
//! moves at Table 1's 1.047 rad/s, the CON lane's cap, unloaded at 28 V
//! and under the design hinge moment (1.9 N m) at 22 V, the low end of the
//! supply range; with a 30 % supply decrease (FM4, 19.6 V) under that load
//! it falls below the cap, to the plant's closed form
//! (`PlantParams::loaded_motor_speed_rad_s`, at the CON lane's modulation
//! limit `m_max`). The speed loop is proportional (eq. 5), so the cruise
//! sits below the cap by its droop against the friction and the load (0.6 %
//! unloaded, 3.4 % under 1.9 N m).

mod common;
use common::*;
use ema_sim::{Fault, FaultKind, FaultSchedule, Fidelity};

const RATE: f64 = 1.047;

/// Mean lever speed over the middle of a large travel, rad/s, at the supply
/// fraction given, against a constant hinge moment `load_nm` opposing the
/// motion.
fn cruise_speed(supply_fraction: Option<f64>, load_nm: f64) -> f64 {
    let mut cfg = config(Fidelity::Averaged);
    cfg.plant.aero.dynamic_pressure_pa = 0.0;
    cfg.plant.aero.hinge_moment_offset_nm = -load_nm;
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
fn the_rate_holds_at_28_v_unloaded_and_at_22_v_under_the_design_load() {
    let cfg = config(Fidelity::Averaged);
    assert_eq!(
        cfg.control.omega_m_cmd_max_rad_s,
        RATE * cfg.plant.gearbox.ratio
    );
    let w = cruise_speed(None, 0.0);
    let w22 = cruise_speed(Some(22.0 / 28.0), 1.9);
    // The proportional speed loop's droop: the current of the friction and
    // the load over its gain `K_w K_t`, at the output.
    let p = &cfg.plant;
    let droop = |load_nm: f64| {
        let w_m = RATE * p.gearbox.ratio;
        let t =
            p.motor_friction_nm(w_m) + load_nm / (p.gearbox.ratio * p.gearbox.efficiency_driving);
        t / (cfg.control.k_w * p.torque_constant_nm_per_a()) / p.gearbox.ratio
    };
    println!(
        "cruise at 28 V unloaded {w:.4} rad/s (cap less droop {:.4}), at 22 V under 1.9 N m \
         {w22:.4} rad/s ({:.4})",
        RATE - droop(0.0),
        RATE - droop(1.9)
    );
    for (x, load) in [(w, 0.0), (w22, 1.9)] {
        assert!(x <= RATE, "cruise {x}");
        assert!(
            (x - (RATE - droop(load))).abs() < 0.015 * RATE,
            "cruise {x} under {load} N m"
        );
    }
    // The voltage margin: unloaded at 28 V the bus would allow far more.
    let free = cfg
        .plant
        .no_load_speed_estimate_rad_s(cfg.control.m_max * 28.0);
    assert!(free > 1.3 * RATE, "{free}");
}

#[test]
fn a_supply_decrease_under_load_falls_below_the_rate_as_the_closed_form_says() {
    let cfg = config(Fidelity::Averaged);
    let w70 = cruise_speed(Some(0.7), 1.9);
    let closed_form = cfg
        .plant
        .loaded_motor_speed_rad_s(cfg.control.m_max * 0.7 * 28.0, 1.9)
        / cfg.plant.gearbox.ratio;
    println!("cruise at 70 % supply under 1.9 N m: {w70:.4} rad/s (closed form {closed_form:.4})");
    assert!(w70 < 0.95 * RATE, "{w70}");
    assert!(
        ((w70 - closed_form) / closed_form).abs() < 0.02,
        "{w70} vs {closed_form}"
    );
}
