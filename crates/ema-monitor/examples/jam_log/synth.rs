//! A synthetic monitor log: a first-order-plus-speed-loop actuator response
//! to a smooth flight-control demand, sampled at the monitor rate, with an
//! optional mechanical jam and an optional dropped RVDT sample.
//!
//! Shared by the `jam_log` example (which writes the shipped example log)
//! and the monitor's tests (which check that the shipped log is what this
//! code writes). Only `+ - * /` and comparisons are used, so the output is
//! bit-identical on every IEEE 754 platform.

#![allow(dead_code)]

use std::io::{self, Write};

/// Monitor sample time, s (Table 1).
pub const T_M_S: f64 = 0.004;
/// Integration substeps of the actuator per monitor sample (0.25 ms).
const SUBSTEPS: usize = 16;

/// What to generate.
#[derive(Debug, Clone, Copy)]
pub struct LogSpec {
    /// Length of the log, s.
    pub duration_s: f64,
    /// Time at which the output jams (position frozen), s.
    pub jam_at_s: Option<f64>,
    /// Time of one dropped RVDT sample, written as `NaN`, s.
    pub dropout_at_s: Option<f64>,
}

impl LogSpec {
    /// The shipped example: 10 s of manoeuvres, one dropped feedback sample
    /// at 3.0 s, a jam at 6.1 s, 100 ms into the move that starts at 6.0 s.
    pub const EXAMPLE: LogSpec = LogSpec {
        duration_s: 10.0,
        jam_at_s: Some(6.1),
        dropout_at_s: Some(3.0),
    };
}

/// One monitor sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Sample time, s.
    pub time_s: f64,
    /// Deflection demand, rad.
    pub theta_demand_rad: f64,
    /// ML-RVDT position feedback, rad (NaN for a dropped sample).
    pub theta_feedback_rad: f64,
    /// Supply voltage, V.
    pub supply_voltage_v: f64,
}

/// Demand levels, rad, held 1.5 s each and shaped by the command filter.
const LEVELS_RAD: [f64; 8] = [0.0, 0.15, -0.05, 0.2, 0.0, -0.18, 0.1, -0.08];
const HOLD_S: f64 = 1.5;

/// Reference actuator of Table 1 and eqs. (8), (16): position-loop pole
/// p_a, speed-loop pole p_v, speed limit 1.047 rad/s at 28 V, acceleration
/// limit, end strokes.
const P_A: f64 = 41.469;
const P_V: f64 = 207.345;
const OMEGA_SAT_PER_VOLT: f64 = 1.047 / 28.0;
const ALPHA_SAT: f64 = 121.671;
const THETA_SAT: f64 = 0.524;

/// A xorshift64 draw in [-1, 1): sensor noise with a fixed seed.
struct Noise(u64);

impl Noise {
    fn next(&mut self) -> f64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// Generates the samples of `spec`.
pub fn generate(spec: LogSpec) -> Vec<Sample> {
    let n = (spec.duration_s / T_M_S).round() as usize;
    let dt = T_M_S / SUBSTEPS as f64;
    // Command filter: second order, 1.5 Hz, damping 0.8 (how a flight
    // control law shapes the pilot's input).
    let wn = 2.0 * std::f64::consts::PI * 1.5;
    let zeta = 0.8;
    let (mut cmd, mut cmd_rate) = (0.0_f64, 0.0_f64);
    // Actuator: position, speed.
    let (mut theta, mut omega) = (0.0_f64, 0.0_f64);
    let mut noise = Noise(0x9E37_79B9_7F4A_7C15);
    let jam_k = spec.jam_at_s.map(|t| (t / T_M_S).round() as usize);
    let dropout_k = spec.dropout_at_s.map(|t| (t / T_M_S).round() as usize);
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let time_s = k as f64 * T_M_S;
        // Supply: 28 V with a 0.5 Hz triangular ripple of ±0.15 V and noise.
        let phase = (k % 500) as f64 / 500.0;
        let tri = if phase < 0.5 {
            4.0 * phase - 1.0
        } else {
            3.0 - 4.0 * phase
        };
        let supply_voltage_v = 28.0 + 0.15 * tri + 0.02 * noise.next();
        // RVDT: ±20 µrad noise.
        let mut theta_feedback_rad = theta + 20e-6 * noise.next();
        if Some(k) == dropout_k {
            theta_feedback_rad = f64::NAN;
        }
        out.push(Sample {
            time_s,
            theta_demand_rad: cmd,
            theta_feedback_rad,
            supply_voltage_v,
        });
        let level = LEVELS_RAD[((time_s + 1e-9) / HOLD_S) as usize % LEVELS_RAD.len()];
        let jammed = jam_k.is_some_and(|j| k >= j);
        for _ in 0..SUBSTEPS {
            let cmd_acc = wn * wn * (level - cmd) - 2.0 * zeta * wn * cmd_rate;
            cmd_rate += dt * cmd_acc;
            cmd += dt * cmd_rate;
            if jammed {
                omega = 0.0;
                continue;
            }
            let omega_sat = OMEGA_SAT_PER_VOLT * supply_voltage_v;
            let omega_d = P_A * (cmd - theta);
            let alpha = (P_V * (omega_d - omega)).clamp(-ALPHA_SAT, ALPHA_SAT);
            omega = (omega + dt * alpha).clamp(-omega_sat, omega_sat);
            theta = (theta + dt * omega).clamp(-THETA_SAT, THETA_SAT);
        }
    }
    out
}

/// The header of a monitor log.
pub const HEADER: &str = "time_s,theta_demand_rad,theta_feedback_rad,supply_voltage_v";

/// Writes `samples` as a monitor log CSV (4 ms time stamps, µrad and mV
/// resolution).
pub fn write_csv(samples: &[Sample], w: &mut impl Write) -> io::Result<()> {
    writeln!(w, "{HEADER}")?;
    for s in samples {
        writeln!(
            w,
            "{:.3},{:.6},{:.6},{:.3}",
            s.time_s, s.theta_demand_rad, s.theta_feedback_rad, s.supply_voltage_v
        )?;
    }
    Ok(())
}
