//! The watchdog monitor WDM (item 8 of the paper's list): the MON lane's
//! watch of the cross-lane link and of the CON lane.
//!
//! Every frame of the link carries the link hardware's frame counter
//! ([`MonInputs::link_seq`], +1 per MON sample while frames arrive) and
//! the CON lane's software alive counter ([`MonInputs::con_alive`], +1 per
//! MON sample while its software runs). Per sample, each compared bit for
//! bit with its value at the last valid sample:
//!
//! - `link_seq` unchanged: evidence of a lost link (`link_loss`); changed
//!   (by any amount: a skipped frame is a live link): health.
//! - `link_seq` changed and `con_alive` unchanged: evidence of a hung CON
//!   lane (`lane_hang:con`): the link hardware keeps sending the last
//!   buffer the CON lane wrote. Both changed: health. `link_seq`
//!   unchanged: the alive counter tells nothing (the frame is stale) and
//!   its counter holds.
//!
//! Each fault has a counter, up 2 on evidence and down 1 on health, within
//! `[0, count_th]`; at `count_th` the fault is isolated, latched. With the
//! default 20 that is 10 stalled samples in a row, 40 ms: a frame that
//! arrives a sample late (one stall, then +2) only lifts the counter to 2
//! and the next live samples take it back; 40 ms is half the PTMs'
//! fastest detection (20 exceedances of 4 ms), so a hung CON lane, whose
//! duties stay frozen, is named before the PTMs see the runaway it causes.
//!
//! A bad sample (a counter that is not finite or outside `[0, 65536)`; a
//! fractional one is taken as it is, the sender counts in whole numbers) holds both counters and is not remembered: the
//! next valid sample is compared with the last valid one, so a frozen
//! counter interleaved with bad samples still shows as frozen and a bad
//! sample cannot hide a stall; it reports a NaN residual. A counter that
//! is never valid (a replay without the link's columns) shows nothing.
//!
//! The monitor's residual `u` is the number of samples since
//! `link_seq` last changed (its threshold `count_th / 2`, the stall that
//! isolates), its counter the larger of the two. The CON lane's own
//! watchdog of the MON lane is outside this library.

use crate::lane::{Input, LaneParams, MAX_SIGNALS, MonInputs, Monitor, MonitorOutput};
use crate::lane::{ParamInfo, Role, Signal};
use crate::mode::{Isolation, Lane};
use crate::persist::{Evidence, bits, count_threshold, update};
use crate::{Float, ParamError};

/// The watchdog's parameters (`[monitor.watchdog]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WatchdogParams<F> {
    /// The counter value that isolates a fault (an integer, 1 to 1000):
    /// `count_th / 2` stalled samples in a row.
    pub count_th: F,
}

impl<F: Float> WatchdogParams<F> {
    /// The defaults: `count_th` 20, 10 stalled samples (module doc).
    #[must_use]
    pub fn default_params() -> Self {
        Self {
            count_th: F::from_f64(20.0),
        }
    }
}

/// The watchdog monitor (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WatchdogMonitor<F> {
    p: WatchdogParams<F>,
    count_th: u16,
}

/// The watchdog's state.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WatchdogState {
    /// The bits of the last valid `[link_seq, con_alive]`, if any.
    pub last: Option<[u64; 2]>,
    /// The link-loss counter.
    pub link_count: u16,
    /// The CON-lane hang counter.
    pub hang_count: u16,
    /// Samples since `link_seq` last changed (saturating).
    pub stalled: u16,
    /// What the monitor has isolated (latched).
    pub isolated: Isolation,
}

/// A frame counter as the link sends it: a number in `[0, 65536)` (a
/// whole one; the range is checked, the step in whole numbers is the
/// sender's).
#[inline(always)]
fn counter_is_valid<F: Float>(x: F) -> bool {
    x.is_finite() && x >= F::ZERO && x < F::from_u16(u16::MAX) + F::from_u16(1)
}

