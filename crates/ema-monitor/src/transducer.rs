//! The in-lane transducer monitor, TDM (item 4 of the paper's list of
//! health monitors): each position transducer's signals against the
//! identity they satisfy whatever the position.
//!
//! - **The RVDTs:** the demodulated secondaries of a healthy RVDT sum to
//!   its excitation, `v_a + v_b = v_ex_v` (default 6.0 V), at every
//!   position, bias or drift included (a position offset moves both
//!   secondaries, their sum unchanged). An open secondary reads 0 V: the sum
//!   falls by the lost secondary's voltage, `(v_ex_v / 2)(1 + theta / 0.6)`
//!   for `v_a`, at least 0.38 V within the ±0.524 rad end stroke.
//!   `sum_tol_v` (default 0.15 V, 2.5 % of the excitation: room for the
//!   excitation's regulation, far above the noise) keeps the check blind
//!   only beyond -0.57 rad for an open `v_a` (+0.57 rad for `v_b`), outside
//!   the stroke.
//! - **The resolver:** `sin^2 + cos^2 = 1` within `sc_tol` (default 0.1:
//!   the windings' amplitude mismatch within ±5 %, far above the noise). An
//!   open sine winding reads 0, so the identity reads `cos^2 phi`: it breaks
//!   by `sin^2 phi`, which exceeds `sc_tol` only while `|sin phi| >
//!   sqrt(sc_tol)` = 0.32, the shaft angle more than 18° away from 0 and
//!   from pi. That is physics, not the monitor's choice: at 0 and pi a
//!   healthy sine winding reads 0 too. A motor at rest near those angles
//!   hides the fault until it turns (80 % of the angles show it, so a
//!   turning motor's counter climbs: +2 on four samples in five, -1 on
//!   one). An open cosine winding breaks it likewise, away from ±pi/2: it
//!   too is `sensor_open:resolver`.
//! - A stuck or biased transducer keeps its identity: the cross-lane
//!   position monitor ([`crate::XPositionMonitor`]) sees those.
//!
//! RVDT2 is the MON lane's own; RVDT1 and the resolver are the CON lane's,
//! over the link, and their checks hold (no counter moves) while the link's
//! data are stale (not fresh by the watchdog's rule: both counters valid,
//! the frame counter advanced by a step, the alive counter moved,
//! [`crate::cross::LinkWatch`]): their
//! frozen values satisfy the identity or not as they did, and a link loss
//! is never taken for a transducer fault.
//!
//! **A bad sample** (a non-finite secondary, sine or cosine: a
//! non-finite identity) holds that transducer's counter and reports a NaN
//! residual: one missing value names nothing. A hold never lowers a
//! counter, so the evidence between bad samples accumulates (an open
//! winding with every other sample NaN is still named).
//!
//! **A transducer lost to non-finite readings** is named `sensor_open`:
//! each has a bad-sample counter, up 2 on a non-finite identity, down 1
//! on a finite one ([`crate::cross::bad_count`], leaky as the evidence
//! counters are), and one that reaches `count_th` is isolated open,
//! latched: a steady non-finite stream in `ceil(count_th / 2)` samples
//! (default 5, 20 ms: as many as an open winding's evidence needs from a
//! counter at 0), and one non-finite on more than one sample in three
//! (four in five, one in two) too. This monitor owns the three transducers' non-finite
//! streams: the cross-lane position monitor holds while an RVDT's sum is
//! broken or not finite ([`crate::XPositionMonitor`]), so one NaN stream
//! is named once, here. RVDT2's counter counts every sample; RVDT1's and the
//! resolver's count the fresh samples only and hold over stale ones: a
//! fresh frame was sent by the link and written by a live CON lane, so a
//! non-finite value in it is the CON lane's transducer's (as for the
//! CON-lane current sensors, [`crate::XCurrentMonitor`]); garbage link
//! counters leave the frame stale, the watchdog's to name.
//!
//! Each transducer has a counter, up by 2 on evidence, down by 1 on a
//! sample that satisfies the identity, within `[0, count_th]`; at
//! `count_th` it isolates `sensor_open` on that transducer (latched). The
//! residual `u` is the largest of the three breaks, each over its tolerance
//! (threshold 1); the signals are the breaks themselves.

