//! Deterministic elementary functions for the simulation's hot loops,
//! shared by the CON lane (`ema-control`) and the plant (`ema-plant`).
//!
//! - [`sin_cos`]: `sin` and `cos` of one angle in one call, without the
//!   library's two separate calls: Cody-Waite reduction by pi/2 and the
//!   minimax kernels of the FreeBSD/musl libm (error below one ulp on
//!   [-pi/4, pi/4]).
//! - [`round`] and [`floor`]: the library's exact results, inline (on the
//!   baseline x86-64 target, without SSE4.1 `roundsd`, the library versions
//!   are function calls, and the sensors use them at every PWM period).
//!
//! Why a crate of its own: the system libm is not one function. glibc picks
//! its `sin`/`cos` at load time by the CPU's features (an FMA and a non-FMA
//! build), and other platforms ship other code, so a controller calling
//! `f64::sin_cos` could differ in the last bit from one machine to the next,
//! and a closed loop amplifies a last bit into a different run. These are
//! pure Rust and inline: the same bits on every platform, and no library
//! call per PWM period on either side of the loop. The CON lane and the plant
//! use the same kernels, but neither depends on the other.
//!
//! Beside them, [`Num`]: how every crate of the project prints a number in
//! a message.

// The kernel coefficients are quoted as the reference libm prints them.
#![allow(clippy::excessive_precision)]

/// A number for a message: as Rust prints it (the shortest digits that
/// read back to the same value), but in exponent form where that would
/// run to dozens of zeros (`1e-300`, not 300 digits; `2.5e20`, not 21).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || !a.is_finite() || (1e-5..1e16).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

/// `2 / pi`.
const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
/// First 33 bits of pi/2: `n * PIO2_1` is exact for |n| < 2^20.
const PIO2_1: f64 = 1.570_796_326_734_125_6;
/// `pi/2 - PIO2_1`.
const PIO2_1T: f64 = 6.077_100_506_506_192_2e-11;

const S1: f64 = -1.666_666_666_666_663_2e-1;
const S2: f64 = 8.333_333_333_322_49e-3;
const S3: f64 = -1.984_126_982_985_795e-4;
const S4: f64 = 2.755_731_370_707_006_8e-6;
const S5: f64 = -2.505_076_025_340_686_3e-8;
const S6: f64 = 1.589_690_995_211_55e-10;

const C1: f64 = 4.166_666_666_666_660_2e-2;
const C2: f64 = -1.388_888_888_887_411e-3;
const C3: f64 = 2.480_158_728_947_673e-5;
const C4: f64 = -2.755_731_435_139_066_3e-7;
const C5: f64 = 2.087_572_321_298_175e-9;
const C6: f64 = -1.135_964_755_778_819_5e-11;

/// `1.5 * 2^52`: adding and subtracting it rounds any |y| < 2^51 to the
/// nearest integer (ties to even) in the default rounding mode.
const TOINT: f64 = 6_755_399_441_055_744.0;

