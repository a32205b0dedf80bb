//! What the isolating monitors of the paper's items 3-5 share: the
//! freshness of the cross-lane link's data, the persistence counters, the
//! validation of their counter threshold, bit-for-bit comparison, an
//! RVDT's position from its secondaries, and the run of non-finite
//! readings that names a signal lost (items 3-9).

use crate::lane::MonInputs;
use crate::{Float, ParamError};

/// The most a valid frame's `link_seq` may have advanced (mod 65536) from
/// the last valid one, one MON sample after it, and still be a frame of
/// the same live link: the link's hardware counts +1 per MON sample, so
/// 1 is the rule and up to 3 frames lost in between are tolerated. Each
/// bad sample in between (a counter not valid) allows one more.
pub const LINK_MAX_ADVANCE: u16 = 4;

/// A link counter as the link sends it: a number in `[0, 65536)`. Its
/// range is checked; that it is a whole number is not (the sender counts
/// in whole numbers: a fractional garbage value is caught by the advance
/// rule, [`LinkWatch`], as it rarely steps by 1 to 4).
#[inline(always)]
pub fn counter_is_valid<F: Float>(x: F) -> bool {
    x.is_finite() && x >= F::ZERO && x < F::from_u16(u16::MAX) + F::from_u16(1)
}

/// How a sample's `link_seq` compares with the last valid one
/// ([`LinkWatch::step`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeqStep {
    /// A counter is not valid ([`counter_is_valid`]), or there is no
    /// valid sample before it: nothing is told.
    Bad,
    /// Unchanged, bit for bit: no new frame (a lost link).
    Stalled,
    /// Advanced by 1 to [`LINK_MAX_ADVANCE`] (mod 65536; more after bad
    /// samples): a new frame of the live link.
    Advanced,
    /// Any other change, a step back or a jump: not a frame of the live
    /// link (a link replaying old frames, or garbage that happens to be in
    /// range), evidence of a bad link.
    Jumped,
}

/// The freshness of the cross-lane link's data, one rule for every monitor
/// that reads them, and the same validity as the watchdog's
/// ([`crate::WatchdogMonitor`]): a sample is *valid* when both the link's
/// frame counter ([`MonInputs::link_seq`]) and the CON lane's alive counter
/// ([`MonInputs::con_alive`]) are valid ([`counter_is_valid`]), and
/// *fresh* when it is valid, its `link_seq` advanced ([`SeqStep::Advanced`])
/// and its `con_alive` changed from the last valid sample.
///
/// A lost link stops the first, a hung CON lane the second; either way the
/// frame's data hold their last value, and a cross-lane monitor that read
/// them would take a frozen CON-lane sensor for a stuck one. A link that
/// replays old frames steps its counter back; a garbage frame has its
/// counters out of range (or, in range, off the step): its data are not
/// the CON lane's either. A sample that is not valid is not remembered:
/// the next valid one is compared with the last valid one. A valid one is,
/// fresh or not (a link that restarts its count is fresh again at its
/// second frame). The first valid sample, with nothing to compare, is
/// stale.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LinkWatch<F> {
    seq: F,
    alive: F,
    seen: bool,
    /// Samples not valid since the last valid one (saturating).
    skipped: u16,
}

impl<F: Float> LinkWatch<F> {
    /// Takes this sample's counters: how `link_seq` moved, and whether
    /// `con_alive` changed (false unless the sample is valid and follows a
    /// valid one).
    #[inline]
    pub fn step(&mut self, x: &MonInputs<F>) -> (SeqStep, bool) {
        let valid = counter_is_valid(x.link_seq) & counter_is_valid(x.con_alive);
        if !valid {
            self.skipped = self.skipped.saturating_add(1);
            return (SeqStep::Bad, false);
        }
        let step = if !self.seen {
            SeqStep::Bad
        } else if bits(x.link_seq) == bits(self.seq) {
            SeqStep::Stalled
        } else {
            let mut d = x.link_seq - self.seq;
            if d < F::ZERO {
                d = d + F::from_u16(u16::MAX) + F::from_u16(1);
            }
            let most = F::from_u16(LINK_MAX_ADVANCE.saturating_add(self.skipped));
            if d >= F::from_u16(1) && d <= most {
                SeqStep::Advanced
            } else {
                SeqStep::Jumped
            }
        };
        let alive_moved = self.seen && bits(x.con_alive) != bits(self.alive);
        self.seq = x.link_seq;
        self.alive = x.con_alive;
        self.seen = true;
        self.skipped = 0;
        (step, alive_moved)
    }

