//! Discrete PI regulator with anti-windup by the realisable reference.
//!
//! `u = k_p e + x + u_ff`; the caller limits `u` to `u_sat` (a scalar clamp
//! or a vector limit over several axes) and then commits the integrator
//! with `x <- x + k_i T_s (e + (u_sat - u) / k_p)`: the integrator
//! integrates the error of the reference the limited output could have
//! met. While the output is not limited the correction is zero (plain
//! forward-Euler integration); while it is, the integrator settles at the
//! limited output minus the feed-forward (at the rate `k_i / k_p`) instead
//! of winding up, so the output leaves the limit as soon as the error asks
//! it to. (Tracking the limit in one sample, `x <- u_sat - k_p e`, drives
//! the integrator far negative on a large step, which then takes a long
//! time to unwind: rejected for that reason.)

/// Gains of one PI regulator (validated by the owner of the parameters).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PiGains {
    /// Proportional gain, output unit per error unit.
    pub k_p: f64,
    /// Integral gain, output unit per (error unit x s).
    pub k_i: f64,
}

impl PiGains {
    /// The unlimited output `k_p e + x + u_ff` for error `e`, integrator
    /// state `x` and feed-forward `u_ff`.
    #[inline]
    pub fn output(&self, e: f64, x: f64, u_ff: f64) -> f64 {
        self.k_p * e + x + u_ff
    }

    /// The integrator update after limiting:
    /// `x + k_i T_s (e + (u_sat - u) / k_p)`. With `k_i = 0` the regulator
    /// is proportional and the integrator stays as it is.
    #[inline]
    pub fn commit(&self, x: f64, e: f64, dt_s: f64, u: f64, u_sat: f64) -> f64 {
        if self.k_i == 0.0 || self.k_p <= 0.0 {
            x
        } else {
            x + self.k_i * dt_s * (e + (u_sat - u) / self.k_p)
        }
    }

    /// One step of a scalar-limited PI: returns the limited output and
    /// updates the integrator `x` in place.
    #[inline]
    pub fn step_clamped(&self, x: &mut f64, e: f64, u_ff: f64, dt_s: f64, u_max: f64) -> f64 {
        let u = self.output(e, *x, u_ff);
        let u_sat = limit(u, u_max);
        *x = self.commit(*x, e, dt_s, u, u_sat);
        u_sat
    }
}

/// `x` limited to `[-max, max]`; never panics (a NaN `x` passes through,
/// a NaN or negative `max` acts as 0).
#[inline]
pub fn limit(x: f64, max: f64) -> f64 {
    let m = if max > 0.0 { max } else { 0.0 };
    if x > m {
        m
    } else if x < -m {
        -m
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_when_unlimited() {
        let g = PiGains {
            k_p: 2.0,
            k_i: 10.0,
        };
        let mut x = 0.0;
        let mut u = 0.0;
        for _ in 0..100 {
            u = g.step_clamped(&mut x, 1.0, 0.0, 1e-3, 100.0);
        }
        // x = 100 * 10 * 1e-3 * 1 = 1.0 after the 100 commits; the last
        // output used x before its commit.
        assert!((x - 1.0).abs() < 1e-12);
        assert!((u - (2.0 + 0.99)).abs() < 1e-12);
    }

    #[test]
    fn anti_windup_leaves_the_limit_at_once() {
        let g = PiGains {
            k_p: 1.0,
            k_i: 1000.0,
        };
        let mut x = 0.0;
        // A long saturation: error 5, limit 1.
        for _ in 0..10_000 {
            let u = g.step_clamped(&mut x, 5.0, 0.0, 1e-3, 1.0);
            assert!(u <= 1.0);
        }
        // The integrator is held near u_max - k_p e, not wound up.
        assert!(x.abs() < 10.0, "integrator wound up to {x}");
        // The error reverses: the output must drop below the limit on the
        // first or second sample, not after unwinding a huge integral.
        let u1 = g.step_clamped(&mut x, -0.5, 0.0, 1e-3, 1.0);
        assert!(u1 < 1.0, "stuck at the limit: {u1}");
        let _ = g.step_clamped(&mut x, -0.5, 0.0, 1e-3, 1.0);
        let u3 = g.step_clamped(&mut x, -0.5, 0.0, 1e-3, 1.0);
        assert!(u3 < 0.0, "slow to unwind: {u3}");
    }

    #[test]
    fn limit_is_respected_with_feed_forward() {
        let g = PiGains {
            k_p: 3.0,
            k_i: 50.0,
        };
        let mut x = 0.0;
        for k in 0..1000 {
            let e = ((k as f64) * 0.1).sin() * 10.0;
            let u = g.step_clamped(&mut x, e, 4.0, 1e-3, 2.5);
            assert!(u.abs() <= 2.5);
        }
    }
}
