//! The CON lane after a coil fault: what the MON lane commands, and the
//! fault-aware current loop.
//!
//! The drive is phase-isolating (each coil on its own H-bridge), so a coil
//! the MON lane isolates can be taken out of the loop: its bridge is
//! switched off and the coils left are regulated one by one, each to its
//! share of the torque demand. The torque of coil `k` is
//! `T_k = -p lambda s_k i_k`, `s_k = sin(theta_e - k 2 pi / 3)`; the
//! least-copper-loss currents that give the healthy machine's torque
//! `1.5 p lambda i_q` with the coils of the set `H` left are
//!
//! `i_k* = -c s_k`, `c = 1.5 i_q / sum_{j in H} s_j^2`,
//!
//! which is the three-phase FOC's current with all three coils
//! (`sum s_j^2 = 1.5`), a current of between 1 and 3 times `i_q` with two
//! (`sum = 1 + cos(2 theta_e - ...) / 2`, never below 0.5: the torque stays
//! smooth), and with one a current that would grow without bound at the
//! coil's torque zeros: each coil's demand is limited to the current limit,
//! so a single coil gives a torque that dips to zero twice per electrical
//! revolution. Each coil has its own PI regulator in the stationary frame
//! (gains of the d/q regulators, `k_p = omega_c L`, `k_i = omega_c R`) with
//! its back-EMF as feed-forward, and its voltage limited to
//! `m_max V_bus` (an H-bridge applies up to the bus to its coil).
//!
//! A coil shorted at its terminals keeps carrying the current its back-EMF
//! drives round the short, `L di/dt + R i = -e_k = omega_e lambda s_k`,
//! whose torque `-p lambda s_k i_k` brakes the motor (and ripples at twice
//! the electrical frequency). No sensor sees that current (it circulates
//! inside the motor, past the bridge's current sensor), so the CON lane
//! models it from the resolver's angle and speed with its nominal `R`, `L`
//! and `lambda` (exact for a constant back-EMF over a sample; started at
//! the sinusoidal steady state when the coil is isolated) and asks the
//! coils left for the healthy torque plus the modelled brake:
//! `c = (1.5 i_q + sum_{shorted} s_k i_k) / sum_{j in H} s_j^2`, the
//! compensation of the short-circuit drag of fault-tolerant PM drives.
//!
//! In the fail-safe mode every bridge shorts its coil (both low-side
//! switches on): the motor then brakes in proportion to its speed, which
//! damps the surface while it floats under the aerodynamic load.

use crate::command::{BridgeCommand, LaneCommand};
use crate::controller::{ConMeasurements, ConOutput, ControlState};
use crate::params::ControlParams;
use crate::pi::limit;

/// `sin(theta_e - k 2 pi / 3)` for the three coils from `sin theta_e`,
/// `cos theta_e`.
#[inline]
pub fn coil_sines(sin_e: f64, cos_e: f64) -> [f64; 3] {
    const SQRT3_2: f64 = 0.866_025_403_784_438_6;
    [
        sin_e,
        -0.5 * sin_e - SQRT3_2 * cos_e,
        -0.5 * sin_e + SQRT3_2 * cos_e,
    ]
}

/// The smallest `sum s_j^2` the reference divides by (a single coil near
/// its torque zero): below it the demand is limited anyway.
const MIN_SUM_SQ: f64 = 1e-3;

impl ControlParams {
    /// The per-coil current demands for the enabled coils that give the
    /// torque of `i_q_ref` (module doc), each limited to `i_max_a`; zero for
    /// a disabled coil. `s`: the coils' [`coil_sines`].
    #[inline]
    pub fn coil_current_demands(&self, i_q_ref: f64, s: [f64; 3], enabled: [bool; 3]) -> [f64; 3] {
        let mut sum = 0.0;
        for k in 0..3 {
            if enabled[k] {
                sum += s[k] * s[k];
            }
        }
        let c = 1.5 * i_q_ref / sum.max(MIN_SUM_SQ);
        core::array::from_fn(|k| {
            if enabled[k] {
                limit(-c * s[k], self.i_max_a)
            } else {
                0.0
            }
        })
    }

    /// The isolated shorted coils' modelled currents advanced by one
    /// sample (module doc), and their torque in units of `-p lambda`,
    /// `sum s_k i_k`, which the coils left must add to the demand. Zero
    /// and no state without a shorted coil.
    #[inline]
    fn shorted_coils(
        &self,
        s: &mut ControlState,
        cmd: &LaneCommand,
        omega_e: f64,
        sines: [f64; 3],
    ) -> f64 {
        let mut brake = 0.0;
        let mut decay = None;
        for (k, (i_k, s_k)) in s.short_current_a.iter_mut().zip(sines).enumerate() {
            if !cmd.coil_shorted[k] || cmd.coil_enabled[k] {
                *i_k = 0.0;
                continue;
            }
            let a = *decay.get_or_insert_with(|| {
                (-self.r_phase_ohm * self.sample_time_s() / self.l_phase_h).exp()
            });
            let i_inf = omega_e * self.flux_linkage_wb * s_k / self.r_phase_ohm;
            let i = i_inf + (*i_k - i_inf) * a;
            // A non-finite speed (a bad resolver sample) holds the model.
            if i.is_finite() {
                *i_k = i;
            }
            brake += s_k * *i_k;
        }
        brake
    }

