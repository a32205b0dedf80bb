//! The cross-lane position monitor, XPM (item 5 of the paper's list of
//! health monitors): RVDT1's lever position (the CON lane's, over the link)
//! against RVDT2's (the MON lane's). Both read the same lever; their
//! biases differ by up to 0.1 mrad and drift by 0.2 urad/s each, so a
//! mismatch above `pos_tol_rad` (default 3 mrad: over two hours of drift in
//! opposite senses, the bias difference, the noise, 2e-5 rad each, with a
//! margin) that persists means one has failed. Which one, and how:
//!
//! - **Open** (a secondary lost): the RVDT's secondaries' sum is broken
//!   (beyond `sum_tol_v` of `v_ex_v`). Its position means nothing, and the
//!   transducer monitor isolates it ([`crate::TransducerMonitor`]): this
//!   monitor holds while either sum is broken, so it names nothing twice.
//! - **Stuck:** the mismatch, one RVDT's position unchanged bit for bit for
//!   `stuck_samples` samples (default 25) while the other's changed at this
//!   sample. A healthy RVDT repeats its quantised position about one sample
//!   in four (noise 2e-5 rad over an 18 urad quantum), 25 in a row about
//!   once in 10^15 samples. While one is unchanged, but not yet for
//!   `stuck_samples`, the monitor holds: it may be stuck, not biased.
//! - **Bias:** the mismatch with both moving, told by a third measurement:
//!   the lever position derived from the resolver. Its angle, `atan2(sin,
//!   cos)`, is unwrapped sample to sample (the motor turns at most 0.34 rad
//!   per 4 ms sample, below pi) into a multi-turn motor angle, divided by
//!   `gear_ratio` (default 80) and anchored to the RVDTs' mean while they
//!   agree (within `pos_tol_rad / 2`), through a first-order filter of gain
//!   `anchor_gain` (default 0.02 per sample, a 0.2 s time constant) that
//!   follows the gearbox's compliance and freeplay. After the RVDTs part
//!   the anchor holds, and the reference errs from the true lever by what
//!   the compliance and freeplay have changed since, at most `ref_tol_rad`
//!   (default 1 mrad). With `d1`, `d2` the RVDTs' distances from the
//!   reference, RVDT `j` is the biased one when `d_j > d_other + 2
//!   ref_tol_rad`: with the reference within `ref_tol_rad` of the lever,
//!   the healthy one's distance is at most `ref_tol_rad`, the biased one's
//!   at least `b - ref_tol_rad`, so a healthy RVDT is never named and a bias
//!   `b` above `4 ref_tol_rad` is.
//! - **Unattributed** (the flag, no isolation): a mismatch with both moving
//!   and no decision: a bias between `pos_tol_rad` and `4 ref_tol_rad`,
//!   or no anchored reference (the RVDTs parted while the link was stale or
//!   the resolver's identity broken, `sc_tol`, before they agreed again).
//!   The two RVDTs alone cannot be told apart: either may be the one off.
//!
//! Each RVDT has a stuck and a bias counter, and the monitor one
//! unattributed counter; per sample one class of evidence (or none) is
//! taken, its counter gains 2 and every other loses 1; a sample within
//! `pos_tol_rad` is health, every counter loses 1. A counter at `count_th`
//! isolates (`sensor_stuck` or `sensor_bias` on `rvdt1` or `rvdt2`), or, the
//! unattributed one, raises the flag alone; all latched. The residual `u`
//! is the mismatch `|theta_1 - theta_2|`, rad (threshold `pos_tol_rad`).
//!
//! **The link.** RVDT1 and the resolver come over the link; while its data
//! are stale (not fresh by the watchdog's rule, [`crate::cross::LinkWatch`]:
//! both counters valid, the frame counter advanced by a step, the alive
//! counter moved) the monitor holds, so a link loss is
//! never taken for a stuck RVDT1, and it drops the resolver's unwrapping
//! (the motor may turn more than pi between two fresh samples) and its
//! anchor, which are rebuilt once the link delivers and the RVDTs agree.
//!
//! **A bad sample** (a non-finite secondary, sine or cosine) holds the
//! counters, is not remembered (the runs of unchanged positions skip it)
//! and reports a NaN residual, as the other isolators do
//! ([`crate::XCurrentMonitor`]): naming a healthy RVDT would move a lane to
//! a failed twin; a hold never lowers a counter, so evidence between bad
//! samples accumulates (a stuck RVDT with every third sample of its twin
//! non-finite is still named). A non-finite resolver sample drops the
//! anchor, like a stale one. **A transducer lost to non-finite readings**
//! is not this monitor's to name: the transducer monitor names it open
//! when its leaky bad-sample counter reaches `count_th` (a steady stream:
//! `ceil(count_th / 2)` non-finite samples)
//! ([`crate::TransducerMonitor`]), and this monitor holds on a non-finite
//! RVDT as on a broken sum, so one NaN stream is named once.

