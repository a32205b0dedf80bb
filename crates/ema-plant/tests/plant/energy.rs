//! Energy balance over manoeuvres, convergence under a halved step, and
//! bitwise determinism.

use ema_plant::{
    Bridge, EnergyLedger, PlantFaults, PlantParams, PlantState, Scheme, step, stored_energy_j,
};

use crate::common::{averaged, rotor_frame_duties, switching_period};

/// Rotor-frame q voltage of the averaged manoeuvre at time `t`: accelerate
/// into the positive end stop and push on it, reverse at full voltage,
/// brake regeneratively with a low voltage against the back-EMF, then
/// freewheel through the bridges and finally coast with the bridges off.
fn manoeuvre_m_q(t: f64) -> Option<f64> {
    match t {
        t if t < 0.35 => Some(0.8),
        t if t < 0.8 => Some(-0.9),
        t if t < 0.95 => Some(-0.1),
        t if t < 1.05 => Some(0.0),
        _ => None,
    }
}

fn manoeuvre_bridges(p: &PlantParams, s: &PlantState, t: f64, dt: f64) -> [Bridge; 3] {
    match manoeuvre_m_q(t) {
        Some(0.0) => [Bridge::Averaged(0.0); 3],
        Some(m) => averaged(rotor_frame_duties(p, s, 0.0, m, dt)),
        None => [Bridge::Off; 3],
    }
}

/// The reference actuator under a sixth of its dynamic pressure (about
/// 80 m/s at sea level). The manoeuvre is open loop: with no position loop
/// holding it, the reference hinge-moment gradient (12.5 N m/rad on
/// `J_eq = 0.36 kg m^2`, a 0.9 Hz aerodynamic spring) swings the lever from
/// the end stop through zero and back-drives the motor to 2.3 times its
/// no-load speed, which the high-inductance winding barely brakes (its
/// current at speed tends to `lambda / L`). That is outside the envelope
/// the integrator's step is sized for (the coil up to twice the no-load
/// speed); the lighter load keeps the manoeuvre inside it.
fn manoeuvre_params() -> PlantParams {
    let mut p = PlantParams::default();
    p.aero.dynamic_pressure_pa /= 6.0;
    p
}

/// Runs the averaged manoeuvre (1.2 s, intervals of 50 us) under the
/// given aero load; returns the final state, the ledger and whether the
/// supply took energy back at some point.
fn averaged_manoeuvre(p: &PlantParams) -> (PlantState, EnergyLedger, bool, f64) {
    let dt = 50e-6;
    let mut s = PlantState::at_rest(p, 0.45);
    let f = PlantFaults::default();
    let mut ledger = EnergyLedger::default();
    let e0 = stored_energy_j(p, &s, &f);
    let mut regenerated = false;
    let mut max_lever: f64 = 0.0;
    for n in 0..24_000 {
        let t = n as f64 * dt;
        let b = manoeuvre_bridges(p, &s, t, dt);
        let before = ledger.supply_j;
        step(p, &mut s, &b, &f, dt, &mut ledger);
        regenerated |= ledger.supply_j < before;
        max_lever = max_lever.max(s.theta_lever_rad(p));
    }
    // The ledger's stored change is the state's.
    let de = stored_energy_j(p, &s, &f) - e0;
    assert!((ledger.stored_change_j - de).abs() < 1e-9 * (1.0 + de.abs()));
    (s, ledger, regenerated, max_lever)
}

#[test]
fn energy_balance_closes_over_an_averaged_manoeuvre() {
    let p = manoeuvre_params();
    let (_, ledger, regenerated, max_lever) = averaged_manoeuvre(&p);
    println!("averaged manoeuvre: largest lever angle {max_lever:.4} rad");
    assert!(regenerated, "the manoeuvre must regenerate");
    assert!(
        max_lever > p.structure.theta_sat_rad,
        "the manoeuvre must reach the end stop"
    );
    for (name, v) in [
        ("copper", ledger.copper_j),
        ("conduction", ledger.conduction_j),
        ("switching", ledger.switching_j),
        ("diode", ledger.diode_j),
        ("friction", ledger.friction_j),
        ("gearbox", ledger.gearbox_j),
        ("structural damping", ledger.structural_damping_j),
        ("source resistance", ledger.source_resistance_j),
    ] {
        assert!(v > 0.0, "{name} loss must be booked: {ledger:?}");
    }
    assert!(ledger.load_work_j.abs() > 0.0);
    let rel = ledger.relative_residual();
    println!(
        "averaged manoeuvre: supply {:.4} J, residual {:.3e} J ({:.3e} %)",
        ledger.supply_j,
        ledger.residual_j,
        100.0 * rel
    );
    // The requirement is 1 %; the scheme closes it to a few 1e-6: guard that.
    assert!(
        rel < 1e-5,
        "residual {rel:e} of the supply energy: {ledger:?}"
    );
}

