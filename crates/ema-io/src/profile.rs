//! Position-demand profiles: the synthetic trainer profile and user profiles
//! read from CSV.
//!
//! The paper stimulates its actuator with a recorded elevator command of a
//! light jet trainer in severe pull-up/push-down manoeuvres (not public). The
//! [`trainer`] profile synthesises a command of the same character (paper,
//! Figure 5): a pilot input made of held levels joined by ramps, shaped by
//! the flight-control law's command filter (a second-order low-pass), sampled
//! at the CON-lane position-loop rate. Every number that defines it is in
//! [`TRAINER`], so it can be tuned in one place.

use crate::fsio::{LineIndexed, LineTooLong, csv_error_line};
use std::path::{Path, PathBuf};

use ema_sim::CommandProfile;

/// One move of the pilot input: starting `at_s` after the manoeuvre start,
/// the input ramps linearly from its current level to `level_rad` in
/// `ramp_s`, then holds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PilotMove {
    /// Start of the ramp, s from the manoeuvre start.
    pub at_s: f64,
    /// Ramp duration, s (> 0).
    pub ramp_s: f64,
    /// Level reached at the end of the ramp, rad of surface deflection.
    pub level_rad: f64,
}

/// The defining numbers of the trainer profile (and of any profile made
/// the same way: a pilot input of ramps and holds through the command
/// filter, as a campaign's generated manoeuvres are).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainerDesign<'a> {
    /// Start times of the manoeuvres, s. The aircraft is trimmed (input 0)
    /// at each start and the input starts to move right there.
    pub manoeuvre_starts_s: &'a [f64],
    /// Length of each manoeuvre, s; the profile lasts
    /// the last start plus `manoeuvre_length_s`.
    pub manoeuvre_length_s: f64,
    /// The pilot input of one manoeuvre, in time order, ending at trim (0).
    pub moves: &'a [PilotMove],
    /// Natural frequency of the command filter, Hz.
    pub filter_natural_hz: f64,
    /// Damping ratio of the command filter.
    pub filter_damping: f64,
    /// Sample period of the profile, s (the CON-lane position-loop period).
    pub sample_s: f64,
    /// RK4 sub-steps of the filter per sample (the input is piecewise
    /// linear, so this resolves the ramp corners finely).
    pub substeps: u32,
}

/// The trainer profile: three identical pull-up/push-down manoeuvres of
/// 10.4 s (31.2 s in all), so that faults injected at 10.4 s and 20.8 s fall
/// between manoeuvres. Negative deflection is trailing edge up (pull-up).
///
/// Each manoeuvre: a sharp pull-up to -29 % of full stroke right at the
/// start, an abrupt return to trim at 1.3 s, a push-down to +23 % at 2.5 s
/// and back at 4.0 s, a smaller pull-up to -19 % at 5.5 s and a slow
/// return to trim from 7.0 s, then trim held until the next manoeuvre. See
/// `docs/profile.md` for the resulting speeds and accelerations.
pub const TRAINER: TrainerDesign<'static> = TrainerDesign {
    manoeuvre_starts_s: &[0.0, 10.4, 20.8],
    manoeuvre_length_s: 10.4,
    moves: &[
        PilotMove {
            at_s: 0.0,
            ramp_s: 0.10,
            level_rad: -0.150,
        },
        PilotMove {
            at_s: 1.3,
            ramp_s: 0.02,
            level_rad: 0.0,
        },
        PilotMove {
            at_s: 2.5,
            ramp_s: 0.20,
            level_rad: 0.120,
        },
        PilotMove {
            at_s: 4.0,
            ramp_s: 0.30,
            level_rad: 0.0,
        },
        PilotMove {
            at_s: 5.5,
            ramp_s: 0.30,
            level_rad: -0.100,
        },
        PilotMove {
            at_s: 7.0,
            ramp_s: 0.50,
            level_rad: 0.0,
        },
    ],
    filter_natural_hz: 2.5,
    filter_damping: 0.8,
    sample_s: 1e-3,
    substeps: 10,
};

/// The trainer profile with the exact speed and acceleration of its
/// demand (the command filter's states), for checks and documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainerKinematics {
    /// The profile itself.
    pub profile: CommandProfile,
    /// Demanded output speed at each sample, rad/s.
    pub speed_rad_s: Vec<f64>,
    /// Demanded output acceleration at each sample, rad/s^2.
    pub accel_rad_s2: Vec<f64>,
}

