//! The plant's equations and their integration.
//!
//! # State and conventions
//!
//! - Phase `k` (0, 1, 2 = a, b, c) sits at `theta_k = theta_e - k 2 pi / 3`,
//!   `theta_e = p theta_m`. The magnet flux linked by coil `k` is
//!   `lambda cos(theta_k)` (d axis on the magnet at `theta_e = 0`), so its
//!   back-EMF is `e_k = -omega_e lambda sin(theta_k)` and the torque is
//!   `T_em = sum e_k i_k / omega_m = -p lambda sum sin(theta_k) i_k`, which is
//!   `1.5 p lambda i_q` with the amplitude-invariant Park transform
//!   `i_q = -(2/3) sum i_k sin(theta_k)`, `i_d = (2/3) sum i_k cos(theta_k)`.
//! - The coils are isolated (each on its own full H-bridge, no star point),
//!   so the three currents are independent: `L di_k/dt = u_k - R i_k - e_k`.
//! - The lever turns with the motor through a rigid gearbox:
//!   `theta_lever = theta_m / tau_g`. The surface is behind the first mode
//!   (spring-damper) and the hinge freeplay; the end stops act on the lever.
//!
//! # Integrator
//!
//! An explicit Runge-Kutta scheme on the whole state (three currents, motor
//! angle and speed, surface angle and speed, PSU temperature) *and* on the
//! ten power terms of the energy ledger, so the ledger is integrated by the
//! same scheme as the states and the balance closes to the scheme's error on
//! the quadratic stored energy (see the energy-balance tests). The default
//! is Heun's method (second order, two evaluations per sub-step); classic
//! RK4 is the reference (`solver.scheme = "rk4"`). An interval is split into
//! equal sub-steps no longer than `solver.max_substep_s` (50 us by default:
//! one sub-step per PWM period in averaged fidelity, one per edge interval
//! in switching fidelity, so a short interval costs one sub-step).
//! `PlantParams::stiffness_bound_per_s` bounds the stiffest eigenvalue and
//! validation keeps `h |lambda|` below 90 % of the scheme's real-axis
//! stability limit (2 for Heun, 2.785 for RK4).
//!
//! The right-hand side is continuous everywhere except at one place, the
//! body diodes of an Off bridge, which are handled as an event: within a
//! sub-step the conduction direction is frozen; when the current would cross
//! zero, the sub-step is cut at the linearly interpolated crossing, the
//! current is set to exactly zero (the energy of the tiny remainder is booked
//! as diode loss) and the rest of the sub-step runs with the coil open. The
//! current therefore reaches zero and stays there, without chattering.

mod coefficients;
mod state;

pub use state::{Bridge, PlantFaults, PlantOutputs, PlantState};

use crate::energy::EnergyLedger;
use crate::model::coefficients::K;
use crate::model::state::{
    NP, NX, P_COND, P_CU, P_DAMP, P_DIODE, P_FRIC, P_GB, P_LOAD, P_SRC, P_SUPPLY, P_SW, Pv, TEMP,
    TH_M, TH_S, W_M, W_S, Xv, to_x,
};
use crate::params::{PlantParams, Scheme};
use crate::smooth::smooth_sign;
use ema_num::sin_cos;

/// `sqrt(3) / 2 = sin(2 pi / 3)`.
const SQRT3_2: f64 = 0.866_025_403_784_438_6;

/// Penetration over which the damping of an end stop or of the freeplay
/// contact ramps in from zero, rad: keeps the contact force continuous
/// (a damper that engages at full strength would jump by `c v` at contact).
const STOP_DAMPING_RAMP_RAD: f64 = 1.0e-4;

/// Electrical angle `theta_e = p * theta_m` (not wrapped), rad: the angle
/// of the d axis (magnet flux) from coil a. The CON lane's Park transform
/// uses the same convention (`i_q = -(2/3) sum i_k sin(theta_e - k 2pi/3)`).
pub fn electrical_angle(p: &PlantParams, s: &PlantState) -> f64 {
    f64::from(p.motor.pole_pairs) * s.theta_m_rad
}

/// How a coil is connected over one (piece of a) sub-step.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    /// Coil open: current held at zero.
    Open,
    /// Coil shorted at its terminals; bridge isolated.
    Short,
    /// Bridge conducting through two MOSFETs: `u = a V_bus - 2 R_on i`.
    /// `sw`: the period-average switching loss coefficient (times
    /// `2 f_pwm t_sw V_bus |i|`), booked in the ledger and heating the PSU:
    /// 1 for an averaged bridge that switches (`|a| < 1`), 0 otherwise (a
    /// switching-fidelity state books its commutations at the edges,
    /// [`switching_edge`]).
    Drive { a: f64, sw: f64 },
    /// Body diodes conducting, current direction `sigma` (+-1):
    /// `u = -sigma (V_bus + 2 V_d)`.
    Diode { sigma: f64 },
    /// Off bridge at zero current, diodes blocking: coil open.
    Blocked,
}

/// Sines of the three phase angles from `sin`/`cos` of `theta_e`.
#[inline]
fn phase_sines(s: f64, c: f64) -> [f64; 3] {
    // sin(x - 2pi/3) = -s/2 - (sqrt3/2) c ; sin(x + 2pi/3) = -s/2 + (sqrt3/2) c.
    [s, -0.5 * s - SQRT3_2 * c, -0.5 * s + SQRT3_2 * c]
}

