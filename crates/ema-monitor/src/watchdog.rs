//! The watchdog monitor WDM (item 8 of the paper's list): the MON lane's
//! watch of the cross-lane link and of the CON lane.
//!
//! Every frame of the link carries the link hardware's frame counter
//! ([`MonInputs::link_seq`], +1 per MON sample while frames arrive) and
//! the CON lane's software alive counter ([`MonInputs::con_alive`], +1 per
//! MON sample while its software runs). Per sample, each compared bit for
//! bit with its value at the last valid sample:
//!
//! - `link_seq` unchanged: evidence of a lost link (`link_loss`).
//!   Advanced by 1 to 4 (mod 65536, [`crate::cross::LINK_MAX_ADVANCE`];
//!   one more per bad sample in between: up to three lost frames are a
//!   live link): health. Any other change, a step back or a jump (a link
//!   replaying old frames, garbage that happens to be in range): evidence
//!   of a lost link too, and the alive counter tells nothing.
//! - `link_seq` advanced and `con_alive` unchanged: evidence of a hung CON
//!   lane (`lane_hang:con`): the link hardware keeps sending the last
//!   buffer the CON lane wrote. Both moved: health. `link_seq` not
//!   advanced: the alive counter tells nothing (the frame is stale) and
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
//! fractional one is taken as it is, the sender counts in whole numbers,
//! and one off the step is a jump) holds both counters and is not
//! remembered: the next valid sample is compared with the last valid one,
//! so a frozen counter interleaved with bad samples still shows as frozen
//! and a bad sample cannot hide a stall; it reports a NaN residual. **A
//! counter lost to bad values** is a stall as well: each counter has a
//! bad-sample counter, leaky like the evidence counters (up 2 on a bad
//! value, down 1 on a valid one, [`crate::cross::bad_count`]), and
//! `link_seq`'s reaching `count_th` (a steady bad stream: `ceil(count_th /
//! 2)` samples, default 10, the stall that isolates; also a counter bad on
//! more than one sample in three, one in two included) is a lost link
//! (`link_loss`: no frame the link's hardware counted arrives);
//! `con_alive`'s, counted only while `link_seq` is valid, is a hung CON
//! lane (`lane_hang:con`: the frames arrive, the CON lane's software does
//! not count in them); while `link_seq` is bad the alive counter's holds,
//! as its evidence counter does. So a link that delivers garbage is named
//! as lost, never as a failed CON-lane sensor: the cross-lane monitors
//! take a frame's data as the CON lane's only when it is fresh by the same
//! rule, both counters valid, `link_seq` advanced and `con_alive` moved
//! ([`crate::cross::LinkWatch`]). A replay without the link's columns does
//! not run this monitor (its columns are missing); a lane fed NaN there
//! names the link lost.
//!
//! The monitor's residual `u` is the number of samples since
//! `link_seq` last advanced (its threshold `count_th / 2`, the stall that
//! isolates), its counter the larger of the two. The CON lane's own
//! watchdog of the MON lane is outside this library.

use crate::cross::{LinkWatch, SeqStep, bad_count, counter_is_valid};
use crate::lane::{Input, LaneParams, MAX_SIGNALS, MonInputs, Monitor, MonitorOutput};
use crate::lane::{ParamInfo, Role, Signal};
use crate::mode::{Isolation, Lane};
use crate::persist::{Evidence, count_threshold, update};
use crate::{Float, ParamError};

