//! Physical parameters of the actuator: one immutable, validated set per run.
//!
//! Each section comes in two forms generated from one field list by
//! [`section!`]: the parameter struct (`MotorParams`, every field set) and its
//! TOML form (`MotorConfig`, every field optional, unknown keys rejected).
//! `Default` is the reference actuator derived in `docs/actuator.md`.

use serde::{Deserialize, Serialize};

use crate::error::{ConfigError, finite, in_range, non_negative, positive};
use crate::section::section;
use crate::sensors::SensorsParams;
use crate::smooth::SMOOTH_SIGN_SLOPE;

section! {
    /// Three-phase permanent-magnet synchronous motor with three electrically
    /// isolated windings (no star point, no mutual inductance between coils:
    /// the fault-tolerant layout puts each coil on its own teeth).
    MotorParams,
    /// TOML form of [`MotorParams`] (`[plant.motor]`).
    MotorConfig {
        /// Pole pairs `p`; electrical angle `theta_e = p * theta_m`.
        pole_pairs: u32,
        /// Phase (coil) resistance, ohm.
        r_phase_ohm: f64,
        /// Phase (coil) self-inductance, H.
        l_phase_h: f64,
        /// Magnet flux linkage `lambda` of one coil, peak, Wb
        /// (phase back-EMF amplitude = `p * lambda * omega_m`).
        flux_linkage_wb: f64,
        /// Rotor inertia including the first gear stage, kg m^2.
        j_rotor_kg_m2: f64,
        /// Coulomb friction torque of the motor and bearings, N m.
        coulomb_friction_nm: f64,
        /// Viscous friction coefficient of the motor, N m s/rad.
        viscous_friction_nm_s_per_rad: f64,
        /// Motor speed from which the smoothed Coulomb friction has its full
        /// value (a C1 cubic through zero speed, slope 1.5 / this), rad/s.
        coulomb_smoothing_speed_rad_s: f64,
    }
}

section! {
    /// The phase-isolating drive: three full H-bridges (12 MOSFETs).
    DriveParams,
    /// TOML form of [`DriveParams`] (`[plant.drive]`).
    DriveConfig {
        /// PWM carrier frequency, Hz (used by the averaged switching-loss estimate
        /// and by the loop to place the edges).
        pwm_frequency_hz: f64,
        /// On-resistance of one MOSFET, ohm (two in every conduction path).
        r_on_ohm: f64,
        /// Forward drop of one body diode, V (two in every diode path).
        diode_drop_v: f64,
        /// Dead time inserted by the loop between complementary switches, s
        /// (the loop passes `Bridge::Off` during it; 0 disables it).
        dead_time_s: f64,
        /// Switching (commutation) time of the MOSFETs, s:
        /// energy per edge `0.5 * V_bus * |i| * t_sw`.
        switching_time_s: f64,
    }
}

section! {
    /// The DC supply: an ideal source behind a source resistance (no bus
    /// capacitor: the bus voltage is algebraic).
    SupplyParams,
    /// TOML form of [`SupplyParams`] (`[plant.supply]`).
    SupplyConfig {
        /// Nominal source voltage, V.
        nominal_voltage_v: f64,
        /// Source (internal plus harness) resistance, ohm.
        source_resistance_ohm: f64,
    }
}

section! {
    /// Two-stage reduction gearbox between the motor and the output lever.
    GearboxParams,
    /// TOML form of [`GearboxParams`] (`[plant.gearbox]`).
    GearboxConfig {
        /// Overall ratio `tau_g` (motor angle / lever angle).
        ratio: f64,
        /// Efficiency when the motor drives the load (power flows to the output).
        efficiency_driving: f64,
        /// Efficiency when the load back-drives the motor (power flows to the motor).
        efficiency_backdriven: f64,
        /// Inertia of the second stage and the lever, on the output side, kg m^2
        /// (the reference design lumps it into `j_rotor_kg_m2`: 0).
        j_output_kg_m2: f64,
        /// Motor speed from which the direction-dependent loss torque has its
        /// full value (same C1 cubic law as the Coulomb friction), rad/s.
        loss_smoothing_speed_rad_s: f64,
    }
}

