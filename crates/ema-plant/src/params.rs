//! Physical parameters of the actuator: one immutable, validated set per run.
//!
//! Each section comes in two forms generated from one field list by
//! [`section!`]: the parameter struct (`MotorParams`, every field set) and its
//! TOML form (`MotorConfig`, every field optional, unknown keys rejected).
//! `Default` is the reference actuator derived in `docs/actuator.md`.
//!
//! The schema only: the quantities derived from it are in `design`, the
//! integrator's stability bound in `stability`, the checks in `validate`.

use serde::{Deserialize, Serialize};

use crate::section::section;
use crate::sensors::SensorsParams;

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
            l_phase_h: 0.28,
            flux_linkage_wb: 0.05538,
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
            loss_smoothing_speed_rad_s: 2.5,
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
