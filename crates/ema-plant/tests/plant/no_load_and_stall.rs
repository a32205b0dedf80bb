//! No-load speed and locked-rotor torque against their closed forms.

use ema_plant::{
    EnergyLedger, PlantFaults, PlantParams, PlantState, electromagnetic_torque_nm, step,
};

use crate::common::{averaged, dq, free_params, rotor_frame_duties, run};

/// Steady state of the dq equations with the rotor-frame voltage
/// `(m_d, m_q) V_bus` applied and no load:
/// `[R, -w L; w L, R] [i_d; i_q] = [u_d; u_q - w lambda]`, `K_t i_q = T_f(w)`,
/// `V_bus = V_src - R_src * 1.5 (m_d i_d + m_q i_q)`. Returns the motor speed.
pub fn closed_form_no_load_speed(p: &PlantParams, f: &PlantFaults, m_d: f64, m_q: f64) -> f64 {
    let pp = f64::from(p.motor.pole_pairs);
    let lam = p.motor.flux_linkage_wb * f.flux_fraction;
    let kt = 1.5 * pp * lam;
    let r = p.r_path_ohm();
    let l = p.motor.l_phase_h;
    let v_src = p.supply.nominal_voltage_v * f.supply_fraction;
    let i_q_at = |w: f64| {
        let we = pp * w;
        let mut v_bus = v_src;
        let mut iq = 0.0;
        for _ in 0..50 {
            let (ud, uq) = (m_d * v_bus, m_q * v_bus);
            let det = r * r + (we * l).powi(2);
            let id = (r * ud + we * l * (uq - we * lam)) / det;
            iq = (r * (uq - we * lam) - we * l * ud) / det;
            v_bus = v_src - p.supply.source_resistance_ohm * 1.5 * (m_d * id + m_q * iq);
        }
        iq
    };
    let g = |w: f64| kt * i_q_at(w) - p.motor_friction_nm(w);
    let (mut lo, mut hi) = (1.0, 2.0 * v_src / (pp * lam));
    assert!(g(lo) > 0.0 && g(hi) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The CON lane's modulation limit (`ControlParams::m_max` of `ema-control`,
/// 0.98): the field-oriented drive's phase-voltage amplitude stops at
/// `m_max V_bus`, so its no-load speed is the closed form at `m_max V`. The
/// closed-loop check of the same number is `ema-sim`'s `no_load_speed` test.
const CON_M_MAX: f64 = 0.98;

/// Time constant of the unloaded motor's speed near `omega_m` under a fixed
/// rotor-frame voltage, s: the linearised electrical damping
/// `1.5 (p lambda)^2 R_path / (R_path^2 + (p omega_m L)^2)` plus the viscous
/// friction, on the motor-side inertia with the surface riding on the lever.
/// The high-inductance winding makes it long at speed (0.25 s at the no-load
/// speed of the reference motor, 1.4 s with 60 % flux).
fn speed_time_constant_s(p: &PlantParams, f: &PlantFaults, omega_m: f64) -> f64 {
    let pp = f64::from(p.motor.pole_pairs);
    let ke = p.back_emf_constant_v_s_per_rad() * f.flux_fraction;
    let r = p.r_path_ohm();
    let x = pp * omega_m * p.motor.l_phase_h;
    let b = 1.5 * ke * ke * r / (r * r + x * x) + p.motor.viscous_friction_nm_s_per_rad;
    let t = p.gearbox.ratio;
    let j = p.j_motor_side_kg_m2() + p.structure.j_surface_kg_m2 / (t * t);
    j / b
}

/// Runs the unloaded motor under the rotor-frame voltage `(m_d, m_q)` from
/// rest at 50 us for 12 speed time constants at the expected speed
/// `omega_m` (at least 1.2 s) and returns the final state and the speed
/// 0.1 s earlier.
fn spin_up_for(
    p: &PlantParams,
    f: &PlantFaults,
    m_d: f64,
    m_q: f64,
    omega_m: f64,
) -> (PlantState, f64) {
    let dt = 50e-6;
    let mut s = PlantState::at_rest(p, 0.0);
    let mut ledger = EnergyLedger::default();
    let drive = |_t: f64, s: &PlantState| averaged(rotor_frame_duties(p, s, m_d, m_q, dt));
    let t_run = (12.0 * speed_time_constant_s(p, f, omega_m)).max(1.1);
    let n = (t_run / dt).ceil() as usize;
    run(p, &mut s, f, &mut ledger, dt, n, drive);
    let w_before = s.omega_m_rad_s;
    run(p, &mut s, f, &mut ledger, dt, 2_000, drive);
    (s, w_before)
}

/// The q-axis voltage drive (`u_d = 0`) at modulation `m_q`, run long enough
/// for its closed-form speed; returns the final state, the speed 0.1 s
/// earlier and the closed form.
fn spin_up(p: &PlantParams, f: &PlantFaults, m_q: f64) -> (PlantState, f64, f64) {
    let expected = closed_form_no_load_speed(p, f, 0.0, m_q);
    let (s, w_before) = spin_up_for(p, f, 0.0, m_q, expected);
    (s, w_before, expected)
}

#[test]
fn no_load_speed_under_q_axis_voltage_matches_closed_form() {
    let p = free_params();
    let f = PlantFaults::default();
    let (s, w_before, expected) = spin_up(&p, &f, 1.0);
    assert!(
        (s.omega_m_rad_s - w_before).abs() < 1e-4 * expected,
        "not settled"
    );
    let rel = (s.omega_m_rad_s - expected) / expected;
    assert!(
        rel.abs() < 1e-3,
        "speed {} vs closed form {expected} ({rel:e})",
        s.omega_m_rad_s
    );
}

/// The steady rotor-frame voltage vector of the field-oriented drive at no
/// load (`i_d = 0`) at modulation `m` of the design closed form on `p_eff`,
/// with the source at `v_src`: returns `(m_d, m_q, omega_m, i_q)`. The
/// closed form is evaluated with the source at `m v_src` (the bus sag of
/// the friction current, 2 mV, differs by a negligible amount).
fn foc_no_load_vector(p_eff: &PlantParams, v_src: f64, m: f64) -> (f64, f64, f64, f64) {
    let w = p_eff.no_load_motor_speed_rad_s(m * v_src);
    let iq = p_eff.motor_friction_nm(w) / p_eff.torque_constant_nm_per_a();
    let ud = -f64::from(p_eff.motor.pole_pairs) * w * p_eff.motor.l_phase_h * iq;
    let uq = p_eff.back_emf_constant_v_s_per_rad() * w + p_eff.r_path_ohm() * iq;
    let v_amp = (ud * ud + uq * uq).sqrt();
    (m * ud / v_amp, m * uq / v_amp, w, iq)
}

/// Spins the plant `p` under faults `f` with the vector of the design
/// closed form on `p_eff` at modulation `m`, and checks the speed and
/// `i_d = 0`.
fn check_foc_no_load(
    p: &PlantParams,
    f: &PlantFaults,
    p_eff: &PlantParams,
    v_src: f64,
    m: f64,
) -> f64 {
    let (m_d, m_q, w, iq) = foc_no_load_vector(p_eff, v_src, m);
    let (s, w_before) = spin_up_for(p, f, m_d, m_q, w);
    assert!((s.omega_m_rad_s - w_before).abs() < 2e-4 * w, "not settled");
    let rel = (s.omega_m_rad_s - w) / w;
    assert!(
        rel.abs() < 1e-3,
        "speed {} vs design closed form {w}",
        s.omega_m_rad_s
    );
    let (id, iq_sim) = dq(p, &s);
    assert!(id.abs() < 2e-3, "i_d = {id}");
    assert!((iq_sim - iq).abs() < 2e-3, "i_q = {iq_sim} vs {iq}");
    s.omega_m_rad_s
}

#[test]
fn field_oriented_no_load_speed_has_the_rate_s_voltage_margin() {
    // The plant, driven with its steady voltage vector at the CON lane's
    // modulation limit, settles at the design closed form (i_d = 0); at
    // 28 V that is well above Table 1's 1.047 rad/s (the CON lane caps the
    // speed demand there), and the rate holds at 22 V under the design
    // hinge moment (docs/actuator.md). At full modulation the closed form
    // holds too.
    let p = free_params();
    let v = p.supply.nominal_voltage_v;
    let w_con = p.no_load_speed_estimate_rad_s(CON_M_MAX * v);
    println!("no-load output speed, closed form at m_max: {w_con:.5} rad/s");
    assert!(w_con > 1.3 * 1.047);
    let w = check_foc_no_load(&p, &PlantFaults::default(), &p, v, CON_M_MAX);
    assert!((w / p.gearbox.ratio - w_con).abs() < 2e-3 * w_con);
    let loaded = p.loaded_motor_speed_rad_s(CON_M_MAX * 22.0, 1.9) / p.gearbox.ratio;
    assert!(
        loaded >= 1.047 * 0.999,
        "rate at 22 V under 1.9 N m: {loaded}"
    );
    let w_full = check_foc_no_load(&p, &PlantFaults::default(), &p, v, 1.0);
    assert!(w_full > w);
}

#[test]
fn supply_fraction_lowers_no_load_speed_proportionally() {
    let p = free_params();
    let v = p.supply.nominal_voltage_v;
    let healthy = check_foc_no_load(&p, &PlantFaults::default(), &p, v, 1.0);
    let low = PlantFaults {
        supply_fraction: 0.7,
        ..PlantFaults::default()
    };
    let w07 = check_foc_no_load(&p, &low, &p, 0.7 * v, 1.0);
    let ratio = w07 / healthy;
    // Proportional but for the friction current's resistive drop.
    assert!((ratio - 0.7).abs() < 2e-3, "ratio {ratio}");
    // The q-axis-voltage drive agrees with its own closed form too.
    let (s, _, expected) = spin_up(&p, &low, 1.0);
    assert!(((s.omega_m_rad_s - expected) / expected).abs() < 1e-3);
}

#[test]
fn flux_fraction_scales_back_emf_in_the_no_load_speed() {
    // 60 % flux is the same plant as one with 0.6 lambda: the back-EMF per
    // rad/s falls to 0.6 and the no-load speed rises to about 1/0.6.
    let p = free_params();
    let f = PlantFaults {
        flux_fraction: 0.6,
        ..PlantFaults::default()
    };
    let mut p_eff = p.clone();
    p_eff.motor.flux_linkage_wb *= 0.6;
    let v = p.supply.nominal_voltage_v;
    let w = check_foc_no_load(&p, &f, &p_eff, v, 1.0);
    let healthy = p.no_load_motor_speed_rad_s(v);
    // About 1/0.6: lower by the friction current's drops, which the weaker
    // magnet raises by 1/0.6 (at 141 rad/s its reactive drop p omega L i_q
    // is 2.8 V, perpendicular, 0.5 % of the bus; resistive 0.2 V). The
    // closed forms give the ratio exactly.
    let ratio_closed = w / healthy;
    let ratio_cf = p_eff.no_load_motor_speed_rad_s(v) / healthy;
    println!("60 % flux: speed ratio {ratio_closed:.4}, closed form {ratio_cf:.4}");
    assert!((ratio_closed / ratio_cf - 1.0).abs() < 1e-3);
    assert!(
        (ratio_closed * 0.6 - 1.0).abs() < 6e-2,
        "ratio {ratio_closed}"
    );
    let (s, _, expected) = spin_up(&p, &f, 1.0);
    assert!(((s.omega_m_rad_s - expected) / expected).abs() < 1e-3);
}

/// Locked rotor (jam), rotor-frame voltage `(0, m_q)` for 0.3 s (12 L/R of the reference coil).
fn stall(p: &PlantParams, f: &PlantFaults, theta_m: f64, m_q: f64) -> f64 {
    let dt = 50e-6;
    let mut s = PlantState::at_rest(p, theta_m / p.gearbox.ratio);
    let mut ledger = EnergyLedger::default();
    let d = rotor_frame_duties(p, &s, 0.0, m_q, dt);
    for _ in 0..6_000 {
        step(p, &mut s, &averaged(d), f, dt, &mut ledger);
    }
    assert_eq!(s.omega_m_rad_s, 0.0);
    electromagnetic_torque_nm(p, &s, f)
}

#[test]
fn stall_torque_matches_closed_form() {
    let p = PlantParams::default();
    let f = PlantFaults {
        jam: true,
        ..PlantFaults::default()
    };
    for theta_m in [0.0, 0.37, 2.9] {
        let t = stall(&p, &f, theta_m, 1.0);
        let expected = p.stall_torque_nm(p.supply.nominal_voltage_v);
        assert!(
            ((t - expected) / expected).abs() < 1e-4,
            "torque {t} vs {expected} at {theta_m}"
        );
    }
}

#[test]
fn flux_fraction_scales_torque() {
    let p = PlantParams::default();
    let f1 = PlantFaults {
        jam: true,
        ..PlantFaults::default()
    };
    let f06 = PlantFaults {
        flux_fraction: 0.6,
        ..f1
    };
    let t1 = stall(&p, &f1, 0.5, 0.5);
    let t06 = stall(&p, &f06, 0.5, 0.5);
    assert!((t06 / t1 - 0.6).abs() < 1e-9, "ratio {}", t06 / t1);
}