section! {
    /// The mechanical assembly from the lever to the surface: the first
    /// vibrational mode, the hinge freeplay, the surface and the end stops.
    StructureParams,
    /// TOML form of [`StructureParams`] (`[plant.structure]`).
    StructureConfig {
        /// Stiffness of the first mode between the lever and the surface, N m/rad.
        first_mode_stiffness_nm_per_rad: f64,
        /// Damping of the first mode, N m s/rad.
        first_mode_damping_nm_s_per_rad: f64,
        /// Hinge freeplay: half-width of the dead band in the lever-to-surface
        /// connection, rad (0 = none).
        freeplay_half_width_rad: f64,
        /// Surface inertia about the hinge, kg m^2.
        j_surface_kg_m2: f64,
        /// End stroke `theta_sat`: the lever's end stops are at +-theta_sat, rad.
        theta_sat_rad: f64,
        /// End-stop contact stiffness on the lever, N m/rad.
        stop_stiffness_nm_per_rad: f64,
        /// End-stop contact damping on the lever, N m s/rad.
        stop_damping_nm_s_per_rad: f64,
    }
}

section! {
    /// Aerodynamic hinge moment on the surface:
    /// `H = q * S * c * dCh/ddelta * theta_s + H_0` (a negative `dCh/ddelta`
    /// is a restoring moment).
    AeroParams,
    /// TOML form of [`AeroParams`] (`[plant.aero]`).
    AeroConfig {
        /// Hinge-moment derivative `dCh/ddelta`, 1/rad.
        dch_ddelta_per_rad: f64,
        /// Surface reference area `S`, m^2.
        surface_area_m2: f64,
        /// Surface reference chord `c`, m.
        chord_m: f64,
        /// Dynamic pressure `q` of the flight condition, Pa.
        dynamic_pressure_pa: f64,
        /// Constant hinge moment `H_0` (trim, tab), N m.
        hinge_moment_offset_nm: f64,
    }
}

section! {
    /// PSU (drive electronics) temperature: one thermal capacitance heated by
    /// the drive losses, cooled through one thermal resistance to ambient.
    ThermalParams,
    /// TOML form of [`ThermalParams`] (`[plant.thermal]`).
    ThermalConfig {
        /// Ambient temperature, degC.
        ambient_temp_c: f64,
        /// Thermal capacitance of the PSU and its heat sink, J/K.
        capacitance_j_per_k: f64,
        /// Thermal resistance from the PSU to ambient, K/W.
        resistance_k_per_w: f64,
    }
}

/// The explicit Runge-Kutta scheme of the plant's integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scheme {
    /// Heun's method (explicit trapezoidal rule): second order, two
    /// right-hand-side evaluations per sub-step; real-axis stability limit 2.
    Heun,
    /// Classic fourth-order Runge-Kutta: four evaluations per sub-step;
    /// real-axis stability limit 2.785.
    Rk4,
}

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

section! {
    /// The integrator: an explicit Runge-Kutta scheme on the full state and
    /// on the energy ledger's power terms, fixed step, with each interval
    /// split into equal sub-steps none longer than `max_substep_s`.
    SolverParams,
    /// TOML form of [`SolverParams`] (`[plant.solver]`).
    SolverConfig {
        /// The scheme (`"heun"` or `"rk4"`).
        scheme: Scheme,
        /// Longest integration sub-step, s.
        max_substep_s: f64,
    }
}

/// All physical parameters of the actuator. `Default` is the reference
/// actuator; `docs/actuator.md` derives every value.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct PlantParams {
    /// Motor.
    pub motor: MotorParams,
    /// Drive (H-bridges).
    pub drive: DriveParams,
    /// Supply.
    pub supply: SupplyParams,
    /// Gearbox.
    pub gearbox: GearboxParams,
    /// First mode, freeplay, surface, end stops.
    pub structure: StructureParams,
    /// Aerodynamic hinge moment.
    pub aero: AeroParams,
    /// The fourteen sensors.
    pub sensors: SensorsParams,
    /// PSU thermal model.
    pub thermal: ThermalParams,
    /// Integrator.
    pub solver: SolverParams,
}

