//! The coefficients of the plant's equations for one parameter set and one
//! fault state, in the form the right-hand side uses (reciprocals taken,
//! fault fractions applied), derived once per call or per [`PreparedPlant`].
//!
//! [`PreparedPlant`]: crate::PreparedPlant

use crate::model::state::PlantFaults;
use crate::params::{PlantParams, Scheme};

/// Parameters of one call, in the form the right-hand side uses.
#[derive(Debug, Clone, Copy)]
pub(super) struct K {
    pub(super) p: f64,
    pub(super) r: f64,
    pub(super) inv_l: f64,
    pub(super) l: f64,
    pub(super) lambda: f64,
    pub(super) j_m: f64,
    pub(super) inv_j_m: f64,
    pub(super) t_c: f64,
    pub(super) b_v: f64,
    pub(super) inv_w_c: f64,
    pub(super) r2on: f64,
    pub(super) vd2: f64,
    pub(super) v_src: f64,
    pub(super) r_src: f64,
    /// `2 f_pwm t_sw`: period-average switching loss per unit of `V_bus |i|`
    /// (four leg commutations per bridge per period of the unipolar PWM,
    /// each `0.5 V_bus |i| t_sw`: the edges the switching fidelity books).
    pub(super) f_tsw: f64,
    pub(super) inv_tau: f64,
    pub(super) c_drive: f64,
    pub(super) c_back: f64,
    pub(super) inv_w_g: f64,
    pub(super) k_m: f64,
    pub(super) c_m: f64,
    pub(super) b_fp: f64,
    pub(super) inv_j_s: f64,
    pub(super) j_s: f64,
    pub(super) k_a: f64,
    pub(super) h0: f64,
    pub(super) th_sat: f64,
    pub(super) k_st: f64,
    pub(super) c_st: f64,
    pub(super) inv_c_th: f64,
    pub(super) inv_r_th: f64,
    pub(super) t_amb: f64,
    pub(super) jammed: bool,
    pub(super) scheme: Scheme,
    /// Longest sub-step, s.
    pub(super) h_max: f64,
}

impl K {
    #[inline]
    pub(super) fn new(p: &PlantParams, f: &PlantFaults, jammed: bool) -> Self {
        let m = &p.motor;
        let g = &p.gearbox;
        let st = &p.structure;
        let flux = if f.flux_fraction.is_finite() {
            f.flux_fraction.max(0.0)
        } else {
            1.0
        };
        let sf = if f.supply_fraction.is_finite() {
            f.supply_fraction.max(0.0)
        } else {
            1.0
        };
        let j_m = p.j_motor_side_kg_m2();
        Self {
            p: f64::from(m.pole_pairs),
            r: m.r_phase_ohm,
            inv_l: 1.0 / m.l_phase_h,
            l: m.l_phase_h,
            lambda: m.flux_linkage_wb * flux,
            j_m,
            inv_j_m: 1.0 / j_m,
            t_c: m.coulomb_friction_nm,
            b_v: m.viscous_friction_nm_s_per_rad,
            inv_w_c: 1.0 / m.coulomb_smoothing_speed_rad_s,
            r2on: 2.0 * p.drive.r_on_ohm,
            vd2: 2.0 * p.drive.diode_drop_v,
            v_src: p.supply.nominal_voltage_v * sf,
            r_src: p.supply.source_resistance_ohm,
            f_tsw: 2.0 * p.drive.pwm_frequency_hz * p.drive.switching_time_s,
            inv_tau: 1.0 / g.ratio,
            c_drive: 1.0 / g.efficiency_driving - 1.0,
            c_back: 1.0 - g.efficiency_backdriven,
            inv_w_g: 1.0 / g.loss_smoothing_speed_rad_s,
            k_m: st.first_mode_stiffness_nm_per_rad,
            c_m: st.first_mode_damping_nm_s_per_rad,
            b_fp: st.freeplay_half_width_rad,
            inv_j_s: 1.0 / st.j_surface_kg_m2,
            j_s: st.j_surface_kg_m2,
            k_a: p.hinge_moment_gradient_nm_per_rad(),
            h0: p.aero.hinge_moment_offset_nm,
            th_sat: st.theta_sat_rad,
            k_st: st.stop_stiffness_nm_per_rad,
            c_st: st.stop_damping_nm_s_per_rad,
            inv_c_th: 1.0 / p.thermal.capacitance_j_per_k,
            inv_r_th: if f.cooling_fraction.is_finite() {
                f.cooling_fraction.max(0.0)
            } else {
                1.0
            } / p.thermal.resistance_k_per_w,
            t_amb: p.thermal.ambient_temp_c,
            jammed,
            scheme: p.solver.scheme,
            h_max: p.solver.max_substep_s,
        }
    }
}
