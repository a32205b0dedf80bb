//! The CON-lane control law: the three nested regulators of equations
//! (4)-(6) as a discrete-time field-oriented controller.
//!
//! One call of [`ControlParams::step`] is one current-loop sample (one PWM
//! period). The speed loop runs on every `speed_loop_divider`-th sample,
//! the position loop on every `position_loop_divider`-th, both aligned on
//! sample 0; between their samples their outputs are held. Within a sample
//! the order is position, speed, current, so a fresh speed demand reaches
//! the current loop in the same sample.
//!
//! The controller sees only its measurements ([`ConMeasurements`]) and the
//! position demand. The duties it returns are meant for the *next* PWM
//! period (one sample of computational delay, applied by the simulation
//! loop); the inverse Park transform advances the angle by
//! `delay_compensation_samples * omega_e * T_s` to account for it.

use crate::command::{BridgeCommand, LaneCommand};
use crate::params::ControlParams;
use crate::pi::limit;
use crate::transforms::{clarke, inverse_clarke, inverse_park, park, wrap_pi};

/// The largest lever angle an RVDT2 reading can be, rad: beyond any
/// RVDT's range (the reference actuator's ±0.6 rad); a reading beyond it
/// does not move the anchor.
pub const MAX_LEVER_RAD: f64 = 1.0;

/// The most position samples in a row the loop reads the anchored
/// resolver-derived position for an RVDT1 whose sum is broken: 40, 40 ms
/// at 1 kHz, beyond the MON lane's 16 ms to isolate it
/// ([`ControlParams::step_commanded`]).
pub const RVDT1_HOLD_SAMPLES: u32 = 40;

/// What the CON lane measures at the start of a PWM period.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ConMeasurements {
    /// Coil currents from CS_a1, CS_b1, CS_c1, A.
    pub i_abc_a: [f64; 3],
    /// Motor shaft (mechanical) angle from the resolver, rad (any range:
    /// successive readings are unwrapped).
    pub theta_resolver_rad: f64,
    /// Output-lever angle from RVDT1, rad.
    pub theta_rvdt1_rad: f64,
    /// RVDT1's demodulated secondaries `[v_a, v_b]`, V: their sum checks
    /// each reading (an open winding breaks it; [`ControlParams::step_commanded`]).
    /// An integrator must give them with the ratio: a reading whose sum
    /// is not the excitation (`[0, 0]`, the default) is not used once the
    /// anchor is known.
    pub rvdt1_v: [f64; 2],
    /// Supply (bus) voltage from the SVS, V.
    pub supply_v: f64,
    /// Output-lever angle from the MON lane's RVDT2, received over the
    /// cross-lane link, rad: what anchors the resolver-derived position
    /// the position loop reads once the MON lane has isolated RVDT1
    /// ([`LaneCommand::position_from_rvdt2`], [`ControlParams::step_commanded`]).
    pub theta_rvdt2_link_rad: f64,
    /// The MON lane's alive counter in the frame that carried
    /// `theta_rvdt2_link_rad`: a new value, a new RVDT2 reading (taken one
    /// PWM period before the CON lane receives it).
    pub rvdt2_link_stamp: u16,
}

/// Plain-data state of the CON lane.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlState {
    /// Current-loop samples taken so far (decides which loops run).
    pub sample: u64,
    /// False until the first sample (the first resolver reading seeds the unwrapping).
    pub initialised: bool,
    /// Last resolver reading, rad.
    pub theta_resolver_prev_rad: f64,
    /// Unwrapped motor angle (sum of wrapped reading differences), rad.
    pub theta_m_unwrapped_rad: f64,
    /// Unwrapped motor angle at the last speed-loop sample, rad.
    pub theta_m_at_speed_sample_rad: f64,
    /// Measured motor speed (last speed-loop sample), rad/s.
    pub omega_m_meas_rad_s: f64,
    /// Motor speed demand of the position loop (eq. 6), rad/s.
    pub omega_md_rad_s: f64,
    /// Speed-loop integrator, A.
    pub speed_integral_a: f64,
    /// q-axis current demand of the speed loop (eq. 5), A.
    pub i_q_ref_a: f64,
    /// Current-regulator integrators `[d, q, 0]`, V (per coil `[a, b, c]`
    /// while the fault-aware loop runs).
    pub current_integral_v: [f64; 3],
    /// Modelled current of each isolated shorted coil, A (zero for the
    /// others; [`crate::reconfig`]).
    pub short_current_a: [f64; 3],
    /// The MON lane's command of the last sample (a change restarts the
    /// current regulators).
    pub command: LaneCommand,
    /// RVDT2's reading over the link minus the resolver-derived lever
    /// position at the time of the reading, low-passed, rad; `None` until
    /// the first finite reading ([`ControlParams::step_commanded`]).
    pub anchor_rad: Option<f64>,
    /// The stamp of the last RVDT2 reading taken into `anchor_rad`.
    pub anchor_stamp: u16,
    /// Position samples in a row with RVDT1's sum broken (saturating).
    pub rvdt1_broken_samples: u32,
}

