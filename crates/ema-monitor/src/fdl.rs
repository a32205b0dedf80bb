//! Fault detection logic (FDL): Figure 3 of the paper.

use crate::params::positive;
use crate::{Float, ParamError};

/// The least counter threshold `lat` [`Fdl::new`] takes: 3 (a counter
/// that goes up 2 per exceedance then needs two of them).
const LAT_MIN: u16 = 3;

/// The largest counter threshold `lat` [`Fdl::new`] takes: 1000.
const LAT_MAX: u16 = 1000;

/// The fault detection logic of Figure 3, identical for both PTMs: a
/// fault-state counter driven by the normalised residual of eq. (1), and a
/// latched fault flag.
///
/// Note 8: `u > u_th` (strictly) adds 2 to the counter, otherwise a
/// non-zero counter loses 1; the counter is kept within `[0, lat]`; the flag
/// rises when the counter reaches `lat` (`>=`) and stays raised until an
/// explicit reset, because detection engages the fail-safe mode. So the
/// flag needs at least `ceil(lat / 2)` exceedances (20 samples at
/// `lat = 40`).
///
/// Note 9: a residual that is not finite counts as an exceedance, so a NaN
/// can never hide a fault (`NaN > u_th` is false).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fdl<F> {
    u_th: F,
    lat: u16,
}

/// State of the FDL: the counter and the latched flag.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FdlState {
    count: u16,
    flag: bool,
}

impl FdlState {
    /// The fault-state counter `count_PTM`, in `[0, lat]`.
    #[must_use]
    pub fn count(&self) -> u16 {
        self.count
    }

    /// The latched fault flag `flag_PTM`.
    #[must_use]
    pub fn flag(&self) -> bool {
        self.flag
    }

    /// The state of a raised flag: the counter at `lat`, the flag latched
    /// (what a monitor's [`crate::Monitor::latch`] sets).
    #[must_use]
    pub fn latched(lat: u16) -> Self {
        Self {
            count: lat,
            flag: true,
        }
    }
}

impl<F: Float> Fdl<F> {
    /// Builds the FDL, refusing a non-finite or non-positive `u_th`, a
    /// `u_th` of 1 or more, and a `lat` outside 3 to 1000.
    ///
    /// The counter goes up 2 per exceedance, so a `lat` of 1 or 2 would
    /// flag on one sample (a single noise spike, or one bad sample, would
    /// engage the fail-safe mode); beyond 1000 (500 exceedances, 2 s at
    /// 4 ms; Table 1's is 40) detection comes too late to matter.
    ///
    /// `u = 1` is an error of a whole end stroke `theta_sat`, half the
    /// travel: with the prediction held within `±theta_sat`, a threshold
    /// there is exceeded only by a feedback beyond the stroke, so a jam
    /// would never be flagged (a threshold in per cent or mrad given as a
    /// fraction, most likely).
    pub fn new(u_th: F, lat: u16) -> Result<Self, ParamError> {
        positive("u_th", u_th)?;
        if u_th >= F::from_f64(1.0) {
            return Err(ParamError::TooLarge("u_th"));
        }
        if !(LAT_MIN..=LAT_MAX).contains(&lat) {
            return Err(ParamError::Range("lat", "an integer from 3 to 1000"));
        }
        Ok(Self { u_th, lat })
    }

    /// The FDL from constants known to be valid (Table 1).
    pub(crate) const fn new_unchecked(u_th: F, lat: u16) -> Self {
        Self { u_th, lat }
    }

    /// The normalised-error threshold `u_th`.
    #[must_use]
    pub fn u_th(&self) -> F {
        self.u_th
    }

    /// The counter threshold `lat_PTM` at which the flag rises.
    #[must_use]
    pub fn lat(&self) -> u16 {
        self.lat
    }

