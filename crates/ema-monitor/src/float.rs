//! The scalar type of the monitors: `f32` (the MON lane's single-precision
//! FPU) or `f64` (simulation and log analysis).

use core::fmt::Debug;
use core::ops::{Add, Div, Mul, Neg, Sub};

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// A floating-point scalar the monitors can run on: `f32` or `f64`, nothing
/// else (the trait is sealed).
///
/// It exists so one implementation of the equations serves both the MON
/// lane's single-precision FPU and the double-precision simulation, with no
/// external crate and no `libm`: the monitors need only `+ - * /`,
/// comparisons and a finiteness test.
pub trait Float:
    Copy
    + Default
    + PartialOrd
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + sealed::Sealed
{
    /// 0.
    const ZERO: Self;
    /// A quiet NaN, reported as the residual of a bad sample.
    const NAN: Self;
    /// +infinity: the cap of a limit that has none.
    const INFINITY: Self;

    /// Converts from `f64`, rounding to nearest (and overflowing to ±inf)
    /// for `f32`.
    fn from_f64(x: f64) -> Self;

    /// Converts to `f64` exactly.
    fn to_f64(self) -> f64;

    /// Neither NaN nor infinite.
    fn is_finite(self) -> bool;

    /// Its bit pattern, widened: equal exactly for bit-identical values
    /// (what the stuck-signal and frame-counter checks compare), with no
    /// conversion of the value.
    fn bits(self) -> u64;

    /// A small whole number, exactly (no conversion call on the target).
    fn from_u16(n: u16) -> Self;

    /// Absolute value, by a sign test (`-0.0` stays `-0.0`, which compares
    /// equal to zero).
    #[inline(always)]
    fn abs(self) -> Self {
        if self < Self::ZERO { -self } else { self }
    }

    /// Symmetric saturation `clamp(self, -limit, +limit)` for `limit >= 0`.
    ///
    /// Unlike `f64::clamp` it cannot panic; a NaN `self` stays NaN (the
    /// monitors never feed it one: bad samples are screened first).
    #[inline(always)]
    fn clamp_sym(self, limit: Self) -> Self {
        // An if-else chain, which compiles to predicted branches on x86-64.
        // Measured faster than branch-free min/max, even on erratic inputs:
        // speculation takes the clamp off the predictors' loop-carried
        // dependency chain.
        if self > limit {
            limit
        } else if self < -limit {
            -limit
        } else {
            self
        }
    }

    /// `min(self, limit)`, by one comparison: `self` unless `limit` is
    /// below it, so a NaN `self` stays NaN and `x.at_most(INFINITY)` is
    /// `x`, bit for bit, for every `x`.
    #[inline(always)]
    fn at_most(self, limit: Self) -> Self {
        if limit < self { limit } else { self }
    }

    /// `atan2(self, x)`, rad, in `[-pi, pi]`, of `self = y`: no `libm`, no
    /// call. The ratio of the smaller to the larger magnitude, `a` in
    /// `[0, 1]`, is reduced to `|t| <= tan(pi/8)` (`atan a = pi/4 +
    /// atan((a - 1)/(a + 1))` above it), where the odd Taylor series to
    /// `t^15` errs by less than `t^17 / 17` < 2e-8 rad; the octant and the
    /// quadrant follow by symmetry. `atan2(0, 0)` is 0; a NaN argument
    /// gives NaN or an arbitrary angle, never a panic (the monitors screen
    /// non-finite samples first).
    #[inline]
    fn atan2(self, x: Self) -> Self {
        let f = Self::from_f64;
        let (ax, ay) = (x.abs(), self.abs());
        let (num, den, swap) = if ay > ax {
            (ax, ay, true)
        } else {
            (ay, ax, false)
        };
        // Both zero (or a NaN): no angle.
        let some = den > Self::ZERO;
        if !some {
            return Self::ZERO;
        }
        let a = num / den;
        let (t, base) = if a > f(core::f64::consts::SQRT_2 - 1.0) {
            ((a - f(1.0)) / (a + f(1.0)), f(core::f64::consts::FRAC_PI_4))
        } else {
            (a, Self::ZERO)
        };
        let t2 = t * t;
        let mut p = f(-1.0 / 15.0);
        for c in [
            1.0 / 13.0,
            -1.0 / 11.0,
            1.0 / 9.0,
            -1.0 / 7.0,
            1.0 / 5.0,
            -1.0 / 3.0,
            1.0,
        ] {
            p = p * t2 + f(c);
        }
        let r = base + t * p;
        let r = if swap {
            f(core::f64::consts::FRAC_PI_2) - r
        } else {
            r
        };
        let r = if x < Self::ZERO {
            f(core::f64::consts::PI) - r
        } else {
            r
        };
        if self < Self::ZERO { -r } else { r }
    }

    /// `max(self, 0)`; NaN maps to 0.
    #[inline(always)]
    fn max_zero(self) -> Self {
        if self > Self::ZERO { self } else { Self::ZERO }
    }
}