impl<F: Float> WatchdogMonitor<F> {
    /// A validated monitor.
    pub fn new(p: WatchdogParams<F>) -> Result<Self, ParamError> {
        let count_th = count_threshold("count_th", p.count_th)?;
        Ok(Self { p, count_th })
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &WatchdogParams<F> {
        &self.p
    }

    /// One sample (module doc).
    #[inline]
    pub fn step(&self, s: &mut WatchdogState, x: &MonInputs<F>) -> MonitorOutput<F> {
        let valid = counter_is_valid(x.link_seq) && counter_is_valid(x.con_alive);
        let now = [bits(x.link_seq), bits(x.con_alive)];
        let (link, hang) = match (valid, s.last) {
            (true, Some([seq, alive])) => {
                let seq_moved = now[0] != seq;
                let alive_moved = now[1] != alive;
                s.stalled = if seq_moved {
                    0
                } else {
                    s.stalled.saturating_add(1)
                };
                if !seq_moved {
                    (Evidence::Fault, Evidence::Hold)
                } else if alive_moved {
                    (Evidence::Health, Evidence::Health)
                } else {
                    (Evidence::Health, Evidence::Fault)
                }
            }
            _ => (Evidence::Hold, Evidence::Hold),
        };
        if valid {
            s.last = Some(now);
        }
        if update(&mut s.link_count, link, self.count_th) {
            s.isolated.link_loss = true;
        }
        if update(&mut s.hang_count, hang, self.count_th) {
            s.isolated.set_lane_hang(Lane::Con);
        }
        MonitorOutput {
            signals: [F::ZERO; MAX_SIGNALS],
            u: if valid {
                F::from_u16(s.stalled)
            } else {
                F::NAN
            },
            count: s.link_count.max(s.hang_count),
            flag: !s.isolated.is_none(),
        }
    }
}

impl<F: Float> Monitor<F> for WatchdogMonitor<F> {
    type State = WatchdogState;
    type Params = WatchdogParams<F>;