    /// Takes this sample's counters; true when the link's data are fresh.
    #[inline]
    pub fn fresh(&mut self, x: &MonInputs<F>) -> bool {
        let (step, alive_moved) = self.step(x);
        step == SeqStep::Advanced && alive_moved
    }
}

/// The value's bits, through the exact conversion to `f64`: "unchanged"
/// means this, bit for bit.
#[inline(always)]
pub fn bits<F: Float>(x: F) -> u64 {
    Float::bits(x)
}

/// A persistence counter's evidence: up by 2, at most `th`.
#[inline(always)]
pub fn up(c: &mut u16, th: u16) {
    *c = c.saturating_add(2).min(th);
}

/// A persistence counter's health: down by 1, at least 0.
#[inline(always)]
pub fn down(c: &mut u16) {
    *c = c.saturating_sub(1);
}

/// Validates a sample count given as a real number: an integer from 2 to
/// 10000.
pub fn sample_count<F: Float>(key: &'static str, v: F) -> Result<u16, ParamError> {
    crate::params::positive(key, v)?;
    let c = v.to_f64();
    if (2.0..=10000.0).contains(&c) && c == f64::from(c as u16) {
        Ok(c as u16)
    } else {
        Err(ParamError::Range(key, "an integer from 2 to 10000"))
    }
}

/// One sample of a signal's bad-sample counter, leaky like the evidence
/// counters: up 2 (at most `count_th`) on a non-finite reading, down 1 (at
/// least 0) on a finite one; true when it has reached `count_th`, the
/// signal lost. A steady non-finite stream is named in `ceil(count_th /
/// 2)` samples, as a signal lost to a reading the monitor can judge; a
/// signal non-finite on more than one sample in three is named too (one
/// in two included), one in three or fewer never. A sample that tells
/// nothing of the signal (a stale frame, for a CON-lane value) is not
/// passed here: the counter holds.
#[inline(always)]
pub fn bad_count(c: &mut u16, finite: bool, count_th: u16) -> bool {
    if finite {
        down(c);
    } else {
        up(c, count_th);
    }
    *c >= count_th
}

/// The RVDTs' position scale: `theta = RVDT_SCALE (va - vb) / (va + vb)`,
/// rad (the stroke of the transducer's range, ±0.6 rad).
pub const RVDT_SCALE_RAD: f64 = 0.6;

/// An RVDT's position from its secondaries `[va, vb]`, rad, when both are
/// finite and their sum is within `tol` of `v_ex` (an RVDT whose sum is
/// broken has an open winding: its position means nothing); `None`
/// otherwise.
#[inline]
pub fn rvdt_position<F: Float>(v: [F; 2], v_ex: F, tol: F) -> Option<F> {
    let [va, vb] = v;
    let sum = va + vb;
    let within = (sum - v_ex).abs() <= tol;
    if !(va.is_finite() & vb.is_finite() & within) {
        return None;
    }
    Some(F::from_f64(RVDT_SCALE_RAD) * (va - vb) / sum)
}