/// What one CON-lane sample produces.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ConOutput {
    /// Bridge duties `v_k / V_bus_measured` in `[-1, 1]`, for the next PWM period.
    pub duty_abc: [f64; 3],
    /// Coil-voltage demands, V.
    pub v_abc_v: [f64; 3],
    /// Limited rotor-frame voltage demands `[d, q, 0]`, V.
    pub v_dq0_v: [f64; 3],
    /// Measured rotor-frame currents `[d, q, 0]`, A.
    pub i_dq0_a: [f64; 3],
    /// Current demands `[d, q, 0]`, A.
    pub i_dq0_ref_a: [f64; 3],
    /// Motor speed demand, rad/s.
    pub omega_md_rad_s: f64,
    /// Measured motor speed, rad/s.
    pub omega_m_meas_rad_s: f64,
    /// Per-coil current demands, A (what the cross-lane link carries to
    /// the MON lane's current monitor).
    pub i_abc_ref_a: [f64; 3],
    /// What each bridge does in the next period.
    pub bridges: [BridgeCommand; 3],
    /// True when the voltage limit cut the regulators' demand this sample.
    pub voltage_limited: bool,
}

impl ControlParams {
    /// One CON-lane sample: position loop (eq. 6), speed loop (eq. 5) and
    /// the dq0 current loop (eq. 4 as FOC). Never fails, never allocates.
    #[inline]
    pub fn step(
        &self,
        s: &mut ControlState,
        m: &ConMeasurements,
        theta_demand_rad: f64,
    ) -> ConOutput {
        self.step_commanded(s, m, theta_demand_rad, &LaneCommand::NORMAL)
    }

    /// [`ControlParams::step`] under the MON lane's command `cmd`: the
    /// healthy FOC while every coil is enabled, the fault-aware current
    /// loop of [`crate::reconfig`] once a coil is isolated, every coil
    /// shorted in the fail-safe mode. A change of command restarts the
    /// current regulators.
    ///
    /// **RVDT1 lost.** The gearbox drives the lever rigidly, so the
    /// resolver's unwrapped motor angle over `gear_ratio` is the lever's
    /// position up to a constant. The CON lane keeps that constant, the
    /// anchor, from RVDT2's readings over the link (each against the
    /// resolver-derived position at the time it was taken, through a
    /// first-order filter of gain `anchor_gain` per reading); once RVDT1 is
    /// isolated its position loop reads the resolver-derived position plus
    /// the anchor: the lever at the CON lane's own rate and resolution,
    /// where RVDT2 alone arrives at the MON lane's 4 ms. Before the first
    /// reading it reads RVDT2 itself.
    ///
    /// **RVDT1's sum check.** Before RVDT1 is isolated, a reading whose
    /// secondaries' sum is off the excitation by more than
    /// `rvdt_sum_tol_v` (an open winding: its ratio reads full scale) is
    /// not used: the position loop reads the anchored resolver-derived
    /// position for that sample (RVDT1 itself before the first anchor),
    /// for at most [`RVDT1_HOLD_SAMPLES`] position samples in a row. The
    /// MON lane's transducer monitor isolates RVDT1 within a few of its
    /// samples (16 ms); until then the loop does not chase a full-scale
    /// reading. Beyond, the MON lane has not isolated it (it cannot see
    /// RVDT1 without the link), and the loop reads RVDT1 as it is: the
    /// actuator then leaves its demand and the PTMs see it, as a lane left
    /// without a position sensor of its own must end fail-safe.
    #[inline]
    pub fn step_commanded(
        &self,
        s: &mut ControlState,
        m: &ConMeasurements,
        theta_demand_rad: f64,
        cmd: &LaneCommand,
    ) -> ConOutput {
        if *cmd != s.command {
            s.command = *cmd;
            s.current_integral_v = [0.0; 3];
            let theta_e = self.electrical_angle_rad(m.theta_resolver_rad);
            let omega_e = f64::from(self.pole_pairs) * s.omega_m_meas_rad_s;
            s.short_current_a = self.short_steady_currents(cmd, theta_e, omega_e);
        }
        if s.initialised && m.rvdt2_link_stamp != s.anchor_stamp {
            s.anchor_stamp = m.rvdt2_link_stamp;
            self.anchor(s, m, cmd);
        }
        let k = s.sample;
        // One integer division per sample where possible: the position
        // samples are a subset of the speed samples (validation keeps the
        // position divider a multiple of the speed divider).
        let speed_sample = k.is_multiple_of(u64::from(self.speed_loop_divider));
        self.measure_speed(s, m, speed_sample);
        if speed_sample && k.is_multiple_of(u64::from(self.position_loop_divider)) {
            // Eq. (6): omega_md = K_theta (theta_d - theta_a), limited so the
            // voltage, not this limit, bounds the speed.
            let anchored = s
                .anchor_rad
                .map(|a| s.theta_m_unwrapped_rad / self.gear_ratio + a);
            let sum = m.rvdt1_v[0] + m.rvdt1_v[1];
            s.rvdt1_broken_samples = if (sum - self.rvdt_excitation_v).abs() <= self.rvdt_sum_tol_v
            {
                0
            } else {
                s.rvdt1_broken_samples.saturating_add(1)
            };
            let hold = (1..=RVDT1_HOLD_SAMPLES).contains(&s.rvdt1_broken_samples);
            let feedback = if cmd.position_from_rvdt2 {
                anchored.unwrap_or(m.theta_rvdt2_link_rad)
            } else if hold {
                anchored.unwrap_or(m.theta_rvdt1_rad)
            } else {
                m.theta_rvdt1_rad
            };
            let e = theta_demand_rad - feedback;
            s.omega_md_rad_s = limit(self.k_theta * e, self.omega_m_cmd_max_rad_s);
        }
        if speed_sample {
            // Eq. (5): i_d(emand) = K_w (omega_md - omega_m), here as the
            // q-axis current demand, with an optional integral term.
            let e = s.omega_md_rad_s - s.omega_m_meas_rad_s;
            let u = self.k_w * e + s.speed_integral_a;
            let u_sat = limit(u, self.i_max_a);
            if self.k_w_i > 0.0 {
                let t_w = f64::from(self.speed_loop_divider) * self.sample_time_s();
                // Realisable-reference anti-windup, as in [`crate::pi`].
                s.speed_integral_a += self.k_w_i * t_w * (e + (u_sat - u) / self.k_w);
            }
            s.i_q_ref_a = u_sat;
        }
        let out = if cmd.is_normal() {
            self.current_loop(s, m, [0.0, s.i_q_ref_a, 0.0])
        } else {
            self.coil_loop(s, m, s.i_q_ref_a, cmd)
        };
        s.sample = s.sample.wrapping_add(1);
        out
    }

