//! The bridge from the plant's parameters to the control design data: the
//! plant's own helper methods are the one source of truth for its derived
//! quantities (`K_t`, `J_eq`, the no-load speed).

use crate::params::PlantDesign;

pub(crate) fn from_plant(p: &ema_plant::PlantParams) -> PlantDesign {
    PlantDesign {
        pole_pairs: p.motor.pole_pairs,
        r_phase_ohm: p.motor.r_phase_ohm,
        l_phase_h: p.motor.l_phase_h,
        flux_linkage_wb: p.motor.flux_linkage_wb,
        torque_constant_nm_per_a: p.torque_constant_nm_per_a(),
        gear_ratio: p.gearbox.ratio,
        j_eq_kg_m2: p.j_eq_kg_m2(),
        nominal_supply_v: p.supply.nominal_voltage_v,
        no_load_motor_speed_rad_s: p.no_load_motor_speed_rad_s(p.supply.nominal_voltage_v),
        pwm_frequency_hz: p.drive.pwm_frequency_hz,
    }
}

#[cfg(test)]
mod tests {
    use crate::ControlParams;

    #[test]
    fn design_agrees_with_the_plant_helpers() {
        let plant = ema_plant::PlantParams::default();
        let c = ControlParams::for_plant(&plant, 41.469, 207.345, 121.671).unwrap();
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        assert!(rel(c.k_theta, plant.k_theta(41.469)) < 1e-12);
        assert!(rel(c.k_w, plant.k_w(207.345)) < 1e-12);
        assert!(rel(c.i_max_a, plant.current_limit_a(121.671)) < 1e-12);
        assert_eq!(c.sample_rate_hz, plant.drive.pwm_frequency_hz);
    }
}
