//! The manoeuvre generator: a random command for each run of a campaign,
//! so that a monitor is not tuned to one command.
//!
//! A manoeuvre is a pilot input of ramps and holds through the trainer
//! profile's command filter ([`ema_io::profile::TrainerDesign`]: the same
//! flight-control law's shaping), drawn from a seed, of the trainer
//! profile's length ([`MANOEUVRE_S`]). After a hold at trim it chains
//! segments of three kinds until the end:
//!
//! - a **pull-up or push-down** (half the segments): a ramp to a level of
//!   either sign up to the trainer's largest (0.15 rad, 29 % of the
//!   stroke), held 0.5 to 2 s, then back to trim;
//! - a **frequency sweep** (a quarter): 4 to 10 ramps of alternating sign
//!   and 0.02 to 0.08 rad, each shorter than the one before (from 0.4-0.8 s
//!   down to a fifth of it), then back to trim;
//! - a **small hold** (a quarter): a step of up to 0.02 rad, held 0.3 to
//!   1.5 s.
//!
//! A ramp is never faster than the trainer's fastest input (7.5 rad/s,
//! its 0.15 rad return to trim in 20 ms), and the filter bounds the
//! demand's rate and acceleration as it does the trainer's. Each segment's
//! start is a manoeuvre start of the profile.

use ema_io::profile::{PilotMove, TRAINER, TrainerDesign};
use ema_sim::CommandProfile;
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

/// The length of a generated manoeuvre, s: the trainer profile's.
pub const MANOEUVRE_S: f64 = 31.2;

/// The largest level of a pull-up or push-down, rad (the trainer's).
pub const LEVEL_MAX_RAD: f64 = 0.15;

/// The fastest ramp of the pilot input, rad/s (the trainer's).
pub const RAMP_RATE_MAX_RAD_S: f64 = 7.5;

/// The ChaCha stream of the manoeuvre draws (apart from the sensors'
/// noise streams, numbered from 0).
pub const STREAM: u64 = 1 << 40;

/// A uniform draw in `[lo, hi)`.
pub(crate) fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
    lo + (hi - lo) * u
}

/// The pilot input of the manoeuvre of `seed`: its moves, and each
/// segment's start, s.
pub fn pilot_input(seed: u64) -> (Vec<PilotMove>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(STREAM);
    let mut moves = Vec::new();
    let mut starts = Vec::new();
    let mut t = uniform(&mut rng, 0.5, 1.5);
    let mut level = 0.0_f64;
    let mut ramp_to = |moves: &mut Vec<PilotMove>, t: f64, to: f64, longest: f64| -> f64 {
        let shortest = ((to - level).abs() / RAMP_RATE_MAX_RAD_S).max(0.02);
        let ramp = longest.max(shortest);
        moves.push(PilotMove {
            at_s: t,
            ramp_s: ramp,
            level_rad: to,
        });
        level = to;
        ramp
    };
    while t < MANOEUVRE_S - 1.0 {
        starts.push(t);
        let kind = uniform(&mut rng, 0.0, 1.0);
        if kind < 0.5 {
            let sign = if uniform(&mut rng, 0.0, 1.0) < 0.5 {
                -1.0
            } else {
                1.0
            };
            let to = sign * uniform(&mut rng, 0.03, LEVEL_MAX_RAD);
            let longest = uniform(&mut rng, 0.02, 0.5);
            t += ramp_to(&mut moves, t, to, longest);
            t += uniform(&mut rng, 0.5, 2.0);
            let longest = uniform(&mut rng, 0.02, 0.5);
            t += ramp_to(&mut moves, t, 0.0, longest);
            t += uniform(&mut rng, 0.3, 1.5);
        } else if kind < 0.75 {
            let n = 4 + (uniform(&mut rng, 0.0, 7.0) as usize).min(6);
            let amplitude = uniform(&mut rng, 0.02, 0.08);
            let first = uniform(&mut rng, 0.4, 0.8);
            let ratio = 0.2_f64.powf(1.0 / (n - 1) as f64);
            for k in 0..n {
                let to = if k % 2 == 0 { amplitude } else { -amplitude };
                let half = first * ratio.powi(k as i32);
                t += ramp_to(&mut moves, t, to, half);
            }
            t += ramp_to(&mut moves, t, 0.0, 0.1);
            t += uniform(&mut rng, 0.3, 1.5);
        } else {
            let to = uniform(&mut rng, -0.02, 0.02);
            t += ramp_to(&mut moves, t, to, 0.1);
            t += uniform(&mut rng, 0.3, 1.5);
        }
    }
    (moves, starts)
}

