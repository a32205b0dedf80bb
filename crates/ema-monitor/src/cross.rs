//! What the isolating monitors of the paper's items 3-5 share: the
//! freshness of the cross-lane link's data, the persistence counters, the
//! validation of their counter threshold, bit-for-bit comparison, an
//! RVDT's position from its secondaries, and the run of non-finite
//! readings that names a signal lost (items 3-9).

use crate::lane::MonInputs;
use crate::{Float, ParamError};

/// Whether the link's data are fresh: the link's frame counter
/// ([`MonInputs::link_seq`]) and the CON lane's alive counter
/// ([`MonInputs::con_alive`]) have both changed since the previous sample.
///
/// A lost link stops the first, a hung CON lane the second; either way the
/// frame's data hold their last value, and a cross-lane monitor that read
/// them would take a frozen CON-lane sensor for a stuck one. A non-finite
/// counter (a replay without the link's columns) is stale too. The first
/// sample, with nothing to compare, is stale.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LinkWatch<F> {
    seq: F,
    alive: F,
    seen: bool,
}

impl<F: Float> LinkWatch<F> {
    /// Takes this sample's counters; true when the link's data are fresh.
    #[inline]
    pub fn fresh(&mut self, x: &MonInputs<F>) -> bool {
        let finite = x.link_seq.is_finite() & x.con_alive.is_finite();
        let fresh = finite
            && self.seen
            && bits(x.link_seq) != bits(self.seq)
            && bits(x.con_alive) != bits(self.alive);
        if finite {
            self.seq = x.link_seq;
            self.alive = x.con_alive;
            self.seen = true;
        }
        fresh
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

/// Validates a counter threshold given as a real number: an integer from 1
/// to 1000 (the key names it in the error).
pub fn count_threshold<F: Float>(key: &'static str, v: F) -> Result<u16, ParamError> {
    crate::params::positive(key, v)?;
    let c = v.to_f64();
    if c <= 1000.0 && c == f64::from(c as u16) {
        Ok(c as u16)
    } else {
        Err(ParamError::Range(key, "an integer from 1 to 1000"))
    }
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

/// The consecutive non-finite samples of one signal that name it lost:
/// as many as a counter at 0 needs samples of evidence to reach
/// `count_th` (up 2 each), `ceil(count_th / 2)`, so a signal lost to
/// non-finite readings is named no later than one lost to a reading the
/// monitor can judge.
#[inline(always)]
pub const fn bad_run_limit(count_th: u16) -> u16 {
    count_th.div_ceil(2)
}

/// One sample of a run of non-finite readings: the run grows by 1
/// (saturating at `limit`) on a non-finite one and restarts at 0 on a
/// finite one; true when it has reached `limit`. A sample that tells
/// nothing of the signal (a stale frame) is not passed here: the run
/// holds.
#[inline(always)]
pub fn track_bad(run: &mut u16, finite: bool, limit: u16) -> bool {
    *run = if finite {
        0
    } else {
        run.saturating_add(1).min(limit)
    };
    *run >= limit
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
    fn helpers() {
        assert_eq!(count_threshold("k", 10.0_f64), Ok(10));
        assert!(count_threshold("k", 0.5_f64).is_err());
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
        assert_eq!(
            [1, 2, 10, 11, 50, 1000].map(bad_run_limit),
            [1, 1, 5, 6, 25, 500]
        );
        let mut r = 0;
        let got: [bool; 7] =
            [false, false, true, false, false, false, false].map(|f| track_bad(&mut r, f, 3));
        assert_eq!(got, [false, false, false, false, false, true, true]);
        assert_eq!(r, 3);
        let mut c = 9;
        up(&mut c, 10);
        assert_eq!(c, 10);
        down(&mut c);
        assert_eq!(c, 9);
    }
}
