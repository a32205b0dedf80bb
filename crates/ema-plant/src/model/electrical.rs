//! The electrical part of the plant: the coils, their H-bridges and the
//! supply. How each coil is connected (its [`Mode`]: driven, body diodes,
//! shorted, open), the bus current and voltage, the back-EMF and the torque,
//! the coil equations with their losses (the general right-hand side and the
//! all-conducting fast path that shortcuts it), the body diodes' clamp at a
//! zero crossing, the switching loss of one commutation and whether the
//! protection has isolated a bridge.
//!
//! Both right-hand sides end in `mechanical`, to which they hand the
//! electromagnetic torque, the bus current and the electrical losses.

use crate::energy::EnergyLedger;
use crate::model::coefficients::K;
use crate::model::mechanical::{Electrical, mechanics};
use crate::model::state::{Bridge, NX, P_DIODE, PlantFaults, PlantState, Pv, TH_M, W_M, Xv, to_x};
use crate::params::PlantParams;
use ema_num::sin_cos;

/// `sqrt(3) / 2 = sin(2 pi / 3)`.
const SQRT3_2: f64 = 0.866_025_403_784_438_6;

/// Electrical angle `theta_e = p * theta_m` (not wrapped), rad: the angle
/// of the d axis (magnet flux) from coil a. The CON lane's Park transform
/// uses the same convention (`i_q = -(2/3) sum i_k sin(theta_e - k 2pi/3)`).
pub fn electrical_angle(p: &PlantParams, s: &PlantState) -> f64 {
    f64::from(p.motor.pole_pairs) * s.theta_m_rad
}

/// How a coil is connected over one (piece of a) sub-step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Mode {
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
pub(super) fn phase_sines(s: f64, c: f64) -> [f64; 3] {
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
pub(super) fn bus(k: &K, modes: &[Mode; 3], i: [f64; 3]) -> (f64, f64) {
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
pub(super) fn modes(
    k: &K,
    bridges: &[Bridge; 3],
    f: &PlantFaults,
    x: &Xv,
    sn: &[f64; 3],
) -> [Mode; 3] {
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

/// Phase sines at the stage state `x`, by rotation from the sub-step's
/// start angle (`th0`, `sin`/`cos` of `p th0`): one library-free rotation
/// instead of three `sin` calls.
#[inline(always)]
pub(super) fn stage_sines(k: &K, x: &Xv, th0: f64, s0: f64, c0: f64) -> [f64; 3] {
    let (sd, cd) = small_sin_cos(k.p * (x[TH_M] - th0));
    phase_sines(s0 * cd + c0 * sd, c0 * cd - s0 * sd)
}

/// The right-hand side at state `x` with phase sines `sn`: state
/// derivative and power terms, for any coil modes.
#[inline(always)]
pub(super) fn rhs(k: &K, m: &[Mode; 3], x: &Xv, sn: &[f64; 3]) -> (Xv, Pv) {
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
pub(super) struct Driven {
    pub(super) a: [f64; 3],
    pub(super) sw: [f64; 3],
}

/// [`rhs`] with every coil conducting through its bridge: the same
/// arithmetic in the same order (so the same bits), without the per-phase
/// mode dispatch.
#[inline(always)]
pub(super) fn rhs_driven(k: &K, d: &Driven, x: &Xv, sn: &[f64; 3]) -> (Xv, Pv) {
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

/// Sets to zero the current of coil `first` and of every diode-conducting
/// coil whose current reversed, booking its remaining field energy
/// `0.5 L i^2` as diode loss (the reverse-recovery charge takes it).
#[inline]
pub(super) fn clamp_diodes(k: &K, m: &[Mode; 3], x: &mut Xv, acc: &mut Pv, first: usize) {
    for ph in 0..3 {
        if let Mode::Diode { sigma } = m[ph]
            && (ph == first || sigma * x[ph] < 0.0)
        {
            acc[P_DIODE] += 0.5 * k.l * x[ph] * x[ph];
            x[ph] = 0.0;
        }
    }
}

/// The bridges as [`Driven`] when every coil conducts through its bridge
/// (no open or shorted coil, no Off bridge): the modes [`modes`] gives them,
/// which do not depend on the state.
#[inline]
pub(super) fn driven(bridges: &[Bridge; 3], f: &PlantFaults) -> Option<Driven> {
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
pub(super) fn driven_healthy(bridges: &[Bridge; 3]) -> Option<Driven> {
    driven(bridges, &PlantFaults::default())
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

#[cfg(test)]
mod tests {
    use super::*;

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
