//! Each fault's physics, and the body-diode path of an Off bridge.

use ema_plant::{
    Bridge, EnergyLedger, PlantFaults, PlantParams, PlantState, electromagnetic_torque_nm, outputs,
    step,
};

use crate::common::{averaged, free_params, rotor_frame_duties, run};

const DT: f64 = 50e-6;

#[test]
fn open_coil_carries_no_current() {
    let p = PlantParams::default();
    let mut s = PlantState::at_rest(&p, 0.0);
    let mut ledger = EnergyLedger::default();
    let healthy = PlantFaults::default();
    let drive = |_t: f64, s: &PlantState| averaged(rotor_frame_duties(&p, s, 0.0, 0.3, DT));
    run(&p, &mut s, &healthy, &mut ledger, DT, 2_000, drive);
    // Stop where phase a carries current.
    while s.i_abc_a[0].abs() < 0.1 {
        run(&p, &mut s, &healthy, &mut ledger, DT, 1, drive);
    }
    let open_a = PlantFaults {
        open: [true, false, false],
        ..PlantFaults::default()
    };
    let mut max_b: f64 = 0.0;
    for n in 0..4_000 {
        // Keep commanding phase a hard, including full positive voltage.
        let mut b = averaged(rotor_frame_duties(&p, &s, 0.0, 0.3, DT));
        if n % 2 == 0 {
            b[0] = Bridge::Positive;
        }
        step(&p, &mut s, &b, &open_a, DT, &mut ledger);
        assert_eq!(s.i_abc_a[0], 0.0);
        max_b = max_b.max(s.i_abc_a[1].abs());
        let out = outputs(&p, &s, &b, &open_a);
        if n % 2 == 0 {
            // The bridge output is open: no current, no drop.
            assert_eq!(out.v_coil_abc_v[0], out.v_bus_v);
        }
    }
    assert!(max_b > 0.1, "the healthy phases keep carrying current");
    // The field energy of the opened coil was booked: the ledger closes.
    assert!(ledger.relative_residual() < 1e-5, "{ledger:?}");
}

/// A heavy rotor turning at `omega` (nearly constant over the test), all
/// bridges Off (the healthy coils' back-EMF is below the bus: no current),
/// phase a shorted. Returns the peak |i_a| and the mean torque over the last
/// `periods` electrical periods, and the final speed.
fn shorted_spin(omega: f64) -> (f64, f64, f64) {
    let mut p = free_params();
    p.motor.j_rotor_kg_m2 = 2.0;
    let mut s = PlantState::at_rest(&p, 0.0);
    s.omega_m_rad_s = omega;
    s.omega_s_rad_s = omega / p.gearbox.ratio;
    let f = PlantFaults {
        short: [true, false, false],
        ..PlantFaults::default()
    };
    let mut ledger = EnergyLedger::default();
    let off = [Bridge::Off; 3];
    let dt = 10e-6;
    // 15 L/R to settle.
    let n_settle = (15.0 * p.electrical_time_constant_s() / dt).ceil() as usize;
    for _ in 0..n_settle {
        step(&p, &mut s, &off, &f, dt, &mut ledger);
    }
    let period = 2.0 * std::f64::consts::PI / (f64::from(p.motor.pole_pairs) * omega);
    let n = (5.0 * period / dt).round() as usize;
    let (mut peak, mut torque) = (0.0_f64, 0.0);
    for _ in 0..n {
        step(&p, &mut s, &off, &f, dt, &mut ledger);
        peak = peak.max(s.i_abc_a[0].abs());
        torque += electromagnetic_torque_nm(&p, &s, &f) / n as f64;
        assert_eq!(s.i_abc_a[1], 0.0);
        assert_eq!(s.i_abc_a[2], 0.0);
    }
    assert!(ledger.relative_residual() < 1e-3 || ledger.supply_j.abs() < 1e-9);
    (peak, torque, s.omega_m_rad_s)
}

#[test]
fn shorted_coil_current_is_driven_by_its_back_emf() {
    let p = free_params();
    for omega in [20.0, 60.0] {
        let (peak, torque, w_end) = shorted_spin(omega);
        let expected = p.short_circuit_current_a(w_end);
        assert!(
            ((peak - expected) / expected).abs() < 5e-3,
            "peak {peak} vs {expected} at {omega}"
        );
        // Drag: a braking torque of the closed-form mean value.
        let drag = p.short_coil_drag_torque_nm(w_end);
        assert!(torque < 0.0);
        assert!(
            ((-torque - drag) / drag).abs() < 1e-2,
            "drag {} vs {drag}",
            -torque
        );
    }
}