/// `sin` and `cos` of a small angle by their Taylor series (errors below
/// `d^7 / 5040` and `d^6 / 720`, 2e-11 at the 0.05 rad bound: far below the
/// integrator's own error); falls back to the library for larger angles.
/// The angle is the rotor's electrical advance within one sub-step,
/// `p omega_m h`: 0.017 rad at the no-load speed and 50 us.
#[inline]
fn small_sin_cos(d: f64) -> (f64, f64) {
    if d.abs() <= 0.05 {
        let d2 = d * d;
        let s = d * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0)));
        let c = 1.0 - d2 * 0.5 * (1.0 - d2 * (1.0 / 12.0));
        (s, c)
    } else {
        sin_cos(d)
    }
}

/// Bus current drawn by the bridges (positive = from the supply), A, and
/// the resulting bus voltage `V_bus = V_src sf - R_src i_bus`, V.
#[inline]
fn bus(k: &K, modes: &[Mode; 3], i: [f64; 3]) -> (f64, f64) {
    let mut i_bus = 0.0;
    for ph in 0..3 {
        match modes[ph] {
            Mode::Drive { a, .. } => i_bus += a * i[ph],
            Mode::Diode { sigma } => i_bus -= sigma * i[ph],
            _ => {}
        }
    }
    (i_bus, k.v_src - k.r_src * i_bus)
}

/// Modes of the three coils at the start of a piece of sub-step.
#[inline]
fn modes(k: &K, bridges: &[Bridge; 3], f: &PlantFaults, x: &Xv, sn: &[f64; 3]) -> [Mode; 3] {
    let mut m = [Mode::Blocked; 3];
    let mut any_off = false;
    for ph in 0..3 {
        m[ph] = if f.open[ph] {
            Mode::Open
        } else if f.short[ph] {
            Mode::Short
        } else {
            match bridges[ph] {
                Bridge::Averaged(d) => {
                    let a = if d.is_finite() {
                        d.clamp(-1.0, 1.0)
                    } else {
                        0.0
                    };
                    let sw = if a.abs() < 1.0 { 1.0 } else { 0.0 };
                    Mode::Drive { a, sw }
                }
                Bridge::Positive => Mode::Drive { a: 1.0, sw: 0.0 },
                Bridge::Negative => Mode::Drive { a: -1.0, sw: 0.0 },
                Bridge::Freewheel => Mode::Drive { a: 0.0, sw: 0.0 },
                Bridge::Off => {
                    any_off = true;
                    let i = x[ph];
                    if i > 0.0 {
                        Mode::Diode { sigma: 1.0 }
                    } else if i < 0.0 {
                        Mode::Diode { sigma: -1.0 }
                    } else {
                        Mode::Blocked
                    }
                }
            }
        };
    }
    if any_off {
        // A blocking coil starts conducting when its back-EMF exceeds the bus
        // plus two diode drops (the bus voltage does not depend on it: it
        // carries no current yet).
        let (_, v_bus) = bus(k, &m, [x[0], x[1], x[2]]);
        let omega_e = k.p * x[W_M];
        for ph in 0..3 {
            if m[ph] == Mode::Blocked && !f.open[ph] && !f.short[ph] {
                let e = -omega_e * k.lambda * sn[ph];
                if e.abs() > v_bus + k.vd2 {
                    m[ph] = Mode::Diode { sigma: -e.signum() };
                }
            }
        }
    }
    m
}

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

/// Phase sines at the stage state `x`, by rotation from the sub-step's
/// start angle (`th0`, `sin`/`cos` of `p th0`): one library-free rotation
/// instead of three `sin` calls.
#[inline(always)]
fn stage_sines(k: &K, x: &Xv, th0: f64, s0: f64, c0: f64) -> [f64; 3] {
    let (sd, cd) = small_sin_cos(k.p * (x[TH_M] - th0));
    phase_sines(s0 * cd + c0 * sd, c0 * cd - s0 * sd)
}

/// The right-hand side at state `x` with phase sines `sn`: state
/// derivative and power terms, for any coil modes.
#[inline(always)]
fn rhs(k: &K, m: &[Mode; 3], x: &Xv, sn: &[f64; 3]) -> (Xv, Pv) {
    let i = [x[0], x[1], x[2]];
    let omega_e = k.p * x[W_M];
    let (i_bus, v_bus) = bus(k, m, i);
    let v_abs = v_bus.abs();

    let mut dx = [0.0; NX];
    let mut p_cu = 0.0;
    let mut p_cond = 0.0;
    let mut p_diode = 0.0;
    let mut p_sw = 0.0;
    let mut t_em = 0.0;
    for ph in 0..3 {
        let u = match m[ph] {
            Mode::Open | Mode::Blocked => continue,
            Mode::Short => 0.0,
            Mode::Drive { a, sw } => {
                let ii = i[ph];
                p_cond += k.r2on * ii * ii;
                let ps = k.f_tsw * v_abs * ii.abs();
                p_sw += sw * ps;
                a * v_bus - k.r2on * ii
            }
            Mode::Diode { sigma } => {
                p_diode += k.vd2 * sigma * i[ph];
                -sigma * (v_bus + k.vd2)
            }
        };
        let ii = i[ph];
        let e = -omega_e * k.lambda * sn[ph];
        dx[ph] = (u - k.r * ii - e) * k.inv_l;
        p_cu += k.r * ii * ii;
        t_em -= k.p * k.lambda * sn[ph] * ii;
    }
    let el = Electrical {
        i_bus,
        t_em,
        p_cu,
        p_cond,
        p_diode,
        p_sw,
    };
    mechanics(k, x, &el, &mut dx)
}

