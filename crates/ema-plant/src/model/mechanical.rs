//! The mechanical and thermal part of the right-hand side: the lever
//! turning with the motor through the gearbox (friction, direction-dependent
//! gearbox loss), the first mode with the hinge freeplay, the surface under
//! its hinge moment, the end stops (one-sided contacts) and the PSU
//! temperature; and the power vector of the whole right-hand side.
//!
//! It takes what the coils give ([`Electrical`]: torque, bus current and
//! their losses) from `electrical`, which calls it last.

use crate::model::coefficients::K;
use crate::model::state::{Pv, TEMP, TH_M, TH_S, W_M, W_S, Xv};
use crate::smooth::smooth_sign;

/// Penetration over which the damping of an end stop or of the freeplay
/// contact ramps in from zero, rad: keeps the contact force continuous
/// (a damper that engages at full strength would jump by `c v` at contact).
const STOP_DAMPING_RAMP_RAD: f64 = 1.0e-4;

/// One-sided contact (end stop, or one side of the freeplay): returns the
/// contact force magnitude (>= 0) and its dissipated power for penetration
/// `pen` (> 0) and penetration rate `v_in`. The elastic part `k pen` is
/// stored energy; the damping ramps in over [`STOP_DAMPING_RAMP_RAD`] and the
/// contact never pulls (a clipped force dissipates `(F - k pen) v_in >= 0`).
#[inline]
fn contact(pen: f64, v_in: f64, k: f64, c: f64) -> (f64, f64) {
    let w = (pen * (1.0 / STOP_DAMPING_RAMP_RAD)).min(1.0);
    let f_el = k * pen;
    let f = (f_el + c * w * v_in).max(0.0);
    (f, (f - f_el) * v_in)
}

/// What the coils give the rest of the right-hand side.
pub(super) struct Electrical {
    pub(super) i_bus: f64,
    pub(super) t_em: f64,
    pub(super) p_cu: f64,
    pub(super) p_cond: f64,
    pub(super) p_diode: f64,
    /// Switching loss, W: booked in the ledger and heating the PSU.
    pub(super) p_sw: f64,
}

/// The mechanical and thermal part of the right-hand side (lever, first
/// mode with freeplay, surface, end stops, friction, gearbox, PSU), and the
/// power vector.
#[inline(always)]
pub(super) fn mechanics(k: &K, x: &Xv, el: &Electrical, dx: &mut Xv) -> (Xv, Pv) {
    // Lever, first mode with freeplay, surface.
    let th_l = x[TH_M] * k.inv_tau;
    let w_l = x[W_M] * k.inv_tau;
    let delta = th_l - x[TH_S];
    let ddelta = w_l - x[W_S];
    let (t_conn, p_conn) = if k.b_fp > 0.0 {
        let pen = delta.abs() - k.b_fp;
        if pen > 0.0 {
            let sg = if delta > 0.0 { 1.0 } else { -1.0 };
            let (fc, pl) = contact(pen, sg * ddelta, k.k_m, k.c_m);
            (sg * fc, pl)
        } else {
            (0.0, 0.0)
        }
    } else {
        (k.k_m * delta + k.c_m * ddelta, k.c_m * ddelta * ddelta)
    };
    let pen = th_l.abs() - k.th_sat;
    let (t_stop, p_stop) = if pen > 0.0 {
        let sg = if th_l > 0.0 { 1.0 } else { -1.0 };
        let (fc, pl) = contact(pen, sg * w_l, k.k_st, k.c_st);
        (-sg * fc, pl)
    } else {
        (0.0, 0.0)
    };
    // Torque of the load on the lever (positive along +theta).
    let t_l = t_stop - t_conn;
    let h = k.k_a * x[TH_S] + k.h0;

    let (dth_m, dw_m, p_fric, p_gb) = if k.jammed {
        (0.0, 0.0, 0.0, 0.0)
    } else {
        let w = x[W_M];
        let t_f = k.t_c * smooth_sign(w * k.inv_w_c) + k.b_v * w;
        // Driving (the load resists the motion): loss (1/eta_d - 1) |T_L|;
        // back-driven: (1 - eta_b) |T_L|; always opposing the motion.
        let c = if t_l * w < 0.0 { k.c_drive } else { k.c_back };
        let t_loss = c * t_l.abs() * k.inv_tau * smooth_sign(w * k.inv_w_g);
        (
            w,
            (el.t_em - t_f + t_l * k.inv_tau - t_loss) * k.inv_j_m,
            t_f * w,
            t_loss * w,
        )
    };
    dx[TH_M] = dth_m;
    dx[W_M] = dw_m;
    dx[TH_S] = x[W_S];
    dx[W_S] = (t_conn + h) * k.inv_j_s;
    let p_heat = el.p_cond + el.p_diode + el.p_sw;
    dx[TEMP] = (p_heat - (x[TEMP] - k.t_amb) * k.inv_r_th) * k.inv_c_th;

    let i_bus = el.i_bus;
    let pw = [
        k.v_src * i_bus + el.p_sw,
        k.r_src * i_bus * i_bus,
        el.p_cu,
        el.p_cond,
        el.p_diode,
        el.p_sw,
        p_fric,
        p_gb,
        p_conn + p_stop,
        -h * x[W_S],
    ];
    (*dx, pw)
}
