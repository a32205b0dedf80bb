//! The jam isolator: what the paper says a jam looks like, a position
//! error the PTMs see with the current at its limit, named.
//!
//! Per sample, with the CON lane's per-coil current demands (over the
//! link) and the MON lane's position feedback:
//!
//! - **Evidence of a jam:** the output does not move (the feedback changes
//!   by less than `still_rad` from the last sample), the position error
//!   `|theta_d - theta_fb|` is above `err_rad`, and the current demand is at
//!   the limit: its amplitude `sqrt(2/3 sum i_k^2)` at least `limit_ratio`
//!   of `i_limit_a`. A healthy actuator at its current limit accelerates
//!   (at `alpha_sat`, 121.7 rad/s² for Table 1, it moves 1 mrad in the
//!   first 4 ms): it does not stand still for long.
//! - **Evidence of health:** the output moves, or the error is small, or
//!   the current is below the limit.
//! - **A bad sample** (a non-finite input), or a stale link (not fresh by
//!   the watchdog's rule, [`crate::cross::LinkWatch`]: both counters valid,
//!   `link_seq` advanced by a step, `con_alive` moved: a hung CON lane's
//!   resent demands are old), holds the counter and is not remembered: a
//!   jam shows again in the next valid samples, and the PTMs count every
//!   bad sample of their own inputs. An input non-finite for good keeps this monitor
//!   from naming a jam, and others catch the case: a non-finite demand or
//!   feedback is an exceedance of both PTMs at every sample, which engage
//!   the fail-safe mode (the mode a named jam gives) within `lat / 2`
//!   samples, and a non-finite RVDT2 is named `sensor_open` by the
//!   transducer monitor; a non-finite current demand comes from a CON lane
//!   whose voltage demand is non-finite too (`con_output_error`, the
//!   voltage-demand monitor), a link counter bad for good is `link_loss`
//!   (the watchdog), and a jam behind either still leaves the output off
//!   its demand, which the PTMs flag (the paper's Table 2). Only the
//!   fault's name is lost, not the fail-safe mode.
//!
//! The counter (up 2 on evidence, down 1 on health, within
//! `[0, count_th]`, saturating: a corrupted restored counter neither wraps
//! nor panics) isolates `jam` when it reaches `count_th`, latched.
//! Its residual `u` is the current demand's amplitude over the limit.

use crate::cross::{LinkWatch, down, up};
use crate::lane::{Input, LaneParams, MAX_SIGNALS, MonInputs, Monitor, MonitorOutput};
use crate::lane::{ParamInfo, Role, Signal};
use crate::mode::Isolation;
use crate::params::positive;
use crate::{Float, ParamError};

/// The jam isolator's parameters (`[monitor.jam]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JamParams<F> {
    /// The CON lane's current limit, A (> 0): the reference actuator's
    /// `I_max`, 1.6478 A.
    pub i_limit_a: F,
    /// The fraction of it that counts as at the limit, in (0, 1].
    pub limit_ratio: F,
    /// A feedback change below this per sample is standing still, rad (> 0).
    pub still_rad: F,
    /// A position error above this is an error, rad (> 0).
    pub err_rad: F,
    /// The counter value that isolates (an integer, 3 to 1000).
    pub count_th: F,
}

impl<F: Float> JamParams<F> {
    /// The defaults, for the reference actuator.
    #[must_use]
    pub fn default_params() -> Self {
        Self {
            i_limit_a: F::from_f64(1.6478),
            limit_ratio: F::from_f64(0.9),
            still_rad: F::from_f64(5e-5),
            err_rad: F::from_f64(2e-3),
            count_th: F::from_f64(20.0),
        }
    }
}

/// The jam isolator (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JamMonitor<F> {
    p: JamParams<F>,
    count_th: u16,
}

/// Its state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct JamState<F> {
    /// The last valid feedback.
    pub last_feedback: Option<F>,
    /// The link's freshness (the shared rule).
    pub link: LinkWatch<F>,
    /// The counter.
    pub count: u16,
    /// Whether it has isolated a jam (latched).
    pub isolated: bool,
}