use crate::cross::{LinkWatch, bad_count, down, up};
use crate::lane::{Input, LaneParams, MAX_SIGNALS, MonInputs, Monitor, MonitorOutput};
use crate::lane::{ParamInfo, Role, Signal};
use crate::mode::{Isolation, Sensor, SensorFault};
use crate::params::positive;
use crate::persist::count_threshold;
use crate::{Float, ParamError};

/// The transducers it checks, in the order of its counters.
const SENSORS: [Sensor; 3] = [Sensor::Rvdt1, Sensor::Rvdt2, Sensor::Resolver];

/// The transducer monitor's parameters (`[monitor.transducer]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransducerParams<F> {
    /// The RVDTs' excitation, the sum of their secondaries, V (> 0).
    pub v_ex_v: F,
    /// The largest break of a healthy RVDT's sum, V (> 0, below `v_ex_v / 2`).
    pub sum_tol_v: F,
    /// The largest break of a healthy resolver's `sin^2 + cos^2`, in (0, 1).
    pub sc_tol: F,
    /// The counter value that isolates a fault (an integer, 3 to 1000).
    pub count_th: F,
}

impl<F: Float> TransducerParams<F> {
    /// The defaults (module doc): 6.0 V, 0.15 V, 0.1, 10.
    #[must_use]
    pub fn default_params() -> Self {
        Self {
            v_ex_v: F::from_f64(6.0),
            sum_tol_v: F::from_f64(0.15),
            sc_tol: F::from_f64(0.1),
            count_th: F::from_f64(10.0),
        }
    }
}

/// The transducer monitor (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransducerMonitor<F> {
    p: TransducerParams<F>,
    count_th: u16,
}

/// The transducer monitor's state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TransducerState<F> {
    /// The link's counters at the previous sample.
    pub link: LinkWatch<F>,
    /// Open counters, `[rvdt1, rvdt2, resolver]`.
    pub open_count: [u16; 3],
    /// Each identity's bad-sample counter (RVDT1 and the resolver: over
    /// fresh samples), up 2 on a non-finite one, down 1 on a finite one,
    /// up to `count_th`.
    pub bad_run: [u16; 3],
    /// What the monitor has isolated (latched).
    pub isolated: Isolation,
}

impl<F: Float> TransducerMonitor<F> {
    /// A validated monitor.
    pub fn new(p: TransducerParams<F>) -> Result<Self, ParamError> {
        positive("v_ex_v", p.v_ex_v)?;
        positive("sum_tol_v", p.sum_tol_v)?;
        if p.sum_tol_v >= p.v_ex_v * F::from_f64(0.5) {
            return Err(ParamError::Range("sum_tol_v", "below v_ex_v / 2"));
        }
        positive("sc_tol", p.sc_tol)?;
        if p.sc_tol >= F::from_f64(1.0) {
            return Err(ParamError::Range("sc_tol", "below 1"));
        }
        let count_th = count_threshold("count_th", p.count_th)?;
        Ok(Self { p, count_th })
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &TransducerParams<F> {
        &self.p
    }

    /// One sample (module doc).
    #[inline]
    pub fn step(&self, s: &mut TransducerState<F>, x: &MonInputs<F>) -> MonitorOutput<F> {
        let fresh = s.link.fresh(x);
        let [si, co] = x.resolver_sc;
        // The breaks, each `None` when not checked this sample and NaN for
        // a bad one.
        let rvdt = |[va, vb]: [F; 2]| va + vb - self.p.v_ex_v;
        let breaks = [
            fresh.then(|| rvdt(x.rvdt1_v)),
            Some(rvdt(x.rvdt2_v)),
            fresh.then(|| si * si + co * co - F::from_f64(1.0)),
        ];
        let tols = [self.p.sum_tol_v, self.p.sum_tol_v, self.p.sc_tol];
        let mut u = F::ZERO;
        let mut bad = false;
        let mut signals = [F::ZERO; MAX_SIGNALS];
        for (k, ((b, tol), sensor)) in breaks.iter().zip(tols).zip(SENSORS).enumerate() {
            let (Some(b), Some(cnt), Some(run)) =
                (*b, s.open_count.get_mut(k), s.bad_run.get_mut(k))
            else {
                continue;
            };
            if let Some(sig) = signals.get_mut(k) {
                *sig = b;
            }
            if bad_count(run, b.is_finite(), self.count_th) {
                s.isolated.set_sensor(sensor, SensorFault::Open);
            }
            if !b.is_finite() {
                bad = true;
                continue;
            }
            let r = b.abs() / tol;
            if r > u {
                u = r;
            }
            if b.abs() > tol {
                up(cnt, self.count_th);
            } else {
                down(cnt);
            }
            if *cnt >= self.count_th {
                s.isolated.set_sensor(sensor, SensorFault::Open);
            }
        }
        MonitorOutput {
            signals,
            u: if bad { F::NAN } else { u },
            count: self.count(s),
            flag: !s.isolated.is_none(),
        }
    }
}

impl<F: Float> TransducerMonitor<F> {
    /// The largest counter, the bad-sample counters included.
    fn count(&self, s: &TransducerState<F>) -> u16 {
        let runs = s.bad_run.iter().map(|r| (*r).min(self.count_th));
        s.open_count.iter().copied().chain(runs).max().unwrap_or(0)
    }
}

impl<F: Float> Monitor<F> for TransducerMonitor<F> {
    type State = TransducerState<F>;
    type Params = TransducerParams<F>;

