//! The PWM carrier and the edges of the three H-bridges.
//!
//! Symmetric triangle carrier `c(t)`, from -1 at the period start up to +1
//! at mid-period and back to -1 at its end. Unipolar (3-level) modulation of
//! each full bridge: leg A is high while `d > c(t)`, leg B while
//! `-d > c(t)`. The coil sees `+V_bus` (A high, B low), `-V_bus` (A low,
//! B high) or 0 (both high or both low: freewheel). The compare instants
//! follow in closed form, so the edges need no search:
//!
//! - leg A high on `[0, t_a)` and `(T - t_a, T]`, `t_a = T (1 + d) / 4`;
//! - leg B high on `[0, t_b)` and `(T - t_b, T]`, `t_b = T (1 - d) / 4`;
//!
//! so the coil is driven for `|t_a - t_b| * 2 = |d| T` per period, centred
//! at `T / 4` and `3 T / 4` (the output ripple is at twice the PWM rate),
//! and the period starts and ends in freewheel: the CON lane's samples at
//! the period start fall in the middle of a freewheel interval, where the
//! current equals its period average.
//!
//! Dead time (optional): after each leg commutation, both switches of the
//! leg are off for `t_d`; the leg then follows its conducting body diode (a
//! current leaving leg A through the coil returns via the low diode of A,
//! so A sits low; it enters leg B through B's high diode, so B sits high).
//! When both legs of a bridge are in dead time the bridge is `Off` (all four
//! switches open). The current sign is taken at the start of each interval.
//! A dead-time window that would run past the period end is cut there.

use ema_plant::Bridge;

/// Maximum number of instants in one period: per bridge 4 edges and 4
/// dead-time ends, plus the period end.
pub(crate) const MAX_EVENTS: usize = 3 * 8 + 1;

/// The compare instants of one bridge for duty `d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BridgeTiming {
    /// Leg A high before this and after `T - t_a`, s.
    pub t_a: f64,
    /// Leg B high before this and after `T - t_b`, s.
    pub t_b: f64,
}

impl BridgeTiming {
    /// A bridge that does not switch: both legs low all period (the coil
    /// shorted through the low-side switches, no edge).
    pub const STILL: Self = Self { t_a: 0.0, t_b: 0.0 };

    /// Timing of duty `d` (clamped to [-1, 1]; NaN acts as 0) in a period `t_pwm`.
    pub fn new(d: f64, t_pwm: f64) -> Self {
        let d = if d.is_nan() { 0.0 } else { d.clamp(-1.0, 1.0) };
        Self {
            t_a: 0.25 * t_pwm * (1.0 + d),
            t_b: 0.25 * t_pwm * (1.0 - d),
        }
    }
}

/// A leg switches only if its compare instant is strictly inside the half
/// period (at 0 or `T / 2` the two edges merge and the leg does not move).
#[inline]
fn leg_switches(t_x: f64, t_pwm: f64) -> bool {
    t_x > 0.0 && t_x < 0.5 * t_pwm
}

/// Nominal state of a leg (high?) at time `t` in the period.
#[inline]
fn leg_high(t: f64, t_x: f64, t_pwm: f64) -> bool {
    t < t_x || t > t_pwm - t_x
}

/// Whether a leg is in dead time at `t`.
#[inline]
fn leg_dead(t: f64, t_x: f64, t_pwm: f64, t_dead: f64) -> bool {
    if t_dead <= 0.0 || !leg_switches(t_x, t_pwm) {
        return false;
    }
    let e2 = t_pwm - t_x;
    (t >= t_x && t < t_x + t_dead) || (t >= e2 && t < e2 + t_dead)
}

/// The bridge state at time `t` of the period (take `t` inside an interval
/// between instants, e.g. its midpoint); `i_a` is the coil current, used
/// only during dead time.
pub(crate) fn bridge_state(
    timing: &BridgeTiming,
    t: f64,
    t_pwm: f64,
    t_dead: f64,
    i_a: f64,
) -> Bridge {
    let dead_a = leg_dead(t, timing.t_a, t_pwm, t_dead);
    let dead_b = leg_dead(t, timing.t_b, t_pwm, t_dead);
    if dead_a && dead_b {
        return Bridge::Off;
    }
    if (dead_a || dead_b) && i_a == 0.0 {
        return Bridge::Off;
    }
    let a = if dead_a {
        i_a < 0.0
    } else {
        leg_high(t, timing.t_a, t_pwm)
    };
    let b = if dead_b {
        i_a > 0.0
    } else {
        leg_high(t, timing.t_b, t_pwm)
    };
    match (a, b) {
        (true, false) => Bridge::Positive,
        (false, true) => Bridge::Negative,
        _ => Bridge::Freewheel,
    }
}

/// One instant of a period: the integration of the plant stops there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Event {
    /// Time from the period start, s.
    pub t: f64,
    /// Phase whose leg commutes at `t` (a switching-loss edge), or `None`
    /// for an instant that only ends a dead-time window or the period.
    pub edge_phase: Option<usize>,
}

/// The instants of one period, sorted by time, in a fixed array.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Events {
    /// The instants; only the first `len` are valid.
    pub ev: [Event; MAX_EVENTS],
    /// Number of valid instants.
    pub len: usize,
}

