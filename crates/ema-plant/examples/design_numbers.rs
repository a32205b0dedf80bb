//! Prints the derived design quantities of the reference actuator.
use ema_plant::PlantParams;

fn main() {
    let p = PlantParams::default();
    let v = p.supply.nominal_voltage_v;
    println!("J_eq = {:.6} kg m^2", p.j_eq_kg_m2());
    println!("J_motor_side = {:.6e} kg m^2", p.j_motor_side_kg_m2());
    println!(
        "K_e = p lambda = {:.6} V s/rad",
        p.back_emf_constant_v_s_per_rad()
    );
    println!("K_t = {:.6} N m/A", p.torque_constant_nm_per_a());
    println!("L/R = {:.6} s", p.electrical_time_constant_s());
    println!(
        "no-load motor speed at {v} V = {:.6} rad/s",
        p.no_load_motor_speed_rad_s(v)
    );
    println!(
        "no-load output speed at {v} V = {:.6} rad/s",
        p.no_load_speed_estimate_rad_s(v)
    );
    println!(
        "no-load output speed at {} V = {:.6} rad/s",
        0.7 * v,
        p.no_load_speed_estimate_rad_s(0.7 * v)
    );
    println!(
        "stall torque (motor) at {v} V = {:.6} N m",
        p.stall_torque_nm(v)
    );
    let imax = p.current_limit_a(121.671);
    println!("I_max(alpha_sat = 121.671) = {:.6} A", imax);
    println!("K_t I_max = {:.6} N m", p.torque_constant_nm_per_a() * imax);
    println!("K_theta(41.469) = {:.6}", p.k_theta(41.469));
    println!("K_w(207.345) = {:.6} A s/rad", p.k_w(207.345));
    println!(
        "lambda / L = {:.6} A (ratio to I_max {:.3})",
        p.motor.flux_linkage_wb / p.motor.l_phase_h,
        p.motor.flux_linkage_wb / p.motor.l_phase_h / imax
    );
    println!(
        "short-circuit current at no-load speed = {:.6} A",
        p.short_circuit_current_a(p.no_load_motor_speed_rad_s(v))
    );
    println!(
        "short-coil drag peak = {:.6} N m ({:.1} % of K_t I_max)",
        p.short_coil_drag_torque_peak_nm(),
        100.0 * p.short_coil_drag_torque_peak_nm() / (p.torque_constant_nm_per_a() * imax)
    );
    println!(
        "short-coil drag at no-load speed = {:.6} N m",
        p.short_coil_drag_torque_nm(p.no_load_motor_speed_rad_s(v))
    );
    println!(
        "first mode = {:.4} Hz, zeta = {:.4}",
        p.first_mode_frequency_hz(),
        p.first_mode_damping_ratio()
    );
    println!(
        "hinge gradient = {:.6} N m/rad, H(theta_sat) = {:.6} N m",
        p.hinge_moment_gradient_nm_per_rad(),
        p.hinge_moment_nm(p.structure.theta_sat_rad)
    );
    println!(
        "static shift at H(theta_sat) = {:.6e} rad",
        p.static_position_shift_rad(
            p.hinge_moment_nm(p.structure.theta_sat_rad),
            41.469,
            207.345
        )
    );
    println!(
        "design lever torque bound = {:.3} N m",
        p.design_lever_torque_bound_nm()
    );
    println!(
        "stiffness bound = {:.3} 1/s, h*lambda = {:.4}, margin = {:.3}",
        p.stiffness_bound_per_s(),
        p.stiffness_bound_per_s() * p.solver.max_substep_s,
        p.stability_margin()
    );
}
