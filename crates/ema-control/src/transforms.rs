//! Clarke and Park transforms (amplitude-invariant), with the zero-sequence
//! component kept: the three coils are electrically isolated, each on its own
//! H-bridge, so `i_a + i_b + i_c` is free and must be controlled.
//!
//! Angle convention (shared with the plant): the electrical angle
//! `theta_e = pole_pairs * theta_m`; the d axis is aligned with the magnet
//! flux of phase a at `theta_e = 0`, i.e. the permanent-magnet flux linkage
//! of coil k is `lambda * cos(theta_e - k 2 pi / 3)` and its back-EMF is
//! `e_k = -omega_e * lambda * sin(theta_e - k 2 pi / 3)`. In this frame the
//! back-EMF is `e_d = 0`, `e_q = omega_e * lambda`, and the torque is
//! `1.5 * pole_pairs * lambda * i_q`.

/// `sqrt(3) / 2`.
const SQRT3_2: f64 = 0.866_025_403_784_438_6;
/// `1 / sqrt(3)`.
const INV_SQRT3: f64 = 0.577_350_269_189_625_8;

/// Stationary-frame components: `[alpha, beta, zero]`.
pub type AlphaBeta0 = [f64; 3];
/// Rotor-frame components: `[d, q, zero]`.
pub type Dq0 = [f64; 3];

/// Clarke transform, amplitude-invariant: a balanced set of amplitude `X`
/// maps to an `(alpha, beta)` vector of magnitude `X`; the zero sequence is
/// the mean of the three phases.
#[inline]
pub fn clarke(x_abc: [f64; 3]) -> AlphaBeta0 {
    let [a, b, c] = x_abc;
    const THIRD: f64 = 1.0 / 3.0;
    [
        (2.0 * a - b - c) * THIRD,
        (b - c) * INV_SQRT3,
        (a + b + c) * THIRD,
    ]
}

/// Inverse of [`clarke`].
#[inline]
pub fn inverse_clarke(x_ab0: AlphaBeta0) -> [f64; 3] {
    let [al, be, z] = x_ab0;
    [
        al + z,
        -0.5 * al + SQRT3_2 * be + z,
        -0.5 * al - SQRT3_2 * be + z,
    ]
}

/// Park rotation by the electrical angle whose cosine and sine are given:
/// `d = alpha cos + beta sin`, `q = -alpha sin + beta cos`; the zero
/// sequence passes through.
#[inline]
pub fn park(x_ab0: AlphaBeta0, cos_theta_e: f64, sin_theta_e: f64) -> Dq0 {
    let [al, be, z] = x_ab0;
    [
        al * cos_theta_e + be * sin_theta_e,
        -al * sin_theta_e + be * cos_theta_e,
        z,
    ]
}

/// Inverse of [`park`].
#[inline]
pub fn inverse_park(x_dq0: Dq0, cos_theta_e: f64, sin_theta_e: f64) -> AlphaBeta0 {
    let [d, q, z] = x_dq0;
    [
        d * cos_theta_e - q * sin_theta_e,
        d * sin_theta_e + q * cos_theta_e,
        z,
    ]
}

/// Phase quantities to the rotor frame at electrical angle `theta_e_rad`.
#[inline]
pub fn abc_to_dq0(x_abc: [f64; 3], theta_e_rad: f64) -> Dq0 {
    let (s, c) = ema_num::sin_cos(theta_e_rad);
    park(clarke(x_abc), c, s)
}

/// Rotor-frame quantities to the phases at electrical angle `theta_e_rad`.
#[inline]
pub fn dq0_to_abc(x_dq0: Dq0, theta_e_rad: f64) -> [f64; 3] {
    let (s, c) = ema_num::sin_cos(theta_e_rad);
    inverse_clarke(inverse_park(x_dq0, c, s))
}

/// Wraps an angle into `(-pi, pi]`.
#[inline]
pub fn wrap_pi(angle_rad: f64) -> f64 {
    use core::f64::consts::{PI, TAU};
    // `a % TAU` is `a` itself below one turn (the usual case: the difference
    // of two wrapped readings): skip the library's fmod.
    let mut a = if angle_rad.abs() < TAU {
        angle_rad
    } else {
        angle_rad % TAU
    };
    if a > PI {
        a -= TAU;
    } else if a <= -PI {
        a += TAU;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::TAU;
    use proptest::prelude::*;

    #[test]
    fn balanced_set_maps_to_constant_dq() {
        // i_k = I cos(theta_e - k 2pi/3 + phi): d = I cos(phi), q = I sin(phi).
        let (amp, phi) = (1.7, 0.3);
        for n in 0..50 {
            let th = n as f64 * 0.37;
            let abc = [0.0, 1.0, 2.0].map(|k: f64| amp * (th - k * TAU / 3.0 + phi).cos());
            let dq0 = abc_to_dq0(abc, th);
            assert!((dq0[0] - amp * phi.cos()).abs() < 1e-12);
            assert!((dq0[1] - amp * phi.sin()).abs() < 1e-12);
            assert!(dq0[2].abs() < 1e-12);
        }
    }

    #[test]
    fn back_emf_convention_is_pure_q() {
        // e_k = -omega_e lambda sin(theta_e - k 2pi/3) => e_d = 0, e_q = omega_e lambda.
        let (omega_e, lambda) = (300.0, 0.08);
        let th = 1.234;
        let e = [0.0, 1.0, 2.0].map(|k: f64| -omega_e * lambda * (th - k * TAU / 3.0).sin());
        let dq0 = abc_to_dq0(e, th);
        assert!(dq0[0].abs() < 1e-9);
        assert!((dq0[1] - omega_e * lambda).abs() < 1e-9);
    }

    #[test]
    fn wrap_pi_range() {
        assert!((wrap_pi(3.0 * TAU + 0.5) - 0.5).abs() < 1e-12);
        assert!((wrap_pi(-0.5 - TAU) + 0.5).abs() < 1e-12);
        assert!(wrap_pi(core::f64::consts::PI) > 0.0);
    }

    proptest! {
        #[test]
        fn round_trip(a in -10.0..10.0f64, b in -10.0..10.0f64, c in -10.0..10.0f64, th in -50.0..50.0f64) {
            let back = dq0_to_abc(abc_to_dq0([a, b, c], th), th);
            for (x, y) in back.iter().zip([a, b, c]) {
                prop_assert!((x - y).abs() < 1e-12);
            }
            let ab0 = clarke([a, b, c]);
            let (s, co) = th.sin_cos();
            let back_ab0 = inverse_park(park(ab0, co, s), co, s);
            for (x, y) in back_ab0.iter().zip(ab0) {
                prop_assert!((x - y).abs() < 1e-12);
            }
        }

        #[test]
        fn park_preserves_magnitude(al in -10.0..10.0f64, be in -10.0..10.0f64, th in -50.0..50.0f64) {
            let (s, co) = th.sin_cos();
            let dq = park([al, be, 0.0], co, s);
            prop_assert!(((dq[0].hypot(dq[1])) - al.hypot(be)).abs() < 1e-12);
        }
    }
}