impl Float for f32 {
    const ZERO: Self = 0.0;
    const NAN: Self = f32::NAN;
    const INFINITY: Self = f32::INFINITY;

    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x as f32
    }

    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }

    #[inline(always)]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }

    #[inline(always)]
    fn bits(self) -> u64 {
        u64::from(self.to_bits())
    }

    #[inline(always)]
    fn from_u16(n: u16) -> Self {
        f32::from(n)
    }
}

impl Float for f64 {
    const ZERO: Self = 0.0;
    const NAN: Self = f64::NAN;
    const INFINITY: Self = f64::INFINITY;

    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x
    }

    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }

    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }

    #[inline(always)]
    fn bits(self) -> u64 {
        self.to_bits()
    }

    #[inline(always)]
    fn from_u16(n: u16) -> Self {
        f64::from(n)
    }
}

#[cfg(test)]
mod tests {
    use super::Float;

    #[test]
    fn clamp_sym_saturates_both_sides() {
        assert_eq!(Float::clamp_sym(2.0_f64, 1.0), 1.0);
        assert_eq!(Float::clamp_sym(-2.0_f64, 1.0), -1.0);
        assert_eq!(Float::clamp_sym(0.5_f64, 1.0), 0.5);
        assert_eq!(Float::clamp_sym(f64::INFINITY, 1.0), 1.0);
        assert_eq!(Float::clamp_sym(f64::NEG_INFINITY, 1.0), -1.0);
        assert_eq!(Float::clamp_sym(0.5_f32, 0.0), 0.0);
        assert!(Float::clamp_sym(f64::NAN, 1.0).is_nan());
    }

    #[test]
    fn atan2_within_2e_8_rad_everywhere() {
        let mut worst = 0.0_f64;
        for k in 0..100_000 {
            let phi = -core::f64::consts::PI + k as f64 * core::f64::consts::TAU / 100_000.0;
            for r in [1.0, 1e-3, 7.5] {
                let (y, x) = (r * phi.sin(), r * phi.cos());
                let e = (Float::atan2(y, x) - y.atan2(x)).abs();
                worst = worst.max(e);
            }
        }
        assert!(worst < 2e-8, "{worst}");
        assert_eq!(Float::atan2(0.0_f64, 0.0), 0.0);
        assert_eq!(Float::atan2(0.0_f64, -1.0), core::f64::consts::PI);
        assert!((Float::atan2(-1.0_f32, 0.0) + core::f32::consts::FRAC_PI_2).abs() < 1e-6);
        let _ = Float::atan2(f64::NAN, 1.0);
    }

    #[test]
    fn abs_and_max_zero() {
        assert_eq!(Float::abs(-3.0_f32), 3.0);
        assert_eq!(Float::abs(3.0_f64), 3.0);
        assert_eq!(Float::max_zero(-1.0_f64), 0.0);
        assert_eq!(Float::max_zero(f64::NAN), 0.0);
        assert_eq!(Float::max_zero(2.0_f32), 2.0);
        assert_eq!(Float::at_most(2.0_f64, 1.0), 1.0);
        assert_eq!(Float::at_most(-2.0_f32, 1.0), -2.0);
        assert!(Float::at_most(f64::NAN, 1.0).is_nan());
        for x in [0.0_f64, -0.0, 1.5, f64::MAX, f64::INFINITY, -f64::INFINITY] {
            assert_eq!(Float::at_most(x, f64::INFINITY).to_bits(), x.to_bits());
        }
    }
}