impl TrainerDesign<'_> {
    /// Length of the profile, s.
    pub fn duration_s(&self) -> f64 {
        self.manoeuvre_starts_s.last().copied().unwrap_or(0.0) + self.manoeuvre_length_s
    }

    /// The pilot input at `t_s` (s from the profile start), rad.
    pub fn pilot_input_rad(&self, t_s: f64) -> f64 {
        // The manoeuvre in progress (inputs hold trim before the first start).
        let Some(start) = self
            .manoeuvre_starts_s
            .iter()
            .copied()
            .rev()
            .find(|&s| s <= t_s)
        else {
            return 0.0;
        };
        let tau = t_s - start;
        let mut level = 0.0;
        for m in self.moves {
            if tau <= m.at_s {
                break;
            }
            let w = ((tau - m.at_s) / m.ramp_s).min(1.0);
            level += w * (m.level_rad - level);
        }
        level
    }

    /// Builds the profile: the pilot input through the command filter
    /// `theta'' = w_n^2 (x - theta) - 2 zeta w_n theta'`, integrated by RK4
    /// with `substeps` steps per sample, from rest at trim.
    pub fn build(&self) -> TrainerKinematics {
        self.build_with(|t| self.pilot_input_rad(t))
    }

    /// [`TrainerDesign::build`] with the pilot input `input` (s from the
    /// profile start to rad) in place of [`TrainerDesign::pilot_input_rad`]
    /// (a faster form of the same input, for a long list of moves).
    pub fn build_with(&self, input: impl Fn(f64) -> f64) -> TrainerKinematics {
        let w_n = 2.0 * std::f64::consts::PI * self.filter_natural_hz;
        let zeta = self.filter_damping;
        let accel =
            |x: f64, theta: f64, omega: f64| w_n * w_n * (x - theta) - 2.0 * zeta * w_n * omega;
        let n = (self.duration_s() / self.sample_s).round() as usize;
        let samples_per_s = (1.0 / self.sample_s).round();
        let h = self.sample_s / f64::from(self.substeps);
        let (mut theta, mut omega) = (0.0_f64, 0.0_f64);
        let mut time_s = Vec::with_capacity(n + 1);
        let mut theta_demand_rad = Vec::with_capacity(n + 1);
        let mut speed_rad_s = Vec::with_capacity(n + 1);
        let mut accel_rad_s2 = Vec::with_capacity(n + 1);
        for k in 0..=n {
            // k / rate is the correctly rounded sample time (10.4 s exactly as parsed).
            let t = k as f64 / samples_per_s;
            time_s.push(t);
            theta_demand_rad.push(theta);
            speed_rad_s.push(omega);
            accel_rad_s2.push(accel(input(t), theta, omega));
            if k == n {
                break;
            }
            for j in 0..self.substeps {
                let t0 = t + f64::from(j) * h;
                let (x0, xm, x1) = (input(t0), input(t0 + 0.5 * h), input(t0 + h));
                let (k1t, k1w) = (omega, accel(x0, theta, omega));
                let (k2t, k2w) = (
                    omega + 0.5 * h * k1w,
                    accel(xm, theta + 0.5 * h * k1t, omega + 0.5 * h * k1w),
                );
                let (k3t, k3w) = (
                    omega + 0.5 * h * k2w,
                    accel(xm, theta + 0.5 * h * k2t, omega + 0.5 * h * k2w),
                );
                let (k4t, k4w) = (omega + h * k3w, accel(x1, theta + h * k3t, omega + h * k3w));
                theta += h / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t);
                omega += h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
            }
        }
        TrainerKinematics {
            profile: CommandProfile {
                time_s,
                theta_demand_rad,
                manoeuvre_starts_s: self.manoeuvre_starts_s.to_vec(),
            },
            speed_rad_s,
            accel_rad_s2,
        }
    }
}

/// The trainer profile of [`TRAINER`].
pub fn trainer() -> CommandProfile {
    TRAINER.build().profile
}