/// The run of an unchanged reading: `run + 1` (at most `cap`) when `x`
/// equals `prev` bit for bit and `prev` is known, else 0; then `prev = x`.
#[inline]
pub fn track_run<F: Float>(run: &mut u16, prev: &mut Option<F>, x: F, cap: u16) {
    *run = match *prev {
        Some(p) if bits(p) == bits(x) => run.saturating_add(1).min(cap),
        _ => 0,
    };
    *prev = Some(x);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_link_is_fresh_when_both_counters_move() {
        let mut w = LinkWatch::<f64>::default();
        let mut x = MonInputs::ptm(0.0, 0.0, 28.0);
        let mut at = |seq: f64, alive: f64| {
            x.link_seq = seq;
            x.con_alive = alive;
            w.fresh(&x)
        };
        assert!(!at(1.0, 1.0));
        assert!(at(2.0, 2.0));
        assert!(!at(2.0, 3.0), "the link stopped");
        assert!(!at(3.0, 3.0), "the CON lane stopped");
        assert!(at(4.0, 4.0));
        assert!(!at(f64::NAN, 5.0));
        assert!(at(5.0, 6.0));
    }

    #[test]
    fn garbage_counters_are_never_fresh() {
        // Out of range (the watchdog's validity), whatever they do.
        let mut w = LinkWatch::<f64>::default();
        let mut x = MonInputs::ptm(0.0, 0.0, 28.0);
        for j in 0..100 {
            (x.link_seq, x.con_alive) = (f64::from(j), f64::from(j));
            assert_eq!(w.fresh(&x), j > 0);
        }
        for j in 0..20 {
            x.link_seq = -1.0 - f64::from(j);
            x.con_alive = 1e9 + 1000.0 * f64::from(j);
            assert!(!w.fresh(&x));
            (x.link_seq, x.con_alive) = (65536.0 + f64::from(j), f64::from(j));
            assert!(!w.fresh(&x));
        }
        assert!(!counter_is_valid(65536.0_f32) && counter_is_valid(65535.0_f32));
        assert!(!counter_is_valid(-0.5_f64) && !counter_is_valid(f64::INFINITY));
    }

    #[test]
    fn a_frame_is_fresh_only_when_its_counter_steps_ahead() {
        let mut w = LinkWatch::<f32>::default();
        let mut x = MonInputs::ptm(0.0, 0.0, 28.0);
        let mut at = |seq: f32, alive: f32| {
            x.link_seq = seq;
            x.con_alive = alive;
            w.step(&x).0
        };
        assert_eq!(at(65534.0, 1.0), SeqStep::Bad);
        assert_eq!(at(65535.0, 2.0), SeqStep::Advanced);
        assert_eq!(at(0.0, 3.0), SeqStep::Advanced, "the wrap");
        assert_eq!(at(4.0, 4.0), SeqStep::Advanced, "three frames lost");
        assert_eq!(at(9.0, 5.0), SeqStep::Jumped);
        assert_eq!(at(8.0, 6.0), SeqStep::Jumped, "a step back");
        assert_eq!(at(8.0, 7.0), SeqStep::Stalled);
        assert_eq!(at(f32::NAN, 8.0), SeqStep::Bad);
        assert_eq!(at(-3.0, 8.0), SeqStep::Bad);
        assert_eq!(at(14.0, 9.0), SeqStep::Advanced, "two bad samples allow 6");
        assert_eq!(at(15.5, 10.0), SeqStep::Advanced);
        assert_eq!(at(16.0, 11.0), SeqStep::Jumped, "a fraction off the step");
        // A link replaying two frames: fresh one sample in two at most.
        let mut w = LinkWatch::<f64>::default();
        let mut x = MonInputs::ptm(0.0, 0.0, 28.0);
        let mut fresh = 0;
        for j in 0..2000 {
            x.link_seq = f64::from(j % 2);
            x.con_alive = f64::from(j % 2);
            fresh += u32::from(w.fresh(&x));
        }
        assert_eq!(fresh, 1000, "the step back is not");
    }

    #[test]
    fn the_bad_count_is_leaky() {
        let named = |pattern: &[bool], n: usize| {
            let mut c = 0;
            (0..n).position(|k| bad_count(&mut c, pattern[k % pattern.len()], 20))
        };
        assert_eq!(named(&[false], 100), Some(9), "10 samples, as before");
        let four_of_five = [false, false, false, false, true];
        assert!(named(&four_of_five, 1000).is_some());
        assert!(named(&[false, true], 1000).is_some());
        assert_eq!(named(&[false, true, true], 100_000), None);
        let mut c = u16::MAX;
        assert!(bad_count(&mut c, false, 20));
        assert_eq!(c, 20);
    }

    #[test]
    fn a_garbage_link_is_named_lost_and_nothing_else() {
        use crate::lane::{LaneParams, MonLane, MonitorList};
        use crate::{Isolation, StandardLane};
        let lane = StandardLane::<f64>::new(
            &LaneParams::table1(),
            &StandardLane::<f64>::default_params(),
        )
        .unwrap();
        let mut l = MonLane::new(lane);
        // A healthy lane at rest (as the lane's own test), the link live.
        let mut x = MonInputs::ptm(0.0, 0.0, 28.0);
        x.i_abc_a = [0.0; 3];
        x.i_con_abc_a = [0.0; 3];
        x.v_abc_v = [0.0; 3];
        x.i_demand_abc_a = [0.0; 3];
        x.v_demand_abc_v = [0.0; 3];
        x.rvdt1_v = [3.0; 2];
        x.rvdt2_v = [3.0; 2];
        x.resolver_sc = [0.0, 1.0];
        for j in 0..120_u16 {
            x.link_seq = f64::from(j);
            x.con_alive = f64::from(j);
            x.psu_temp_c = 25.0 + 0.1 * f64::from(j % 3);
            x.supply_v = 28.0 + 0.01 * f64::from(j % 3);
            l.step(&x);
        }
        assert!(l.isolation().is_none(), "{:?}", l.isolation());
        // Then garbage: counters out of range and moving, the CON lane's
        // currents and voltage demands NaN.
        for j in 0..20_u16 {
            x.link_seq = -1.0 - f64::from(j);
            x.con_alive = 1e9 + 1000.0 * f64::from(j);
            x.i_con_abc_a = [f64::NAN; 3];
            x.v_demand_abc_v = [f64::NAN; 3];
            x.psu_temp_c = 25.0 + 0.1 * f64::from(j % 3);
            x.supply_v = 28.0 + 0.01 * f64::from(j % 3);
            l.step(&x);
        }
        let want = Isolation {
            link_loss: true,
            ..Isolation::NONE
        };
        assert_eq!(l.isolation(), want);
    }

    #[test]
    fn helpers() {
        assert_eq!(crate::persist::count_threshold("k", 10.0_f64), Ok(10));
        assert!(crate::persist::count_threshold("k", 0.5_f64).is_err());
        assert!(
            crate::persist::count_threshold("k", 2.0_f64).is_err(),
            "one sample would trip it"
        );
        assert_eq!(crate::persist::count_threshold("k", 3.0_f64), Ok(3));
        assert!(sample_count("k", 1.0_f64).is_err());
        assert_eq!(sample_count("k", 25.0_f32), Ok(25));
        let p = rvdt_position([4.0_f64, 2.0], 6.0, 0.1).unwrap();
        assert!((p - 0.2).abs() < 1e-12);
        assert!(rvdt_position([0.0_f64, 2.0], 6.0, 0.1).is_none());
        assert!(rvdt_position([f64::NAN, 2.0], 6.0, 0.1).is_none());
        let (mut run, mut prev) = (0, None);
        for (x, want) in [(1.0_f64, 0), (1.0, 1), (1.0, 2), (2.0, 0), (2.0, 1)] {
            track_run(&mut run, &mut prev, x, 100);
            assert_eq!(run, want);
        }
        let mut c = 9;
        up(&mut c, 10);
        assert_eq!(c, 10);
        down(&mut c);
        assert_eq!(c, 9);
    }
}