#[test]
fn shorted_coil_brakes_the_motor() {
    // The coast starts at three times the speed of the drag peak, omega_m =
    // R / (p L) (about 9 rad/s for the reference winding), and lasts three
    // electrical time constants L / R: the short-circuit current needs about
    // L / R to build up, and as the rotor slows the drag grows towards its
    // peak. Friction alone keeps most of the speed over that time.
    let p = free_params();
    let pp = f64::from(p.motor.pole_pairs);
    let w_peak = 1.0 / (pp * p.electrical_time_constant_s());
    let w0 = 3.0 * w_peak;
    let n = (3.0 * p.electrical_time_constant_s() / DT).round() as usize;
    let coast = |f: &PlantFaults| {
        let mut s = PlantState::at_rest(&p, 0.0);
        s.omega_m_rad_s = w0;
        s.omega_s_rad_s = w0 / p.gearbox.ratio;
        let mut ledger = EnergyLedger::default();
        run(&p, &mut s, f, &mut ledger, DT, n, |_, _| [Bridge::Off; 3]);
        s.omega_m_rad_s
    };
    let free = coast(&PlantFaults::default());
    let shorted = coast(&PlantFaults {
        short: [false, true, false],
        ..PlantFaults::default()
    });
    println!("coast from {w0:.1} rad/s for {n} steps: free {free:.2}, shorted {shorted:.2} rad/s");
    assert!(free > 0.6 * w0, "friction alone: {free}");
    assert!(shorted < 0.5 * free, "short {shorted} vs free {free}");
}

#[test]
fn shorted_coils_bridge_carries_no_bus_current() {
    let p = PlantParams::default();
    let mut s = PlantState::at_rest(&p, 0.0);
    s.omega_m_rad_s = 50.0;
    let f = PlantFaults {
        short: [true, true, true],
        ..PlantFaults::default()
    };
    let mut ledger = EnergyLedger::default();
    run(&p, &mut s, &f, &mut ledger, DT, 200, |_, _| {
        [Bridge::Positive; 3]
    });
    assert_eq!(ledger.supply_j, 0.0);
    assert_eq!(ledger.conduction_j, 0.0);
    assert!(ledger.copper_j > 0.0);
    let out = outputs(&p, &s, &[Bridge::Positive; 3], &f);
    assert_eq!(out.v_coil_abc_v, [0.0; 3]);
    assert_eq!(out.v_bus_v, p.supply.nominal_voltage_v);
}

#[test]
fn jam_holds_the_lever_while_the_surface_rings() {
    let p = PlantParams::default();
    let mut s = PlantState::at_rest(&p, 0.0);
    let mut ledger = EnergyLedger::default();
    let healthy = PlantFaults::default();
    let drive = |_t: f64, s: &PlantState| averaged(rotor_frame_duties(&p, s, 0.0, 0.5, DT));
    run(&p, &mut s, &healthy, &mut ledger, DT, 4_000, drive);
    let w_lever = s.omega_m_rad_s / p.gearbox.ratio;
    assert!(w_lever > 0.3);
    let jam = PlantFaults {
        jam: true,
        ..PlantFaults::default()
    };
    let mut held = None;
    let mut max_ws: f64 = 0.0;
    let n_jam = (8.0 * p.electrical_time_constant_s() / DT).ceil() as usize;
    for _ in 0..n_jam {
        let b = averaged(rotor_frame_duties(&p, &s, 0.0, 0.5, DT));
        step(&p, &mut s, &b, &jam, DT, &mut ledger);
        let lever = s.theta_lever_rad(&p);
        let h = *held.get_or_insert(lever);
        assert_eq!(lever.to_bits(), h.to_bits());
        assert_eq!(s.omega_m_rad_s, 0.0);
        max_ws = max_ws.max(s.omega_s_rad_s.abs());
    }
    // The surface, moving with the lever when it stopped, oscillates on the
    // first mode: its speed is of the order of the lever's before the jam.
    assert!(max_ws > 0.3 * w_lever, "surface speed {max_ws}");
    // The motor still produces torque against the jam: after 8 L/R locked,
    // the locked-rotor torque of half modulation, half the full-modulation
    // stall torque (the bus sag differs by 1.1 % between the two).
    let t_em = electromagnetic_torque_nm(&p, &s, &jam);
    let t_lock = 0.5 * p.stall_torque_nm(p.supply.nominal_voltage_v);
    assert!(
        ((t_em - t_lock) / t_lock).abs() < 0.02,
        "torque against the jam {t_em} vs {t_lock}"
    );
    assert!(ledger.relative_residual() < 1e-5, "{ledger:?}");
}