use crate::cross::{LinkWatch, down, rvdt_position, sample_count, track_run, up};
use crate::lane::{Input, LaneParams, MAX_SIGNALS, MonInputs, Monitor, MonitorOutput};
use crate::lane::{ParamInfo, Role, Signal};
use crate::mode::{Isolation, Sensor, SensorFault};
use crate::params::positive;
use crate::persist::count_threshold;
use crate::{Float, ParamError};

/// The RVDTs, in the order of the counters.
const SENSORS: [Sensor; 2] = [Sensor::Rvdt1, Sensor::Rvdt2];

/// The multi-turn motor angle is kept within this, rad (64 turns), its
/// excess moved into the anchor's offset.
const MOTOR_WRAP_RAD: f64 = 64.0 * core::f64::consts::TAU;

/// The cross-lane position monitor's parameters (`[monitor.xposition]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct XPositionParams<F> {
    /// The largest mismatch of two healthy RVDTs, rad (> 0).
    pub pos_tol_rad: F,
    /// The gearbox ratio, motor angle over lever angle (finite, at least 1
    /// in magnitude; negative if the lever turns against the motor).
    pub gear_ratio: F,
    /// The resolver-derived reference's largest error after anchoring, rad
    /// (> 0, below `pos_tol_rad`).
    pub ref_tol_rad: F,
    /// The anchor filter's gain per sample, in (0, 1].
    pub anchor_gain: F,
    /// The RVDTs' excitation, V (> 0).
    pub v_ex_v: F,
    /// The largest break of a healthy RVDT's sum, V (> 0, below `v_ex_v / 2`).
    pub sum_tol_v: F,
    /// The largest break of a healthy resolver's `sin^2 + cos^2`, in (0, 1).
    pub sc_tol: F,
    /// The samples a position must be unchanged to be stuck (an integer, 2
    /// to 10000).
    pub stuck_samples: F,
    /// The counter value that isolates a fault (an integer, 3 to 1000).
    pub count_th: F,
}

impl<F: Float> XPositionParams<F> {
    /// The defaults (module doc).
    #[must_use]
    pub fn default_params() -> Self {
        Self {
            pos_tol_rad: F::from_f64(3e-3),
            gear_ratio: F::from_f64(80.0),
            ref_tol_rad: F::from_f64(1e-3),
            anchor_gain: F::from_f64(0.02),
            v_ex_v: F::from_f64(6.0),
            sum_tol_v: F::from_f64(0.15),
            sc_tol: F::from_f64(0.1),
            stuck_samples: F::from_f64(25.0),
            count_th: F::from_f64(10.0),
        }
    }
}

/// The cross-lane position monitor (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct XPositionMonitor<F> {
    p: XPositionParams<F>,
    stuck_samples: u16,
    count_th: u16,
}

/// The cross-lane position monitor's state; arrays of two are indexed
/// `[rvdt1, rvdt2]`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct XPositionState<F> {
    /// The link's counters at the previous sample.
    pub link: LinkWatch<F>,
    /// The positions at the last fresh, valid sample.
    pub prev: [Option<F>; 2],
    /// For how many fresh samples each position has been unchanged.
    pub run: [u16; 2],
    /// The resolver's angle at the previous fresh sample, rad (`None`: the
    /// unwrapping starts again).
    pub phi_prev: Option<F>,
    /// The unwrapped motor angle, rad (within 64 turns).
    pub motor_rad: F,
    /// The reference's offset: lever = motor / gear_ratio + offset, rad.
    pub offset_rad: F,
    /// Whether the reference is anchored.
    pub anchored: bool,
    /// Stuck counters.
    pub stuck_count: [u16; 2],
    /// Bias counters.
    pub bias_count: [u16; 2],
    /// The counter of mismatches that cannot be attributed.
    pub unattributed_count: u16,
    /// A mismatch flagged but not attributed (latched).
    pub unattributed: bool,
    /// The latched flag.
    pub flag: bool,
    /// What the monitor has isolated (latched).
    pub isolated: Isolation,
}

