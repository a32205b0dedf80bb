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
//! fractional one is taken as it is, the sender counts in whole numbers)
//! holds both counters and is not remembered: the next valid sample is
//! compared with the last valid one, so a frozen counter interleaved with
//! bad samples still shows as frozen and a bad sample cannot hide a stall;
//! it reports a NaN residual. **A counter lost to bad values** is a stall
//! as well: `link_seq` bad for `ceil(count_th / 2)` consecutive samples
//! (default 10, the stall that isolates) is a lost link (`link_loss`: no
//! frame the link's hardware counted arrives); `con_alive` bad for as many
//! consecutive samples while `link_seq` is valid is a hung CON lane
//! (`lane_hang:con`: the frames arrive, the CON lane's software does not
//! count in them); while `link_seq` is bad the alive counter's run holds,
//! as its counter does. A valid value restarts the run. So a link that
//! delivers garbage for good is named as lost, never as a failed CON-lane
//! sensor: the cross-lane monitors take a frame's data as the CON lane's
//! only when both counters are valid and moving (`LinkWatch`). A replay
//! without the link's columns does not run this monitor (its columns are
//! missing); a lane fed NaN there names the link lost.
//!
//! The monitor's residual `u` is the number of samples since
//! `link_seq` last changed (its threshold `count_th / 2`, the stall that
//! isolates), its counter the larger of the two. The CON lane's own
//! watchdog of the MON lane is outside this library.

use crate::cross::{bad_run_limit, track_bad};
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
    /// Bad values in a row of `[link_seq, con_alive]` (the latter while
    /// `link_seq` is valid), up to `ceil(count_th / 2)`.
    pub bad_run: [u16; 2],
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
        let (seq_ok, alive_ok) = (counter_is_valid(x.link_seq), counter_is_valid(x.con_alive));
        let valid = seq_ok && alive_ok;
        // Counters lost to bad values (module doc).
        let limit = bad_run_limit(self.count_th);
        let [seq_run, alive_run] = &mut s.bad_run;
        if track_bad(seq_run, seq_ok, limit) {
            s.isolated.link_loss = true;
        }
        if seq_ok && track_bad(alive_run, alive_ok, limit) {
            s.isolated.set_lane_hang(Lane::Con);
        }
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
            count: s.link_count.max(s.hang_count).max(self.run_count(s)),
            flag: !s.isolated.is_none(),
        }
    }
}

impl<F: Float> WatchdogMonitor<F> {
    /// The larger run of bad counters as a counter: 2 a sample, as a stall.
    fn run_count(&self, s: &WatchdogState) -> u16 {
        let [a, b] = s.bad_run;
        a.max(b).saturating_mul(2).min(self.count_th)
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
        let [seq_run, alive_run] = state.bad_run;
        if state.hang_count.max(alive_run) > state.link_count.max(seq_run) {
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
        // A live link with every other sample's counters bad: nothing.
        let mut s = WatchdogState::default();
        for k in 0..10_000 {
            let mut x = frame(k, 3 * k);
            if k % 2 == 0 {
                match k / 2 % 4 {
                    0 => x.link_seq = f64::NAN,
                    1 => x.con_alive = f64::INFINITY,
                    2 => x.link_seq = -1.0,
                    _ => (x.link_seq, x.con_alive) = (f64::NAN, 1e9),
                }
            }
            assert!(!m.step(&mut s, &x).flag, "{k}");
        }
        let mut x = frame(1, 1);
        x.link_seq = -1.0;
        assert!(!m.sample_is_valid(&x));
        x.link_seq = 65536.0;
        assert!(!m.sample_is_valid(&x));
    }

    #[test]
    fn counters_lost_to_bad_values_are_a_lost_link_or_a_hung_con_lane() {
        let m = monitor();
        for bad in [f64::NAN, f64::INFINITY, -1.0, 65536.0] {
            // The frame counter bad for good (the alive counter too, or
            // not): a lost link, in 10 samples, and nothing else.
            for alive_too in [false, true] {
                let mut s = WatchdogState::default();
                let mut first = None;
                for k in 0..300 {
                    let mut x = frame(k, k);
                    if k >= 100 {
                        x.link_seq = bad;
                        if alive_too {
                            x.con_alive = bad;
                        }
                    }
                    if m.step(&mut s, &x).flag && first.is_none() {
                        first = Some(k);
                    }
                }
                let want = Isolation {
                    link_loss: true,
                    ..Isolation::NONE
                };
                assert_eq!(s.isolated, want, "{bad} {alive_too}");
                assert_eq!(first, Some(109), "{bad} {alive_too}");
            }
            // The alive counter bad for good in frames that arrive: a hung
            // CON lane, in 10 samples.
            let mut s = WatchdogState::default();
            let mut first = None;
            for k in 0..300 {
                let mut x = frame(k, k);
                if k >= 100 {
                    x.con_alive = bad;
                }
                if m.step(&mut s, &x).flag && first.is_none() {
                    first = Some(k);
                }
            }
            let mut want = Isolation::NONE;
            want.set_lane_hang(Lane::Con);
            assert_eq!(s.isolated, want, "{bad}");
            assert_eq!(first, Some(109), "{bad}");
        }
        // Every input NaN (a lane fed the PTMs' inputs alone): the link.
        let mut s = WatchdogState::default();
        for _ in 0..10 {
            m.step(&mut s, &MonInputs::ptm(0.0, 0.0, 28.0));
        }
        assert!(s.isolated.link_loss && s.isolated.lane_hang == [false; 2]);
        // Nine bad frames in ten: the run restarts at each valid one.
        let mut s = WatchdogState::default();
        for k in 0..10_000 {
            let mut x = frame(k, k);
            if k % 10 != 0 {
                x.link_seq = f64::NAN;
            }
            m.step(&mut s, &x);
        }
        assert!(s.isolated.is_none());
        let mut s = WatchdogState {
            bad_run: [0, 1],
            ..WatchdogState::default()
        };
        m.latch(&mut s);
        assert_eq!(s.isolated.lane_hang, [true, false]);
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