    /// One sample of the current loop alone, with explicit rotor-frame
    /// current demands `[d, q, 0]` (A); the speed measurement still runs.
    /// For commissioning and tests of the inner loop.
    pub fn step_current_demand(
        &self,
        s: &mut ControlState,
        m: &ConMeasurements,
        i_dq0_ref_a: [f64; 3],
    ) -> ConOutput {
        let speed_sample = s.sample.is_multiple_of(u64::from(self.speed_loop_divider));
        self.measure_speed(s, m, speed_sample);
        let out = self.current_loop(s, m, i_dq0_ref_a);
        s.sample = s.sample.wrapping_add(1);
        out
    }

    /// The electrical angle of the d axis at the resolver reading
    /// `theta_resolver_rad`: `pole_pairs * theta + resolver_offset_rad`.
    #[inline(always)]
    pub(crate) fn electrical_angle_rad(&self, theta_resolver_rad: f64) -> f64 {
        f64::from(self.pole_pairs) * theta_resolver_rad + self.resolver_offset_rad
    }

    /// One RVDT2 reading into the anchor ([`ControlParams::step_commanded`]).
    /// The reading was taken one period ago: it is set against the motor
    /// angle of the last sample (not yet updated by this one's reading).
    /// A reading beyond [`MAX_LEVER_RAD`] (no lever angle) or non-finite
    /// is not taken, nor any once RVDT2 is isolated. The innovation is
    /// folded by whole motor turns (`2 pi / gear_ratio` of lever, 78.5
    /// mrad at 80): a resolver whose unwrapped count slipped a turn (a
    /// glitch) moves the anchor by that turn at once, so the anchored
    /// position does not jump with it; below half a turn the filter acts.
    #[inline]
    fn anchor(&self, s: &mut ControlState, m: &ConMeasurements, cmd: &LaneCommand) {
        let theta = m.theta_rvdt2_link_rad;
        if cmd.rvdt2_lost || theta.is_nan() || theta.abs() > MAX_LEVER_RAD {
            return;
        }
        let offset = theta - s.theta_m_unwrapped_rad / self.gear_ratio;
        let next = match s.anchor_rad {
            Some(a) => {
                let turn = core::f64::consts::TAU / self.gear_ratio;
                let d = offset - a;
                let slips = (d / turn).round();
                a + slips * turn + self.anchor_gain * (d - slips * turn)
            }
            None => offset,
        };
        if next.is_finite() {
            s.anchor_rad = Some(next);
        }
    }