#[test]
fn off_bridge_current_decays_through_the_diodes_to_zero_and_stays() {
    // Locked rotor: no back-EMF, so the decay has a closed form. With the
    // current returned to the bus, i_bus = -i and V_bus = V_src + R_src i:
    // L di/dt = -(V_src + 2 V_d) - (R + R_src) i.
    let p = PlantParams::default();
    let jam = PlantFaults {
        jam: true,
        ..PlantFaults::default()
    };
    let mut s = PlantState::at_rest(&p, 0.0);
    let mut ledger = EnergyLedger::default();
    let pos = [Bridge::Positive, Bridge::Off, Bridge::Off];
    let dt = 20e-6;
    // Charge the coil for 5 L/R: it is then within 1 % of V_src / (R_path + R_src).
    let tau = p.electrical_time_constant_s();
    let n_charge = (5.0 * tau / dt).ceil() as usize;
    run(&p, &mut s, &jam, &mut ledger, dt, n_charge, |_, _| pos);
    let i0 = s.i_abc_a[0];
    let i_dc = p.supply.nominal_voltage_v / (p.r_path_ohm() + p.supply.source_resistance_ohm);
    assert!(i0 > 0.98 * i_dc, "{i0} vs {i_dc}");
    assert_eq!(s.i_abc_a[1], 0.0);
    let a = p.supply.nominal_voltage_v + 2.0 * p.drive.diode_drop_v;
    let b = p.motor.r_phase_ohm + p.supply.source_resistance_ohm;
    let l = p.motor.l_phase_h;
    let t_zero = l / b * (1.0 + b * i0 / a).ln();
    let closed = |t: f64| (i0 + a / b) * (-b * t / l).exp() - a / b;
    let supply_before = ledger.supply_j;
    let off = [Bridge::Off; 3];
    let mut t = 0.0;
    let mut reached = None;
    // Run well past the zero (closed form: 0.66 L/R for the reference coil).
    assert!(t_zero < 2.0 * tau);
    let n_decay = (4.0 * tau / dt).ceil() as usize;
    for n in 0..n_decay {
        step(&p, &mut s, &off, &jam, dt, &mut ledger);
        t += dt;
        let i = s.i_abc_a[0];
        assert!(i >= 0.0, "the diode current never reverses ({i} at {t})");
        if t < t_zero - dt {
            let rel = (i - closed(t)) / i0;
            assert!(rel.abs() < 1e-5, "decay {i} vs {} at {t}", closed(t));
            assert!(i > 0.0);
        }
        if i == 0.0 && reached.is_none() {
            reached = Some((n, t));
        }
        if let Some((_, tr)) = reached {
            assert_eq!(i, 0.0, "stays at zero after {tr}");
        }
    }
    let (_, tr) = reached.expect("the current reaches zero");
    assert!(
        (tr - t_zero).abs() <= dt,
        "zero at {tr}, closed form {t_zero}"
    );
    // The coil's energy went back to the supply.
    assert!(ledger.supply_j < supply_before);
    assert!(ledger.relative_residual() < 1e-5, "{ledger:?}");
}

#[test]
fn off_bridge_rectifies_a_back_emf_above_the_bus() {
    // A collapsed supply (10 %) and a fast heavy rotor: the back-EMF exceeds
    // the bus plus two diode drops, the diodes conduct into the bus and brake.
    // The speed is chosen from the parameters: a back-EMF amplitude of 4.5
    // times the diode-clamped bus. The rectified current is limited by the
    // coil's reactance (it tends to lambda / L at high speed), so the run
    // lasts 32 L/R (0.9 s for the reference coil) to return more than 0.5 J.
    let mut p = free_params();
    p.motor.j_rotor_kg_m2 = 1.0;
    let sf = 0.1;
    let f = PlantFaults {
        supply_fraction: sf,
        ..PlantFaults::default()
    };
    let v_src = sf * p.supply.nominal_voltage_v;
    let v_clamp = v_src + 2.0 * p.drive.diode_drop_v;
    let w0 = 4.5 * v_clamp / p.back_emf_constant_v_s_per_rad();
    let mut s = PlantState::at_rest(&p, 0.0);
    s.omega_m_rad_s = w0;
    s.omega_s_rad_s = w0 / p.gearbox.ratio;
    let mut ledger = EnergyLedger::default();
    let n = (32.0 * p.electrical_time_constant_s() / DT).round() as usize;
    run(&p, &mut s, &f, &mut ledger, DT, n, |_, _| [Bridge::Off; 3]);
    println!(
        "rectification from {w0:.1} rad/s over {n} steps: supply {:.4} J, diodes {:.4} J, speed {:.3} rad/s",
        ledger.supply_j, ledger.diode_j, s.omega_m_rad_s
    );
    assert!(
        ledger.supply_j < -0.5,
        "energy into the supply: {}",
        ledger.supply_j
    );
    // The same rectified charge flows through two diodes and into the
    // source: energy into the source / diode loss = V_src / (2 V_d), but for
    // the field energy left in the coils at each zero crossing (booked as
    // diode loss).
    let ratio = -ledger.supply_j / ledger.diode_j;
    let expected = v_src / (2.0 * p.drive.diode_drop_v);
    assert!(
        ratio < expected && ratio > 0.95 * expected,
        "supply / diode energy {ratio} vs {expected}"
    );
    assert!(s.omega_m_rad_s < w0, "the rectification brakes the rotor");
    assert!(ledger.relative_residual() < 1e-5, "{ledger:?}");
}
