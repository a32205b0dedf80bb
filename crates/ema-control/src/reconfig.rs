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
        let theta_e = pp * m.theta_resolver_rad + self.resolver_offset_rad;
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
        let i_ref = self.coil_current_demands(i_q_ref, sines, cmd.coil_enabled);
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
            fail_safe: false,
            position_from_rvdt2: false,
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
}
