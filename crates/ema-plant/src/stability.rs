//! Numerical stability of the plant's explicit integrator: the real-axis
//! stability limits of the schemes, the stiffness bound of the linearised
//! plant and its stiffest element, the first mode under aerodynamic load
//! and Heun's growth check on it, and the stability margin.
//!
//! Validation refuses a sub-step beyond these limits, so that the hot path
//! never checks them again.

use crate::error::ConfigError;
use crate::params::{PlantParams, Scheme};
use crate::smooth::SMOOTH_SIGN_SLOPE;

/// Real-axis stability limit of the classic RK4 scheme: `|1 + z + z^2/2 +
/// z^3/6 + z^4/24| <= 1` for real `z = h * lambda` down to -2.785.
pub const RK4_REAL_STABILITY_LIMIT: f64 = 2.785;

/// Largest fraction of the scheme's real-axis stability limit that
/// validation accepts for `h * |lambda|` of the stiffest element.
pub const MAX_STABILITY_FRACTION: f64 = 0.9;

impl Scheme {
    /// Largest `h * |lambda|` on the negative real axis for which the scheme
    /// is stable.
    pub fn real_stability_limit(self) -> f64 {
        match self {
            Scheme::Heun => 2.0,
            Scheme::Rk4 => RK4_REAL_STABILITY_LIMIT,
        }
    }
}

impl PlantParams {
    /// The largest eigenvalue magnitude of the linearised plant, 1/s, over
    /// its stiff elements (each bounded separately, `c/m + sqrt(k/m)` for a
    /// spring-damper): end stops on the lever, the first mode with the
    /// aerodynamic hinge-moment gradient in parallel (a restoring or an
    /// unstable spring on the surface alike), the smoothed Coulomb friction,
    /// the smoothed gearbox loss at the design lever torque, the coil
    /// (`R/L + omega_e` at twice the no-load speed) and the PSU thermal time
    /// constant. The sub-step times this must stay below the scheme's
    /// stability limit.
    pub fn stiffness_bound_per_s(&self) -> f64 {
        self.stiffest_element().1
    }

    /// The element of [`PlantParams::stiffness_bound_per_s`] with the
    /// largest bound (named with the keys that set it), and the bound, 1/s.
    pub fn stiffest_element(&self) -> (&'static str, f64) {
        let t = self.gearbox.ratio;
        let jm = self.j_motor_side_kg_m2();
        let j_lever = jm * t * t;
        let s = &self.structure;
        let stop =
            s.stop_damping_nm_s_per_rad / j_lever + (s.stop_stiffness_nm_per_rad / j_lever).sqrt();
        // The first mode between the lever (heavy) and the surface: reduced inertia.
        let j_red = (j_lever * s.j_surface_kg_m2) / (j_lever + s.j_surface_kg_m2);
        let k_aero = self.hinge_moment_gradient_nm_per_rad().abs();
        let mode = s.first_mode_damping_nm_s_per_rad / j_red
            + ((s.first_mode_stiffness_nm_per_rad + k_aero) / j_red).sqrt();
        let coulomb = SMOOTH_SIGN_SLOPE * self.motor.coulomb_friction_nm
            / (self.motor.coulomb_smoothing_speed_rad_s * jm)
            + self.motor.viscous_friction_nm_s_per_rad / jm;
        let g = &self.gearbox;
        let c_loss = (1.0 / g.efficiency_driving - 1.0).max(1.0 - g.efficiency_backdriven);
        let gear = SMOOTH_SIGN_SLOPE * c_loss * self.design_lever_torque_bound_nm()
            / (t * g.loss_smoothing_speed_rad_s * jm);
        let p = f64::from(self.motor.pole_pairs);
        let w_nl = self.supply.nominal_voltage_v / self.back_emf_constant_v_s_per_rad();
        let coil = self.r_path_ohm() / self.motor.l_phase_h + 2.0 * p * w_nl;
        let thermal = 1.0 / (self.thermal.resistance_k_per_w * self.thermal.capacitance_j_per_k);
        let elements = [
            ("the end stops (plant.structure.stop_*)", stop),
            (
                "the first mode with the aerodynamic load (plant.structure, plant.aero)",
                mode,
            ),
            (
                "the smoothed Coulomb friction (plant.motor.coulomb_*)",
                coulomb,
            ),
            (
                "the smoothed gearbox loss at the design lever torque (plant.gearbox, \
                 plant.structure.stop_stiffness_nm_per_rad)",
                gear,
            ),
            ("the coil (plant.motor)", coil),
            ("the PSU thermal time constant (plant.thermal)", thermal),
        ];
        // The largest; a NaN bound (a parameter so large that it overflowed)
        // is the one named.
        let mut stiffest = elements[0];
        for e in &elements[1..] {
            if stiffest.1.is_nan() {
                break;
            }
            if e.1.is_nan() || e.1 > stiffest.1 {
                stiffest = *e;
            }
        }
        stiffest
    }