/// The largest demanded deflection of `profile` when it lies beyond the
/// end stroke `theta_sat_rad` (the actuator will sit on an end stop there),
/// rad; `None` when the whole demand is within the stroke.
pub fn beyond_end_stroke(profile: &CommandProfile, theta_sat_rad: f64) -> Option<f64> {
    let peak = profile
        .theta_demand_rad
        .iter()
        .fold(0.0f64, |m, &x| m.max(x.abs()));
    (peak > theta_sat_rad).then_some(peak)
}

/// Why a profile CSV was refused. Line and column numbers are 1-based; the
/// header is line 1.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ProfileError {
    /// The file could not be read.
    #[error("{path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        #[source]
        source: std::io::Error,
    },
    /// The file is not well-formed CSV.
    #[error("{path}: line {line}: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// The line.
        line: u64,
        /// What the CSV reader said.
        message: String,
    },
    /// A required column is missing, or an unknown one is present.
    #[error("{path}: line 1: {message}")]
    Header {
        /// The file.
        path: PathBuf,
        /// What is wrong with the header.
        message: String,
    },
    /// A value is unusable.
    #[error("{path}: line {line}, column {column} (`{name}`): {message}")]
    Value {
        /// The file.
        path: PathBuf,
        /// The line.
        line: u64,
        /// The column number.
        column: usize,
        /// The column name.
        name: &'static str,
        /// What was expected.
        message: String,
    },
    /// The profile as a whole is unusable.
    #[error("{path}: {message}")]
    Profile {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

const COL_TIME: &str = "time_s";
const COL_THETA: &str = "theta_demand_rad";
const COL_START: &str = "manoeuvre_start";

/// Reads a profile from a CSV file with a header and the columns `time_s`
/// (s, strictly increasing, first 0) and `theta_demand_rad` (rad, finite),
/// and optionally `manoeuvre_start` (0 or 1: the rows where a manoeuvre
/// starts). Without that column the profile is one manoeuvre starting at 0.
pub fn load_csv(path: &Path) -> Result<CommandProfile, ProfileError> {
    let file =
        crate::fsio::open_regular_input(path, "a CSV file").map_err(|source| ProfileError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    parse_csv(path, file)
}

/// [`load_csv`] on any reader; `path` names the source in errors.
pub fn parse_csv<R: std::io::Read>(path: &Path, reader: R) -> Result<CommandProfile, ProfileError> {
    let p = || path.to_path_buf();
    let csv_err = |e: csv::Error, input: &LineIndexed<R>| match LineTooLong::of(&e) {
        // Its message gives its line.
        Some(long) => ProfileError::Profile {
            path: p(),
            message: long.to_string(),
        },
        None => ProfileError::Csv {
            path: p(),
            line: csv_error_line(&e, input).unwrap_or(0),
            message: crate::fsio::csv_error_message(&e),
        },
    };
    // Untrimmed (each field is trimmed below) and flexible: a field over a
    // line end (an unclosed quote) and a row of another length are told
    // here, in that order, so the first names the line where the quote
    // opens.
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(LineIndexed::new(reader));
    let shape = |record: &csv::ByteRecord, len: usize, line: u64| {
        if let Some(i) = crate::csvtext::line_spanning_field(record) {
            return Err(ProfileError::Csv {
                path: p(),
                line,
                message: format!("column {}: {}", i + 1, crate::csvtext::LINE_SPANNING),
            });
        }
        if record.len() != len {
            return Err(ProfileError::Csv {
                path: p(),
                line,
                message: format!("{} fields where the header has {len}", record.len()),
            });
        }
        Ok(())
    };
    let header_len = match rdr.byte_headers() {
        Ok(h) if crate::csvtext::is_utf16(h) => {
            return Err(ProfileError::Header {
                path: p(),
                message: crate::csvtext::UTF16.to_string(),
            });
        }
        Ok(h) => {
            shape(h, h.len(), 1)?;
            h.len()
        }
        Err(e) => return Err(csv_err(e, rdr.get_ref())),
    };
    let headers = match rdr.headers() {
        Ok(h) => h.clone(),
        Err(e) => return Err(csv_err(e, rdr.get_ref())),
    };
    let (mut i_time, mut i_theta, mut i_start) = (None, None, None);
    for (i, h) in headers.iter().enumerate() {
        let h = h.trim();
        let slot = match h {
            COL_TIME => &mut i_time,
            COL_THETA => &mut i_theta,
            COL_START => &mut i_start,
            other => {
                return Err(ProfileError::Header {
                    path: p(),
                    message: format!(
                        "unknown column `{}` (column {}); expected `{COL_TIME}`, `{COL_THETA}` and optionally `{COL_START}`{}",
                        crate::csvtext::quote_field(other.as_bytes()),
                        i + 1,
                        // The names run together: a separator other than the comma.
                        if other.contains([';', '\t']) {
                            " (the columns must be separated by commas)"
                        } else {
                            ""
                        }
                    ),
                });
            }
        };
        if slot.replace(i).is_some() {
            return Err(ProfileError::Header {
                path: p(),
                message: format!("column `{h}` appears twice"),
            });
        }
    }
    let missing = |name: &str| ProfileError::Header {
        path: p(),
        message: format!("missing column `{name}`"),
    };
    let i_time = i_time.ok_or_else(|| missing(COL_TIME))?;
    let i_theta = i_theta.ok_or_else(|| missing(COL_THETA))?;

    let mut time_s: Vec<f64> = Vec::new();
    let mut theta_demand_rad = Vec::new();
    let mut manoeuvre_starts_s = Vec::new();
    let mut record = csv::StringRecord::new();
    loop {
        match rdr.read_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(csv_err(e, rdr.get_ref())),
        }
        let line = rdr.get_ref().line_of(record.position());
        shape(record.as_byte_record(), header_len, line)?;
        let value_err = |i: usize, name: &'static str, message: String| ProfileError::Value {
            path: p(),
            line,
            column: i + 1,
            name,
            message,
        };
        let number = |i: usize, name: &'static str| -> Result<f64, ProfileError> {
            let s = record.get(i).unwrap_or("").trim();
            let quoted = || crate::csvtext::quote_field(s.as_bytes());
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(value_err(i, name, format!("`{}` is not finite", quoted()))),
                Err(_) => Err(value_err(
                    i,
                    name,
                    format!("`{}` is not a number", quoted()),
                )),
            }
        };
        let t = number(i_time, COL_TIME)?;
        match time_s.last() {
            None if t != 0.0 => {
                return Err(value_err(
                    i_time,
                    COL_TIME,
                    format!("the first time must be 0, found {}", ema_num::Num(t)),
                ));
            }
            Some(&prev) if t <= prev => {
                return Err(value_err(
                    i_time,
                    COL_TIME,
                    format!(
                        "time must increase strictly: {} after {}",
                        ema_num::Num(t),
                        ema_num::Num(prev)
                    ),
                ));
            }
            _ => {}
        }
        let theta = number(i_theta, COL_THETA)?;
        if let Some(i) = i_start {
            match record.get(i).unwrap_or("").trim() {
                "0" => {}
                "1" => manoeuvre_starts_s.push(t),
                s => {
                    let s = crate::csvtext::quote_field(s.as_bytes());
                    return Err(value_err(i, COL_START, format!("`{s}` must be 0 or 1")));
                }
            }
        }
        time_s.push(t);
        theta_demand_rad.push(theta);
    }
    if time_s.len() < 2 {
        return Err(ProfileError::Profile {
            path: p(),
            message: format!("a profile needs at least 2 rows, found {}", time_s.len()),
        });
    }
    if i_start.is_none() {
        manoeuvre_starts_s.push(0.0);
    } else if manoeuvre_starts_s.is_empty() {
        return Err(ProfileError::Profile {
            path: p(),
            message: format!("no row has `{COL_START}` = 1"),
        });
    }
    Ok(CommandProfile {
        time_s,
        theta_demand_rad,
        manoeuvre_starts_s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_demand_beyond_the_end_stroke_is_told() {
        let p = CommandProfile {
            time_s: vec![0.0, 1.0, 2.0],
            theta_demand_rad: vec![0.0, -0.6, 0.2],
            manoeuvre_starts_s: vec![0.0],
        };
        assert_eq!(beyond_end_stroke(&p, 0.524), Some(0.6));
        assert_eq!(beyond_end_stroke(&p, 0.6), None);
        assert_eq!(beyond_end_stroke(&trainer(), 0.524), None);
    }

    /// Nominal maximum output speed, rad/s (Table 1, omega_sat).
    const OMEGA_SAT: f64 = 1.047;
    /// Output acceleration at the current limit, rad/s^2 (Table 1, alpha_sat).
    const ALPHA_SAT: f64 = 121.671;
    /// End stroke, rad (Table 1, theta_sat).
    const THETA_SAT: f64 = 0.524;

    fn max_abs(v: &[f64]) -> f64 {
        v.iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    /// Pins the numbers quoted in docs/profile.md: print them with
    /// `cargo test -p ema-io trainer_profile_numbers -- --nocapture`.
    #[test]
    fn trainer_profile_numbers() {
        let k = TRAINER.build();
        let p = &k.profile;
        let dt = TRAINER.sample_s;
        let n_man = (TRAINER.manoeuvre_length_s / dt).round() as usize;
        let first_second = (1.0 / dt).round() as usize;
        let peak_speed = max_abs(&k.speed_rad_s);
        let peak_accel = max_abs(&k.accel_rad_s2);
        let peak_theta = max_abs(&p.theta_demand_rad);
        println!("samples: {}, duration {} s", p.time_s.len(), p.duration_s());
        println!(
            "peak |speed| {peak_speed:.4} rad/s = {:.1} % of omega_sat",
            100.0 * peak_speed / OMEGA_SAT
        );
        println!(
            "peak |accel| {peak_accel:.3} rad/s^2 = {:.1} % of alpha_sat",
            100.0 * peak_accel / ALPHA_SAT
        );
        println!(
            "peak |theta| {peak_theta:.4} rad = {:.1} % of theta_sat",
            100.0 * peak_theta / THETA_SAT
        );
        for (m, &start) in p.manoeuvre_starts_s.iter().enumerate() {
            let i0 = (start / dt).round() as usize;
            let s1 = max_abs(&k.speed_rad_s[i0..i0 + first_second]);
            let smax = max_abs(&k.speed_rad_s[i0..i0 + n_man]);
            let i13 = i0 + (1.3 / dt).round() as usize;
            let reversal = max_abs(&k.speed_rad_s[i13..i13 + first_second]);
            let amax = max_abs(&k.accel_rad_s2[i0..i0 + n_man]);
            let th = &p.theta_demand_rad[i0..i0 + n_man];
            let (lo, hi) = th
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
            println!(
                "manoeuvre {m}: first-second peak speed {s1:.4} rad/s ({:.1} %), reversal peak {reversal:.4} rad/s ({:.1} %), \
manoeuvre peak {smax:.4} rad/s, peak accel {amax:.3} rad/s^2, theta in [{lo:.4}, {hi:.4}] rad",
                100.0 * s1 / OMEGA_SAT,
                100.0 * reversal / OMEGA_SAT
            );
            // Severe: the first second demands more than 80 % of the nominal
            // maximum speed (beyond what the actuator gives on 70 % of its
            // supply), and no move asks for more than 96 % of it (the healthy
            // actuator keeps a voltage margin).
            assert!((0.80..=0.90).contains(&(s1 / OMEGA_SAT)), "{s1}");
            assert!(smax <= 0.96 * OMEGA_SAT, "{smax}");
            // Tens of percent of full stroke.
            assert!(lo < -0.2 * THETA_SAT && hi > 0.05 * THETA_SAT);
        }
        assert!(peak_accel < 0.5 * ALPHA_SAT, "{peak_accel}");
        assert!(peak_theta < 0.6 * THETA_SAT);
        assert_eq!(p.manoeuvre_starts_s, vec![0.0, 10.4, 20.8]);
        assert_eq!(p.time_s.len(), 31_201);
        assert_eq!(p.duration_s(), 31.2);
    }

    /// Trimmed at each manoeuvre start, moving right after it, and back to
    /// trim (at rest) well before the next one, so faults at 10.4 s and
    /// 20.8 s fall between manoeuvres.
    #[test]
    fn trainer_manoeuvres_start_trimmed_and_end_at_rest() {
        let k = TRAINER.build();
        let p = &k.profile;
        for &start in &p.manoeuvre_starts_s {
            let i0 = (start / TRAINER.sample_s).round() as usize;
            assert_eq!(p.time_s[i0], start);
            assert!(
                p.theta_demand_rad[i0].abs() < 1e-6,
                "{}",
                p.theta_demand_rad[i0]
            );
            assert!(k.speed_rad_s[i0].abs() < 1e-6);
            // Moving within 20 ms of the start.
            assert!(k.speed_rad_s[i0 + 20].abs() > 1e-3);
            if i0 > 0 {
                // At rest during the last second before the start.
                let before = &k.speed_rad_s[i0 - 1000..i0];
                assert!(max_abs(before) < 1e-5, "{}", max_abs(before));
            }
        }
        // The abrupt speed change at 1.3 s: the speed reverses within 0.3 s of it.
        let at = |t: f64| k.speed_rad_s[(t / TRAINER.sample_s).round() as usize];
        assert!(at(1.3).abs() < 0.02);
        assert!(at(1.5) > 0.3);
    }

    /// Smooth: no corners in position, speed or acceleration at the 1 kHz
    /// sample rate (the acceleration changes by less than 2 % of alpha_sat
    /// per sample: the filter bounds the jerk of the pilot's abrupt inputs;
    /// a corner in speed would show a jump of the acceleration).
    #[test]
    fn trainer_is_smooth() {
        let k = TRAINER.build();
        let max_jump = k
            .accel_rad_s2
            .windows(2)
            .fold(0.0_f64, |m, w| m.max((w[1] - w[0]).abs()));
        assert!(
            max_jump < 0.02 * ALPHA_SAT,
            "acceleration jump {max_jump} rad/s^2 per sample"
        );
        // The stored speed is the derivative of the stored position (the
        // central difference errs by about dt^2/6 times the jerk, at most
        // about 3e-4 rad/s at the sharpest input).
        let dt = TRAINER.sample_s;
        for i in 1..k.profile.time_s.len() - 1 {
            let fd = (k.profile.theta_demand_rad[i + 1] - k.profile.theta_demand_rad[i - 1])
                / (2.0 * dt);
            assert!(
                (fd - k.speed_rad_s[i]).abs() < 5e-4,
                "at {i}: {fd} vs {}",
                k.speed_rad_s[i]
            );
        }
    }

    /// Halving the filter's sub-step changes the profile by far less than
    /// the RVDT quantum (the discretisation is converged).
    #[test]
    fn trainer_filter_is_converged() {
        let a = TRAINER.build().profile;
        let fine = TrainerDesign {
            substeps: 2 * TRAINER.substeps,
            ..TRAINER
        }
        .build()
        .profile;
        let d = a
            .theta_demand_rad
            .iter()
            .zip(&fine.theta_demand_rad)
            .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(d < 1e-9, "{d}");
    }

    #[test]
    fn pilot_input_holds_and_ramps() {
        assert_eq!(TRAINER.pilot_input_rad(-1.0), 0.0);
        assert_eq!(TRAINER.pilot_input_rad(0.0), 0.0);
        let m0 = TRAINER.moves[0];
        assert!((TRAINER.pilot_input_rad(0.5 * m0.ramp_s) - 0.5 * m0.level_rad).abs() < 1e-12);
        assert_eq!(TRAINER.pilot_input_rad(1.0), TRAINER.moves[0].level_rad);
        assert_eq!(TRAINER.pilot_input_rad(9.0), 0.0);
        assert_eq!(TRAINER.pilot_input_rad(10.4), 0.0);
        assert_eq!(TRAINER.pilot_input_rad(11.4), TRAINER.moves[0].level_rad);
    }

    fn parse(text: &str) -> Result<CommandProfile, ProfileError> {
        parse_csv(Path::new("p.csv"), text.as_bytes())
    }

    #[test]
    fn csv_profile_good() {
        let p = parse("time_s,theta_demand_rad\n0,0\n0.5,0.1\n1.0,-0.2\n").unwrap();
        assert_eq!(p.time_s, vec![0.0, 0.5, 1.0]);
        assert_eq!(p.theta_demand_rad, vec![0.0, 0.1, -0.2]);
        assert_eq!(p.manoeuvre_starts_s, vec![0.0]);
        let p =
            parse("theta_demand_rad, time_s, manoeuvre_start\n0,0,1\n0.1,1,0\n0.2,2,1\n").unwrap();
        assert_eq!(p.time_s, vec![0.0, 1.0, 2.0]);
        assert_eq!(p.manoeuvre_starts_s, vec![0.0, 2.0]);
    }

    #[test]
    fn csv_profile_errors_name_file_line_and_column() {
        let msg = |t: &str| parse(t).unwrap_err().to_string();
        assert_eq!(
            msg("time_s,theta_demand_rad\n0,0\n0.5,x\n"),
            "p.csv: line 3, column 2 (`theta_demand_rad`): `x` is not a number"
        );
        assert_eq!(
            msg("time_s,theta_demand_rad\n0,0\n0.5,0\n0.5,0\n"),
            "p.csv: line 4, column 1 (`time_s`): time must increase strictly: 0.5 after 0.5"
        );
        assert_eq!(
            msg("time_s,theta_demand_rad\n0,0\n1,inf\n"),
            "p.csv: line 3, column 2 (`theta_demand_rad`): `inf` is not finite"
        );
        assert_eq!(
            msg("time_s,theta_demand_rad\n0.1,0\n1,0\n"),
            "p.csv: line 2, column 1 (`time_s`): the first time must be 0, found 0.1"
        );
        assert!(msg("time_s\n0\n1\n").contains("missing column `theta_demand_rad`"));
        assert!(
            msg("time_s,theta_demand_rad,x\n0,0,0\n").contains("unknown column `x` (column 3)")
        );
        assert!(
            msg("time_s;theta_demand_rad\n0;0\n1;0\n")
                .ends_with("(the columns must be separated by commas)")
        );
        assert!(msg("time_s,theta_demand_rad\n0,0\n").contains("at least 2 rows"));
        assert!(
            msg("time_s,theta_demand_rad\n0,0\n1,0,3\n")
                .contains("line 3: 3 fields where the header has 2")
        );
        assert_eq!(
            msg("time_s,theta_demand_rad,manoeuvre_start\n0,0,1\n1,0,2\n"),
            "p.csv: line 3, column 3 (`manoeuvre_start`): `2` must be 0 or 1"
        );
        assert!(
            msg("time_s,theta_demand_rad,manoeuvre_start\n0,0,0\n1,0,0\n").contains("no row has")
        );
        // A quote never closed: refused where it opens, not read as the
        // rest of the file (the message stays short).
        let mut text = String::from("time_s,theta_demand_rad\n0,0\n");
        for k in 1..500 {
            let theta = if k == 3 { "\"0.1" } else { "0.1" };
            text.push_str(&format!("{k},{theta}\n"));
        }
        let m = msg(&text);
        assert_eq!(
            m,
            format!("p.csv: line 5: column 2: {}", crate::csvtext::LINE_SPANNING)
        );
        assert!(
            msg(&format!(
                "time_s,theta_demand_rad\n0,0\n1,{}\n",
                "9".repeat(400)
            ))
            .ends_with(&format!("`{}…` is not finite", "9".repeat(40)))
        );
        assert!(
            msg(&format!(
                "time_s,theta_demand_rad\n0,0\n1,{}x\n",
                "9".repeat(400)
            ))
            .ends_with(&format!("`{}…` is not a number", "9".repeat(40)))
        );
        // The file's numbers are written short.
        let big = format!("1{}", "0".repeat(300));
        assert_eq!(
            msg(&format!("time_s,theta_demand_rad\n{big},0\n")),
            "p.csv: line 2, column 1 (`time_s`): the first time must be 0, found 1e300"
        );
        assert_eq!(
            msg(&format!("time_s,theta_demand_rad\n0,0\n{big},0\n1,0\n")),
            "p.csv: line 4, column 1 (`time_s`): time must increase strictly: 1 after 1e300"
        );
        let utf16: Vec<u8> = "\u{feff}time_s,theta_demand_rad\n0,0\n1,0\n"
            .encode_utf16()
            .flat_map(u16::to_le_bytes)
            .collect();
        let m = parse_csv(Path::new("p.csv"), &utf16[..])
            .unwrap_err()
            .to_string();
        assert_eq!(m, format!("p.csv: line 1: {}", crate::csvtext::UTF16));
        let e = load_csv(Path::new("does/not/exist.csv")).unwrap_err();
        // The file in the message, the I/O error as its source (printed
        // once, after it, by an error chain).
        assert_eq!(e.to_string(), "does/not/exist.csv");
        let source = std::error::Error::source(&e).expect("the I/O error");
        assert!(!source.to_string().is_empty());
    }
}
