//! The bridge from the plant's parameters to the CON lane's design data.
//!
//! The control library knows no plant model: its gains are designed from a
//! handful of nominal numbers ([`ema_control::PlantDesign`]). The simulation
//! loop knows both sides, so it fills them in here, through the plant's own
//! helper methods (`K_t`, `J_eq`, the no-load speed): the plant stays the one
//! source of truth.

use ema_control::{ConfigError, ControlConfig, ControlParams, DesignTargets, PlantDesign};
use ema_plant::PlantParams;

/// The design data of a plant.
pub fn plant_design(p: &PlantParams) -> PlantDesign {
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

/// The reference CON-lane design for a plant: the Table 1 poles `p_a`,
/// `p_v` and acceleration at current limit, with the default rates and
/// current-loop bandwidth.
pub fn reference_control(p: &PlantParams) -> Result<ControlParams, ConfigError> {
    ControlParams::design(&plant_design(p), &DesignTargets::default())
}

/// A `[control]` configuration resolved against a plant.
pub fn resolve_control(c: &ControlConfig, p: &PlantParams) -> Result<ControlParams, ConfigError> {
    c.resolve(&plant_design(p))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn design_agrees_with_the_plant_helpers() {
        let plant = PlantParams::default();
        let t = DesignTargets::default();
        let c = reference_control(&plant).unwrap();
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        assert!(rel(c.k_theta, plant.k_theta(t.p_a_rad_s)) < 1e-12);
        assert!(rel(c.k_w, plant.k_w(t.p_v_rad_s)) < 1e-12);
        assert!(rel(c.i_max_a, plant.current_limit_a(t.alpha_sat_rad_s2)) < 1e-12);
        assert_eq!(c.sample_rate_hz, plant.drive.pwm_frequency_hz);
    }
}