/// Three bridges conducting (the modes of a healthy drive, in either
/// fidelity): duty `a` and switching-loss coefficient `sw` (as in
/// `Mode::Drive`), per phase.
#[derive(Debug, Clone, Copy)]
struct Driven {
    a: [f64; 3],
    sw: [f64; 3],
}

/// [`rhs`] with every coil conducting through its bridge: the same
/// arithmetic in the same order (so the same bits), without the per-phase
/// mode dispatch.
#[inline(always)]
fn rhs_driven(k: &K, d: &Driven, x: &Xv, sn: &[f64; 3]) -> (Xv, Pv) {
    let i = [x[0], x[1], x[2]];
    let omega_e = k.p * x[W_M];
    let mut i_bus = 0.0;
    for (a, ii) in d.a.iter().zip(i) {
        i_bus += a * ii;
    }
    let v_bus = k.v_src - k.r_src * i_bus;
    let v_abs = v_bus.abs();

    let mut dx = [0.0; NX];
    let mut p_cu = 0.0;
    let mut p_cond = 0.0;
    let mut p_sw = 0.0;
    let mut t_em = 0.0;
    for ph in 0..3 {
        let ii = i[ph];
        p_cond += k.r2on * ii * ii;
        let ps = k.f_tsw * v_abs * ii.abs();
        p_sw += d.sw[ph] * ps;
        let u = d.a[ph] * v_bus - k.r2on * ii;
        let e = -omega_e * k.lambda * sn[ph];
        dx[ph] = (u - k.r * ii - e) * k.inv_l;
        p_cu += k.r * ii * ii;
        t_em -= k.p * k.lambda * sn[ph] * ii;
    }
    let el = Electrical {
        i_bus,
        t_em,
        p_cu,
        p_cond,
        p_diode: 0.0,
        p_sw,
    };
    mechanics(k, x, &el, &mut dx)
}

/// What the coils give the rest of the right-hand side.
struct Electrical {
    i_bus: f64,
    t_em: f64,
    p_cu: f64,
    p_cond: f64,
    p_diode: f64,
    /// Switching loss, W: booked in the ledger and heating the PSU.
    p_sw: f64,
}