impl<F: Float> JamMonitor<F> {
    /// A validated monitor.
    pub fn new(p: JamParams<F>) -> Result<Self, ParamError> {
        positive("i_limit_a", p.i_limit_a)?;
        positive("limit_ratio", p.limit_ratio)?;
        if p.limit_ratio > F::from_f64(1.0) {
            return Err(ParamError::Range("limit_ratio", "at most 1"));
        }
        positive("still_rad", p.still_rad)?;
        positive("err_rad", p.err_rad)?;
        let count_th = crate::persist::count_threshold("count_th", p.count_th)?;
        Ok(Self { p, count_th })
    }

    /// One sample (module doc).
    #[inline]
    pub fn step(&self, s: &mut JamState<F>, x: &MonInputs<F>) -> MonitorOutput<F> {
        let p = &self.p;
        let fresh = s.link.fresh(x);
        let [a, b, c] = x.i_demand_abc_a;
        let amp2 = (a * a + b * b + c * c) * F::from_f64(2.0 / 3.0);
        let finite =
            x.theta_demand_rad.is_finite() & x.theta_feedback_rad.is_finite() & amp2.is_finite();
        let limit = p.limit_ratio * p.i_limit_a;
        let mut u = F::NAN;
        if finite {
            // amp / limit without a square root: compared squared, and
            // reported as the squared ratio's rough root below.
            u = amp2 / (p.i_limit_a * p.i_limit_a);
            if let Some(last) = s.last_feedback
                && fresh
            {
                let still = (x.theta_feedback_rad - last).abs() < p.still_rad;
                let err = (x.theta_demand_rad - x.theta_feedback_rad).abs() > p.err_rad;
                if still && err && amp2 >= limit * limit {
                    up(&mut s.count, self.count_th);
                } else {
                    down(&mut s.count);
                }
            }
            s.last_feedback = Some(x.theta_feedback_rad);
            if s.count >= self.count_th {
                s.isolated = true;
            }
        }
        MonitorOutput {
            signals: [F::ZERO; MAX_SIGNALS],
            u,
            count: s.count,
            flag: s.isolated,
        }
    }
}

