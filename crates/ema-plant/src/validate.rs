//! Validation of the parameters: every value checked once, before a run,
//! the error naming its key (`plant.motor.r_phase_ohm`) and what it accepts.
//!
//! Beyond the ranges of each value, it refuses a winding that cannot start
//! the motor and a sub-step beyond the scheme's stability limit (the
//! stiffness bound of `stability`), so that the hot path never checks again.

use crate::error::{ConfigError, finite, in_range, non_negative, positive};
use crate::params::PlantParams;
use crate::stability::MAX_STABILITY_FRACTION;
use ema_num::Num;

impl PlantParams {
    /// Checks every value; the error names the key (`plant.motor.r_phase_ohm`)
    /// and what was expected.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let m = &self.motor;
        if !(1..=64).contains(&m.pole_pairs) {
            return Err(ConfigError::new(
                "plant.motor.pole_pairs",
                "an integer in 1..=64",
                m.pole_pairs.to_string(),
            ));
        }
        positive("plant.motor.r_phase_ohm", m.r_phase_ohm)?;
        positive("plant.motor.l_phase_h", m.l_phase_h)?;
        positive("plant.motor.flux_linkage_wb", m.flux_linkage_wb)?;
        positive("plant.motor.j_rotor_kg_m2", m.j_rotor_kg_m2)?;
        non_negative("plant.motor.coulomb_friction_nm", m.coulomb_friction_nm)?;
        non_negative(
            "plant.motor.viscous_friction_nm_s_per_rad",
            m.viscous_friction_nm_s_per_rad,
        )?;
        positive(
            "plant.motor.coulomb_smoothing_speed_rad_s",
            m.coulomb_smoothing_speed_rad_s,
        )?;

        let d = &self.drive;
        positive("plant.drive.pwm_frequency_hz", d.pwm_frequency_hz)?;
        non_negative("plant.drive.r_on_ohm", d.r_on_ohm)?;
        non_negative("plant.drive.diode_drop_v", d.diode_drop_v)?;
        let half_period = 0.5 / d.pwm_frequency_hz;
        in_range(
            "plant.drive.dead_time_s",
            d.dead_time_s,
            0.0,
            0.1 * half_period,
            "a value in [0, 5 % of the PWM period]",
        )?;
        in_range(
            "plant.drive.switching_time_s",
            d.switching_time_s,
            0.0,
            0.1 * half_period,
            "a value in [0, 5 % of the PWM period]",
        )?;

        // Bounds far beyond any actuator's, so that a slip of the exponent
        // is named at its key rather than as a winding that cannot start
        // the motor or an overflow of a derived bound.
        in_range(
            "plant.supply.nominal_voltage_v",
            self.supply.nominal_voltage_v,
            1.0,
            1e4,
            "a value in [1 V, 10 kV]",
        )?;
        non_negative(
            "plant.supply.source_resistance_ohm",
            self.supply.source_resistance_ohm,
        )?;

        let g = &self.gearbox;
        in_range(
            "plant.gearbox.ratio",
            g.ratio,
            1e-3,
            1e5,
            "a value in [0.001, 1e5]",
        )?;
        in_range(
            "plant.gearbox.efficiency_driving",
            g.efficiency_driving,
            1e-3,
            1.0,
            "a value in (0, 1]",
        )?;
        in_range(
            "plant.gearbox.efficiency_backdriven",
            g.efficiency_backdriven,
            1e-3,
            1.0,
            "a value in (0, 1]",
        )?;
        non_negative("plant.gearbox.j_output_kg_m2", g.j_output_kg_m2)?;
        positive(
            "plant.gearbox.loss_smoothing_speed_rad_s",
            g.loss_smoothing_speed_rad_s,
        )?;