    const NAME: &'static str = "watchdog";
    const LABEL: &'static str = "WDM";
    const SIGNALS: &'static [Signal] = &[];
    const INPUTS: &'static [Input] = &[Input::LinkSeq, Input::ConAlive];
    const PARAMS: &'static [ParamInfo] = &[ParamInfo {
        key: "count_th",
        unit: "-",
        doc: "counter value that isolates a stall (an integer; half of it in stalled samples)",
    }];
    const LANE_KEYS: &'static [&'static str] = &[];
    const ROLE: Role = Role::Isolator;

    fn default_params() -> WatchdogParams<F> {
        WatchdogParams::default_params()
    }

    fn param(p: &WatchdogParams<F>, key: &str) -> Option<F> {
        (key == "count_th").then_some(p.count_th)
    }

    fn set_param(p: &mut WatchdogParams<F>, key: &str, value: F) -> bool {
        if key == "count_th" {
            p.count_th = value;
            true
        } else {
            false
        }
    }

    fn new(_lane: &LaneParams<F>, p: &WatchdogParams<F>) -> Result<Self, ParamError> {
        WatchdogMonitor::new(*p)
    }

    #[inline(always)]
    fn step(&self, state: &mut WatchdogState, x: &MonInputs<F>) -> MonitorOutput<F> {
        WatchdogMonitor::step(self, state, x)
    }

    #[inline(always)]
    fn sample_is_valid(&self, x: &MonInputs<F>) -> bool {
        counter_is_valid(x.link_seq) && counter_is_valid(x.con_alive)
    }

    #[inline(always)]
    fn u_th(&self) -> F {
        F::from_f64(f64::from(self.count_th / 2))
    }

    #[inline(always)]
    fn lat(&self) -> u16 {
        self.count_th
    }

    #[inline(always)]
    fn flag(state: &WatchdogState) -> bool {
        !state.isolated.is_none()
    }

    #[inline(always)]
    fn isolation(state: &WatchdogState) -> Isolation {
        state.isolated
    }

    #[inline(always)]
    fn latch(&self, state: &mut WatchdogState) {
        // A latched flag names what has started to count; with nothing
        // counted the link is the likelier loss (it stops both counters).
        if state.hang_count > state.link_count {
            state.isolated.set_lane_hang(Lane::Con);
        } else {
            state.isolated.link_loss = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::persist::testing::Rng;

    fn monitor() -> WatchdogMonitor<f64> {
        WatchdogMonitor::new(WatchdogParams::default_params()).unwrap()
    }

    fn frame(seq: u32, alive: u32) -> MonInputs<f64> {
        MonInputs {
            link_seq: f64::from(seq % 65536),
            con_alive: f64::from(alive % 65536),
            ..MonInputs::ptm(0.0, 0.0, 28.0)
        }
    }

    /// Runs `n` samples from counters near the wrap; after `fault_at`,
    /// the link (`link`) or the alive counter (`!link`) freezes.
    fn run(n: u32, fault_at: u32, link: bool) -> (WatchdogState, Option<u32>) {
        let m = monitor();
        let mut s = WatchdogState::default();
        let mut first = None;
        let (mut seq, mut alive) = (65_500_u32, 65_530_u32);
        for k in 0..n {
            if k < fault_at || !link {
                seq += 1;
            }
            if k < fault_at {
                alive += 1;
            }
            let o = m.step(&mut s, &frame(seq, alive));
            if o.flag && first.is_none() {
                first = Some(k);
            }
        }
        (s, first)
    }

    #[test]
    fn a_live_link_across_the_wrap_never_flags_even_with_jitter() {
        let (s, first) = run(200_000, u32::MAX, true);
        assert_eq!(first, None);
        assert!(s.isolated.is_none());
        // Frames a sample late now and then (a stall, then +2).
        let m = monitor();
        let mut s = WatchdogState::default();
        let mut rng = Rng(7);
        let (mut seq, mut alive) = (0_u32, 100_u32);
        let mut late = false;
        for _ in 0..100_000 {
            if late {
                late = false;
            } else {
                late = rng.uniform() < 0.05;
                seq += if late { 0 } else { 1 };
            }
            alive += 1;
            let o = m.step(&mut s, &frame(seq, alive));
            assert!(!o.flag);
        }
    }

    #[test]
    fn a_lost_link_is_isolated_as_such_in_ten_samples() {
        let (s, first) = run(200, 100, true);
        let want = Isolation {
            link_loss: true,
            ..Isolation::NONE
        };
        assert_eq!(s.isolated, want);
        assert_eq!(first, Some(109));
    }

    #[test]
    fn a_hung_con_lane_is_isolated_as_such_in_ten_samples() {
        let (s, first) = run(200, 100, false);
        let mut want = Isolation::NONE;
        want.set_lane_hang(Lane::Con);
        assert_eq!(s.isolated, want);
        assert_eq!(first, Some(109));
    }

    #[test]
    fn bad_samples_hold_and_do_not_hide_a_stall() {
        let m = monitor();
        let mut s = WatchdogState::default();
        for k in 0..100 {
            let o = m.step(&mut s, &frame(k, k));
            assert!(!o.flag);
        }
        // Frozen at 99, every other sample NaN or out of range.
        for k in 0..40 {
            let mut x = frame(99, 99);
            if k % 2 == 0 {
                x.link_seq = if k % 4 == 0 { f64::NAN } else { 70_000.0 };
            }
            let o = m.step(&mut s, &x);
            assert_eq!(o.u.is_nan(), k % 2 == 0);
        }
        assert!(s.isolated.link_loss);
        // All bad: nothing.
        let mut s = WatchdogState::default();
        for _ in 0..100 {
            m.step(&mut s, &MonInputs::ptm(0.0, 0.0, 28.0));
        }
        assert!(s.isolated.is_none());
        let mut x = frame(1, 1);
        x.link_seq = -1.0;
        assert!(!m.sample_is_valid(&x));
        x.link_seq = 65536.0;
        assert!(!m.sample_is_valid(&x));
    }

    #[test]
    fn parameters_are_validated_by_name() {
        for v in [0.0, 2.5, f64::NAN, 1001.0] {
            let mut p = WatchdogParams::<f64>::default_params();
            assert!(WatchdogMonitor::<f64>::set_param(&mut p, "count_th", v));
            let e = WatchdogMonitor::new(p).unwrap_err();
            assert_eq!(e.field(), "count_th");
        }
        let p = WatchdogParams::<f64>::default_params();
        assert!(!WatchdogMonitor::<f64>::set_param(&mut p.clone(), "x", 1.0));
        assert!(WatchdogMonitor::<f32>::new(WatchdogParams::default_params()).is_ok());
    }
}