/// What one sample shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Evidence {
    Hold,
    Health,
    Stuck(usize),
    Bias(usize),
    Unattributed,
}

impl<F: Float> XPositionMonitor<F> {
    /// A validated monitor.
    pub fn new(p: XPositionParams<F>) -> Result<Self, ParamError> {
        let one = F::from_f64(1.0);
        positive("pos_tol_rad", p.pos_tol_rad)?;
        if !p.gear_ratio.is_finite() {
            return Err(ParamError::NonFinite("gear_ratio"));
        }
        if p.gear_ratio.abs() < one {
            return Err(ParamError::Range("gear_ratio", "at least 1 in magnitude"));
        }
        positive("ref_tol_rad", p.ref_tol_rad)?;
        if p.ref_tol_rad >= p.pos_tol_rad {
            return Err(ParamError::Range("ref_tol_rad", "below pos_tol_rad"));
        }
        positive("anchor_gain", p.anchor_gain)?;
        if p.anchor_gain > one {
            return Err(ParamError::Range("anchor_gain", "at most 1"));
        }
        positive("v_ex_v", p.v_ex_v)?;
        positive("sum_tol_v", p.sum_tol_v)?;
        if p.sum_tol_v >= p.v_ex_v * F::from_f64(0.5) {
            return Err(ParamError::Range("sum_tol_v", "below v_ex_v / 2"));
        }
        positive("sc_tol", p.sc_tol)?;
        if p.sc_tol >= one {
            return Err(ParamError::Range("sc_tol", "below 1"));
        }
        let stuck_samples = sample_count("stuck_samples", p.stuck_samples)?;
        let count_th = count_threshold("count_th", p.count_th)?;
        Ok(Self {
            p,
            stuck_samples,
            count_th,
        })
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &XPositionParams<F> {
        &self.p
    }

    /// The resolver-derived lever position, rad, when anchored.
    #[must_use]
    pub fn reference(&self, s: &XPositionState<F>) -> Option<F> {
        s.anchored
            .then(|| s.motor_rad / self.p.gear_ratio + s.offset_rad)
    }

    /// Unwraps this sample's resolver angle into the motor angle; false
    /// (and the unwrapping and the anchor dropped) if the resolver's sample
    /// is bad.
    fn unwrap_resolver(&self, s: &mut XPositionState<F>, x: &MonInputs<F>) -> bool {
        let [si, co] = x.resolver_sc;
        let sc = si * si + co * co - F::from_f64(1.0);
        let valid = si.is_finite() & co.is_finite() & (sc.abs() <= self.p.sc_tol);
        if !valid {
            s.phi_prev = None;
            s.anchored = false;
            return false;
        }
        let phi = si.atan2(co);
        if let Some(prev) = s.phi_prev {
            let (pi, tau) = (
                F::from_f64(core::f64::consts::PI),
                F::from_f64(core::f64::consts::TAU),
            );
            let mut d = phi - prev;
            if d > pi {
                d = d - tau;
            } else if d < -pi {
                d = d + tau;
            }
            s.motor_rad = s.motor_rad + d;
            let wrap = F::from_f64(MOTOR_WRAP_RAD);
            if s.motor_rad.abs() > wrap {
                let w = if s.motor_rad > F::ZERO { wrap } else { -wrap };
                s.motor_rad = s.motor_rad - w;
                s.offset_rad = s.offset_rad + w / self.p.gear_ratio;
            }
        }
        s.phi_prev = Some(phi);
        true
    }

    /// One sample (module doc).
    #[inline]
    pub fn step(&self, s: &mut XPositionState<F>, x: &MonInputs<F>) -> MonitorOutput<F> {
        let fresh = s.link.fresh(x);
        let bad = !x
            .rvdt1_v
            .iter()
            .chain(x.rvdt2_v.iter())
            .chain(x.resolver_sc.iter())
            .all(|v| v.is_finite());
        let t1 = rvdt_position(x.rvdt1_v, self.p.v_ex_v, self.p.sum_tol_v);
        let t2 = rvdt_position(x.rvdt2_v, self.p.v_ex_v, self.p.sum_tol_v);
        let mut u = F::ZERO;
        if !fresh {
            s.phi_prev = None;
            s.anchored = false;
        } else {
            let resolver = self.unwrap_resolver(s, x);
            if let (Some(t1), Some(t2)) = (t1, t2) {
                u = (t1 - t2).abs();
                let evidence = self.classify(s, t1, t2, resolver);
                self.count(s, evidence);
            }
        }
        let th = self.count_th;
        for ((st, b), sensor) in s.stuck_count.iter().zip(s.bias_count).zip(SENSORS) {
            if *st >= th {
                s.isolated.set_sensor(sensor, SensorFault::Stuck);
            }
            if b >= th {
                s.isolated.set_sensor(sensor, SensorFault::Bias);
            }
        }
        s.unattributed |= s.unattributed_count >= th;
        s.flag |= s.unattributed || !s.isolated.is_none();
        let reference = self.reference(s);
        let signals = [
            t1.unwrap_or(F::NAN),
            t2.unwrap_or(F::NAN),
            reference.unwrap_or(F::ZERO),
            if reference.is_some() {
                F::from_f64(1.0)
            } else {
                F::ZERO
            },
        ];
        let count = s
            .stuck_count
            .iter()
            .chain(s.bias_count.iter())
            .copied()
            .chain([s.unattributed_count])
            .max()
            .unwrap_or(0);
        MonitorOutput {
            signals: {
                let mut out = [F::ZERO; MAX_SIGNALS];
                for (o, v) in out.iter_mut().zip(signals) {
                    *o = v;
                }
                out
            },
            u: if bad { F::NAN } else { u },
            count,
            flag: s.flag,
        }
    }

    /// What a fresh sample with both sums whole shows (module doc), and the
    /// anchor's update while the RVDTs agree.
    fn classify(&self, s: &mut XPositionState<F>, t1: F, t2: F, resolver: bool) -> Evidence {
        let n = self.stuck_samples;
        for ((r, p), t) in s.run.iter_mut().zip(s.prev.iter_mut()).zip([t1, t2]) {
            track_run(r, p, t, n);
        }
        let diff = (t1 - t2).abs();
        let half = F::from_f64(0.5);
        if diff <= self.p.pos_tol_rad {
            if resolver && diff <= half * self.p.pos_tol_rad {
                let mean = half * (t1 + t2);
                let err = mean - s.motor_rad / self.p.gear_ratio - s.offset_rad;
                s.offset_rad = if s.anchored {
                    s.offset_rad + self.p.anchor_gain * err
                } else {
                    s.offset_rad + err
                };
                s.anchored = true;
            }
            return Evidence::Health;
        }
        match s.run {
            [r, 0] if r >= n => Evidence::Stuck(0),
            [0, r] if r >= n => Evidence::Stuck(1),
            [0, 0] => match self.reference(s) {
                Some(reference) => {
                    let (d1, d2) = ((t1 - reference).abs(), (t2 - reference).abs());
                    let margin = F::from_f64(2.0) * self.p.ref_tol_rad;
                    if d1 > d2 + margin {
                        Evidence::Bias(0)
                    } else if d2 > d1 + margin {
                        Evidence::Bias(1)
                    } else {
                        Evidence::Unattributed
                    }
                }
                None => Evidence::Unattributed,
            },
            _ => Evidence::Hold,
        }
    }

    /// The counters' update for `evidence`.
    fn count(&self, s: &mut XPositionState<F>, evidence: Evidence) {
        let th = self.count_th;
        if evidence == Evidence::Hold {
            return;
        }
        for j in 0..2 {
            if let (Some(st), Some(b)) = (s.stuck_count.get_mut(j), s.bias_count.get_mut(j)) {
                if evidence == Evidence::Stuck(j) {
                    up(st, th);
                } else {
                    down(st);
                }
                if evidence == Evidence::Bias(j) {
                    up(b, th);
                } else {
                    down(b);
                }
            }
        }
        if evidence == Evidence::Unattributed {
            up(&mut s.unattributed_count, th);
        } else {
            down(&mut s.unattributed_count);
        }
    }
}

impl<F: Float> Monitor<F> for XPositionMonitor<F> {
    type State = XPositionState<F>;
    type Params = XPositionParams<F>;

