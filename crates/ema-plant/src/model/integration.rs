//! The integration: an explicit Runge-Kutta scheme (Heun's or RK4) on the
//! flat state and the ledger's power terms, with frozen coil modes per
//! sub-step; an interval split into equal sub-steps, each cut at the body
//! diodes' zero crossings; and [`PreparedPlant`], the step with its
//! coefficients derived once, which [`step`] builds at every call. Also the
//! plant's stored energy, whose change a full step books.
//!
//! The hot path: every function of the plant that a sub-step calls is
//! `#[inline(always)]` or `#[inline]`.

use crate::energy::EnergyLedger;
use crate::model::coefficients::K;
use crate::model::electrical::{
    Driven, Mode, clamp_diodes, driven, driven_healthy, modes, phase_sines, rhs, rhs_driven,
    stage_sines,
};
use crate::model::faults::apply_faults;
use crate::model::outputs::outputs_k;
use crate::model::state::{
    Bridge, NP, NX, P_COND, P_CU, P_DAMP, P_DIODE, P_FRIC, P_GB, P_LOAD, P_SRC, P_SUPPLY, P_SW,
    PlantFaults, PlantOutputs, PlantState, Pv, TEMP, TH_M, TH_S, W_M, W_S, Xv, to_x,
};
use crate::params::{PlantParams, Scheme};
use ema_num::sin_cos;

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
///
/// [`outputs`]: crate::model::outputs::outputs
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
    ///
    /// [`outputs`]: crate::model::outputs::outputs
    #[inline]
    pub fn outputs(&self, s: &PlantState, bridges: &[Bridge; 3]) -> PlantOutputs {
        outputs_k(&self.k, &self.f, s, bridges)
    }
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
}