/// The mechanical and thermal part of the right-hand side (lever, first
/// mode with freeplay, surface, end stops, friction, gearbox, PSU), and the
/// power vector.
#[inline(always)]
fn mechanics(k: &K, x: &Xv, el: &Electrical, dx: &mut Xv) -> (Xv, Pv) {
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

#[inline(always)]
fn axpy(x: &Xv, a: f64, d: &Xv) -> Xv {
    let mut y = *x;
    for n in 0..NX {
        y[n] += a * d[n];
    }
    y
}

/// One classic RK4 step of length `h` with frozen modes (right-hand side
/// `f(x, phase sines)`); returns the new state and the energy of each
/// ledger term over the step, J.
#[inline(always)]
fn rk4<F: Fn(&Xv, &[f64; 3]) -> (Xv, Pv)>(
    k: &K,
    f: F,
    x: &Xv,
    s0: f64,
    c0: f64,
    h: f64,
) -> (Xv, Pv) {
    let th0 = x[TH_M];
    let (k1, p1) = f(x, &phase_sines(s0, c0));
    let x2 = axpy(x, 0.5 * h, &k1);
    let (k2, p2) = f(&x2, &stage_sines(k, &x2, th0, s0, c0));
    let x3 = axpy(x, 0.5 * h, &k2);
    let (k3, p3) = f(&x3, &stage_sines(k, &x3, th0, s0, c0));
    let x4 = axpy(x, h, &k3);
    let (k4, p4) = f(&x4, &stage_sines(k, &x4, th0, s0, c0));
    let h6 = h / 6.0;
    let mut y = *x;
    for n in 0..NX {
        y[n] += h6 * (k1[n] + 2.0 * (k2[n] + k3[n]) + k4[n]);
    }
    let mut e = [0.0; NP];
    for n in 0..NP {
        e[n] = h6 * (p1[n] + 2.0 * (p2[n] + p3[n]) + p4[n]);
    }
    (y, e)
}

/// One Heun step (explicit trapezoidal rule) of length `h` with frozen
/// modes; returns the new state and the energy of each ledger term, J.
#[inline(always)]
fn heun<F: Fn(&Xv, &[f64; 3]) -> (Xv, Pv)>(
    k: &K,
    f: F,
    x: &Xv,
    s0: f64,
    c0: f64,
    h: f64,
) -> (Xv, Pv) {
    let th0 = x[TH_M];
    let (k1, p1) = f(x, &phase_sines(s0, c0));
    let x2 = axpy(x, h, &k1);
    let (k2, p2) = f(&x2, &stage_sines(k, &x2, th0, s0, c0));
    heun_update(x, h, (&k1, &p1), (&k2, &p2))
}

/// Heun's update from the two stages' derivatives and powers: the new state
/// `x + h/2 (k1 + k2)` and each ledger term's energy `h/2 (p1 + p2)`, J.
#[inline(always)]
fn heun_update(x: &Xv, h: f64, (k1, p1): (&Xv, &Pv), (k2, p2): (&Xv, &Pv)) -> (Xv, Pv) {
    let h2 = 0.5 * h;
    let mut y = *x;
    for n in 0..NX {
        y[n] += h2 * (k1[n] + k2[n]);
    }
    let mut e = [0.0; NP];
    for n in 0..NP {
        e[n] = h2 * (p1[n] + p2[n]);
    }
    (y, e)
}

/// One step of the configured scheme with any coil modes.
#[inline(always)]
fn rk_step(k: &K, m: &[Mode; 3], x: &Xv, s0: f64, c0: f64, h: f64) -> (Xv, Pv) {
    let f = |x: &Xv, sn: &[f64; 3]| rhs(k, m, x, sn);
    match k.scheme {
        Scheme::Heun => heun(k, f, x, s0, c0, h),
        Scheme::Rk4 => rk4(k, f, x, s0, c0, h),
    }
}

/// One step of the configured scheme with every coil conducting.
#[inline(always)]
fn rk_step_driven(k: &K, d: &Driven, x: &Xv, s0: f64, c0: f64, h: f64) -> (Xv, Pv) {
    match k.scheme {
        // [`heun`] written out with `rhs_driven` called directly (the same
        // arithmetic in the same order, so the same bits): the closure form
        // is compiled as a function returning both vectors through memory,
        // called twice per step, in the loop's most frequent path.
        Scheme::Heun => {
            let th0 = x[TH_M];
            let (k1, p1) = rhs_driven(k, d, x, &phase_sines(s0, c0));
            let x2 = axpy(x, h, &k1);
            let (k2, p2) = rhs_driven(k, d, &x2, &stage_sines(k, &x2, th0, s0, c0));
            heun_update(x, h, (&k1, &p1), (&k2, &p2))
        }
        Scheme::Rk4 => rk4(
            k,
            |x: &Xv, sn: &[f64; 3]| rhs_driven(k, d, x, sn),
            x,
            s0,
            c0,
            h,
        ),
    }
}

#[inline(always)]
fn add(acc: &mut Pv, e: &Pv) {
    for n in 0..NP {
        acc[n] += e[n];
    }
}

/// One sub-step of length `h` from `x` with every coil conducting through
/// its bridge: the new state and the step's energies.
#[inline(always)]
fn driven_substep(k: &K, d: &Driven, x: &Xv, h: f64) -> (Xv, Pv) {
    let (s0, c0) = sin_cos(k.p * x[TH_M]);
    rk_step_driven(k, d, x, s0, c0, h)
}

/// One sub-step of length `h`, with the body-diode zero-crossing event.
#[inline]
fn substep(k: &K, bridges: &[Bridge; 3], f: &PlantFaults, x: &mut Xv, acc: &mut Pv, h: f64) {
    let mut remaining = h;
    // At most one cut per coil, plus the final piece.
    for _ in 0..4 {
        let (s0, c0) = sin_cos(k.p * x[TH_M]);
        let sn = phase_sines(s0, c0);
        let m = modes(k, bridges, f, x, &sn);
        let (x1, e1) = rk_step(k, &m, x, s0, c0, remaining);
        // Earliest zero crossing of a diode current that started non-zero.
        let mut frac = 1.0;
        let mut first = usize::MAX;
        for ph in 0..3 {
            if let Mode::Diode { sigma } = m[ph] {
                let (i0, i1) = (x[ph], x1[ph]);
                if sigma * i0 > 0.0 && sigma * i1 <= 0.0 {
                    let fr = i0 / (i0 - i1);
                    if fr < frac || first == usize::MAX {
                        frac = fr;
                        first = ph;
                    }
                }
            }
        }
        if first == usize::MAX {
            *x = x1;
            add(acc, &e1);
            // A diode path that only just opened and reversed: clamp it.
            clamp_diodes(k, &m, x, acc, usize::MAX);
            return;
        }
        let h1 = remaining * frac.clamp(0.0, 1.0);
        let (x2, e2) = rk_step(k, &m, x, s0, c0, h1);
        *x = x2;
        add(acc, &e2);
        clamp_diodes(k, &m, x, acc, first);
        remaining -= h1;
        if remaining <= 1e-12 * h {
            return;
        }
    }
}

/// Sets to zero the current of coil `first` and of every diode-conducting
/// coil whose current reversed, booking its remaining field energy
/// `0.5 L i^2` as diode loss (the reverse-recovery charge takes it).
#[inline]
fn clamp_diodes(k: &K, m: &[Mode; 3], x: &mut Xv, acc: &mut Pv, first: usize) {
    for ph in 0..3 {
        if let Mode::Diode { sigma } = m[ph]
            && (ph == first || sigma * x[ph] < 0.0)
        {
            acc[P_DIODE] += 0.5 * k.l * x[ph] * x[ph];
            x[ph] = 0.0;
        }
    }
}

fn stored(k: &K, x: &Xv) -> f64 {
    let e_l = 0.5 * k.l * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    let e_k = 0.5 * k.j_m * x[W_M] * x[W_M] + 0.5 * k.j_s * x[W_S] * x[W_S];
    let th_l = x[TH_M] * k.inv_tau;
    let delta = th_l - x[TH_S];
    let d = if k.b_fp > 0.0 {
        (delta.abs() - k.b_fp).max(0.0)
    } else {
        delta
    };
    let pen = (th_l.abs() - k.th_sat).max(0.0);
    e_l + e_k + 0.5 * k.k_m * d * d + 0.5 * k.k_st * pen * pen
}

/// Applies the discrete effects of the faults at the start of an interval:
/// opens coils, engages or releases the jam. Books the energy they destroy.
fn apply_faults(k: &K, f: &PlantFaults, s: &mut PlantState, ledger: &mut EnergyLedger) {
    for ph in 0..3 {
        if f.open[ph] && s.i_abc_a[ph] != 0.0 {
            ledger.copper_j += 0.5 * k.l * s.i_abc_a[ph] * s.i_abc_a[ph];
            s.i_abc_a[ph] = 0.0;
        }
    }
    if f.jam {
        match s.jam_theta_m_rad {
            None => {
                ledger.structural_damping_j += 0.5 * k.j_m * s.omega_m_rad_s * s.omega_m_rad_s;
                s.jam_theta_m_rad = Some(s.theta_m_rad);
                s.omega_m_rad_s = 0.0;
            }
            Some(th) => {
                s.theta_m_rad = th;
                s.omega_m_rad_s = 0.0;
            }
        }
    } else {
        s.jam_theta_m_rad = None;
    }
}

/// The bridges as [`Driven`] when every coil conducts through its bridge
/// (no open or shorted coil, no Off bridge): the modes [`modes`] gives them,
/// which do not depend on the state.
#[inline]
fn driven(bridges: &[Bridge; 3], f: &PlantFaults) -> Option<Driven> {
    let mut d = Driven {
        a: [0.0; 3],
        sw: [0.0; 3],
    };
    for (ph, bridge) in bridges.iter().enumerate() {
        if f.open[ph] || f.short[ph] {
            return None;
        }
        let (a, sw) = match *bridge {
            Bridge::Averaged(a) => {
                let a = if a.is_finite() {
                    a.clamp(-1.0, 1.0)
                } else {
                    0.0
                };
                (a, if a.abs() < 1.0 { 1.0 } else { 0.0 })
            }
            Bridge::Positive => (1.0, 0.0),
            Bridge::Negative => (-1.0, 0.0),
            Bridge::Freewheel => (0.0, 0.0),
            Bridge::Off => return None,
        };
        d.a[ph] = a;
        d.sw[ph] = sw;
    }
    Some(d)
}

/// [`driven`] without an open or shorted coil: the same result, without
/// the per-phase fault checks.
#[inline]
fn driven_healthy(bridges: &[Bridge; 3]) -> Option<Driven> {
    driven(bridges, &PlantFaults::default())
}

/// Advances the state by `dt_s` with constant bridge states and faults.
///
/// The interval is integrated in `ceil(dt / max_substep)` equal RK4
/// sub-steps (one when `dt` is already short), each cut at body-diode zero
/// crossings. Every ledger term is accumulated, including `stored_change_j`,
/// and `residual_j` is brought up to date, so the ledger is complete after
/// any number of calls (the loop must not add the stored-energy change
/// again). A non-positive or non-finite `dt_s` does nothing. Never panics.
///
/// Derives the equations' coefficients at every call: a loop that steps
/// many times under the same faults builds a [`PreparedPlant`] once and
/// calls [`PreparedPlant::step`] (the same result, bit for bit).
pub fn step(
    p: &PlantParams,
    s: &mut PlantState,
    bridges: &[Bridge; 3],
    f: &PlantFaults,
    dt_s: f64,
    ledger: &mut EnergyLedger,
) {
    PreparedPlant::new(p, f).step(s, bridges, dt_s, ledger);
}

/// The plant's equations with every coefficient derived once, for one
/// parameter set and one fault state: the fast form of [`step`] and
/// [`outputs`] for a loop that calls them every PWM period. Build a new one
/// whenever the faults change (`PreparedPlant::new` is cheap, but not free:
/// about a dozen divisions).
#[derive(Debug, Clone, Copy)]
pub struct PreparedPlant {
    k: K,
    f: PlantFaults,
    /// No open or shorted coil and no jam: the faults have no discrete
    /// effect on the state, and every bridge state but `Off` conducts.
    coils_healthy: bool,
}

impl PreparedPlant {
    /// The coefficients of `p` under the faults `f` (copied).
    pub fn new(p: &PlantParams, f: &PlantFaults) -> Self {
        Self {
            k: K::new(p, f, f.jam),
            f: *f,
            coils_healthy: !f.jam && f.open == [false; 3] && f.short == [false; 3],
        }
    }

    /// The faults this was prepared for.
    pub fn faults(&self) -> &PlantFaults {
        &self.f
    }

    /// [`step`] with the prepared parameters and faults.
    #[inline]
    pub fn step(
        &self,
        s: &mut PlantState,
        bridges: &[Bridge; 3],
        dt_s: f64,
        ledger: &mut EnergyLedger,
    ) {
        self.step_impl(s, bridges, dt_s, ledger, true);
    }

    /// [`PreparedPlant::step`] booking the energy *flows* only (supply,
    /// losses, load work): `stored_change_j` and `residual_j` are left as
    /// they are. For a loop that closes its ledger once, from
    /// [`stored_energy_j`] at both ends of the run and
    /// [`EnergyLedger::close`], rather than at every call (the stored-energy
    /// change telescopes, so the closed ledger is the same up to the
    /// rounding of the sum). Every state and flow is the same, bit for bit.
    #[inline]
    pub fn step_flows(
        &self,
        s: &mut PlantState,
        bridges: &[Bridge; 3],
        dt_s: f64,
        ledger: &mut EnergyLedger,
    ) {
        self.step_impl(s, bridges, dt_s, ledger, false);
    }

    /// [`PreparedPlant::step_flows`] with the three bridges
    /// [`Bridge::Averaged`] at `duty_abc` (the averaged fidelity's every
    /// PWM period): the same result, bit for bit, compiled for that case.
    #[inline]
    pub fn step_averaged_flows(
        &self,
        s: &mut PlantState,
        duty_abc: &[f64; 3],
        dt_s: f64,
        ledger: &mut EnergyLedger,
    ) {
        let bridges = duty_abc.map(Bridge::Averaged);
        self.step_impl(s, &bridges, dt_s, ledger, false);
    }

    /// The step; `book_stored`: bring `stored_change_j` and `residual_j`
    /// up to date as well.
    #[inline(always)]
    fn step_impl(
        &self,
        s: &mut PlantState,
        bridges: &[Bridge; 3],
        dt_s: f64,
        ledger: &mut EnergyLedger,
        book_stored: bool,
    ) {
        // `dt_s > 0 && dt_s.is_finite()` as two compares (NaN fails both).
        if !(dt_s > 0.0 && dt_s < f64::INFINITY) {
            return;
        }
        let k = &self.k;
        let f = &self.f;
        let e0 = if book_stored {
            stored(k, &to_x(s))
        } else {
            0.0
        };
        if !self.coils_healthy {
            apply_faults(k, f, s, ledger);
        } else {
            // What `apply_faults` does without a jam or an open coil.
            s.jam_theta_m_rad = None;
        }
        let mut x = to_x(s);

        let ratio = dt_s / k.h_max;
        let (n, h) = if ratio <= 1.0 + 1e-9 {
            // `dt_s / 1.0` is `dt_s`: no division.
            (1, dt_s)
        } else {
            let n = (ratio - 1e-9).ceil().min(1.0e7) as usize;
            (n, dt_s / n as f64)
        };
        let mut acc = [0.0; NP];
        let d = if self.coils_healthy {
            driven_healthy(bridges)
        } else {
            driven(bridges, f)
        };
        if let Some(d) = d {
            // Every coil conducts: no mode to decide, no diode event.
            if n == 1 {
                // The usual case (one sub-step per PWM period), straight-line.
                let (x1, e1) = driven_substep(k, &d, &x, h);
                x = x1;
                add(&mut acc, &e1);
            } else {
                for _ in 0..n {
                    let (x1, e1) = driven_substep(k, &d, &x, h);
                    x = x1;
                    add(&mut acc, &e1);
                }
            }
        } else {
            for _ in 0..n {
                substep(k, bridges, f, &mut x, &mut acc, h);
            }
        }
        if k.jammed {
            x[W_M] = 0.0;
        }
        if !self.coils_healthy {
            for (xi, open) in x.iter_mut().zip(f.open) {
                if open {
                    *xi = 0.0;
                }
            }
        }

        s.i_abc_a = [x[0], x[1], x[2]];
        s.theta_m_rad = x[TH_M];
        s.omega_m_rad_s = x[W_M];
        s.theta_s_rad = x[TH_S];
        s.omega_s_rad_s = x[W_S];
        s.psu_temp_c = x[TEMP];

        ledger.supply_j += acc[P_SUPPLY];
        ledger.source_resistance_j += acc[P_SRC];
        ledger.copper_j += acc[P_CU];
        ledger.conduction_j += acc[P_COND];
        ledger.diode_j += acc[P_DIODE];
        ledger.switching_j += acc[P_SW];
        ledger.friction_j += acc[P_FRIC];
        ledger.gearbox_j += acc[P_GB];
        ledger.structural_damping_j += acc[P_DAMP];
        ledger.load_work_j += acc[P_LOAD];
        if book_stored {
            ledger.stored_change_j += stored(k, &x) - e0;
            ledger.close();
        }
    }

    /// [`outputs`] with the prepared parameters and faults.
    #[inline]
    pub fn outputs(&self, s: &PlantState, bridges: &[Bridge; 3]) -> PlantOutputs {
        outputs_k(&self.k, &self.f, s, bridges)
    }
}

/// Books the switching loss of one commutation of the bridge of `phase`:
/// `0.5 * V_bus * |i| * t_sw`, energy taken from the supply (added to both
/// `supply_j` and `switching_j`) and heat given to the PSU at once (its
/// temperature rises by the energy over its heat capacity). The loop calls
/// it at every edge of the switching fidelity; it must not call it for an
/// isolated bridge (a shorted coil: see [`bridge_isolated`]). An open coil
/// carries no current and books nothing. A `phase` beyond 2 is ignored.
pub fn switching_edge(
    p: &PlantParams,
    s: &mut PlantState,
    phase: usize,
    v_bus: f64,
    ledger: &mut EnergyLedger,
) {
    let Some(i) = s.i_abc_a.get(phase) else {
        return;
    };
    let e = 0.5 * v_bus.abs() * i.abs() * p.drive.switching_time_s;
    if e.is_finite() {
        ledger.switching_j += e;
        ledger.supply_j += e;
        ledger.close();
        s.psu_temp_c += e / p.thermal.capacitance_j_per_k;
    }
}

/// Whether the drive's protection has isolated the bridge of `phase` (its
/// coil is shorted): such a bridge carries no current and has no edges.
pub fn bridge_isolated(f: &PlantFaults, phase: usize) -> bool {
    f.short.get(phase).copied().unwrap_or(false) && !f.open.get(phase).copied().unwrap_or(false)
}

/// Electromagnetic torque `T_em = -p lambda sum sin(theta_k) i_k`
/// (`= 1.5 p lambda i_q`), N m.
pub fn electromagnetic_torque_nm(p: &PlantParams, s: &PlantState, f: &PlantFaults) -> f64 {
    let k = K::new(p, f, false);
    let (sn0, cs0) = sin_cos(electrical_angle(p, s));
    let sn = phase_sines(sn0, cs0);
    -k.p * k.lambda * (sn[0] * s.i_abc_a[0] + sn[1] * s.i_abc_a[1] + sn[2] * s.i_abc_a[2])
}

/// Phase back-EMFs `e_k = -omega_e lambda sin(theta_k)`, V.
pub fn back_emf_v(p: &PlantParams, s: &PlantState, f: &PlantFaults) -> [f64; 3] {
    let k = K::new(p, f, false);
    let (sn0, cs0) = sin_cos(electrical_angle(p, s));
    let sn = phase_sines(sn0, cs0);
    let we = k.p * s.omega_m_rad_s;
    [
        -we * k.lambda * sn[0],
        -we * k.lambda * sn[1],
        -we * k.lambda * sn[2],
    ]
}

/// Current drawn from the bus by the three bridges (negative when
/// regenerating), A.
pub fn bus_current_a(
    p: &PlantParams,
    s: &PlantState,
    bridges: &[Bridge; 3],
    f: &PlantFaults,
) -> f64 {
    let k = K::new(p, f, s.jam_theta_m_rad.is_some());
    let x = to_x(s);
    let (sn0, cs0) = sin_cos(electrical_angle(p, s));
    let m = modes(&k, bridges, f, &x, &phase_sines(sn0, cs0));
    bus(&k, &m, s.i_abc_a).0
}

/// Instantaneous true outputs (what the sensors look at).
pub fn outputs(
    p: &PlantParams,
    s: &PlantState,
    bridges: &[Bridge; 3],
    f: &PlantFaults,
) -> PlantOutputs {
    outputs_k(&K::new(p, f, s.jam_theta_m_rad.is_some()), f, s, bridges)
}

#[inline]
fn outputs_k(k: &K, f: &PlantFaults, s: &PlantState, bridges: &[Bridge; 3]) -> PlantOutputs {
    let (v, v_bus) = if let Some(d) = driven(bridges, f) {
        // Every coil conducts: the bridge outputs, no angle needed.
        let mut i_bus = 0.0;
        for (a, ii) in d.a.iter().zip(s.i_abc_a) {
            i_bus += a * ii;
        }
        let v_bus = k.v_src - k.r_src * i_bus;
        let mut v = [0.0; 3];
        for ((v, a), ii) in v.iter_mut().zip(d.a).zip(s.i_abc_a) {
            *v = a * v_bus - k.r2on * ii;
        }
        (v, v_bus)
    } else {
        coil_voltages(k, f, s, bridges)
    };
    PlantOutputs {
        theta_lever_rad: s.theta_m_rad * k.inv_tau,
        theta_surface_rad: s.theta_s_rad,
        theta_m_rad: s.theta_m_rad,
        omega_m_rad_s: s.omega_m_rad_s,
        i_abc_a: s.i_abc_a,
        v_coil_abc_v: v,
        v_bus_v: v_bus,
        hinge_moment_nm: k.k_a * s.theta_s_rad + k.h0,
        psu_temp_c: s.psu_temp_c,
    }
}

/// Coil terminal voltages and bus voltage for any coil modes.
fn coil_voltages(k: &K, f: &PlantFaults, s: &PlantState, bridges: &[Bridge; 3]) -> ([f64; 3], f64) {
    let x = to_x(s);
    let (sn0, cs0) = sin_cos(k.p * s.theta_m_rad);
    let sn = phase_sines(sn0, cs0);
    let m = modes(k, bridges, f, &x, &sn);
    let (_, v_bus) = bus(k, &m, s.i_abc_a);
    let we = k.p * s.omega_m_rad_s;
    let mut v = [0.0; 3];
    for ph in 0..3 {
        let i = s.i_abc_a[ph];
        v[ph] = match m[ph] {
            Mode::Drive { a, .. } => a * v_bus - k.r2on * i,
            Mode::Diode { sigma } => -sigma * (v_bus + k.vd2),
            Mode::Blocked => -we * k.lambda * sn[ph],
            Mode::Short => 0.0,
            Mode::Open => match bridges[ph] {
                Bridge::Averaged(d) if d.is_finite() => d.clamp(-1.0, 1.0) * v_bus,
                Bridge::Positive => v_bus,
                Bridge::Negative => -v_bus,
                _ => 0.0,
            },
        };
    }
    (v, v_bus)
}

/// Energy stored in the plant, J: inductive (`0.5 L sum i^2`), kinetic
/// (rotor with everything rigid to it, and the surface) and elastic (first
/// mode beyond the freeplay, end-stop contact). The aerodynamic hinge
/// moment is a load, not a store: its work is `load_work_j`.
pub fn stored_energy_j(p: &PlantParams, s: &PlantState, f: &PlantFaults) -> f64 {
    let k = K::new(p, f, false);
    stored(&k, &to_x(s))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`PreparedPlant::step_flows`] and [`PreparedPlant::step_averaged_flows`]
    /// are [`PreparedPlant::step`] without the stored-energy bookkeeping:
    /// the same states and flow terms, bit for bit, over a run with faults
    /// (open and shorted coils, a weak magnet) and a sub-divided interval;
    /// the stored-energy change, closed once from both ends, agrees with the
    /// per-step sum to rounding.
    #[test]
    fn flows_only_steps_match_the_full_step() {
        let p = PlantParams::default();
        let mut faults = PlantFaults::default();
        let mut full = PlantState::at_rest(&p, 0.05);
        let (mut flows, mut avg) = (full, full);
        let (mut l_full, mut l_flows, mut l_avg) = (
            EnergyLedger::default(),
            EnergyLedger::default(),
            EnergyLedger::default(),
        );
        let start = stored_energy_j(&p, &full, &faults);
        for n in 0..3000u32 {
            match n {
                1000 => faults.flux_fraction = 0.7,
                1500 => faults.open[0] = true,
                2200 => faults.short[1] = true,
                _ => {}
            }
            let pp = PreparedPlant::new(&p, &faults);
            let t = f64::from(n) * 5.0e-5;
            let duty = [0.0, 1.0, 2.0].map(|k: f64| 0.6 * (40.0 * t - k * 2.1).sin());
            // Every 7th interval is three sub-steps long.
            let dt = if n % 7 == 0 { 1.4e-4 } else { 5.0e-5 };
            let bridges = duty.map(Bridge::Averaged);
            pp.step(&mut full, &bridges, dt, &mut l_full);
            pp.step_flows(&mut flows, &bridges, dt, &mut l_flows);
            pp.step_averaged_flows(&mut avg, &duty, dt, &mut l_avg);
        }
        for s in [flows, avg] {
            assert_eq!(format!("{full:?}"), format!("{s:?}"));
            assert_eq!(full.omega_m_rad_s.to_bits(), s.omega_m_rad_s.to_bits());
        }
        assert!(full.omega_m_rad_s.abs() > 1.0, "the motor turned");
        for mut l in [l_flows, l_avg] {
            // The flow terms: every term but `stored_change_j` and `residual_j`.
            let bits = |l: &EnergyLedger| l.terms_j().map(f64::to_bits)[..10].to_vec();
            assert_eq!(bits(&l_full), bits(&l));
            assert_eq!(l.stored_change_j, 0.0);
            l.stored_change_j = stored_energy_j(&p, &flows, &faults) - start;
            l.close();
            assert!(
                (l.stored_change_j - l_full.stored_change_j).abs() <= 1e-12,
                "{} vs {}",
                l.stored_change_j,
                l_full.stored_change_j
            );
            assert!((l.residual_j - l_full.residual_j).abs() <= 1e-12);
        }
    }

    /// The all-conducting fast path [`rhs_driven`] is the general [`rhs`]
    /// with every coil in `Mode::Drive`, bit for bit: the fast path must
    /// never drift from the physics it shortcuts.
    #[test]
    fn driven_fast_path_matches_the_general_right_hand_side() {
        let p = PlantParams::default();
        let k = K::new(&p, &PlantFaults::default(), false);
        let duties = [[0.3, -0.7, 0.0], [1.0, -1.0, 0.0], [-0.25, 0.5, 0.99]];
        let states = [
            [0.2, -0.1, -0.05, 3.0, 40.0, 0.03, 0.4, 30.0],
            [-0.8, 0.6, 0.3, -11.0, -75.0, -0.12, -0.9, 45.0],
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 25.0],
        ];
        for a in duties {
            let sw = a.map(|d: f64| if d.abs() < 1.0 { 1.0 } else { 0.0 });
            let m = [0, 1, 2].map(|ph| Mode::Drive {
                a: a[ph],
                sw: sw[ph],
            });
            let d = Driven { a, sw };
            for x in &states {
                let (s, c) = sin_cos(k.p * x[TH_M]);
                let sn = phase_sines(s, c);
                let (dx_g, p_g) = rhs(&k, &m, x, &sn);
                let (dx_f, p_f) = rhs_driven(&k, &d, x, &sn);
                assert_eq!(
                    dx_g.map(f64::to_bits),
                    dx_f.map(f64::to_bits),
                    "{a:?} {x:?}"
                );
                assert_eq!(p_g.map(f64::to_bits), p_f.map(f64::to_bits), "{a:?} {x:?}");
            }
        }
    }
}
