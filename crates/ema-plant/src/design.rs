//! Derived design quantities of the actuator: inertias, motor constants,
//! friction, no-load speed, stall torque, loop gains, short-circuit
//! behaviour, the first mode, the hinge moment and the design lever-torque
//! bound.
//!
//! Pure functions of the parameters, as [`PlantParams`] methods, apart from
//! the schema: the model, the stability bound and the validation use them,
//! and so do the loop design and the reports of the other crates (the
//! numbers of `docs/actuator.md`).

use crate::params::PlantParams;
use crate::smooth::smooth_sign;

impl PlantParams {
    /// Total series resistance of one driven coil path: coil plus two MOSFETs, ohm.
    pub fn r_path_ohm(&self) -> f64 {
        self.motor.r_phase_ohm + 2.0 * self.drive.r_on_ohm
    }

    /// Inertia that moves rigidly with the motor shaft, referred to the motor:
    /// rotor (with first stage) plus the output-side inertia over `tau_g^2`, kg m^2.
    pub fn j_motor_side_kg_m2(&self) -> f64 {
        let t = self.gearbox.ratio;
        self.motor.j_rotor_kg_m2 + self.gearbox.j_output_kg_m2 / (t * t)
    }

    /// Output-side equivalent inertia of the reduced model (eq. 3 and 16):
    /// `J_eq = J_m tau_g^2 + J_a`, with `J_a` the lever and the surface, kg m^2.
    pub fn j_eq_kg_m2(&self) -> f64 {
        let t = self.gearbox.ratio;
        self.motor.j_rotor_kg_m2 * t * t
            + self.gearbox.j_output_kg_m2
            + self.structure.j_surface_kg_m2
    }

    /// Back-EMF constant `p * lambda`: phase back-EMF amplitude per motor
    /// speed, V s/rad (also the peak phase torque per ampere, N m/A).
    pub fn back_emf_constant_v_s_per_rad(&self) -> f64 {
        f64::from(self.motor.pole_pairs) * self.motor.flux_linkage_wb
    }

    /// Torque constant `K_t = 1.5 * p * lambda` for the amplitude-invariant
    /// Park transform (`T_em = K_t * i_q`), N m/A.
    pub fn torque_constant_nm_per_a(&self) -> f64 {
        1.5 * self.back_emf_constant_v_s_per_rad()
    }

    /// Electrical time constant `L / R` of one coil, s.
    pub fn electrical_time_constant_s(&self) -> f64 {
        self.motor.l_phase_h / self.motor.r_phase_ohm
    }

    /// Motor friction torque (smoothed Coulomb plus viscous) at `omega_m_rad_s`, N m.
    pub fn motor_friction_nm(&self, omega_m_rad_s: f64) -> f64 {
        let x = omega_m_rad_s / self.motor.coulomb_smoothing_speed_rad_s;
        self.motor.coulomb_friction_nm * smooth_sign(x)
            + self.motor.viscous_friction_nm_s_per_rad * omega_m_rad_s
    }

    /// Steady no-load motor speed of the field-oriented drive at full
    /// modulation, rad/s: [`PlantParams::loaded_motor_speed_rad_s`] with no
    /// load.
    pub fn no_load_motor_speed_rad_s(&self, supply_voltage_v: f64) -> f64 {
        self.loaded_motor_speed_rad_s(supply_voltage_v, 0.0)
    }

