//! What the isolators of items 6-9 share: the counter threshold's
//! validation and the persistence counter of the fault detection logic
//! (Figure 3: up 2 on evidence, down 1 on health, within `[0, count_th]`).

use crate::params::positive;
use crate::{Float, ParamError};

/// What one sample says of one fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Evidence {
    /// Nothing can be told: the counter holds.
    Hold,
    /// Evidence of the fault: the counter goes up by 2.
    Fault,
    /// Evidence of health: the counter goes down by 1.
    Health,
}

/// The counter threshold `count_th`, validated: an integer from 3 to 1000.
///
/// At least 3: a counter goes up 2 on evidence, so a threshold of 1 or 2
/// would let one sample isolate; at most 1000 (2 s at 4 ms: 500 samples of
/// evidence), beyond which detection is too late to engage the fail-safe
/// mode.
pub(crate) fn count_threshold<F: Float>(key: &'static str, x: F) -> Result<u16, ParamError> {
    positive(key, x)?;
    let c = x.to_f64();
    if !((3.0..=1000.0).contains(&c) && c == f64::from(c as u16)) {
        return Err(ParamError::Range(key, "an integer from 3 to 1000"));
    }
    Ok(c as u16)
}

/// An integer parameter from 1 to `max` (a number of samples).
pub(crate) fn samples<F: Float>(key: &'static str, x: F, max: u16) -> Result<u16, ParamError> {
    positive(key, x)?;
    let c = x.to_f64();
    if !(c <= f64::from(max) && c == f64::from(c as u16)) {
        return Err(ParamError::Range(key, "a whole number of samples"));
    }
    Ok(c as u16)
}

/// One update of a persistence counter; returns whether it reached `th`.
#[inline]
pub(crate) fn update(count: &mut u16, e: Evidence, th: u16) -> bool {
    match e {
        Evidence::Fault => crate::cross::up(count, th),
        Evidence::Health => crate::cross::down(count),
        Evidence::Hold => {}
    }
    *count >= th
}

/// The terminal voltages against the CON lane's voltage demands, over
/// the phases whose demand tells something: `|vd| >= v_floor` (a coil
/// switched off or open is demanded 0) and `|vd| < v_sat` (a demand beyond
/// the bus saturates its bridge). Inputs must be finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PhaseGain<F> {
    /// The phases used.
    pub used: [bool; 3],
    /// How many.
    pub n: usize,
    /// `sqrt`-free size of the demand: `sum(vd^2)` over the phases used.
    pub vd2: F,
    /// The common gain `sum(vs vd) / sum(vd^2)` (0 when no phase is used).
    pub g: F,
    /// Each phase's ratio `vs / vd` (0 for a phase not used).
    pub ratio: [F; 3],
    /// Two phases or more, a positive common gain, and every phase used
    /// within `agree_abs + agree_rel |vd|` of `g vd`.
    pub agree: bool,
}

/// The phase gain of `vs` against `vd` (see [`PhaseGain`]).
#[inline(always)]
pub(crate) fn phase_gain<F: Float>(
    vs: &[F; 3],
    vd: &[F; 3],
    v_floor: F,
    v_sat: F,
    agree_abs: F,
    agree_rel: F,
) -> PhaseGain<F> {
    let mut used = [false; 3];
    let mut ratio = [F::ZERO; 3];
    let (mut n, mut num, mut den) = (0, F::ZERO, F::ZERO);
    for (((u, r), &v), &d) in used.iter_mut().zip(ratio.iter_mut()).zip(vs).zip(vd) {
        if d.abs() >= v_floor && d.abs() < v_sat {
            *u = true;
            *r = v / d;
            n += 1;
            num = num + v * d;
            den = den + d * d;
        }
    }
    let g = if n > 0 { num / den } else { F::ZERO };
    let agree = n >= 2
        && g > F::ZERO
        && used
            .iter()
            .zip(vs)
            .zip(vd)
            .all(|((&u, &v), &d)| !u || (v - g * d).abs() <= agree_abs + agree_rel * d.abs());
    PhaseGain {
        used,
        n,
        vd2: den,
        g,
        ratio,
        agree,
    }
}

#[cfg(test)]
#[allow(dead_code)]
pub(crate) mod testing {
    /// A deterministic xorshift64* generator with a Gaussian by the sum of
    /// twelve uniforms (Irwin-Hall), good enough for sensor noise.
    pub struct Rng(pub u64);

    impl Rng {
        pub fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let r = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
            (r >> 11) as f64 / (1u64 << 53) as f64
        }

        pub fn gauss(&mut self) -> f64 {
            (0..12).map(|_| self.uniform()).sum::<f64>() - 6.0
        }

        /// `x` with noise of standard deviation `sd`, quantised to `q`.
        pub fn sensor(&mut self, x: f64, sd: f64, q: f64) -> f64 {
            ((x + sd * self.gauss()) / q).round() * q
        }
    }
}