    /// One FDL update with the residual `u` of eq. (1) (Figure 3, notes 8
    /// and 9); returns whether this sample was an exceedance.
    #[inline(always)]
    pub fn update(&self, state: &mut FdlState, u: F) -> bool {
        let exceeded = u > self.u_th || !u.is_finite();
        let count = if exceeded {
            state.count.saturating_add(2)
        } else {
            state.count.saturating_sub(1)
        };
        state.count = if count > self.lat { self.lat } else { count };
        state.flag |= state.count >= self.lat;
        exceeded
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(fdl: &Fdl<f64>, us: &[f64]) -> ([u16; 16], [bool; 16]) {
        let mut s = FdlState::default();
        let mut counts = [0; 16];
        let mut flags = [false; 16];
        for (k, &u) in us.iter().enumerate() {
            fdl.update(&mut s, u);
            counts[k] = s.count();
            flags[k] = s.flag();
        }
        (counts, flags)
    }

    #[test]
    fn counter_up_two_down_one_floor_zero() {
        let fdl = Fdl::new(0.5, 10).unwrap();
        let us = [0.0, 0.6, 0.6, 0.1, 0.5, 0.2, 0.2, 0.2, 0.7, 0.0];
        let (c, f) = run(&fdl, &us);
        // 0.5 is not above 0.5: the comparison is strict.
        assert_eq!(&c[..10], &[0, 2, 4, 3, 2, 1, 0, 0, 2, 1]);
        assert!(f.iter().all(|&x| !x));
    }

    #[test]
    fn flag_rises_at_lat_and_latches() {
        let fdl = Fdl::new(0.5, 5).unwrap();
        let us = [1.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let (c, f) = run(&fdl, &us);
        // 2, 4, 3, 5 (= lat, capped from 5): flag; then the counter falls
        // and the flag stays.
        assert_eq!(&c[..10], &[2, 4, 3, 5, 4, 3, 2, 1, 0, 0]);
        assert_eq!(
            &f[..10],
            &[
                false, false, false, true, true, true, true, true, true, true
            ]
        );
    }

    #[test]
    fn counter_is_capped_at_lat() {
        let fdl = Fdl::new(0.5, 5).unwrap();
        let (c, f) = run(&fdl, &[1.0, 1.0, 1.0, 1.0, 0.0]);
        assert_eq!(&c[..5], &[2, 4, 5, 5, 4]);
        assert_eq!(&f[..5], &[false, false, true, true, true]);
        // lat = 3, the least: two exceedances, never one.
        let fdl = Fdl::new(0.5, 3).unwrap();
        let (c, f) = run(&fdl, &[1.0, 1.0]);
        assert_eq!((c[0], f[0]), (2, false));
        assert_eq!((c[1], f[1]), (3, true));
        // lat = 1000, the largest: capped there.
        let fdl = Fdl::new(0.5, 1000).unwrap();
        let mut s = FdlState {
            count: 999,
            flag: false,
        };
        fdl.update(&mut s, 1.0);
        assert_eq!((s.count(), s.flag()), (1000, true));
    }

    #[test]
    fn non_finite_residual_is_an_exceedance() {
        let fdl = Fdl::new(0.5, 40).unwrap();
        let (c, _) = run(&fdl, &[f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0]);
        assert_eq!(&c[..4], &[2, 4, 6, 5]);
    }

    #[test]
    fn validation() {
        assert_eq!(
            Fdl::new(f64::NAN, 40).unwrap_err(),
            ParamError::NonFinite("u_th")
        );
        assert_eq!(
            Fdl::new(0.0_f32, 40).unwrap_err(),
            ParamError::NonPositive("u_th")
        );
        assert_eq!(
            Fdl::new(-1.0, 40).unwrap_err(),
            ParamError::NonPositive("u_th")
        );
        assert_eq!(Fdl::new(1.0, 40).unwrap_err(), ParamError::TooLarge("u_th"));
        assert_eq!(
            Fdl::new(4.0_f32, 40).unwrap_err(),
            ParamError::TooLarge("u_th")
        );
        assert!(Fdl::new(0.999, 40).is_ok());
        // One sample must never flag, and a flag must come in time.
        for lat in [0, 1, 2, 1001, u16::MAX] {
            let e = Fdl::new(0.004, lat).unwrap_err();
            assert_eq!(e, ParamError::Range("lat", "an integer from 3 to 1000"));
            assert_eq!(e.field(), "lat");
        }
        assert!(Fdl::new(0.004, 3).is_ok() && Fdl::new(0.004, 1000).is_ok());
        let fdl = Fdl::new(0.004_f64, 40).unwrap();
        assert_eq!((fdl.u_th(), fdl.lat()), (0.004, 40));
    }
}