    /// Motor speed from successive resolver readings. Each reading's
    /// difference to the previous one is wrapped into `(-pi, pi]` and
    /// accumulated (at 20 kHz a motor turning below `pi / T_s`, 63 000 rad/s,
    /// cannot alias); on each speed-loop sample the speed is the change of
    /// the unwrapped angle since the previous speed-loop sample over that
    /// interval: the mean speed over the last speed period, low-passed when
    /// `speed_filter_hz > 0` (off by default).
    /// `speed_sample`: this sample is a speed-loop sample.
    fn measure_speed(&self, s: &mut ControlState, m: &ConMeasurements, speed_sample: bool) {
        let th = m.theta_resolver_rad;
        if !s.initialised {
            // Seeded by the first finite reading: a non-finite one would
            // make every later difference non-finite, and the angle would
            // never be unwrapped again.
            if th.is_finite() {
                s.initialised = true;
                s.theta_resolver_prev_rad = th;
                s.theta_m_unwrapped_rad = th;
                s.theta_m_at_speed_sample_rad = th;
                s.omega_m_meas_rad_s = 0.0;
            }
        } else {
            let d = wrap_pi(th - s.theta_resolver_prev_rad);
            if d.is_finite() {
                s.theta_m_unwrapped_rad += d;
                s.theta_resolver_prev_rad = th;
            }
        }
        if s.sample > 0 && speed_sample {
            // Over the speed period `divider * T_s`: `f_s / divider`, one division.
            let f_w = self.sample_rate_hz / f64::from(self.speed_loop_divider);
            let raw = (s.theta_m_unwrapped_rad - s.theta_m_at_speed_sample_rad) * f_w;
            s.omega_m_meas_rad_s = if self.speed_filter_hz > 0.0 {
                // First-order low-pass, backward Euler over the speed
                // period: gain T_w / (T_w + tau), tau = 1 / (2 pi f_c).
                let tau = 1.0 / (core::f64::consts::TAU * self.speed_filter_hz);
                let g = 1.0 / (1.0 + tau * f_w);
                s.omega_m_meas_rad_s + g * (raw - s.omega_m_meas_rad_s)
            } else {
                raw
            };
            s.theta_m_at_speed_sample_rad = s.theta_m_unwrapped_rad;
        }
    }

