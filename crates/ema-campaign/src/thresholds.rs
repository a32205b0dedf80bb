//! Thresholds replayed offline: a run's residuals do not depend on `u_th`
//! (both predictors are open loop on the feedback once initialised), so
//! the fault detection logic (Figure 3) can be rerun on a recorded residual
//! series at any threshold, and the paper's tuning rule, "the smallest
//! `u_th` without a false alarm", applied exactly.

use ema_monitor::{Fdl, FdlState};
use ema_sim::{
    CommandProfile, Fault, FaultKind, FaultSchedule, SimConfig, SimError, SimResult, simulate,
};

use ema_io::profile::TRAINER;

/// The jams of the rule's other half ("every jam caught within 100 ms"):
/// 0.1 s into each move of the trainer's first manoeuvre, where the demand
/// is moving (a jam at rest shows only when the demand next moves), s.
pub fn jam_instants_s() -> Vec<f64> {
    TRAINER.moves.iter().map(|mv| mv.at_s + 0.1).collect()
}

/// One jam run: `profile` from its start to `after_s` past a jam of the
/// output at `t_jam_s`.
pub fn jam_run(
    cfg: &SimConfig,
    profile: &CommandProfile,
    t_jam_s: f64,
    after_s: f64,
) -> Result<SimResult, SimError> {
    let faults: FaultSchedule = [Fault {
        time_s: t_jam_s,
        kind: FaultKind::Jam,
    }]
    .into_iter()
    .collect();
    simulate(cfg, profile, &faults, t_jam_s + after_s, &mut |_| {})
}

/// The fault detection logic's state after each sample of the residual
/// series `u`, with threshold `u_th` and counter limit `lat`; `None` for a
/// threshold the monitors refuse (not finite and positive, or `lat = 0`).
/// A non-finite residual counts as an exceedance, as in the monitors.
fn fdl_states(u: &[f64], u_th: f64, lat: u16) -> Option<impl Iterator<Item = FdlState> + '_> {
    let fdl = Fdl::new(u_th, lat).ok()?;
    let mut state = FdlState::default();
    Some(u.iter().map(move |&x| {
        fdl.update(&mut state, x);
        state
    }))
}

/// The index of the sample at which the fault detection logic with
/// threshold `u_th` and counter limit `lat` raises its flag on the residual
/// series `u` (`None`: it never does, or the threshold is refused).
pub fn first_flag(u: &[f64], u_th: f64, lat: u16) -> Option<usize> {
    fdl_states(u, u_th, lat)?.position(|s| s.flag())
}

/// The counter and flag series of the fault detection logic with threshold
/// `u_th` and counter limit `lat` on the residual series `u`: what the
/// monitors would have recorded at that threshold. `None` for a threshold
/// the monitors refuse.
pub fn replay(u: &[f64], u_th: f64, lat: u16) -> Option<(Vec<u32>, Vec<bool>)> {
    Some(
        fdl_states(u, u_th, lat)?
            .map(|s| (u32::from(s.count()), s.flag()))
            .unzip(),
    )
}

/// The smallest threshold at which the fault detection logic stays quiet
/// on `u` (no flag over the whole series): the paper's tuning rule on one
/// run. The flag can only change where `u_th` crosses a value of `u` (an
/// exceedance is `u > u_th`), so the answer is one of the series' values,
/// found by bisection (a higher threshold never flags earlier). `None` when
/// no valid threshold (below 1, [`Fdl::new`]) is quiet: the non-finite
/// samples alone raise the flag, or the residual stays at a whole stroke.
/// An all-zero series gives `None` as well: `u_th` must be positive, and
/// any positive value is quiet.
pub fn smallest_quiet_threshold(u: &[f64], lat: u16) -> Option<f64> {
    let mut candidates: Vec<f64> = u
        .iter()
        .copied()
        .filter(|x| x.is_finite() && *x > 0.0 && *x < 1.0)
        .collect();
    candidates.sort_by(f64::total_cmp);
    candidates.dedup();
    let top = *candidates.last()?;
    if first_flag(u, top, lat).is_some() {
        return None;
    }
    // The first candidate that is quiet: every one above it is quiet too.
    let quiet = candidates.partition_point(|&c| first_flag(u, c, lat).is_some());
    candidates.get(quiet).copied()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replays_the_monitors_counter() {
        // 20 exceedances in a row reach lat = 40 at the 20th.
        let u = vec![0.01; 30];
        assert_eq!(first_flag(&u, 0.004, 40), Some(19));
        // Alternating above and below: +2 -1 per pair, 40 after 38 pairs.
        let u: Vec<f64> = (0..200)
            .map(|k| if k % 2 == 0 { 0.01 } else { 0.0 })
            .collect();
        assert_eq!(first_flag(&u, 0.004, 40), Some(76));
        // Equal to the threshold is not an exceedance.
        assert_eq!(first_flag(&[0.004; 50], 0.004, 40), None);
        // A non-finite residual counts.
        assert_eq!(first_flag(&[f64::NAN; 25], 0.004, 40), Some(19));
        // A refused threshold flags nothing.
        assert_eq!(first_flag(&[1.0; 25], -1.0, 40), None);
        assert_eq!(first_flag(&[1.0; 25], 0.004, 0), None);
    }

    #[test]
    fn replay_agrees_with_first_flag_and_latches() {
        let u: Vec<f64> = (0..300)
            .map(|k| if k % 3 == 0 { 0.0 } else { 0.01 })
            .collect();
        let (counts, flags) = replay(&u, 0.004, 40).unwrap();
        let first = flags.iter().position(|&f| f);
        assert_eq!(first, first_flag(&u, 0.004, 40));
        let k = first.unwrap();
        assert_eq!(counts[k], 40);
        assert!(flags[k..].iter().all(|&f| f), "latched");
        assert!(replay(&u, 0.0, 40).is_none());
    }

    #[test]
    fn finds_the_smallest_quiet_threshold() {
        // A burst of 25 samples at 0.003 and a long tail at 0.001: below
        // 0.003 the burst alone reaches lat, at 0.003 nothing exceeds.
        let mut u = vec![0.001; 500];
        u[100..125].fill(0.003);
        let th = smallest_quiet_threshold(&u, 40).unwrap();
        assert_eq!(th, 0.003);
        assert!(first_flag(&u, th, 40).is_none());
        assert!(first_flag(&u, th * (1.0 - 1e-12), 40).is_some());
        // A burst too short to reach lat leaves the tail's level: 0.001 is
        // quiet (nothing exceeds), the burst alone cannot flag, so the
        // smallest quiet value is 0.001.
        let mut u = vec![0.001; 500];
        u[100..110].fill(0.003);
        assert_eq!(smallest_quiet_threshold(&u, 40), Some(0.001));
        // Non-finite samples that alone reach lat: nothing is quiet.
        assert_eq!(smallest_quiet_threshold(&[f64::NAN; 25], 40), None);
    }

    #[test]
    fn the_answer_is_the_boundary_for_random_series() {
        let mut x: u64 = 0x2545_f491_4f6c_dd1d;
        for _ in 0..50 {
            let u: Vec<f64> = (0..400)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    (x >> 11) as f64 / (1u64 << 53) as f64 * 0.004
                })
                .collect();
            let th = smallest_quiet_threshold(&u, 40).unwrap();
            assert!(first_flag(&u, th, 40).is_none());
            // The next smaller value of the series flags.
            let below = u
                .iter()
                .copied()
                .filter(|&v| v < th)
                .fold(f64::NEG_INFINITY, f64::max);
            if below > 0.0 {
                assert!(first_flag(&u, below, 40).is_some());
            }
        }
    }
}
