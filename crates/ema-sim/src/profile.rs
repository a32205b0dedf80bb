//! The position-demand profile the simulation loop plays.

use serde::{Deserialize, Serialize};

/// A position demand as a time series, linearly interpolated, with the
/// start times of its manoeuvres (latencies are measured from them, as the
/// paper's Table 2 does).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CommandProfile {
    /// Sample times, s, strictly increasing, first one 0.
    pub time_s: Vec<f64>,
    /// Position demand at each sample time, rad.
    pub theta_demand_rad: Vec<f64>,
    /// Start times of the manoeuvres, s, increasing.
    pub manoeuvre_starts_s: Vec<f64>,
}

impl CommandProfile {
    /// Length of the profile, s (its last sample time).
    pub fn duration_s(&self) -> f64 {
        self.time_s.last().copied().unwrap_or(0.0)
    }

    /// The demand at time `t_s`, linearly interpolated; held at the first
    /// and last values outside the profile.
    pub fn sample(&self, t_s: f64) -> f64 {
        let (t, y) = (&self.time_s, &self.theta_demand_rad);
        match t.len() {
            0 => 0.0,
            1 => y[0],
            n => {
                if t_s <= t[0] {
                    return y[0];
                }
                if t_s >= t[n - 1] {
                    return y[n - 1];
                }
                let k = t.partition_point(|&tk| tk <= t_s); // 1..n-1
                let (t0, t1) = (t[k - 1], t[k]);
                let w = (t_s - t0) / (t1 - t0);
                y[k - 1] + w * (y[k] - y[k - 1])
            }
        }
    }

    /// The start of the first manoeuvre that begins at or after `t_s`.
    pub fn manoeuvre_start_at_or_after(&self, t_s: f64) -> Option<f64> {
        self.manoeuvre_starts_s.iter().copied().find(|&s| s >= t_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_holds() {
        let p = CommandProfile {
            time_s: vec![0.0, 1.0, 2.0],
            theta_demand_rad: vec![0.0, 1.0, -1.0],
            manoeuvre_starts_s: vec![0.0, 1.0],
        };
        assert_eq!(p.sample(-1.0), 0.0);
        assert_eq!(p.sample(0.5), 0.5);
        assert_eq!(p.sample(1.5), 0.0);
        assert_eq!(p.sample(3.0), -1.0);
        assert_eq!(p.manoeuvre_start_at_or_after(0.5), Some(1.0));
        assert_eq!(p.manoeuvre_start_at_or_after(1.5), None);
    }
}