        let s = &self.structure;
        positive(
            "plant.structure.first_mode_stiffness_nm_per_rad",
            s.first_mode_stiffness_nm_per_rad,
        )?;
        non_negative(
            "plant.structure.first_mode_damping_nm_s_per_rad",
            s.first_mode_damping_nm_s_per_rad,
        )?;
        positive("plant.structure.j_surface_kg_m2", s.j_surface_kg_m2)?;
        positive("plant.structure.theta_sat_rad", s.theta_sat_rad)?;
        in_range(
            "plant.structure.freeplay_half_width_rad",
            s.freeplay_half_width_rad,
            0.0,
            0.1 * s.theta_sat_rad,
            "a value in [0, theta_sat / 10]",
        )?;
        positive(
            "plant.structure.stop_stiffness_nm_per_rad",
            s.stop_stiffness_nm_per_rad,
        )?;
        non_negative(
            "plant.structure.stop_damping_nm_s_per_rad",
            s.stop_damping_nm_s_per_rad,
        )?;

        let a = &self.aero;
        finite("plant.aero.dch_ddelta_per_rad", a.dch_ddelta_per_rad)?;
        non_negative("plant.aero.surface_area_m2", a.surface_area_m2)?;
        non_negative("plant.aero.chord_m", a.chord_m)?;
        non_negative("plant.aero.dynamic_pressure_pa", a.dynamic_pressure_pa)?;
        finite(
            "plant.aero.hinge_moment_offset_nm",
            a.hinge_moment_offset_nm,
        )?;

        self.sensors.validate()?;

        let t = &self.thermal;
        in_range(
            "plant.thermal.ambient_temp_c",
            t.ambient_temp_c,
            -100.0,
            200.0,
            "a value in [-100, 200] degC",
        )?;
        positive("plant.thermal.capacitance_j_per_k", t.capacitance_j_per_k)?;
        positive("plant.thermal.resistance_k_per_w", t.resistance_k_per_w)?;

        // A winding that cannot start the motor against its own friction
        // makes an actuator that never moves (and a stiffness bound of no
        // meaning): say so, naming the winding, before the solver check.
        let v_nom = self.supply.nominal_voltage_v;
        let stall = self.stall_torque_nm(v_nom);
        let t_c = self.motor.coulomb_friction_nm;
        if stall.is_nan() || stall <= t_c {
            return Err(ConfigError::new(
                "plant.motor.r_phase_ohm",
                format!(
                    "a winding that can start the motor: its stall torque at the nominal {} V, \
                     {stall:.3e} N m, must exceed the Coulomb friction, {t_c:.3e} N m \
                     (lower the resistance or raise plant.motor.flux_linkage_wb)",
                    Num(v_nom)
                ),
                Num(m.r_phase_ohm).to_string(),
            ));
        }

        let h = self.solver.max_substep_s;
        in_range(
            "plant.solver.max_substep_s",
            h,
            1e-9,
            1e-3,
            "a value in (0, 1 ms]",
        )?;
        let (element, bound) = self.stiffest_element();
        if !bound.is_finite() {
            // Not the sub-step's fault: some value makes an element's
            // stiffness overflow or vanish into 0/0. Name the element (its
            // keys are in its name), not the solver.
            return Err(ConfigError::new(
                element_key(element),
                format!(
                    "values of physical size: with these parameters {element} has no finite \
                     stiffness (|lambda| = {} 1/s)",
                    Num(bound)
                ),
                "a value far outside its range".to_string(),
            ));
        }
        let max = MAX_STABILITY_FRACTION * self.solver.scheme.real_stability_limit();
        let product = h * bound;
        if product.is_nan() || product > max {
            return Err(ConfigError::new(
                "plant.solver.max_substep_s",
                format!(
                    "at most {:.3e} s: the stiffest element of this plant, {element}, has \
                     |lambda| = {bound:.3e} 1/s and the {:?} scheme needs h * |lambda| <= {max:.3}",
                    max / bound,
                    self.solver.scheme
                ),
                Num(h).to_string(),
            ));
        }
        Ok(())
    }
}

/// The configuration key that stands for an element of
/// [`PlantParams::stiffest_element`]: the section its name gives.
fn element_key(element: &str) -> &'static str {
    if element.contains("end stops") || element.contains("first mode") {
        "plant.structure"
    } else if element.contains("gearbox") {
        "plant.gearbox"
    } else if element.contains("thermal") {
        "plant.thermal"
    } else {
        "plant.motor"
    }
}
