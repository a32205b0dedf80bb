//! The bound `docs/campaign.md` gives for the first shorted coil: against
//! the proportional speed loop, one shorted coil's low-speed viscous drag
//! `(p lambda)^2 / (2 R)` is a fixed share of the loop's gain `K_w K_t`,
//! `E_0 alpha_sat / (3 R I_max p_v omega_sat)` (`E_0 = p lambda omega_sat
//! tau_g`, the back-EMF at the rated rate), whatever the gear ratio and the
//! inertias: 0.21 for the reference design (0.45 for the earlier one
//! without voltage margin, `examples/no-voltage-margin.toml`). Checked here on the reference plant and its CON lane,
//! and on the plant's own drag model at low speed.

use ema_sim::{Fidelity, SimConfig};

#[test]
fn the_shorted_coils_drag_to_speed_gain_ratio_has_its_closed_form() {
    let cfg = SimConfig::reference(Fidelity::Averaged, 0);
    let p = &cfg.plant;
    let m = &p.motor;
    let pl = f64::from(m.pole_pairs) * m.flux_linkage_wb;
    let r = m.r_phase_ohm;
    // The plant's drag model at a speed far below its peak (R / (p L)) is
    // viscous, with the coefficient (p lambda)^2 / (2 R).
    let w_slow = 1e-3 * r / (f64::from(m.pole_pairs) * m.l_phase_h);
    let c_drag = p.short_coil_drag_torque_nm(w_slow) / w_slow;
    assert!(
        ((c_drag - pl * pl / (2.0 * r)) / c_drag).abs() < 1e-3,
        "{c_drag}"
    );
    let gain = cfg.control.k_w * p.torque_constant_nm_per_a();
    let ratio = c_drag / gain;
    // Table 1, as the monitors hold it.
    let t1 = &cfg.monitor.lane().predictor;
    let (alpha_sat, p_v) = (t1.alpha_sat, t1.p_v);
    let omega_sat = t1.omega_sat(p.supply.nominal_voltage_v);
    let e0 = pl * omega_sat * p.gearbox.ratio;
    let closed_form = e0 * alpha_sat / (3.0 * r * cfg.control.i_max_a * p_v * omega_sat);
    println!(
        "drag / gain = {ratio:.4}; closed form {closed_form:.4} (E_0 = {e0:.2} V, R I_max = {:.2} V)",
        r * cfg.control.i_max_a
    );
    assert!((0.18..0.24).contains(&ratio), "{ratio}");
    assert!(
        ((ratio - closed_form) / ratio).abs() < 0.03,
        "{ratio} vs {closed_form}"
    );
}