/// The pilot input of `moves` at `t_s`: the moves follow one another (each
/// starts once the ramp before it has ended), so the input is the last
/// started move's ramp from the level before it, found by bisection
/// (the trainer's [`TrainerDesign::pilot_input_rad`] blends every move in
/// turn, which a long manoeuvre makes slow).
fn input_at(moves: &[PilotMove], t_s: f64) -> f64 {
    let k = moves.partition_point(|m| m.at_s < t_s);
    if k == 0 {
        return 0.0;
    }
    let m = &moves[k - 1];
    let before = if k >= 2 { moves[k - 2].level_rad } else { 0.0 };
    let w = ((t_s - m.at_s) / m.ramp_s).min(1.0);
    before + w * (m.level_rad - before)
}

/// The manoeuvre of `seed` as a command profile of [`MANOEUVRE_S`].
pub fn generate(seed: u64) -> CommandProfile {
    let (moves, starts) = pilot_input(seed);
    // Two RK4 sub-steps a sample: the trainer's ten resolve its ramp
    // corners finely; two keep a generated profile within 1e-6 rad of ten
    // (a twentieth of an RVDT count) at a fifth of the cost.
    let design = TrainerDesign {
        manoeuvre_starts_s: &[0.0],
        manoeuvre_length_s: MANOEUVRE_S,
        moves: &moves,
        substeps: 2,
        ..TRAINER
    };
    let mut profile = design.build_with(|t| input_at(&moves, t)).profile;
    profile.manoeuvre_starts_s = starts;
    profile
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seed_fixes_the_manoeuvre_and_seeds_differ() {
        let a = generate(7);
        assert_eq!(a, generate(7));
        assert_ne!(a.theta_demand_rad, generate(8).theta_demand_rad);
        assert!((a.duration_s() - MANOEUVRE_S).abs() < 1e-9);
    }

    #[test]
    fn the_fast_input_is_the_blended_one() {
        for seed in 0..10 {
            let (moves, _) = pilot_input(seed);
            let design = TrainerDesign {
                manoeuvre_starts_s: &[0.0],
                manoeuvre_length_s: MANOEUVRE_S,
                moves: &moves,
                ..TRAINER
            };
            for k in 0..31_200 {
                let t = k as f64 * 1e-3 + 3e-4;
                let (a, b) = (input_at(&moves, t), design.pilot_input_rad(t));
                assert!((a - b).abs() < 1e-12, "seed {seed}, t {t}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn two_filter_substeps_are_enough() {
        for seed in 0..5 {
            let (moves, _) = pilot_input(seed);
            let fine = TrainerDesign {
                manoeuvre_starts_s: &[0.0],
                manoeuvre_length_s: MANOEUVRE_S,
                moves: &moves,
                ..TRAINER
            }
            .build_with(|t| input_at(&moves, t));
            let coarse = generate(seed);
            let worst = fine
                .profile
                .theta_demand_rad
                .iter()
                .zip(&coarse.theta_demand_rad)
                .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(worst < 1e-6, "seed {seed}: {worst} rad");
        }
    }

    #[test]
    fn manoeuvres_stay_within_the_trainer_envelope() {
        let trainer = ema_io::profile::TRAINER.build();
        let peak = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let t_speed = peak(&trainer.speed_rad_s);
        for seed in 0..40 {
            let (moves, starts) = pilot_input(seed);
            assert!(starts.len() >= 4, "seed {seed}: {} segments", starts.len());
            let mut level = 0.0_f64;
            for m in &moves {
                assert!(m.level_rad.abs() <= LEVEL_MAX_RAD);
                assert!((m.level_rad - level).abs() / m.ramp_s <= RAMP_RATE_MAX_RAD_S + 1e-9);
                level = m.level_rad;
            }
            let k = TrainerDesign {
                manoeuvre_starts_s: &[0.0],
                manoeuvre_length_s: MANOEUVRE_S,
                moves: &moves,
                ..TRAINER
            }
            .build();
            let theta = peak(&k.profile.theta_demand_rad);
            assert!(theta <= 1.1 * LEVEL_MAX_RAD, "seed {seed}: {theta}");
            // The filter holds the demand's speed to what the trainer's
            // own fastest inputs give (a sweep's reversals add a little).
            let speed = peak(&k.speed_rad_s);
            assert!(speed <= 1.5 * t_speed, "seed {seed}: {speed} vs {t_speed}");
        }
    }
}
