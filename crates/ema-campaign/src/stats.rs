//! The statistics of a campaign: exact binomial confidence bounds
//! (Clopper-Pearson) for detection and false-alarm probabilities, and
//! latency percentiles.
//!
//! Clopper-Pearson inverts the binomial test exactly, through the
//! regularised incomplete beta function `I_x(a, b)` (statrs): the lower
//! bound of `x` successes in `n` is the `alpha/2` quantile of
//! `Beta(x, n - x + 1)`, the upper the `1 - alpha/2` quantile of
//! `Beta(x + 1, n - x)`. The quantile is found by bisection on
//! `I_x`, which is monotone: 200 halvings of `[0, 1]` reach the last bit.
//! Its coverage is at least the confidence asked for, whatever `n`: a
//! certification figure must not be optimistic.

use statrs::function::beta::beta_reg;

/// The `q` quantile of `Beta(a, b)` (`a, b > 0`, `0 < q < 1`).
fn beta_quantile(a: f64, b: f64, q: f64) -> f64 {
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if beta_reg(a, b, mid) < q {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The two-sided Clopper-Pearson interval of a probability seen `x` times
/// in `n` trials, at `confidence` (0.95 for 95 %): `(lower, upper)`.
/// `(0, 1)` for `n = 0` (nothing is known).
pub fn clopper_pearson(x: u64, n: u64, confidence: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let x = x.min(n);
    let alpha = 1.0 - confidence;
    let (xf, nf) = (x as f64, n as f64);
    let lower = if x == 0 {
        0.0
    } else {
        beta_quantile(xf, nf - xf + 1.0, alpha / 2.0)
    };
    let upper = if x == n {
        1.0
    } else {
        beta_quantile(xf + 1.0, nf - xf, 1.0 - alpha / 2.0)
    };
    (lower, upper)
}

/// The one-sided Clopper-Pearson upper bound of a probability seen `x`
/// times in `n` trials, at `confidence`: the false-alarm rate that the
/// runs rule out with that confidence. 1 for `n = 0`.
pub fn clopper_pearson_upper(x: u64, n: u64, confidence: f64) -> f64 {
    if n == 0 || x >= n {
        return 1.0;
    }
    let (xf, nf) = (x as f64, n as f64);
    beta_quantile(xf + 1.0, nf - xf, confidence)
}

/// The `p` percentile (0..=100) of `values` by the nearest-rank rule: the
/// smallest value with at least `p` % of the values at or below it (so
/// every percentile is one of the values, and the 100th is the largest).
/// `None` for no values. `values` need not be sorted; NaNs are left out.
pub fn percentile(values: &[f64], p: f64) -> Option<f64> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let rank = ((p / 100.0) * n as f64).ceil() as usize;
    Some(v[rank.clamp(1, n) - 1])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn clopper_pearson_matches_its_closed_forms() {
        // x = 0: upper = 1 - (alpha/2)^(1/n); one-sided: 1 - alpha^(1/n).
        for n in [1_u64, 3, 10, 100, 1000, 100_000] {
            let (lo, hi) = clopper_pearson(0, n, 0.95);
            assert_eq!(lo, 0.0);
            let want = 1.0 - 0.025_f64.powf(1.0 / n as f64);
            assert!(close(hi, want, 1e-12), "n {n}: {hi} vs {want}");
            let up = clopper_pearson_upper(0, n, 0.95);
            let want = 1.0 - 0.05_f64.powf(1.0 / n as f64);
            assert!(close(up, want, 1e-12), "n {n}: {up} vs {want}");
            // x = n: lower = (alpha/2)^(1/n).
            let (lo, hi) = clopper_pearson(n, n, 0.95);
            assert_eq!(hi, 1.0);
            assert!(close(lo, 0.025_f64.powf(1.0 / n as f64), 1e-12));
        }
        // The rule of three: 0 of 1000 bounds the rate below 0.3 %.
        assert!(close(
            clopper_pearson_upper(0, 1000, 0.95),
            3.0 / 1000.0,
            1e-4
        ));
    }

    #[test]
    fn clopper_pearson_matches_published_values() {
        // The bounds by their definition, the binomial tails at alpha / 2
        // (sums of C(n, k) p^k (1 - p)^(n - k), solved by bisection
        // outside this code); 5 of 10 is the textbook [0.1871, 0.8129].
        let (lo, hi) = clopper_pearson(5, 10, 0.95);
        assert!(close(lo, 0.187_086_03, 1e-7) && close(hi, 0.812_913_97, 1e-7));
        let (lo, hi) = clopper_pearson(1, 20, 0.95);
        assert!(close(lo, 0.001_265_09, 1e-7) && close(hi, 0.248_732_76, 1e-7));
        let (lo, hi) = clopper_pearson(95, 100, 0.95);
        assert!(close(lo, 0.887_165_09, 1e-7) && close(hi, 0.983_568_12, 1e-7));
        // Symmetry: x of n mirrors n - x of n.
        let (a, b) = clopper_pearson(3, 17, 0.9);
        let (c, d) = clopper_pearson(14, 17, 0.9);
        assert!(close(a, 1.0 - d, 1e-12) && close(b, 1.0 - c, 1e-12));
        assert_eq!(clopper_pearson(0, 0, 0.95), (0.0, 1.0));
    }

    #[test]
    fn percentiles_are_nearest_rank() {
        let v = [0.3, 0.1, 0.2, 0.5, 0.4];
        assert_eq!(percentile(&v, 50.0), Some(0.3));
        assert_eq!(percentile(&v, 90.0), Some(0.5));
        assert_eq!(percentile(&v, 100.0), Some(0.5));
        assert_eq!(percentile(&v, 0.0), Some(0.1));
        assert_eq!(percentile(&v, 20.0), Some(0.1));
        assert_eq!(percentile(&v, 21.0), Some(0.2));
        assert_eq!(percentile(&[], 50.0), None);
        assert_eq!(percentile(&[f64::NAN, 1.0], 50.0), Some(1.0));
        let many: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&many, 99.0), Some(99.0));
    }
}