    /// Steady motor speed of the field-oriented drive at full modulation
    /// against a hinge moment `hinge_moment_nm` that opposes the motion,
    /// rad/s: the speed where the phase-voltage amplitude needed with
    /// `i_d = 0`, `sqrt((p lambda omega + R_path i_q)^2 + (p omega L i_q)^2)`,
    /// equals the bus voltage, with `i_q` the current of the friction
    /// `T_f(omega)` and of the load through the driving gearbox,
    /// `(T_f + H / (tau_g eta_d)) / K_t`, and the bus sagging by
    /// `R_src * i_bus`, `i_bus = 1.5 u_q i_q / V_bus`. `supply_voltage_v` is
    /// the source voltage (before its resistance).
    pub fn loaded_motor_speed_rad_s(&self, supply_voltage_v: f64, hinge_moment_nm: f64) -> f64 {
        let ke = self.back_emf_constant_v_s_per_rad();
        let kt = self.torque_constant_nm_per_a();
        let r = self.r_path_ohm();
        let l = self.motor.l_phase_h;
        let p = f64::from(self.motor.pole_pairs);
        let load_nm = hinge_moment_nm / (self.gearbox.ratio * self.gearbox.efficiency_driving);
        let mut omega = supply_voltage_v / ke;
        let mut v_bus = supply_voltage_v;
        for _ in 0..50 {
            let i_q = (self.motor_friction_nm(omega) + load_nm) / kt;
            let u_d = p * omega * l * i_q;
            let u_q = (v_bus * v_bus - u_d * u_d).max(0.0).sqrt();
            v_bus = supply_voltage_v - self.supply.source_resistance_ohm * 1.5 * u_q * i_q / v_bus;
            // Within [0, V/ke]: a winding that cannot overcome the friction
            // has no no-load speed, and the iteration must not run away.
            omega = ((u_q - r * i_q) / ke).clamp(0.0, supply_voltage_v.abs() / ke);
        }
        omega
    }

    /// No-load output (lever) speed at full modulation with the source at
    /// `supply_voltage_v`, rad/s (Table 1: 1.047 rad/s at 28 V).
    pub fn no_load_speed_estimate_rad_s(&self, supply_voltage_v: f64) -> f64 {
        self.no_load_motor_speed_rad_s(supply_voltage_v) / self.gearbox.ratio
    }

    /// Locked-rotor motor torque with sinusoidal phase voltages of amplitude
    /// equal to the bus (full modulation, aligned with the q axis): every coil
    /// carries `u_k / R_path`, so `i_q = V_bus / R_path` and
    /// `T = K_t V_bus / R_path`, with `V_bus = V_src / (1 + 1.5 R_src / R_path)`, N m.
    pub fn stall_torque_nm(&self, supply_voltage_v: f64) -> f64 {
        let r = self.r_path_ohm();
        let v_bus = supply_voltage_v / (1.0 + 1.5 * self.supply.source_resistance_ohm / r);
        self.torque_constant_nm_per_a() * v_bus / r
    }

    /// q-axis current limit that gives the output acceleration `alpha_sat`
    /// (Table 1: 121.671 rad/s^2) on the unloaded actuator:
    /// `I_max = alpha_sat * J_eq / (K_t * tau_g)`, A.
    pub fn current_limit_a(&self, alpha_sat_rad_s2: f64) -> f64 {
        alpha_sat_rad_s2 * self.j_eq_kg_m2()
            / (self.torque_constant_nm_per_a() * self.gearbox.ratio)
    }

    /// Position-loop gain `K_theta = p_a * tau_g` (eq. 8), motor rad/s per output rad.
    pub fn k_theta(&self, p_a_per_s: f64) -> f64 {
        p_a_per_s * self.gearbox.ratio
    }

    /// Speed-loop gain `K_w = p_v * J_eq / (K_t * tau_g^2)` (eq. 16), A per motor rad/s.
    pub fn k_w(&self, p_v_per_s: f64) -> f64 {
        let t = self.gearbox.ratio;
        p_v_per_s * self.j_eq_kg_m2() / (self.torque_constant_nm_per_a() * t * t)
    }

    /// Static position shift of the proportional speed and position loops
    /// under a steady output torque: `H / (K_t tau_g K_w K_theta) =
    /// H / (p_a p_v J_eq)`, rad.
    pub fn static_position_shift_rad(
        &self,
        hinge_moment_nm: f64,
        p_a_per_s: f64,
        p_v_per_s: f64,
    ) -> f64 {
        hinge_moment_nm / (p_a_per_s * p_v_per_s * self.j_eq_kg_m2())
    }