impl Events {
    /// All leg edges (and dead-time ends) of the three bridges, then the
    /// period end, sorted by time (insertion sort: at most 25 items).
    pub fn new(timings: &[BridgeTiming; 3], t_pwm: f64, t_dead: f64) -> Self {
        let blank = Event {
            t: t_pwm,
            edge_phase: None,
        };
        let mut ev = [blank; MAX_EVENTS];
        let mut len = 0;
        let mut push = |t: f64, edge_phase: Option<usize>| {
            ev[len] = Event { t, edge_phase };
            len += 1;
        };
        for (k, tm) in timings.iter().enumerate() {
            for t_x in [tm.t_a, tm.t_b] {
                if leg_switches(t_x, t_pwm) {
                    for e in [t_x, t_pwm - t_x] {
                        push(e, Some(k));
                        if t_dead > 0.0 && e + t_dead < t_pwm {
                            push(e + t_dead, None);
                        }
                    }
                }
            }
        }
        push(t_pwm, None);
        // Insertion sort, stable: equal times keep their order.
        for i in 1..len {
            let mut j = i;
            while j > 0 && ev[j - 1].t > ev[j].t {
                ev.swap(j - 1, j);
                j -= 1;
            }
        }
        Self { ev, len }
    }

    /// The valid instants.
    pub fn as_slice(&self) -> &[Event] {
        &self.ev[..self.len]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn mean_voltage(d: f64, t_pwm: f64) -> (f64, usize) {
        let tm = BridgeTiming::new(d, t_pwm);
        let ev = Events::new(&[tm; 3], t_pwm, 0.0);
        let mut t0 = 0.0;
        let mut v = 0.0;
        for e in ev.as_slice() {
            if e.t > t0 {
                let s = bridge_state(&tm, 0.5 * (t0 + e.t), t_pwm, 0.0, 0.0);
                let u = match s {
                    Bridge::Positive => 1.0,
                    Bridge::Negative => -1.0,
                    _ => 0.0,
                };
                v += u * (e.t - t0);
            }
            t0 = e.t;
        }
        let edges = ev
            .as_slice()
            .iter()
            .filter(|e| e.edge_phase == Some(0))
            .count();
        (v / t_pwm, edges)
    }

    proptest! {
        #[test]
        fn period_average_is_the_duty(d in -1.0..1.0f64) {
            let (v, edges) = mean_voltage(d, 50e-6);
            prop_assert!((v - d).abs() < 1e-12);
            // Four leg commutations per period, except at the extremes.
            if d.abs() < 1.0 {
                prop_assert_eq!(edges, 4);
            }
        }

        #[test]
        fn events_sorted_and_bounded(d0 in -1.0..1.0f64, d1 in -1.0..1.0f64, d2 in -1.0..1.0f64, td in 0.0..2e-6f64) {
            let t = 50e-6;
            let tms = [d0, d1, d2].map(|d| BridgeTiming::new(d, t));
            let ev = Events::new(&tms, t, td);
            let s = ev.as_slice();
            prop_assert!(s.windows(2).all(|w| w[0].t <= w[1].t));
            prop_assert!(s.iter().all(|e| e.t > 0.0 && e.t <= t));
            prop_assert_eq!(s.last().map(|e| e.t), Some(t));
        }
    }

    #[test]
    fn period_starts_and_ends_in_freewheel() {
        let t = 50e-6;
        for d in [-0.9, -0.3, 0.0, 0.4, 0.95] {
            let tm = BridgeTiming::new(d, t);
            assert_eq!(bridge_state(&tm, 1e-9, t, 0.0, 0.0), Bridge::Freewheel);
            assert_eq!(bridge_state(&tm, t - 1e-9, t, 0.0, 0.0), Bridge::Freewheel);
            assert_eq!(bridge_state(&tm, 0.5 * t, t, 0.0, 0.0), Bridge::Freewheel);
        }
        let tm = BridgeTiming::new(0.5, t);
        assert_eq!(bridge_state(&tm, 0.25 * t, t, 0.0, 0.0), Bridge::Positive);
        let tm = BridgeTiming::new(-0.5, t);
        assert_eq!(bridge_state(&tm, 0.75 * t, t, 0.0, 0.0), Bridge::Negative);
    }

    #[test]
    fn dead_time_follows_the_diodes() {
        let t = 50e-6;
        let td = 1e-6;
        let tm = BridgeTiming::new(0.2, t); // t_a = 15 us, t_b = 10 us
        // Leg B commutes (high -> low) at 10 us: during its dead time, with
        // positive current B's high diode conducts: B high, A high: freewheel.
        assert_eq!(bridge_state(&tm, 10.5e-6, t, td, 1.0), Bridge::Freewheel);
        // With negative current B's low diode conducts: A high, B low: +V.
        assert_eq!(bridge_state(&tm, 10.5e-6, t, td, -1.0), Bridge::Positive);
        // d = 0: both legs commute together: all four switches off.
        let tm = BridgeTiming::new(0.0, t);
        assert_eq!(bridge_state(&tm, 12.8e-6, t, td, 1.0), Bridge::Off);
    }
}