    const NAME: &'static str = "xposition";
    const LABEL: &'static str = "XPM";
    const SIGNALS: &'static [Signal] = &[
        Signal {
            suffix: "theta1_rad",
            doc: "RVDT1's position, rad (NaN when its sum is broken)",
        },
        Signal {
            suffix: "theta2_rad",
            doc: "RVDT2's position, rad (NaN when its sum is broken)",
        },
        Signal {
            suffix: "theta_ref_rad",
            doc: "the resolver-derived lever position, rad (0 when not anchored)",
        },
        Signal {
            suffix: "anchored",
            doc: "1 when the resolver-derived reference is anchored",
        },
    ];
    const INPUTS: &'static [Input] = &[
        Input::Rvdt1A,
        Input::Rvdt1B,
        Input::Rvdt2A,
        Input::Rvdt2B,
        Input::ResolverSin,
        Input::ResolverCos,
        Input::LinkSeq,
        Input::ConAlive,
    ];
    const PARAMS: &'static [ParamInfo] = &[
        ParamInfo {
            key: "pos_tol_rad",
            unit: "rad",
            doc: "largest mismatch of two healthy RVDTs",
        },
        ParamInfo {
            key: "gear_ratio",
            unit: "-",
            doc: "gearbox ratio, motor angle over lever angle",
        },
        ParamInfo {
            key: "ref_tol_rad",
            unit: "rad",
            doc: "largest error of the resolver-derived reference after anchoring",
        },
        ParamInfo {
            key: "anchor_gain",
            unit: "-",
            doc: "gain per sample of the reference's anchor filter",
        },
        ParamInfo {
            key: "v_ex_v",
            unit: "V",
            doc: "RVDT excitation: the sum of a healthy RVDT's secondaries",
        },
        ParamInfo {
            key: "sum_tol_v",
            unit: "V",
            doc: "largest break of a healthy RVDT's sum",
        },
        ParamInfo {
            key: "sc_tol",
            unit: "-",
            doc: "largest break of a healthy resolver's sin^2 + cos^2",
        },
        ParamInfo {
            key: "stuck_samples",
            unit: "-",
            doc: "samples a position must be unchanged to be stuck (an integer)",
        },
        ParamInfo {
            key: "count_th",
            unit: "-",
            doc: "counter value that isolates a fault (an integer)",
        },
    ];
    const LANE_KEYS: &'static [&'static str] = &[];
    const ROLE: Role = Role::Isolator;

    fn default_params() -> XPositionParams<F> {
        XPositionParams::default_params()
    }

    fn param(p: &XPositionParams<F>, key: &str) -> Option<F> {
        let mut q = *p;
        Self::field(&mut q, key).map(|f| *f)
    }

    fn set_param(p: &mut XPositionParams<F>, key: &str, value: F) -> bool {
        match Self::field(p, key) {
            Some(f) => {
                *f = value;
                true
            }
            None => false,
        }
    }

    fn new(_lane: &LaneParams<F>, p: &XPositionParams<F>) -> Result<Self, ParamError> {
        XPositionMonitor::new(*p)
    }

    #[inline(always)]
    fn step(&self, state: &mut XPositionState<F>, x: &MonInputs<F>) -> MonitorOutput<F> {
        XPositionMonitor::step(self, state, x)
    }

    #[inline(always)]
    fn sample_is_valid(&self, x: &MonInputs<F>) -> bool {
        x.rvdt1_v
            .iter()
            .chain(x.rvdt2_v.iter())
            .chain(x.resolver_sc.iter())
            .all(|v| v.is_finite())
    }

    #[inline(always)]
    fn u_th(&self) -> F {
        self.p.pos_tol_rad
    }

    #[inline(always)]
    fn lat(&self) -> u16 {
        self.count_th
    }

    #[inline(always)]
    fn flag(state: &XPositionState<F>) -> bool {
        state.flag
    }

    #[inline(always)]
    fn isolation(state: &XPositionState<F>) -> Isolation {
        state.isolated
    }

    #[inline(always)]
    fn latch(&self, state: &mut XPositionState<F>) {
        // Name what the counters had started to see, stuck first; the rest
        // stays unattributed.
        for ((st, b), sensor) in state.stuck_count.iter().zip(state.bias_count).zip(SENSORS) {
            if *st > 0 {
                state.isolated.set_sensor(sensor, SensorFault::Stuck);
            } else if b > 0 {
                state.isolated.set_sensor(sensor, SensorFault::Bias);
            }
        }
        state.unattributed |= state.unattributed_count > 0;
        state.flag = true;
    }
}