impl<F: Float> Monitor<F> for JamMonitor<F> {
    type State = JamState<F>;
    type Params = JamParams<F>;
    const NAME: &'static str = "jam";
    const LABEL: &'static str = "JAM";
    const SIGNALS: &'static [Signal] = &[];
    const INPUTS: &'static [Input] = &[
        Input::Demand,
        Input::Feedback,
        Input::CurrentDemandA,
        Input::CurrentDemandB,
        Input::CurrentDemandC,
        Input::LinkSeq,
    ];
    const PARAMS: &'static [ParamInfo] = &[
        ParamInfo {
            key: "i_limit_a",
            unit: "A",
            doc: "the CON lane's current limit",
        },
        ParamInfo {
            key: "limit_ratio",
            unit: "-",
            doc: "the fraction of it that counts as at the limit",
        },
        ParamInfo {
            key: "still_rad",
            unit: "rad",
            doc: "a feedback change per sample below which the output stands still",
        },
        ParamInfo {
            key: "err_rad",
            unit: "rad",
            doc: "a position error above which the output is off its demand",
        },
        ParamInfo {
            key: "count_th",
            unit: "-",
            doc: "the counter value that isolates a jam",
        },
    ];
    const LANE_KEYS: &'static [&'static str] = &[];
    const ROLE: Role = Role::Isolator;

    fn default_params() -> JamParams<F> {
        JamParams::default_params()
    }

    fn param(p: &JamParams<F>, key: &str) -> Option<F> {
        Some(match key {
            "i_limit_a" => p.i_limit_a,
            "limit_ratio" => p.limit_ratio,
            "still_rad" => p.still_rad,
            "err_rad" => p.err_rad,
            "count_th" => p.count_th,
            _ => return None,
        })
    }

    fn set_param(p: &mut JamParams<F>, key: &str, value: F) -> bool {
        let field = match key {
            "i_limit_a" => &mut p.i_limit_a,
            "limit_ratio" => &mut p.limit_ratio,
            "still_rad" => &mut p.still_rad,
            "err_rad" => &mut p.err_rad,
            "count_th" => &mut p.count_th,
            _ => return false,
        };
        *field = value;
        true
    }

    fn new(_lane: &LaneParams<F>, p: &JamParams<F>) -> Result<Self, ParamError> {
        JamMonitor::new(*p)
    }

    #[inline(always)]
    fn step(&self, state: &mut JamState<F>, x: &MonInputs<F>) -> MonitorOutput<F> {
        JamMonitor::step(self, state, x)
    }

    #[inline(always)]
    fn sample_is_valid(&self, x: &MonInputs<F>) -> bool {
        x.theta_demand_rad.is_finite()
            && x.theta_feedback_rad.is_finite()
            && x.i_demand_abc_a.iter().all(|v| v.is_finite())
    }

    #[inline(always)]
    fn u_th(&self) -> F {
        self.p.limit_ratio * self.p.limit_ratio
    }

    #[inline(always)]
    fn lat(&self) -> u16 {
        self.count_th
    }

    #[inline(always)]
    fn flag(state: &JamState<F>) -> bool {
        state.isolated
    }

    #[inline(always)]
    fn isolation(state: &JamState<F>) -> Isolation {
        Isolation {
            jam: state.isolated,
            ..Isolation::NONE
        }
    }

    #[inline(always)]
    fn latch(&self, state: &mut JamState<F>) {
        state.isolated = true;
        state.count = self.count_th;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn monitor() -> JamMonitor<f64> {
        JamMonitor::new(JamParams::default_params()).unwrap()
    }

    /// A sample: demand, feedback, per-coil current demand amplitude.
    fn x(k: u32, demand: f64, feedback: f64, amp: f64) -> MonInputs<f64> {
        let th = 0.3;
        let i = [0.0, 1.0, 2.0].map(|j: f64| amp * (th - j * core::f64::consts::TAU / 3.0).cos());
        MonInputs {
            i_demand_abc_a: i,
            link_seq: f64::from(k % 65536),
            con_alive: f64::from(k % 65536),
            ..MonInputs::ptm(demand, feedback, 28.0)
        }
    }

    #[test]
    fn a_jam_is_isolated_and_a_saturated_healthy_start_is_not() {
        let m = monitor();
        // Jammed at 0.1 rad, demand 0.2 rad, the current at its limit.
        let mut s = JamState::default();
        let first = (0..100u32).position(|k| m.step(&mut s, &x(k, 0.2, 0.1, 1.6478)).flag);
        assert_eq!(first, Some(10), "the 10th still sample after the first");
        assert!(JamMonitor::isolation(&s).jam);
        // A healthy start at the limit: it accelerates at alpha_sat.
        let mut s = JamState::default();
        for k in 0..200u32 {
            let t = f64::from(k) * 0.004;
            let fb = (0.5 * 121.671 * t * t).min(0.5);
            let o = m.step(&mut s, &x(k, 0.5, fb, if fb < 0.5 { 1.6478 } else { 0.1 }));
            assert!(!o.flag, "sample {k}");
        }
        // At rest with a small error and little current: nothing.
        let mut s = JamState::default();
        for k in 0..1000u32 {
            assert!(!m.step(&mut s, &x(k, 0.1, 0.1005, 0.2)).flag);
        }
    }

    #[test]
    fn a_stale_link_and_bad_samples_hold() {
        let m = monitor();
        let mut s = JamState::default();
        for k in 0..8u32 {
            m.step(&mut s, &x(k, 0.2, 0.1, 1.6478));
        }
        let held = s.count;
        let mut stale = x(7, 0.2, 0.1, 1.6478);
        for _ in 0..100 {
            m.step(&mut s, &stale);
        }
        assert_eq!(s.count, held);
        stale.theta_feedback_rad = f64::NAN;
        let o = m.step(&mut s, &stale);
        assert!(o.u.is_nan() && s.count == held);
    }

    #[test]
    fn parameters_are_validated_by_name() {
        let bad = |f: fn(&mut JamParams<f64>)| {
            let mut p = JamParams::default_params();
            f(&mut p);
            JamMonitor::new(p).unwrap_err().field()
        };
        assert_eq!(bad(|p| p.i_limit_a = 0.0), "i_limit_a");
        assert_eq!(bad(|p| p.limit_ratio = 1.5), "limit_ratio");
        assert_eq!(bad(|p| p.still_rad = f64::NAN), "still_rad");
        assert_eq!(bad(|p| p.err_rad = -1.0), "err_rad");
        assert_eq!(bad(|p| p.count_th = 2.5), "count_th");
    }
}