    /// The sinusoidal steady-state currents of the shorted coils of `cmd`
    /// at electrical angle `theta_e` and speed `omega_e`: `omega_e lambda
    /// / |R + j omega_e L| sin(theta_e - k 2 pi / 3 - psi)`, `psi =
    /// atan2(omega_e L, R)`; where the model starts when the command
    /// changes.
    pub(crate) fn short_steady_currents(
        &self,
        cmd: &LaneCommand,
        theta_e: f64,
        omega_e: f64,
    ) -> [f64; 3] {
        let (r, x) = (self.r_phase_ohm, omega_e * self.l_phase_h);
        let amp = omega_e * self.flux_linkage_wb / r.hypot(x);
        let (sn, cs) = ema_num::sin_cos(theta_e - x.atan2(r));
        let lag = coil_sines(sn, cs);
        core::array::from_fn(|k| {
            let i = amp * lag[k];
            if cmd.coil_shorted[k] && !cmd.coil_enabled[k] && i.is_finite() {
                i
            } else {
                0.0
            }
        })
    }

    /// The fault-aware current loop (module doc): the current demand from
    /// the speed loop's `i_q_ref`, one regulator per enabled coil. The
    /// integrators are `s.current_integral_v` (per coil here).
    pub(crate) fn coil_loop(
        &self,
        s: &mut ControlState,
        m: &ConMeasurements,
        i_q_ref: f64,
        cmd: &LaneCommand,
    ) -> ConOutput {
        let ts = self.sample_time_s();
        let pp = f64::from(self.pole_pairs);
        let theta_e = self.electrical_angle_rad(m.theta_resolver_rad);
        let omega_e = pp * s.omega_m_meas_rad_s;
        let v_bus = self.bus_voltage_v(m.supply_v);
        let mut out = ConOutput {
            omega_md_rad_s: s.omega_md_rad_s,
            omega_m_meas_rad_s: s.omega_m_meas_rad_s,
            ..ConOutput::default()
        };
        if cmd.fail_safe {
            s.current_integral_v = [0.0; 3];
            out.bridges = [BridgeCommand::Short; 3];
            return out;
        }
        let (sin_e, cos_e) = ema_num::sin_cos(theta_e);
        let sines = coil_sines(sin_e, cos_e);
        let brake = self.shorted_coils(s, cmd, omega_e, sines);
        let i_ref = self.coil_current_demands(i_q_ref + brake / 1.5, sines, cmd.coil_enabled);
        // Back-EMF feed-forward at the middle of the period the voltage is
        // applied in (the advanced angle, as the FOC's inverse Park).
        let delta = self.delay_compensation_samples * omega_e * ts;
        let (sin_a, cos_a) = ema_num::sin_cos(theta_e + delta);
        let sines_a = coil_sines(sin_a, cos_a);
        let v_max = self.m_max * v_bus;
        let g = self.current_dq;
        let mut limited = false;
        for k in 0..3 {
            if !cmd.coil_enabled[k] {
                s.current_integral_v[k] = 0.0;
                out.bridges[k] = BridgeCommand::Off;
                continue;
            }
            let e = i_ref[k] - m.i_abc_a[k];
            let ff = if self.decoupling {
                -omega_e * self.flux_linkage_wb * sines_a[k]
            } else {
                0.0
            };
            let x = s.current_integral_v[k];
            let u = g.output(e, x, ff);
            let v = limit(u, v_max);
            limited |= v != u;
            s.current_integral_v[k] = g.commit(x, e, ts, u, v);
            out.v_abc_v[k] = v;
            out.duty_abc[k] = limit(v / v_bus, 1.0);
        }
        if out.duty_abc.iter().any(|d| !d.is_finite()) {
            out.duty_abc = [0.0; 3];
            s.current_integral_v = [0.0; 3];
            s.speed_integral_a = 0.0;
        }
        out.i_abc_ref_a = i_ref;
        out.i_dq0_ref_a = [0.0, i_q_ref, 0.0];
        out.voltage_limited = limited;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::DesignTargets;

    fn params() -> ControlParams {
        ControlParams::design(&crate::params::test_design(), &DesignTargets::default()).unwrap()
    }

    #[test]
    fn three_coils_give_the_foc_currents() {
        let p = params();
        for th in [0.0, 0.4, 1.9, -2.7] {
            let (sn, cs) = (f64::sin(th), f64::cos(th));
            let s = coil_sines(sn, cs);
            let i = p.coil_current_demands(0.5, s, [true; 3]);
            let foc = crate::transforms::dq0_to_abc([0.0, 0.5, 0.0], th);
            for k in 0..3 {
                assert!((i[k] - foc[k]).abs() < 1e-12, "{th}: {i:?} vs {foc:?}");
            }
        }
    }

    #[test]
    fn two_coils_keep_the_torque_and_one_coil_is_limited() {
        let p = params();
        let i_q = 0.3 * p.i_max_a;
        for n in 0..360 {
            let th = f64::from(n).to_radians();
            let s = coil_sines(th.sin(), th.cos());
            // Torque in units of p lambda: -sum s_k i_k; healthy 1.5 i_q.
            let torque = |i: [f64; 3]| -(s[0] * i[0] + s[1] * i[1] + s[2] * i[2]);
            let two = p.coil_current_demands(i_q, s, [true, false, true]);
            assert_eq!(two[1], 0.0);
            assert!((torque(two) - 1.5 * i_q).abs() < 1e-12, "{n} deg: {two:?}");
            let one = p.coil_current_demands(i_q, s, [false, false, true]);
            assert!(one[2].abs() <= p.i_max_a);
            assert!(torque(one) <= 1.5 * i_q + 1e-12);
        }
    }

    #[test]
    fn fail_safe_shorts_every_bridge_and_a_disabled_coil_is_off() {
        let p = params();
        let mut s = ControlState::default();
        let m = ConMeasurements {
            supply_v: 28.0,
            ..ConMeasurements::default()
        };
        let cmd = LaneCommand {
            coil_enabled: [true, false, true],
            coil_shorted: [false; 3],
            fail_safe: false,
            position_from_rvdt2: false,
            rvdt2_lost: false,
        };
        let out = p.coil_loop(&mut s, &m, 0.5, &cmd);
        assert_eq!(out.bridges[1], BridgeCommand::Off);
        assert_eq!(out.duty_abc[1], 0.0);
        assert_eq!(out.bridges[0], BridgeCommand::Pwm);
        let safe = LaneCommand {
            fail_safe: true,
            ..cmd
        };
        let out = p.coil_loop(&mut s, &m, 0.5, &safe);
        assert_eq!(out.bridges, [BridgeCommand::Short; 3]);
        assert_eq!(out.duty_abc, [0.0; 3]);
    }

    /// The CON lane's model of a shorted coil: from its steady state, one
    /// sample at a time at a constant speed, it stays on the sinusoidal
    /// steady state, whose amplitude is the closed form `|e| / |R + j
    /// omega_e L|`; and the coils left, asked for the healthy torque plus
    /// the modelled brake, give the healthy torque with the short's.
    #[test]
    fn the_shorted_coil_model_follows_its_steady_state_and_is_compensated() {
        let p = params();
        let cmd = LaneCommand {
            coil_enabled: [true, true, false],
            coil_shorted: [false, false, true],
            ..LaneCommand::NORMAL
        };
        let omega_e = f64::from(p.pole_pairs) * 20.0;
        let ts = p.sample_time_s();
        let mut s = ControlState {
            short_current_a: p.short_steady_currents(&cmd, 0.3, omega_e),
            ..ControlState::default()
        };
        let e = omega_e * p.flux_linkage_wb;
        let closed = e / p.r_phase_ohm.hypot(omega_e * p.l_phase_h);
        let mut peak: f64 = 0.0;
        let i_q = 0.2;
        let mut unlimited = 0;
        for n in 1..=20_000 {
            let th = 0.3 + omega_e * ts * f64::from(n);
            let sines = coil_sines(th.sin(), th.cos());
            let brake = p.shorted_coils(&mut s, &cmd, omega_e, sines);
            let steady = p.short_steady_currents(&cmd, th, omega_e);
            // The model lags its forcing by half a sample at most.
            let tol = 0.01 * closed;
            assert!(
                (s.short_current_a[2] - steady[2]).abs() < tol,
                "sample {n}: {} vs {}",
                s.short_current_a[2],
                steady[2]
            );
            assert_eq!(s.short_current_a[..2], [0.0, 0.0]);
            peak = peak.max(s.short_current_a[2].abs());
            let i = p.coil_current_demands(i_q + brake / 1.5, sines, cmd.coil_enabled);
            if i.iter().any(|x| x.abs() >= p.i_max_a) {
                continue;
            }
            unlimited += 1;
            let torque = -(sines[0] * i[0] + sines[1] * i[1] + sines[2] * s.short_current_a[2]);
            assert!((torque - 1.5 * i_q).abs() < 1e-9, "sample {n}: {torque}");
        }
        assert!(unlimited > 10_000, "{unlimited} samples within the limit");
        assert!((peak - closed).abs() < 0.01 * closed, "{peak} vs {closed}");
        // Neither shorted nor isolated: no model.
        let open = LaneCommand {
            coil_shorted: [false; 3],
            ..cmd
        };
        let sines = coil_sines(0.1_f64.sin(), 0.1_f64.cos());
        assert_eq!(p.shorted_coils(&mut s, &open, omega_e, sines), 0.0);
        assert_eq!(s.short_current_a, [0.0; 3]);
    }
}