/// `(sin x, cos x)`. For |x| beyond 1.6e6 rad (where the two-part reduction
/// loses accuracy) it falls back to the library.
///
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() >= 1.6e6 {
        return x.sin_cos();
    }
    // Nearest quadrant (ties to even: either neighbour of a tie is exact
    // enough for the kernels, which hold to one ulp slightly beyond pi/4).
    let n = (x * INV_PIO2 + TOINT) - TOINT;
    let r = (x - n * PIO2_1) - n * PIO2_1T;
    let z = r * r;
    let s = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    let c = 1.0 - 0.5 * z + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    match (n as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `2^51`: below it, adding and subtracting [`TOINT`] rounds exactly.
const TWO_51: f64 = 2_251_799_813_685_248.0;

/// `x.round()` (half away from zero, sign of zero kept), bit for bit,
/// without a library call and without a data-dependent branch (the
/// fraction of a quantised reading is random: a branch on it would be
/// mispredicted half the time).
#[inline]
pub fn round(x: f64) -> f64 {
    // One compare, false for NaN as well.
    let in_range = x.abs() < TWO_51;
    if !in_range {
        return x.round(); // integers, infinities, NaN (never in the loop)
    }
    let r = (x + TOINT) - TOINT; // nearest, ties to even
    let d = x - r; // exact, in [-0.5, 0.5]
    // A tie rounded toward zero goes away from zero instead (rare: a branch).
    let r = if d.abs() == 0.5 && (d > 0.0) == (x > 0.0) {
        r + 2.0 * d
    } else {
        r
    };
    r.copysign(x)
}

/// `x.floor()`, bit for bit, without a library call and without a
/// data-dependent branch.
#[inline]
pub fn floor(x: f64) -> f64 {
    // One compare, false for NaN as well.
    let in_range = x.abs() < TWO_51;
    if !in_range {
        return x.floor();
    }
    let r = (x + TOINT) - TOINT;
    let r = r - f64::from(u8::from(r > x));
    r.copysign(x)
}

#[cfg(test)]
mod tests {
    use super::{Num, floor, round, sin_cos};

    #[test]
    fn numbers_in_messages_stay_short() {
        let n = |x: f64| Num(x).to_string();
        assert_eq!(n(0.004), "0.004");
        assert_eq!(n(31.2), "31.2");
        assert_eq!(n(-28.0), "-28");
        assert_eq!(n(0.0), "0");
        assert_eq!(n(f64::NAN), "NaN");
        assert_eq!(n(1e-300), "1e-300");
        assert_eq!(n(-2.5e20), "-2.5e20");
        assert_eq!(n(1.5e7), "15000000");
        // What is printed reads back to the same value.
        for x in [1e-300, 0.1 + 0.2, 1.0 / 3.0, 6.02e23] {
            assert_eq!(n(x).parse::<f64>().unwrap(), x);
        }
    }

    #[test]
    fn round_and_floor_match_the_library_bit_for_bit() {
        let mut xs = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            -2.5,
            0.499_999_999_999_999_94,
            -0.499_999_999_999_999_94,
            4_503_599_627_370_495.5,
            -4_503_599_627_370_495.5,
            4_503_599_627_370_496.0,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
        ];
        let mut x = -3000.0;
        while x < 3000.0 {
            xs.push(x);
            x += 0.012_345_6;
        }
        let mut u: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..100_000 {
            u ^= u << 13;
            u ^= u >> 7;
            u ^= u << 17;
            xs.push(f64::from_bits(u));
        }
        for x in xs {
            if x.is_nan() {
                assert!(round(x).is_nan() && floor(x).is_nan());
                continue;
            }
            assert_eq!(round(x).to_bits(), x.round().to_bits(), "round {x:e}");
            assert_eq!(floor(x).to_bits(), x.floor().to_bits(), "floor {x:e}");
        }
    }

    /// The kernel's bits, pinned: the same on every platform by
    /// construction (plain IEEE arithmetic, no fused multiply-add, no
    /// library call), so a change here is a change of the kernel, and it
    /// changes every simulated run. Two of these differ from a correctly
    /// rounded result by one ulp (-1.2 and 2.9), and the sine of 2 pi is
    /// 1e-22 off in absolute terms: within the kernel's stated error.
    #[test]
    fn bits_are_pinned() {
        let golden: [(f64, u64, u64); 6] = [
            (0.3, 0x3fd2_e9cd_95ba_ba33, 0x3fee_921d_d42f_09ba),
            (-1.2, 0xbfed_d343_a21a_55c5, 0x3fd7_30de_943b_79d4),
            (2.9, 0x3fce_9fb8_d648_30e2, 0xbfef_1216_dba3_40c9),
            (100.0, 0xbfe0_3425_b78c_4db8, 0x3feb_981d_bf66_5fdf),
            (-1234.5678, 0xbfb3_fa00_084e_e3dd, 0xbfef_e705_3dc3_1387),
            (
                core::f64::consts::TAU,
                0xbcb1_a626_3310_0000,
                0x3ff0_0000_0000_0000,
            ),
        ];
        for (x, s, c) in golden {
            let (sx, cx) = sin_cos(x);
            assert_eq!((sx.to_bits(), cx.to_bits()), (s, c), "sin_cos({x})");
        }
    }

    #[test]
    fn matches_the_library() {
        let mut worst: f64 = 0.0;
        let mut x = -2000.0;
        while x < 2000.0 {
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
            x += 0.012_345_6;
        }
        assert!(worst < 5e-16, "{worst:e}");
        assert_eq!(sin_cos(1e7), 1e7_f64.sin_cos());
        assert!(sin_cos(f64::NAN).0.is_nan());
    }
}