    /// The dq0 current loop: Clarke and Park on the resolver's electrical
    /// angle, PI regulators on d, q and zero sequence with back-EMF and
    /// cross-coupling feed-forward, voltage limit, inverse transforms on the
    /// advanced angle, duties.
    #[inline(always)]
    fn current_loop(
        &self,
        s: &mut ControlState,
        m: &ConMeasurements,
        i_ref: [f64; 3],
    ) -> ConOutput {
        let ts = self.sample_time_s();
        let pp = f64::from(self.pole_pairs);
        let theta_e = self.electrical_angle_rad(m.theta_resolver_rad);
        let omega_e = pp * s.omega_m_meas_rad_s;
        let (sin_e, cos_e) = ema_num::sin_cos(theta_e);
        let i = park(clarke(m.i_abc_a), cos_e, sin_e);
        let e = [i_ref[0] - i[0], i_ref[1] - i[1], i_ref[2] - i[2]];

        // Rotor-frame coil equations (amplitude-invariant, isolated phases):
        //   L di_d/dt = v_d - R i_d + omega_e L i_q
        //   L di_q/dt = v_q - R i_q - omega_e L i_d - omega_e lambda
        //   L di_0/dt = v_0 - R i_0
        // The feed-forward cancels the rotational terms.
        let ff = if self.decoupling {
            [
                -omega_e * self.l_phase_h * i[1],
                omega_e * (self.l_phase_h * i[0] + self.flux_linkage_wb),
                0.0,
            ]
        } else {
            [0.0; 3]
        };
        let x = s.current_integral_v;
        let g = [self.current_dq, self.current_dq, self.current_0];
        let u = [
            g[0].output(e[0], x[0], ff[0]),
            g[1].output(e[1], x[1], ff[1]),
            g[2].output(e[2], x[2], ff[2]),
        ];

        // Voltage limit: |v_dq| + |v_0| <= m_max V_bus, so every coil
        // voltage |v_k| <= m_max V_bus. d axis first by default (keeps i_d
        // at zero and so the most speed at the voltage limit), q gets what
        // is left of the circle (or the reverse with `q_axis_priority`),
        // the zero sequence what is left of the magnitude.
        let v_bus = self.bus_voltage_v(m.supply_v);
        let v_max = self.m_max * v_bus;
        let rest = |v: f64| (v_max * v_max - v * v).max(0.0).sqrt();
        let (vd, vq) = if self.q_axis_priority {
            let vq = limit(u[1], v_max);
            (limit(u[0], rest(vq)), vq)
        } else {
            let vd = limit(u[0], v_max);
            (vd, limit(u[1], rest(vd)))
        };
        let v0 = limit(u[2], v_max - (vd * vd + vq * vq).sqrt());
        let v_sat = [vd, vq, v0];
        let voltage_limited = v_sat != u;
        for k in 0..3 {
            s.current_integral_v[k] = g[k].commit(x[k], e[k], ts, u[k], v_sat[k]);
        }

        // Inverse transforms on the advanced angle theta_e + delta, its sine
        // and cosine by rotating theta_e's: delta = 1.5 omega_e T_s is at
        // most a few hundredths of a radian, where the series to delta^5
        // is exact to 1e-12 (and stays bounded for any delta).
        let delta = self.delay_compensation_samples * omega_e * ts;
        let (sin_a, cos_a) = if delta.abs() < 0.1 {
            let d2 = delta * delta;
            let sd = delta * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0));
            let cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0));
            (sin_e * cd + cos_e * sd, cos_e * cd - sin_e * sd)
        } else {
            ema_num::sin_cos(theta_e + delta)
        };
        let v_abc = inverse_clarke(inverse_park(v_sat, cos_a, sin_a));
        let i_abc_ref = inverse_clarke(inverse_park(i_ref, cos_e, sin_e));
        let inv_v_bus = 1.0 / v_bus;
        let mut duty = v_abc.map(|v| limit(v * inv_v_bus, 1.0));
        if duty.iter().any(|d| !d.is_finite()) {
            // A non-finite measurement: apply nothing this period and restart
            // the regulators rather than carry the NaN forward.
            duty = [0.0; 3];
            s.current_integral_v = [0.0; 3];
            s.speed_integral_a = 0.0;
        }
        ConOutput {
            duty_abc: duty,
            v_abc_v: v_abc,
            v_dq0_v: v_sat,
            i_dq0_a: i,
            i_dq0_ref_a: i_ref,
            omega_md_rad_s: s.omega_md_rad_s,
            omega_m_meas_rad_s: s.omega_m_meas_rad_s,
            i_abc_ref_a: i_abc_ref,
            bridges: [BridgeCommand::Pwm; 3],
            voltage_limited,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{DesignTargets, PlantDesign};
    use crate::transforms::{abc_to_dq0, dq0_to_abc};
    use core::f64::consts::TAU;
    use proptest::prelude::*;

    fn design() -> PlantDesign {
        crate::params::test_design()
    }

    fn params() -> ControlParams {
        ControlParams::design(&design(), &DesignTargets::default()).unwrap()
    }

    /// Three isolated R-L coils with sinusoidal back-EMF at a constant motor
    /// speed, the test's own model: each PWM period the coil voltages are
    /// held (the averaged bridge) and the coil equation is integrated exactly
    /// over sub-steps with the back-EMF at each sub-step's midpoint.
    struct RlMotor {
        r: f64,
        l: f64,
        lambda: f64,
        pp: f64,
        omega_m: f64,
        theta_m: f64,
        i: [f64; 3],
    }

    impl RlMotor {
        fn advance(&mut self, v: [f64; 3], dt: f64) {
            let n = 20;
            let h = dt / n as f64;
            let a = (-self.r * h / self.l).exp();
            for _ in 0..n {
                let th_mid = self.pp * (self.theta_m + 0.5 * h * self.omega_m);
                for (k, (i_k, v_k)) in self.i.iter_mut().zip(v).enumerate() {
                    let e = -self.pp
                        * self.omega_m
                        * self.lambda
                        * (th_mid - k as f64 * TAU / 3.0).sin();
                    let i_inf = (v_k - e) / self.r;
                    *i_k = i_inf + (*i_k - i_inf) * a;
                }
                self.theta_m += h * self.omega_m;
            }
        }
    }

    /// Runs the current loop alone on the RL model: 200 ms at zero demand
    /// (the speed estimate and the regulators settle on the rotating motor:
    /// the start-up transient, before the first speed sample, is a
    /// disturbance the pole-cancelling PI rejects at the coil's own rate
    /// `R / L`), then a step of the q demand; returns the currents after it.
    fn run_current_step(
        omega_m: f64,
        i_q_step: f64,
        n: usize,
        q_axis_priority: bool,
    ) -> Vec<[f64; 3]> {
        let p = ControlParams {
            q_axis_priority,
            ..params()
        };
        let mut s = ControlState::default();
        let mut mot = RlMotor {
            r: 2.0,
            l: 0.045,
            lambda: 0.0819,
            pp: 4.0,
            omega_m,
            theta_m: 0.3,
            i: [0.0; 3],
        };
        let ts = p.sample_time_s();
        let mut pending = [0.0; 3];
        let mut hist = Vec::with_capacity(n);
        let pre = 4000;
        for k in 0..pre + n {
            let demand = if k < pre { 0.0 } else { i_q_step };
            let m = ConMeasurements {
                i_abc_a: mot.i,
                theta_resolver_rad: wrap_pi(mot.theta_m),
                theta_rvdt1_rad: 0.0,
                rvdt1_v: [3.0, 3.0],
                supply_v: 28.0,
                theta_rvdt2_link_rad: 0.0,
                rvdt2_link_stamp: 0,
            };
            let out = p.step_current_demand(&mut s, &m, [0.0, demand, 0.0]);
            if k >= pre {
                hist.push(out.i_dq0_a);
            }
            // One-sample computational delay: apply last sample's duties.
            mot.advance(pending.map(|d| d * 28.0), ts);
            pending = out.duty_abc;
        }
        hist
    }

    #[test]
    fn current_loop_converges_without_overshoot_on_rl_model() {
        // Bounds: overshoot below 2 % of the step; d and zero sequence within
        // 2 % of the step throughout; within 1 % of the demand after 2 ms (40
        // samples, about 6 time constants of the 500 Hz loop with its delay)
        // for a small step (0.1 A, the regulator stays inside the voltage
        // limit), after 4 ms for a 1 A step (voltage-limited: the 45 mH coil
        // slews at most m_max V_bus / L = 610 A/s). With d first (the
        // default) the d current stays within 2 % of the step throughout.
        // With `q_axis_priority` the voltage limit cuts v_d during the large
        // step at speed, and the d current drifts (to 25 % of a 1 A step at 40 rad/s)
        // before it returns within 2 % of the step by the end of the run
        // (20 ms).
        for (q_first, d_bound) in [(false, 0.02), (true, 0.3)] {
            for (step, settle) in [(0.1, 40), (1.0, 80)] {
                for omega_m in [0.0, 40.0, -70.0] {
                    let h = run_current_step(omega_m, step, 400, q_first);
                    let peak = h.iter().map(|x| x[1]).fold(f64::MIN, f64::max);
                    assert!(peak < step * 1.02, "omega {omega_m}: overshoot to {peak}");
                    for x in &h[settle..] {
                        assert!(
                            (x[1] - step).abs() < 0.01 * step,
                            "omega {omega_m}: q {x:?}"
                        );
                    }
                    for x in &h {
                        assert!(x[0].abs() < d_bound * step, "omega {omega_m}: d {x:?}");
                        assert!(x[2].abs() < 0.02 * step, "omega {omega_m}: 0 {x:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn speed_measurement_unwraps_the_resolver() {
        let p = params();
        let mut s = ControlState::default();
        let omega = 80.0;
        let ts = p.sample_time_s();
        for k in 0..400 {
            let th = wrap_pi(omega * ts * k as f64 + 3.0);
            let m = ConMeasurements {
                theta_resolver_rad: th,
                supply_v: 28.0,
                ..Default::default()
            };
            let _ = p.step(&mut s, &m, 0.0);
        }
        assert!((s.omega_m_meas_rad_s - omega).abs() < 1e-6);
    }

    /// RVDT1 lost: the position loop reads the resolver-derived lever
    /// position anchored to RVDT2's readings (each taken one period before
    /// it arrives, every 80 periods), not RVDT1 and not the held RVDT2; a
    /// non-finite reading leaves the anchor as it was.
    #[test]
    fn without_rvdt1_the_position_loop_reads_the_resolver_anchored_to_rvdt2() {
        let p = params();
        let mut s = ControlState::default();
        let cmd = LaneCommand {
            position_from_rvdt2: true,
            ..LaneCommand::NORMAL
        };
        let ts = p.sample_time_s();
        let omega_m = 40.0;
        let at_zero = 0.0123;
        let lever = |k: u64| omega_m * ts * k as f64 / p.gear_ratio + at_zero;
        let mut rvdt2 = (f64::NAN, 0u16);
        let mut checked = 0;
        for k in 0..4000u64 {
            if k % 80 == 1 {
                let reading = if k == 801 { f64::NAN } else { lever(k - 1) };
                rvdt2 = (reading, rvdt2.1.wrapping_add(1));
            }
            let m = ConMeasurements {
                theta_resolver_rad: wrap_pi(omega_m * ts * k as f64),
                theta_rvdt1_rad: 0.3,
                supply_v: 28.0,
                theta_rvdt2_link_rad: rvdt2.0,
                rvdt2_link_stamp: rvdt2.1,
                ..Default::default()
            };
            let o = p.step_commanded(&mut s, &m, lever(k) + 0.001, &cmd);
            if k > 0 && k % 20 == 0 {
                let want = p.k_theta * 0.001;
                assert!(
                    (o.omega_md_rad_s - want).abs() < 1e-6 * want,
                    "sample {k}: {} vs {want}",
                    o.omega_md_rad_s
                );
                checked += 1;
            }
        }
        assert!(checked > 150);
        let a = s.anchor_rad.expect("anchored");
        assert!((a - at_zero).abs() < 1e-12, "{a}");
    }

    /// Hostile RVDT2 readings (beyond any lever angle, the largest
    /// floats, non-finite) leave the anchor as it was, as does any reading
    /// once RVDT2 is isolated; a resolver count that slipped a whole turn
    /// is absorbed by the next reading.
    #[test]
    fn the_anchor_refuses_hostile_readings_and_absorbs_a_turn_slip() {
        let p = params();
        let mut s = ControlState::default();
        let cmd = LaneCommand {
            position_from_rvdt2: true,
            ..LaneCommand::NORMAL
        };
        let mut stamp = 0u16;
        let mut feed = |s: &mut ControlState, theta: f64, resolver: f64, cmd: &LaneCommand| {
            stamp = stamp.wrapping_add(1);
            let m = ConMeasurements {
                theta_resolver_rad: resolver,
                supply_v: 28.0,
                theta_rvdt2_link_rad: theta,
                rvdt2_link_stamp: stamp,
                ..Default::default()
            };
            let _ = p.step_commanded(s, &m, 0.0, cmd);
        };
        feed(&mut s, 0.01, 0.0, &cmd);
        feed(&mut s, 0.01, 0.0, &cmd);
        assert_eq!(s.anchor_rad, Some(0.01));
        for hostile in [1e300, f64::MAX, -f64::MAX, 1.5, f64::NAN, f64::INFINITY] {
            feed(&mut s, hostile, 0.0, &cmd);
            assert_eq!(s.anchor_rad, Some(0.01), "{hostile}");
        }
        let lost = LaneCommand {
            rvdt2_lost: true,
            ..cmd
        };
        feed(&mut s, 0.02, 0.0, &lost);
        assert_eq!(s.anchor_rad, Some(0.01));
        // The resolver jumps by 2.5 rad, then to -2.5 and back in three
        // samples: its unwrapped count gains a whole turn while the lever
        // stands still. The next RVDT2 reading moves the anchor by that
        // turn, so the anchored position is the lever again, but for the
        // filter's share of the glitched readings (2 % of 31 mrad twice;
        // without the fold it would be 78.5 mrad off).
        feed(&mut s, 0.01, 2.5, &cmd);
        feed(&mut s, 0.01, -2.5, &cmd);
        feed(&mut s, 0.01, 0.0, &cmd);
        let turn = core::f64::consts::TAU;
        assert!(
            (s.theta_m_unwrapped_rad - turn).abs() < 1e-12,
            "{}",
            s.theta_m_unwrapped_rad
        );
        feed(&mut s, 0.01, 0.0, &cmd);
        let position = s.theta_m_unwrapped_rad / p.gear_ratio + s.anchor_rad.unwrap();
        assert!((position - 0.01).abs() < 2e-3, "{position}");
    }

    /// Before any isolation, an RVDT1 reading whose secondaries' sum is
    /// broken (an open winding, or a non-finite secondary) is not used:
    /// the position loop reads the anchored resolver-derived position; a
    /// healthy sum and RVDT1 is read again.
    #[test]
    fn a_broken_rvdt1_sum_is_not_chased() {
        let p = params();
        let mut s = ControlState::default();
        let lever = 0.05;
        let healthy = [3.0 * (1.0 + 0.2 / 0.6), 3.0 * (1.0 - 0.2 / 0.6)];
        let mut m = ConMeasurements {
            theta_resolver_rad: 0.0,
            theta_rvdt1_rad: 0.2,
            rvdt1_v: healthy,
            supply_v: 28.0,
            theta_rvdt2_link_rad: lever,
            rvdt2_link_stamp: 1,
            ..Default::default()
        };
        let demand = lever + 0.001;
        // Sample 0 seeds the resolver's unwrapping, sample 1 takes RVDT2
        // into the anchor; the position loop runs at sample 20.
        let mut step = |m: &ConMeasurements| {
            let mut out = ConOutput::default();
            for _ in 0..20 {
                out = p.step_commanded(&mut s, m, demand, &LaneCommand::NORMAL);
            }
            out.omega_md_rad_s
        };
        let _ = step(&m);
        let on_rvdt1 = step(&m);
        let want = limit(p.k_theta * (demand - 0.2), p.omega_m_cmd_max_rad_s);
        assert_eq!(on_rvdt1, want);
        for broken in [[0.0, healthy[1]], [f64::NAN, healthy[1]], [healthy[0], 6.0]] {
            m.rvdt1_v = broken;
            let w = step(&m);
            assert!((w - p.k_theta * 0.001).abs() < 1e-9, "{broken:?}: {w}");
        }
        m.rvdt1_v = healthy;
        assert_eq!(step(&m), want);
        // Broken for longer than the MON lane needs to isolate it (it
        // cannot without the link): RVDT1 is read as it is again.
        m.rvdt1_v = [0.0, healthy[1]];
        let mut read = Vec::new();
        for _ in 0..RVDT1_HOLD_SAMPLES + 2 {
            read.push(step(&m));
        }
        let held = p.k_theta * 0.001;
        assert!(
            read[..RVDT1_HOLD_SAMPLES as usize]
                .iter()
                .all(|w| (w - held).abs() < 1e-9)
        );
        assert_eq!(read[RVDT1_HOLD_SAMPLES as usize], want);
    }

    /// A non-finite first resolver reading does not seed the unwrapping:
    /// the speed is measured from the first finite one on.
    #[test]
    fn a_non_finite_first_resolver_reading_is_not_the_seed() {
        let p = params();
        let mut s = ControlState::default();
        let omega = 80.0;
        let ts = p.sample_time_s();
        for k in 0..400 {
            let th = if k < 3 {
                f64::NAN
            } else {
                wrap_pi(omega * ts * k as f64 + 1.0)
            };
            let m = ConMeasurements {
                theta_resolver_rad: th,
                supply_v: 28.0,
                ..Default::default()
            };
            let _ = p.step(&mut s, &m, 0.0);
        }
        assert!(s.initialised);
        assert!(
            (s.omega_m_meas_rad_s - omega).abs() < 1e-6,
            "{}",
            s.omega_m_meas_rad_s
        );
    }

    #[test]
    fn loops_run_at_their_rates() {
        let p = params();
        let mut s = ControlState::default();
        let m = ConMeasurements {
            supply_v: 28.0,
            ..Default::default()
        };
        // Position demand changes at sample 1: the position loop sees it only
        // at sample 20.
        let _ = p.step(&mut s, &m, 0.0);
        for _ in 1..20 {
            let o = p.step(&mut s, &m, 0.001);
            assert_eq!(o.omega_md_rad_s, 0.0);
        }
        let o = p.step(&mut s, &m, 0.001);
        assert!((o.omega_md_rad_s - p.k_theta * 0.001).abs() < 1e-12);
        assert!((o.i_dq0_ref_a[1] - p.k_w * p.k_theta * 0.001).abs() < 1e-12);
    }

    proptest! {
        #[test]
        fn limits_are_respected(
            ia in -10.0..10.0f64, ib in -10.0..10.0f64, ic in -10.0..10.0f64,
            th in -10.0..10.0f64, dth in -0.01..0.01f64, rvdt in -0.6..0.6f64,
            demand in -0.6..0.6f64, vbus in 0.0..40.0f64, n in 1usize..60,
            q_first in proptest::bool::ANY,
        ) {
            let p = ControlParams { q_axis_priority: q_first, ..params() };
            let mut s = ControlState::default();
            for k in 0..n {
                let m = ConMeasurements {
                    i_abc_a: [ia, ib, ic],
                    theta_resolver_rad: th + dth * k as f64,
                    theta_rvdt1_rad: rvdt,
                    rvdt1_v: [3.0 * (1.0 + rvdt / 0.6), 3.0 * (1.0 - rvdt / 0.6)],
                    supply_v: vbus,
                    theta_rvdt2_link_rad: rvdt,
                    rvdt2_link_stamp: k as u16,
                };
                let o = p.step(&mut s, &m, demand);
                let vmax = p.m_max * p.bus_voltage_v(vbus);
                for k in 0..3 {
                    prop_assert!(o.duty_abc[k].abs() <= 1.0);
                    prop_assert!(o.v_abc_v[k].abs() <= vmax * (1.0 + 1e-12));
                }
                prop_assert!(o.v_dq0_v[0].hypot(o.v_dq0_v[1]) + o.v_dq0_v[2].abs() <= vmax * (1.0 + 1e-12));
                prop_assert!(o.i_dq0_ref_a[1].abs() <= p.i_max_a);
                prop_assert!(o.omega_md_rad_s.abs() <= p.omega_m_cmd_max_rad_s);
            }
        }
    }

    #[test]
    fn advanced_angle_rotation_matches_sin_cos() {
        // The applied voltage vector equals the one from the direct
        // transform at theta_e + 1.5 omega_e T_s.
        let p = params();
        for (omega, th) in [(80.0, 0.3), (-100.0, 2.9), (10.0, -1.0)] {
            let mut s = ControlState::default();
            let ts = p.sample_time_s();
            let mut out = ConOutput::default();
            let mut theta_m = th;
            for _ in 0..9 {
                let m = ConMeasurements {
                    i_abc_a: [0.1, -0.3, 0.2],
                    theta_resolver_rad: theta_m,
                    supply_v: 28.0,
                    ..Default::default()
                };
                out = p.step(&mut s, &m, 0.0);
                theta_m += omega * ts;
            }
            let theta_e = 4.0 * (theta_m - omega * ts);
            let direct = dq0_to_abc(out.v_dq0_v, theta_e + 1.5 * 4.0 * s.omega_m_meas_rad_s * ts);
            for k in 0..3 {
                assert!(
                    (direct[k] - out.v_abc_v[k]).abs() < 1e-9,
                    "{direct:?} {:?}",
                    out.v_abc_v
                );
            }
            let _ = abc_to_dq0;
        }
    }

    #[test]
    fn non_finite_measurement_gives_zero_duty() {
        let p = params();
        let mut s = ControlState::default();
        let m = ConMeasurements {
            i_abc_a: [f64::NAN, 0.0, 0.0],
            supply_v: 28.0,
            ..Default::default()
        };
        let o = p.step(&mut s, &m, 0.1);
        assert_eq!(o.duty_abc, [0.0; 3]);
        assert_eq!(s.current_integral_v, [0.0; 3]);
    }
}