    /// The first mode with the aerodynamic hinge-moment gradient in
    /// parallel, as an oscillator on the reduced inertia of lever and
    /// surface: its natural frequency `sqrt((k + |k_a|) / J_red)`, rad/s,
    /// and its damping rate `c / (2 J_red)`, 1/s.
    pub fn loaded_first_mode(&self) -> (f64, f64) {
        let t = self.gearbox.ratio;
        let j_lever = self.j_motor_side_kg_m2() * t * t;
        let s = &self.structure;
        let j_red = (j_lever * s.j_surface_kg_m2) / (j_lever + s.j_surface_kg_m2);
        let k = s.first_mode_stiffness_nm_per_rad + self.hinge_moment_gradient_nm_per_rad().abs();
        (
            (k / j_red).sqrt(),
            s.first_mode_damping_nm_s_per_rad / (2.0 * j_red),
        )
    }

    /// Checks that Heun's scheme does not grow the first mode over a run of
    /// `duration_s`: it has no stability on the imaginary axis and
    /// amplifies an oscillation of frequency `omega` by about
    /// `(omega h)^4 / 8` a step, against the mode's damping rate `sigma`
    /// ([`PlantParams::loaded_first_mode`]). Over the run the net growth
    /// may be at most [`MAX_FIRST_MODE_GROWTH`]. The reference actuator's
    /// mode (200 rad/s at 50 us) grows by 1.3e-9 a step, which its damping
    /// outweighs by far; even undamped it would take 11 h to grow by `e`.
    /// RK4 damps oscillations slightly, so only Heun is checked. The error
    /// names `plant.solver.max_substep_s` and its largest value for the run.
    pub fn check_first_mode_growth(&self, duration_s: f64) -> Result<(), ConfigError> {
        if self.solver.scheme != Scheme::Heun {
            return Ok(());
        }
        // The loop's sub-step: at most one PWM period.
        let h = self
            .solver
            .max_substep_s
            .min(1.0 / self.drive.pwm_frequency_hz);
        let (omega, sigma) = self.loaded_first_mode();
        let rate = (omega * h).powi(4) / (8.0 * h) - sigma;
        let allowed = MAX_FIRST_MODE_GROWTH / duration_s;
        if rate.is_nan() || rate > allowed {
            let h_max = (8.0 * (sigma + allowed) / omega.powi(4)).cbrt();
            return Err(ConfigError::new(
                "plant.solver.max_substep_s",
                format!(
                    "at most {h_max:.3e} s for a run of {} s: the first mode with the aerodynamic \
                     load rings at {omega:.3e} rad/s with a damping rate of {sigma:.3e} 1/s, and \
                     Heun's scheme amplifies an oscillation by (omega h)^4 / 8 a step, which over \
                     the run would grow it by more than {} % (or use plant.solver.scheme = \"rk4\")",
                    ema_num::Num(duration_s),
                    100.0 * MAX_FIRST_MODE_GROWTH
                ),
                ema_num::Num(self.solver.max_substep_s).to_string(),
            ));
        }
        Ok(())
    }

    /// `limit / (max_substep * stiffness bound)`, with `limit` the scheme's
    /// real-axis stability limit: how far the chosen sub-step is from
    /// instability (> 1 is stable).
    pub fn stability_margin(&self) -> f64 {
        self.solver.scheme.real_stability_limit()
            / (self.solver.max_substep_s * self.stiffness_bound_per_s())
    }
}

/// The most Heun's scheme may grow the first mode over a run, as a
/// fraction of its amplitude ([`PlantParams::check_first_mode_growth`]).
pub const MAX_FIRST_MODE_GROWTH: f64 = 0.01;