/// Duties of the switching manoeuvre at time `t`: a rotating q voltage whose
/// amplitude reverses, with dead time.
fn switching_manoeuvre(
    p: &PlantParams,
    dead_time_s: f64,
    periods: usize,
) -> (PlantState, EnergyLedger, usize) {
    let t_pwm = 1.0 / p.drive.pwm_frequency_hz;
    let mut s = PlantState::at_rest(p, 0.0);
    let f = PlantFaults::default();
    let mut ledger = EnergyLedger::default();
    let mut edges = 0;
    for n in 0..periods {
        let t = n as f64 * t_pwm;
        let m_q = if t < 0.15 {
            0.7
        } else if t < 0.3 {
            -0.6
        } else {
            0.05
        };
        let d = rotor_frame_duties(p, &s, 0.0, m_q, t_pwm);
        edges += switching_period(p, &mut s, &f, &mut ledger, d, dead_time_s);
    }
    (s, ledger, edges)
}

#[test]
fn energy_balance_closes_with_switching_edges_and_dead_time() {
    let p = PlantParams::default();
    let (_, ledger, edges) = switching_manoeuvre(&p, 0.5e-6, 8_000);
    assert!(edges > 40_000, "{edges}");
    assert!(
        ledger.switching_j > 0.0 && ledger.diode_j > 0.0,
        "{ledger:?}"
    );
    let rel = ledger.relative_residual();
    println!(
        "switching manoeuvre: supply {:.4} J, residual {:.3e} J ({:.3e} %)",
        ledger.supply_j,
        ledger.residual_j,
        100.0 * rel
    );
    assert!(rel < 1e-5, "residual {rel:e}: {ledger:?}");
}

#[test]
fn halving_the_substep_changes_the_averaged_result_by_less_than_the_tolerance() {
    // Same inputs (the duties are held over the same 50 us intervals); the
    // integrator's sub-step goes from 50 us (one per interval) to 25 us.
    let p = manoeuvre_params();
    let mut p_half = p.clone();
    p_half.solver.max_substep_s = 25e-6;
    let (s1, l1, _, _) = averaged_manoeuvre(&p);
    let (s2, l2, _, _) = averaged_manoeuvre(&p_half);
    let d_lever = (s1.theta_lever_rad(&p) - s2.theta_lever_rad(&p)).abs();
    let d_surface = (s1.theta_s_rad - s2.theta_s_rad).abs();
    let d_i = (0..3)
        .map(|k| (s1.i_abc_a[k] - s2.i_abc_a[k]).abs())
        .fold(0.0, f64::max);
    let d_supply = ((l1.supply_j - l2.supply_j) / l2.supply_j).abs();
    println!(
        "averaged, h 50 -> 25 us: lever {d_lever:.3e} rad, surface {d_surface:.3e} rad, current {d_i:.3e} A, supply {d_supply:.3e}"
    );
    // Tolerance: 10 urad, about half an RVDT count (1e-5 of the full
    // stroke); the second-order scheme gives about 3 urad here.
    assert!(
        d_lever < 1e-5 && d_surface < 1e-5,
        "lever {d_lever:e}, surface {d_surface:e}"
    );
    assert!(d_i < 1e-3, "current {d_i:e}");
    assert!(d_supply < 1e-3);
}

#[test]
fn halving_the_substep_changes_the_switching_result_by_less_than_the_tolerance() {
    let p = PlantParams::default();
    let mut p_half = p.clone();
    p_half.solver.max_substep_s = 12.5e-6;
    let mut p_quarter = p.clone();
    p_quarter.solver.max_substep_s = 6.25e-6;
    let (s1, _, _) = switching_manoeuvre(&p, 0.5e-6, 8_000);
    let (s2, _, _) = switching_manoeuvre(&p_half, 0.5e-6, 8_000);
    let (s3, _, _) = switching_manoeuvre(&p_quarter, 0.5e-6, 8_000);
    let d12 = (s1.theta_lever_rad(&p) - s2.theta_lever_rad(&p)).abs();
    let d23 = (s2.theta_lever_rad(&p) - s3.theta_lever_rad(&p)).abs();
    println!("switching, h 50 -> 12.5 -> 6.25 us: lever {d12:.3e}, {d23:.3e} rad");
    assert!(d12 < 1e-5 && d23 < 1e-5, "{d12:e} {d23:e}");
}