/// The watchdog's parameters (`[monitor.watchdog]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WatchdogParams<F> {
    /// The counter value that isolates a fault (an integer, 3 to 1000):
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
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WatchdogState<F> {
    /// The last valid `[link_seq, con_alive]`, if any (the shared rule).
    pub link: LinkWatch<F>,
    /// The link-loss counter.
    pub link_count: u16,
    /// The CON-lane hang counter.
    pub hang_count: u16,
    /// Samples since `link_seq` last advanced (saturating).
    pub stalled: u16,
    /// The bad-sample counters of `[link_seq, con_alive]` (the latter while
    /// `link_seq` is valid), up 2 on a bad value, down 1 on a valid one,
    /// up to `count_th`.
    pub bad_run: [u16; 2],
    /// What the monitor has isolated (latched).
    pub isolated: Isolation,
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
    pub fn step(&self, s: &mut WatchdogState<F>, x: &MonInputs<F>) -> MonitorOutput<F> {
        let (seq_ok, alive_ok) = (counter_is_valid(x.link_seq), counter_is_valid(x.con_alive));
        let valid = seq_ok && alive_ok;
        // Counters lost to bad values (module doc).
        let [seq_run, alive_run] = &mut s.bad_run;
        if bad_count(seq_run, seq_ok, self.count_th) {
            s.isolated.link_loss = true;
        }
        if seq_ok && bad_count(alive_run, alive_ok, self.count_th) {
            s.isolated.set_lane_hang(Lane::Con);
        }
        let (step, alive_moved) = s.link.step(x);
        let (link, hang) = match step {
            SeqStep::Bad => (Evidence::Hold, Evidence::Hold),
            SeqStep::Stalled | SeqStep::Jumped => (Evidence::Fault, Evidence::Hold),
            SeqStep::Advanced if alive_moved => (Evidence::Health, Evidence::Health),
            SeqStep::Advanced => (Evidence::Health, Evidence::Fault),
        };
        s.stalled = match step {
            SeqStep::Bad => s.stalled,
            SeqStep::Advanced => 0,
            SeqStep::Stalled | SeqStep::Jumped => s.stalled.saturating_add(1),
        };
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
    /// The larger bad-sample counter.
    fn run_count(&self, s: &WatchdogState<F>) -> u16 {
        let [a, b] = s.bad_run;
        a.max(b).min(self.count_th)
    }
}

impl<F: Float> Monitor<F> for WatchdogMonitor<F> {
    type State = WatchdogState<F>;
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
    fn step(&self, state: &mut WatchdogState<F>, x: &MonInputs<F>) -> MonitorOutput<F> {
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
    fn flag(state: &WatchdogState<F>) -> bool {
        !state.isolated.is_none()
    }

    #[inline(always)]
    fn isolation(state: &WatchdogState<F>) -> Isolation {
        state.isolated
    }

    #[inline(always)]
    fn latch(&self, state: &mut WatchdogState<F>) {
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
    fn run(n: u32, fault_at: u32, link: bool) -> (WatchdogState<f64>, Option<u32>) {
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
        // A live link with every third sample's counters bad: nothing.
        let mut s = WatchdogState::default();
        for k in 0..10_000 {
            let mut x = frame(k, 3 * k);
            if k % 3 == 0 {
                match k / 3 % 4 {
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
        // Bad frames four in five, or one in two: the bad-sample counter
        // is leaky, the link is lost all the same; one in three: nothing.
        for (every, bad_of, named) in [(5, 4, true), (2, 1, true), (3, 1, false)] {
            let mut s = WatchdogState::default();
            for k in 0..10_000 {
                let mut x = frame(k, k);
                if k % every < bad_of {
                    x.link_seq = f64::NAN;
                }
                m.step(&mut s, &x);
            }
            let want = Isolation {
                link_loss: named,
                ..Isolation::NONE
            };
            assert_eq!(s.isolated, want, "{bad_of} in {every}");
        }
        let mut s = WatchdogState {
            bad_run: [0, 1],
            ..WatchdogState::default()
        };
        m.latch(&mut s);
        assert_eq!(s.isolated.lane_hang, [true, false]);
    }

    #[test]
    fn a_link_replaying_old_frames_is_lost() {
        let m = monitor();
        // Two frames replayed: a step back every other sample.
        let mut s = WatchdogState::default();
        for j in 0..2000 {
            m.step(&mut s, &frame(j % 2, j % 2));
        }
        let want = Isolation {
            link_loss: true,
            ..Isolation::NONE
        };
        assert_eq!(s.isolated, want);
        // Counters in range that jump about: lost too.
        let mut s = WatchdogState::default();
        let mut rng = Rng(3);
        for _ in 0..2000 {
            let seq = (rng.uniform() * 65535.0) as u32;
            m.step(&mut s, &frame(seq, seq));
        }
        assert_eq!(s.isolated, want);
        // A live link that loses up to three frames at a time: nothing.
        let mut s = WatchdogState::default();
        let mut rng = Rng(11);
        let mut seq = 65_000_u32;
        for _ in 0..100_000 {
            seq += 1 + (rng.uniform() * 3.99) as u32 * u32::from(rng.uniform() < 0.1);
            assert!(!m.step(&mut s, &frame(seq, seq)).flag);
        }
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