impl Default for MotorParams {
    fn default() -> Self {
        Self {
            pole_pairs: 4,
            r_phase_ohm: 10.0,
            l_phase_h: 0.12,
            flux_linkage_wb: 0.08124,
            j_rotor_kg_m2: 5.0e-5,
            coulomb_friction_nm: 0.005,
            viscous_friction_nm_s_per_rad: 1.0e-5,
            coulomb_smoothing_speed_rad_s: 0.015,
        }
    }
}

impl Default for DriveParams {
    fn default() -> Self {
        Self {
            pwm_frequency_hz: 20_000.0,
            r_on_ohm: 0.03,
            diode_drop_v: 0.8,
            dead_time_s: 0.0,
            switching_time_s: 100.0e-9,
        }
    }
}

impl Default for SupplyParams {
    fn default() -> Self {
        Self {
            nominal_voltage_v: 28.0,
            source_resistance_ohm: 0.1,
        }
    }
}

impl Default for GearboxParams {
    fn default() -> Self {
        Self {
            ratio: 80.0,
            efficiency_driving: 0.90,
            efficiency_backdriven: 0.85,
            j_output_kg_m2: 0.0,
            loss_smoothing_speed_rad_s: 1.5,
        }
    }
}

impl Default for StructureParams {
    fn default() -> Self {
        Self {
            first_mode_stiffness_nm_per_rad: 1421.2,
            first_mode_damping_nm_s_per_rad: 0.754,
            freeplay_half_width_rad: 0.25e-3,
            j_surface_kg_m2: 0.04,
            theta_sat_rad: 0.524,
            stop_stiffness_nm_per_rad: 1.0e6,
            stop_damping_nm_s_per_rad: 340.0,
        }
    }
}

impl Default for AeroParams {
    fn default() -> Self {
        Self {
            dch_ddelta_per_rad: -0.026,
            surface_area_m2: 0.12,
            chord_m: 0.16,
            dynamic_pressure_pa: 25_000.0,
            hinge_moment_offset_nm: 0.0,
        }
    }
}

impl Default for ThermalParams {
    fn default() -> Self {
        Self {
            ambient_temp_c: 25.0,
            capacitance_j_per_k: 200.0,
            resistance_k_per_w: 1.5,
        }
    }
}

impl Default for SolverParams {
    fn default() -> Self {
        Self {
            scheme: Scheme::Heun,
            max_substep_s: 50.0e-6,
        }
    }
}

/// Real-axis stability limit of the classic RK4 scheme: `|1 + z + z^2/2 +
/// z^3/6 + z^4/24| <= 1` for real `z = h * lambda` down to -2.785.
pub const RK4_REAL_STABILITY_LIMIT: f64 = 2.785;

/// Largest fraction of the scheme's real-axis stability limit that
/// validation accepts for `h * |lambda|` of the stiffest element.
pub const MAX_STABILITY_FRACTION: f64 = 0.9;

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
                format!("{:e}", self.solver.max_substep_s),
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

        // Upper bounds far beyond any actuator, so that a slip of the
        // exponent is named at its key rather than as an overflow of a
        // derived bound.
        in_range(
            "plant.supply.nominal_voltage_v",
            self.supply.nominal_voltage_v,
            f64::MIN_POSITIVE,
            1e4,
            "a value in (0, 10 kV]",
        )?;
        non_negative(
            "plant.supply.source_resistance_ohm",
            self.supply.source_resistance_ohm,
        )?;

        let g = &self.gearbox;
        in_range(
            "plant.gearbox.ratio",
            g.ratio,
            f64::MIN_POSITIVE,
            1e5,
            "a value in (0, 1e5]",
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
                    "a winding that can start the motor: its stall torque at the nominal {v_nom} V, \
                     {stall:.3e} N m, must exceed the Coulomb friction, {t_c:.3e} N m \
                     (lower the resistance or raise plant.motor.flux_linkage_wb)"
                ),
                format!("{:e}", m.r_phase_ohm),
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
                format!("{h:e}"),
            ));
        }
        Ok(())
    }
}

/// The most Heun's scheme may grow the first mode over a run, as a
/// fraction of its amplitude ([`PlantParams::check_first_mode_growth`]).
pub const MAX_FIRST_MODE_GROWTH: f64 = 0.01;