#[test]
fn default_scheme_agrees_with_a_fine_rk4_reference() {
    // Heun at 50 us (the default) against RK4 at 12.5 us on the averaged
    // manoeuvre with its end-stop impact, reversal and regeneration.
    let p = manoeuvre_params();
    let mut reference = p.clone();
    reference.solver.scheme = Scheme::Rk4;
    reference.solver.max_substep_s = 12.5e-6;
    let (s1, l1, _, _) = averaged_manoeuvre(&p);
    let (s2, l2, _, _) = averaged_manoeuvre(&reference);
    let d_lever = (s1.theta_lever_rad(&p) - s2.theta_lever_rad(&p)).abs();
    let d_surface = (s1.theta_s_rad - s2.theta_s_rad).abs();
    println!(
        "Heun 50 us vs RK4 12.5 us: lever {d_lever:.3e} rad, surface {d_surface:.3e} rad, residuals {:.3e} / {:.3e}",
        l1.relative_residual(),
        l2.relative_residual()
    );
    assert!(
        d_lever < 1e-5 && d_surface < 1e-5,
        "lever {d_lever:e}, surface {d_surface:e}"
    );
}

#[test]
fn same_inputs_give_bitwise_identical_states() {
    let p = PlantParams::default();
    let (a, la, _) = switching_manoeuvre(&p, 0.5e-6, 2_000);
    let (b, lb, _) = switching_manoeuvre(&p, 0.5e-6, 2_000);
    let bits = |s: &PlantState| {
        [
            s.i_abc_a[0],
            s.i_abc_a[1],
            s.i_abc_a[2],
            s.theta_m_rad,
            s.omega_m_rad_s,
            s.theta_s_rad,
            s.omega_s_rad_s,
            s.psu_temp_c,
        ]
        .map(f64::to_bits)
    };
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(la.residual_j.to_bits(), lb.residual_j.to_bits());
}

#[test]
fn psu_heats_with_the_drive_losses() {
    let p = PlantParams::default();
    let (s, ledger, _) = switching_manoeuvre(&p, 0.5e-6, 4_000);
    // In switching fidelity each commutation heats the PSU at its edge by
    // the loss the ledger books for it, so the heat is the ledger's drive
    // losses.
    let heat = ledger.conduction_j + ledger.diode_j + ledger.switching_j;
    let rise = s.psu_temp_c - p.thermal.ambient_temp_c;
    // Over 0.2 s (<< the 300 s thermal time constant) almost all heat is
    // stored.
    let expected = heat / p.thermal.capacitance_j_per_k;
    assert!(
        rise > 0.0 && (rise - expected).abs() < 0.01 * expected,
        "rise {rise} vs {expected}"
    );
}

/// A bridge at full duty has no edge, so it books no switching loss and
/// gives the PSU no switching heat, in either fidelity alike.
#[test]
fn a_bridge_at_full_duty_heats_the_psu_by_conduction_only() {
    let p = PlantParams::default();
    let f = PlantFaults::default();
    let t_pwm = 1.0 / p.drive.pwm_frequency_hz;
    let d = [1.0, -1.0, 1.0];
    let mut sw = PlantState::at_rest(&p, 0.0);
    let mut ls = EnergyLedger::default();
    let mut av = sw;
    let mut la = EnergyLedger::default();
    for _ in 0..2_000 {
        switching_period(&p, &mut sw, &f, &mut ls, d, 0.0);
        step(&p, &mut av, &averaged(d), &f, t_pwm, &mut la);
    }
    assert_eq!(ls.switching_j, 0.0);
    assert_eq!(la.switching_j, 0.0);
    let (rs, ra) = (
        sw.psu_temp_c - p.thermal.ambient_temp_c,
        av.psu_temp_c - p.thermal.ambient_temp_c,
    );
    let conduction = ls.conduction_j / p.thermal.capacitance_j_per_k;
    assert!(
        rs > 0.0 && (rs - conduction).abs() < 0.01 * conduction,
        "{rs} vs {conduction}"
    );
    assert!(
        (rs - ra).abs() < 0.02 * ra,
        "switching {rs} K, averaged {ra} K"
    );
}