    /// Steady current amplitude of a coil shorted at its terminals at motor
    /// speed `omega_m_rad_s`: `|e| / |R + j omega_e L|`, A.
    pub fn short_circuit_current_a(&self, omega_m_rad_s: f64) -> f64 {
        let p = f64::from(self.motor.pole_pairs);
        let we = p * omega_m_rad_s;
        let e = we * self.motor.flux_linkage_wb;
        e.abs() / self.motor.r_phase_ohm.hypot(we * self.motor.l_phase_h)
    }

    /// Mean drag torque of one shorted coil at motor speed `omega_m_rad_s`:
    /// `0.5 (omega_e lambda)^2 R / (R^2 + (omega_e L)^2) / omega_m`, N m.
    pub fn short_coil_drag_torque_nm(&self, omega_m_rad_s: f64) -> f64 {
        if omega_m_rad_s == 0.0 {
            return 0.0;
        }
        let p = f64::from(self.motor.pole_pairs);
        let we = p * omega_m_rad_s;
        let (r, l, lam) = (
            self.motor.r_phase_ohm,
            self.motor.l_phase_h,
            self.motor.flux_linkage_wb,
        );
        0.5 * (we * lam).powi(2) * r / (r * r + (we * l).powi(2)) / omega_m_rad_s
    }

    /// Peak over speed of one shorted coil's drag torque, reached at
    /// `omega_e = R / L`: `(p lambda)^2 / (4 p L)`, N m.
    pub fn short_coil_drag_torque_peak_nm(&self) -> f64 {
        let p = f64::from(self.motor.pole_pairs);
        let ke = self.back_emf_constant_v_s_per_rad();
        ke * ke / (4.0 * p * self.motor.l_phase_h)
    }

    /// Frequency of the first mode with the lever held, Hz.
    pub fn first_mode_frequency_hz(&self) -> f64 {
        (self.structure.first_mode_stiffness_nm_per_rad / self.structure.j_surface_kg_m2).sqrt()
            / (2.0 * std::f64::consts::PI)
    }

    /// Damping ratio of the first mode with the lever held.
    pub fn first_mode_damping_ratio(&self) -> f64 {
        let s = &self.structure;
        s.first_mode_damping_nm_s_per_rad
            / (2.0 * (s.first_mode_stiffness_nm_per_rad * s.j_surface_kg_m2).sqrt())
    }

    /// Hinge-moment gradient `q S c dCh/ddelta`, N m/rad.
    pub fn hinge_moment_gradient_nm_per_rad(&self) -> f64 {
        let a = &self.aero;
        a.dynamic_pressure_pa * a.surface_area_m2 * a.chord_m * a.dch_ddelta_per_rad
    }

    /// Aerodynamic hinge moment at surface deflection `theta_s_rad`, N m.
    pub fn hinge_moment_nm(&self, theta_s_rad: f64) -> f64 {
        self.hinge_moment_gradient_nm_per_rad() * theta_s_rad + self.aero.hinge_moment_offset_nm
    }

    /// Design bound of the largest output torque on the lever, N m: the larger
    /// of the locked-rotor torque at nominal supply through the gearbox and
    /// the end-stop force of an impact at [`IMPACT_SPEED_FACTOR`] times the
    /// no-load speed (the closed loop overshoots its cruise on large steps).
    pub fn design_lever_torque_bound_nm(&self) -> f64 {
        let stall = self.stall_torque_nm(self.supply.nominal_voltage_v) * self.gearbox.ratio;
        let j_lever = self.j_motor_side_kg_m2() * self.gearbox.ratio * self.gearbox.ratio;
        let v = IMPACT_SPEED_FACTOR
            * self
                .no_load_speed_estimate_rad_s(self.supply.nominal_voltage_v)
                .abs();
        let impact = v * (self.structure.stop_stiffness_nm_per_rad * j_lever).sqrt();
        stall.max(impact)
    }
}

/// The end-stop impact speed of the stiffness bound, as a multiple of the
/// no-load speed: the closed loop overshoots its cruise on large moves (on
/// the reference actuator without load, up to 1.174 times the
/// full-modulation no-load speed, on a full-stroke reversal 52 ms into a
/// move; `docs/actuator.md`), so the bound takes a quarter more.
pub const IMPACT_SPEED_FACTOR: f64 = 1.25;