    const NAME: &'static str = "transducer";
    const LABEL: &'static str = "TDM";
    const SIGNALS: &'static [Signal] = &[
        Signal {
            suffix: "rvdt1_sum_v",
            doc: "RVDT1's secondaries' sum minus the excitation, V (0 when stale)",
        },
        Signal {
            suffix: "rvdt2_sum_v",
            doc: "RVDT2's secondaries' sum minus the excitation, V",
        },
        Signal {
            suffix: "resolver_sc",
            doc: "the resolver's sin^2 + cos^2 - 1 (0 when stale)",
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
            key: "count_th",
            unit: "-",
            doc: "counter value that isolates a fault (an integer)",
        },
    ];
    const LANE_KEYS: &'static [&'static str] = &[];
    const ROLE: Role = Role::Isolator;

    fn default_params() -> TransducerParams<F> {
        TransducerParams::default_params()
    }

    fn param(p: &TransducerParams<F>, key: &str) -> Option<F> {
        Some(match key {
            "v_ex_v" => p.v_ex_v,
            "sum_tol_v" => p.sum_tol_v,
            "sc_tol" => p.sc_tol,
            "count_th" => p.count_th,
            _ => return None,
        })
    }

    fn set_param(p: &mut TransducerParams<F>, key: &str, value: F) -> bool {
        let field = match key {
            "v_ex_v" => &mut p.v_ex_v,
            "sum_tol_v" => &mut p.sum_tol_v,
            "sc_tol" => &mut p.sc_tol,
            "count_th" => &mut p.count_th,
            _ => return false,
        };
        *field = value;
        true
    }

    fn new(_lane: &LaneParams<F>, p: &TransducerParams<F>) -> Result<Self, ParamError> {
        TransducerMonitor::new(*p)
    }

    #[inline(always)]
    fn step(&self, state: &mut TransducerState<F>, x: &MonInputs<F>) -> MonitorOutput<F> {
        TransducerMonitor::step(self, state, x)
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
        F::from_f64(1.0)
    }

    #[inline(always)]
    fn lat(&self) -> u16 {
        self.count_th
    }

    #[inline(always)]
    fn flag(state: &TransducerState<F>) -> bool {
        !state.isolated.is_none()
    }

    #[inline(always)]
    fn isolation(state: &TransducerState<F>) -> Isolation {
        state.isolated
    }

    #[inline(always)]
    fn latch(&self, state: &mut TransducerState<F>) {
        // Name every transducer whose counter (or run of non-finite
        // identities) had started; with none, the
        // flag cannot rise (an isolation of nothing would be no isolation).
        for ((c, r), sensor) in state.open_count.iter().zip(state.bad_run).zip(SENSORS) {
            if *c > 0 || r > 0 {
                state.isolated.set_sensor(sensor, SensorFault::Open);
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// xorshift64 and near-Gaussian samples (twelve uniforms).
    pub(crate) struct Rng(pub(crate) u64);
    impl Rng {
        pub(crate) fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        pub(crate) fn normal(&mut self) -> f64 {
            (0..12).map(|_| self.uniform()).sum::<f64>() - 6.0
        }
    }

    /// An RVDT's secondaries at `theta` (noise 2e-5 rad, quantum
    /// 1.2/65536 rad, offset `bias`).
    pub(crate) fn rvdt(rng: &mut Rng, theta: f64, bias: f64) -> [f64; 2] {
        let q = 1.2 / 65536.0;
        let t = ((theta + bias + 2e-5 * rng.normal()) / q).round() * q;
        [3.0 * (1.0 + t / 0.6), 3.0 * (1.0 - t / 0.6)]
    }

    /// The resolver's `[sin, cos]` at motor angle `phi` (wrapped, noise
    /// 5e-5 rad, quantum 2 pi / 16384).
    pub(crate) fn resolver(rng: &mut Rng, phi: f64) -> [f64; 2] {
        use core::f64::consts::{PI, TAU};
        let q = TAU / 16384.0;
        let p = ((phi + 5e-5 * rng.normal()) / q).round() * q;
        let w = (p + PI).rem_euclid(TAU) - PI;
        [w.sin(), w.cos()]
    }

    /// A lever moving within the stroke and its motor (gear ratio 80), at
    /// sample `j`: `(theta, phi)`.
    pub(crate) fn motion(j: usize) -> (f64, f64) {
        let t = j as f64 * 0.004;
        let theta = 0.45 * (0.7 * t).sin() + 0.05 * (5.0 * t).sin();
        (theta, 80.0 * theta)
    }

    /// `n` samples; `open` (if any) fails open at sample 200: `0` RVDT1's
    /// `v_a`, `1` RVDT2's, `2` the resolver's sine winding.
    fn run(n: usize, open: Option<usize>, seed: u64) -> (TransducerState<f64>, usize) {
        let m = TransducerMonitor::new(TransducerParams::default_params()).unwrap();
        let mut s = TransducerState::default();
        let mut rng = Rng(seed);
        let mut first = usize::MAX;
        for j in 0..n {
            let (theta, phi) = motion(j);
            let mut x = MonInputs::ptm(0.0, theta, 28.0);
            x.link_seq = (j % 65536) as f64;
            x.con_alive = (j % 65536) as f64;
            x.rvdt1_v = rvdt(&mut rng, theta, 1e-4);
            x.rvdt2_v = rvdt(&mut rng, theta, -1e-5);
            x.resolver_sc = resolver(&mut rng, phi);
            if j >= 200 {
                match open {
                    Some(0) => x.rvdt1_v[0] = 0.0,
                    Some(1) => x.rvdt2_v[0] = 0.0,
                    Some(2) => x.resolver_sc[0] = 0.0,
                    _ => {}
                }
            }
            if m.step(&mut s, &x).flag && first == usize::MAX {
                first = j;
            }
        }
        (s, first)
    }

    #[test]
    fn healthy_noisy_transducers_never_flag() {
        for seed in 1..4 {
            let (s, first) = run(100_000, None, seed);
            assert_eq!(first, usize::MAX);
            assert!(s.isolated.is_none());
        }
    }

    #[test]
    fn an_open_winding_of_each_transducer_is_isolated() {
        for (k, sensor) in SENSORS.iter().enumerate() {
            let (s, first) = run(1000, Some(k), 5);
            let mut want = Isolation::NONE;
            want.set_sensor(*sensor, SensorFault::Open);
            assert_eq!(s.isolated, want, "{}", sensor.name());
            assert!(first > 200 && first < 230, "{}: {first}", sensor.name());
        }
    }

    #[test]
    fn an_open_sine_winding_shows_only_away_from_0_and_pi() {
        let m = TransducerMonitor::new(TransducerParams::<f64>::default_params()).unwrap();
        for (phi, seen) in [(0.1, false), (3.1, false), (1.0, true), (-2.0, true)] {
            let mut s = TransducerState::default();
            let mut x = MonInputs::ptm(0.0, 0.0, 28.0);
            x.rvdt1_v = [3.0, 3.0];
            x.rvdt2_v = [3.0, 3.0];
            for j in 0..100 {
                x.link_seq = j as f64;
                x.con_alive = j as f64;
                x.resolver_sc = [0.0, f64::cos(phi)];
                m.step(&mut s, &x);
            }
            let got = s.isolated.sensor_fault(Sensor::Resolver) == Some(SensorFault::Open);
            assert_eq!(got, seen, "phi {phi}");
        }
    }

    #[test]
    fn a_stale_link_holds_the_con_lane_s_transducers() {
        let m = TransducerMonitor::new(TransducerParams::<f64>::default_params()).unwrap();
        let mut s = TransducerState::default();
        let mut x = MonInputs::ptm(0.0, 0.0, 28.0);
        x.rvdt2_v = [3.0, 3.0];
        // The link's last frame carried broken values: held, never counted.
        x.rvdt1_v = [0.0, 3.0];
        x.resolver_sc = [0.0, 0.0];
        x.link_seq = 7.0;
        x.con_alive = 7.0;
        for _ in 0..500 {
            let o = m.step(&mut s, &x);
            assert!(!o.flag);
        }
        assert_eq!(s.open_count, [0; 3]);
        // RVDT2, the MON lane's own, is checked whatever the link.
        x.rvdt2_v = [3.0, 0.0];
        for _ in 0..5 {
            m.step(&mut s, &x);
        }
        assert_eq!(
            s.isolated.sensor_fault(Sensor::Rvdt2),
            Some(SensorFault::Open)
        );
        assert_eq!(s.isolated.sensor_fault(Sensor::Rvdt1), None);
    }

    /// A fresh, healthy sample `j` of a moving lever.
    fn healthy(rng: &mut Rng, j: usize) -> MonInputs<f64> {
        let (theta, phi) = motion(j);
        let mut x = MonInputs::ptm(0.0, theta, 28.0);
        x.link_seq = (j % 65536) as f64;
        x.con_alive = (j % 65536) as f64;
        x.rvdt1_v = rvdt(rng, theta, 1e-4);
        x.rvdt2_v = rvdt(rng, theta, -1e-5);
        x.resolver_sc = resolver(rng, phi);
        x
    }

    #[test]
    fn bad_samples_hold_and_hide_nothing() {
        let m = TransducerMonitor::new(TransducerParams::<f64>::default_params()).unwrap();
        // Every third sample bad, on each input in turn: nothing named (one
        // in two would be a transducer lost to non-finite readings).
        let mut s = TransducerState::default();
        let mut rng = Rng(3);
        m.step(&mut s, &healthy(&mut rng, 0));
        for j in 1..6000 {
            let mut x = healthy(&mut rng, j);
            if j % 3 == 0 {
                let v = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][j / 3 % 3];
                match j / 12 % 6 {
                    0 => x.rvdt1_v[0] = v,
                    1 => x.rvdt1_v[1] = v,
                    2 => x.rvdt2_v[0] = v,
                    3 => x.rvdt2_v[1] = v,
                    4 => x.resolver_sc[0] = v,
                    _ => x.resolver_sc[1] = v,
                }
                assert!(m.step(&mut s, &x).u.is_nan());
            } else {
                m.step(&mut s, &x);
            }
        }
        assert!(s.isolated.is_none(), "{s:?}");
        let mut x = healthy(&mut rng, 0);
        x.rvdt2_v[1] = f64::NAN;
        assert!(!m.sample_is_valid(&x));
        // An open winding of each transducer between NaN samples is still
        // isolated, as itself alone.
        for (k, sensor) in SENSORS.into_iter().enumerate() {
            let mut s = TransducerState::default();
            let mut x = MonInputs::ptm(0.0, 0.0, 28.0);
            for j in 0..40 {
                x.link_seq = j as f64;
                x.con_alive = j as f64;
                x.rvdt1_v = [3.0, 3.0];
                x.rvdt2_v = [3.0, 3.0];
                x.resolver_sc = [0.6, 0.8];
                let v = if j % 2 == 0 { f64::NAN } else { 0.0 };
                match k {
                    0 => x.rvdt1_v[0] = v,
                    1 => x.rvdt2_v[0] = v,
                    _ => x.resolver_sc[0] = v,
                }
                m.step(&mut s, &x);
            }
            let mut want = Isolation::NONE;
            want.set_sensor(sensor, SensorFault::Open);
            assert_eq!(s.isolated, want, "{}", sensor.name());
        }
    }

    #[test]
    fn a_transducer_lost_to_non_finite_readings_is_named_open_in_5_samples() {
        let m = TransducerMonitor::new(TransducerParams::<f64>::default_params()).unwrap();
        for (k, sensor) in SENSORS.into_iter().enumerate() {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                for input in 0..2 {
                    let mut s = TransducerState::default();
                    let mut rng = Rng(5);
                    let mut first = None;
                    for j in 0..300 {
                        let mut x = healthy(&mut rng, j);
                        if j >= 100 {
                            match k {
                                0 => x.rvdt1_v[input] = bad,
                                1 => x.rvdt2_v[input] = bad,
                                _ => x.resolver_sc[input] = bad,
                            }
                        }
                        if m.step(&mut s, &x).flag && first.is_none() {
                            first = Some(j);
                        }
                    }
                    let mut want = Isolation::NONE;
                    want.set_sensor(sensor, SensorFault::Open);
                    assert_eq!(s.isolated, want, "{} {bad}", sensor.name());
                    assert_eq!(first, Some(104), "{} {bad}", sensor.name());
                }
            }
        }
        // The CON lane's transducers in stale frames (a lost link, a hung
        // CON lane, garbage counters): not theirs, nothing named; RVDT2
        // is the MON lane's own and is named whatever the link.
        for case in 0..3 {
            let mut s = TransducerState::default();
            let mut rng = Rng(6);
            for j in 0..1000 {
                let mut x = healthy(&mut rng, j);
                if j >= 100 {
                    x.rvdt1_v = [f64::NAN; 2];
                    x.resolver_sc = [f64::NAN; 2];
                    match case {
                        0 => x.link_seq = 99.0,
                        1 => x.con_alive = 99.0,
                        _ => (x.link_seq, x.con_alive) = (f64::NAN, f64::NAN),
                    }
                }
                if j >= 900 {
                    x.rvdt2_v[0] = f64::NAN;
                }
                m.step(&mut s, &x);
                assert_eq!(s.isolated.is_none(), j < 904, "case {case} at {j}");
            }
            let mut want = Isolation::NONE;
            want.set_sensor(Sensor::Rvdt2, SensorFault::Open);
            assert_eq!(s.isolated, want);
        }
        // Four in five, one in two: named all the same (the counter is
        // leaky); one in three: not.
        for (every, bad_of, named) in [(5, 4, true), (2, 1, true), (3, 1, false)] {
            let mut s = TransducerState::default();
            let mut rng = Rng(8);
            for j in 0..1000 {
                let mut x = healthy(&mut rng, j);
                if j % every < bad_of {
                    x.resolver_sc[1] = f64::NAN;
                }
                m.step(&mut s, &x);
            }
            assert_eq!(s.isolated.is_none(), !named, "{bad_of} in {every}");
        }
        let mut s = TransducerState::default();
        s.bad_run[0] = 1;
        m.latch(&mut s);
        assert_eq!(
            s.isolated.sensor_fault(Sensor::Rvdt1),
            Some(SensorFault::Open)
        );
    }

    #[test]
    fn it_runs_on_f32() {
        let m = TransducerMonitor::<f32>::new(TransducerParams::default_params()).unwrap();
        let mut s = TransducerState::default();
        let mut x = MonInputs::<f32>::ptm(0.0, 0.0, 28.0);
        for j in 0..100u16 {
            x.link_seq = f32::from(j);
            x.con_alive = f32::from(j);
            x.rvdt1_v = [4.5, 1.5];
            x.rvdt2_v = [4.5, 1.5];
            x.resolver_sc = [0.6, 0.8];
            assert!(!m.step(&mut s, &x).flag);
        }
    }

    #[test]
    fn parameters_are_validated_by_name() {
        let p = TransducerParams::<f64>::default_params();
        for (key, v) in [
            ("v_ex_v", 0.0),
            ("sum_tol_v", 3.0),
            ("sum_tol_v", f64::NAN),
            ("sc_tol", 1.0),
            ("count_th", 0.5),
        ] {
            let mut q = p;
            assert!(TransducerMonitor::<f64>::set_param(&mut q, key, v));
            let e = TransducerMonitor::new(q).unwrap_err();
            assert_eq!(e.field(), key, "{key}: {e:?}");
        }
        assert_eq!(TransducerMonitor::<f64>::param(&p, "v_ex_v"), Some(6.0));
        let m = TransducerMonitor::new(p).unwrap();
        let mut s = TransducerState::default();
        s.open_count[2] = 2;
        m.latch(&mut s);
        assert_eq!(
            s.isolated.sensor_fault(Sensor::Resolver),
            Some(SensorFault::Open)
        );
    }
}