impl<F: Float> XPositionMonitor<F> {
    /// The field of the key `key`.
    fn field<'a>(p: &'a mut XPositionParams<F>, key: &str) -> Option<&'a mut F> {
        Some(match key {
            "pos_tol_rad" => &mut p.pos_tol_rad,
            "gear_ratio" => &mut p.gear_ratio,
            "ref_tol_rad" => &mut p.ref_tol_rad,
            "anchor_gain" => &mut p.anchor_gain,
            "v_ex_v" => &mut p.v_ex_v,
            "sum_tol_v" => &mut p.sum_tol_v,
            "sc_tol" => &mut p.sc_tol,
            "stuck_samples" => &mut p.stuck_samples,
            "count_th" => &mut p.count_th,
            _ => return None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transducer::tests::{Rng, motion, resolver, rvdt};

    #[derive(Clone, Copy, PartialEq, Debug)]
    enum Fault {
        Bias(f64),
        Stuck,
        Open,
    }

    /// `n` samples of a moving lever (up to 0.34 rad per sample at the
    /// motor), its gearbox's compliance wandering by ±0.3 mrad; RVDT `j`
    /// (0, 1) fails as `fault` at sample `at`; the link is lost over
    /// `lost`.
    fn run(
        n: usize,
        fault: Option<(usize, Fault)>,
        at: usize,
        lost: core::ops::Range<usize>,
        seed: u64,
    ) -> (XPositionState<f64>, usize) {
        let m = XPositionMonitor::new(XPositionParams::default_params()).unwrap();
        let mut s = XPositionState::default();
        let mut rng = Rng(seed);
        let mut first = usize::MAX;
        let mut x = MonInputs::ptm(0.0, 0.0, 28.0);
        let mut frozen = [[0.0; 2]; 2];
        for j in 0..n {
            let (theta, phi) = motion(j);
            let t = j as f64 * 0.004;
            let drift = 2e-7 * t;
            let compliance = 3e-4 * (0.9 * t).sin();
            let mut v = [
                rvdt(&mut rng, theta, 1e-4 + drift),
                rvdt(&mut rng, theta, -drift),
            ];
            if let Some((k, f)) = fault.filter(|_| j >= at) {
                match f {
                    Fault::Bias(b) => v[k] = rvdt(&mut rng, theta, b),
                    Fault::Stuck => v[k] = frozen[k],
                    Fault::Open => v[k][0] = 0.0,
                }
            }
            frozen = v;
            if !lost.contains(&j) {
                x.link_seq = (j % 65536) as f64;
                x.con_alive = (j % 65536) as f64;
                x.rvdt1_v = v[0];
                x.resolver_sc = resolver(&mut rng, phi + 80.0 * compliance + 1.0);
            }
            x.rvdt2_v = v[1];
            if m.step(&mut s, &x).flag && first == usize::MAX {
                first = j;
            }
        }
        (s, first)
    }

    #[test]
    fn healthy_noisy_rvdts_never_flag_and_the_reference_follows() {
        for seed in 1..4 {
            let (s, first) = run(100_000, None, 0, 0..0, seed);
            assert_eq!(first, usize::MAX, "seed {seed}");
            assert!(s.anchored);
        }
        // The reference tracks the lever at full motor speed.
        let m = XPositionMonitor::new(XPositionParams::<f64>::default_params()).unwrap();
        let mut s = XPositionState::default();
        let mut x = MonInputs::ptm(0.0, 0.0, 28.0);
        for j in 0..2000 {
            // A triangle within ±0.45 rad at 0.34 rad per sample at the motor.
            let ramp = (0.34 / 80.0 * j as f64) % 1.8;
            let theta = if ramp < 0.9 { ramp - 0.45 } else { 1.35 - ramp };
            x.link_seq = j as f64;
            x.con_alive = j as f64;
            let v = [3.0 * (1.0 + theta / 0.6), 3.0 * (1.0 - theta / 0.6)];
            x.rvdt1_v = v;
            x.rvdt2_v = v;
            x.resolver_sc = [(80.0 * theta).sin(), (80.0 * theta).cos()];
            m.step(&mut s, &x);
            if j == 0 {
                continue;
            }
            let r = m.reference(&s).unwrap();
            assert!((r - theta).abs() < 1e-6, "{j}: {r} {theta}");
        }
    }

    #[test]
    fn a_bias_and_a_stuck_rvdt_of_each_lane_are_isolated() {
        for (k, sensor) in SENSORS.into_iter().enumerate() {
            for (fault, kind, within) in [
                (Fault::Bias(0.01), SensorFault::Bias, 30),
                (Fault::Bias(-0.006), SensorFault::Bias, 30),
                (Fault::Stuck, SensorFault::Stuck, 300),
            ] {
                let (s, first) = run(3000, Some((k, fault)), 1000, 0..0, 9);
                let mut want = Isolation::NONE;
                want.set_sensor(sensor, kind);
                assert_eq!(s.isolated, want, "{k} {fault:?}");
                assert!(
                    first > 1000 && first < 1000 + within,
                    "{k} {fault:?}: {first}"
                );
                assert!(!s.unattributed, "{k} {fault:?}");
            }
        }
    }

    #[test]
    fn an_open_rvdt_is_left_to_the_transducer_monitor() {
        for k in 0..2 {
            let (s, first) = run(3000, Some((k, Fault::Open)), 1000, 0..0, 4);
            assert_eq!(first, usize::MAX);
            assert!(s.isolated.is_none());
        }
    }

    #[test]
    fn without_a_reference_a_bias_is_flagged_unattributed() {
        // The link lost over samples 900..1100, the bias from 1000: when the
        // link returns the RVDTs disagree, and the reference is not
        // anchored.
        let (s, first) = run(3000, Some((0, Fault::Bias(0.01))), 1000, 900..1100, 2);
        assert!(s.isolated.is_none() && s.unattributed, "{s:?}");
        assert!(first > 1100 && first < 1130, "{first}");
        // A bias just above the tolerance, with the reference anchored: its
        // error (the compliance's 0.3 mrad here) is well below
        // `ref_tol_rad`, so it is told, and never the other way round.
        for (k, sensor) in SENSORS.into_iter().enumerate() {
            let (s, _) = run(3000, Some((k, Fault::Bias(0.0035))), 1000, 0..0, 2);
            let mut want = Isolation::NONE;
            want.set_sensor(sensor, SensorFault::Bias);
            assert_eq!(s.isolated, want);
        }
    }

    #[test]
    fn a_stale_link_holds_and_is_never_a_stuck_rvdt1() {
        let (s, first) = run(20_000, None, 0, 1000..15_000, 6);
        assert_eq!(first, usize::MAX);
        assert!(s.isolated.is_none() && s.anchored);
    }

    #[test]
    fn bad_samples_hold_and_hide_nothing() {
        let m = XPositionMonitor::new(XPositionParams::<f64>::default_params()).unwrap();
        let mut s = XPositionState::default();
        let mut x = MonInputs::ptm(0.0, 0.0, 28.0);
        for j in 0..500 {
            x.link_seq = j as f64;
            x.con_alive = j as f64;
            x.rvdt1_v = [f64::NAN, 3.0];
            x.rvdt2_v = [3.0, 3.0];
            x.resolver_sc = [f64::NAN, 1.0];
            assert!(m.step(&mut s, &x).u.is_nan());
        }
        assert!(!s.flag && !s.anchored);
        assert!(!m.sample_is_valid(&x));
        // Each RVDT non-finite for good, the other healthy: left to the
        // transducer monitor, nothing named here.
        for k in 0..2 {
            let mut s = XPositionState::default();
            let mut rng = Rng(4);
            for j in 0..3000 {
                let (theta, phi) = motion(j);
                x.link_seq = j as f64;
                x.con_alive = j as f64;
                x.rvdt1_v = rvdt(&mut rng, theta, 0.0);
                x.rvdt2_v = rvdt(&mut rng, theta, 0.0);
                x.resolver_sc = resolver(&mut rng, phi);
                if j >= 1000 {
                    let v = if k == 0 {
                        &mut x.rvdt1_v
                    } else {
                        &mut x.rvdt2_v
                    };
                    v[j % 2] = [f64::NAN, f64::INFINITY][j / 2 % 2];
                }
                assert!(!m.step(&mut s, &x).flag, "{k} {j}");
            }
        }
        // A stuck RVDT2 between bad samples is still isolated.
        let mut s = XPositionState::default();
        let mut rng = Rng(3);
        for j in 0..300 {
            let theta = 0.001 * j as f64;
            x.link_seq = j as f64;
            x.con_alive = j as f64;
            x.rvdt1_v = if j % 3 == 0 {
                [f64::INFINITY, 3.0]
            } else {
                rvdt(&mut rng, theta, 0.0)
            };
            x.rvdt2_v = [3.0, 3.0];
            x.resolver_sc = [(80.0 * theta).sin(), (80.0 * theta).cos()];
            m.step(&mut s, &x);
        }
        assert_eq!(
            s.isolated.sensor_fault(Sensor::Rvdt2),
            Some(SensorFault::Stuck)
        );
    }

    #[test]
    fn it_runs_on_f32() {
        let m = XPositionMonitor::<f32>::new(XPositionParams::default_params()).unwrap();
        let mut s = XPositionState::default();
        let mut x = MonInputs::<f32>::ptm(0.0, 0.0, 28.0);
        for j in 0..2000u16 {
            let theta = 0.4 * (0.003 * f32::from(j)).sin();
            x.link_seq = f32::from(j);
            x.con_alive = f32::from(j);
            let v = [3.0 * (1.0 + theta / 0.6), 3.0 * (1.0 - theta / 0.6)];
            x.rvdt1_v = v;
            x.rvdt2_v = v;
            x.resolver_sc = [(80.0 * theta).sin(), (80.0 * theta).cos()];
            assert!(!m.step(&mut s, &x).flag);
            if j > 0 {
                assert!((m.reference(&s).unwrap() - theta).abs() < 1e-4);
            }
        }
    }

    #[test]
    fn parameters_are_validated_by_name() {
        let p = XPositionParams::<f64>::default_params();
        for (key, v) in [
            ("pos_tol_rad", 0.0),
            ("gear_ratio", 0.5),
            ("gear_ratio", f64::INFINITY),
            ("ref_tol_rad", 0.01),
            ("anchor_gain", 1.5),
            ("v_ex_v", -6.0),
            ("sum_tol_v", 3.0),
            ("sc_tol", 1.0),
            ("stuck_samples", 0.0),
            ("count_th", 3.5),
        ] {
            let mut q = p;
            assert!(XPositionMonitor::<f64>::set_param(&mut q, key, v));
            let e = XPositionMonitor::new(q).unwrap_err();
            assert_eq!(e.field(), key, "{key}: {e:?}");
        }
        assert_eq!(XPositionMonitor::<f64>::param(&p, "gear_ratio"), Some(80.0));
        assert_eq!(XPositionMonitor::<f64>::param(&p, "lat"), None);
        let mut q = p;
        assert!(XPositionMonitor::<f64>::set_param(
            &mut q,
            "gear_ratio",
            -80.0
        ));
        assert!(XPositionMonitor::new(q).is_ok());
        let m = XPositionMonitor::new(p).unwrap();
        let mut s = XPositionState::default();
        s.bias_count[1] = 2;
        m.latch(&mut s);
        assert_eq!(
            s.isolated.sensor_fault(Sensor::Rvdt2),
            Some(SensorFault::Bias)
        );
        assert!(XPositionMonitor::<f64>::flag(&s));
    }
}
