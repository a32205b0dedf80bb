//! The cross-lane current monitor, XCM (item 3 of the paper's list of
//! health monitors): each coil's current as the CON lane's sensor reads it
//! (CS_a1, CS_b1, CS_c1, over the link) against the MON lane's own (CS_a2,
//! CS_b2, CS_c2). Both read the same coil current, at the same sample (a
//! shorted or open coil reads 0 on both), so a persistent mismatch is a
//! failed current sensor on that phase.
//!
//! Per phase and sample, with the link's data fresh (see below), one class
//! of evidence (or none) is taken, and every counter of the phase but the
//! one it raises loses 1: a sample that shows one fault speaks against the
//! others, so sporadic evidence of one class within a persistent mismatch
//! of another cannot accumulate.
//!
//! - **Health:** `|i_con - i_mon| <= i_tol_a` (default 0.1 A: the two
//!   sensors' noise, 3 mA each, their quantum, 2.4 mA, their biases, 2 mA
//!   each, and their drifts, 10 uA/s each, over more than an hour of
//!   flight, with a margin). Every counter of the phase loses 1.
//! - **Evidence of an open sensor** (`sensor_open`): the mismatch, and one
//!   reading exactly 0, for `stuck_samples` samples in a row, while its twin
//!   reads a current more than `i_tol_a` away. A healthy sensor at no
//!   current reads exactly 0 about one sample in three (its noise over its
//!   quantum), so a single zero against a biased twin is no evidence; 25 in
//!   a row are (about once in 10^13 samples).
//! - **Evidence of a stuck sensor** (`sensor_stuck`): the mismatch, and one
//!   reading unchanged, bit for bit, for `stuck_samples` (default 25)
//!   samples while its twin changed at this sample. A healthy sensor
//!   repeats its quantised reading about one sample in four (noise 3 mA
//!   over a 2.4 mA quantum), 25 in a row about once in 10^15 samples. While
//!   one reading is unchanged and its twin changes, but not yet for
//!   `stuck_samples`, the counters hold: it may be stuck, not biased. A
//!   sensor stuck at exactly 0 cannot be told from an open one: it is
//!   isolated as open.
//! - **Evidence of a bias**, the mismatch with both readings moving: the
//!   phase's bias counter counts, and raises the flag **without isolating
//!   a sensor**. A biased CON sensor and a biased MON sensor cannot be told
//!   apart with these signals: the CON lane regulates its own sensor's
//!   reading to the demand, so a CON sensor biased by `+b` leaves the CON
//!   reading on the demand and the true current, which the MON sensor
//!   reads, at `demand - b`; a MON sensor biased by `-b` leaves both the CON
//!   reading and the true current on the demand and the MON reading at
//!   `demand - b`. The currents and the demand are the same, sample for
//!   sample; only the true current differs, and the phase voltage shows it
//!   only through the coil's resistance (which changes by a third over the
//!   temperature range), its inductance and its back-EMF (at 16 pole pairs
//!   the electrical angle is aliased at the 4 ms sample): a model that would
//!   name a healthy sensor as often as the faulty one. Another monitor (the
//!   position monitors: a biased CON sensor torques the motor, a biased MON
//!   sensor does not) may tell them apart.
//! - **Hold** (no counter moves): when both readings are unchanged, when
//!   the link's data are stale, and for a bad sample.
//!
//! **The link.** The CON lane's readings come over the cross-lane link. Its
//! data are fresh when both link counters are valid, the link's frame
//! counter has advanced by a step and the CON lane's alive counter has
//! changed since the last valid sample (the watchdog's rule,
//! [`crate::cross::LinkWatch`]); otherwise (a lost link, a hung CON lane, a
//! link replaying old frames or delivering garbage, the first sample) they
//! are not the CON lane's readings of now, and the monitor holds, so a
//! link loss or a lane hang is never taken for a sensor fault (the runs of
//! unchanged readings are counted over fresh samples only).
//!
//! **A bad sample** (a non-finite reading of either sensor of a phase)
//! holds that phase's counters, is not remembered (the runs of unchanged
//! readings skip it) and reports a NaN residual, as the current monitor
//! does ([`crate::CoilMonitor`]): one bad sample names nothing, since
//! naming a sensor that has not failed would switch its coil off (a lost
//! CON-lane sensor is a lost coil, [`Isolation::lost_coils`]). A hold never
//! lowers a counter, so the evidence between bad samples still accumulates
//! (an open sensor with every other sample NaN is still named), and the
//! lane sees the bad sample ([`Monitor::sample_is_valid`]).
//!
//! **A sensor lost to non-finite readings** is named `sensor_open`: each
//! sensor has a bad-sample counter, up 2 on a non-finite reading, down 1
//! on a finite one ([`crate::cross::bad_count`], leaky as the evidence
//! counters are), and one that reaches `count_th` is isolated open,
//! whatever its twin reads, latched: a steady non-finite stream in
//! `ceil(count_th / 2)` samples (default 5, 20 ms: as many as an open
//! sensor's evidence needs from a counter at 0), and a sensor non-finite
//! on more than one sample in three (four in five, one in two) too. This
//! monitor owns the six current sensors: no other names them (the current
//! monitor and the PSU temperature monitor hold on a non-finite current).
//! A MON-lane sensor's counter counts every sample. A CON-lane sensor's
//! counts the fresh samples only, and holds over stale ones: a fresh frame
//! carries valid counters, a frame counter a step on and an alive counter
//! that moved, so it was sent by the link and written by a live CON lane,
//! and a non-finite
//! current in it is what the CON lane's sensor read, the CON sensor's
//! fault; a link that delivers garbage, or none, or old frames, leaves the
//! frames stale, which the watchdog names (`link_loss`,
//! `lane_hang:con`, [`crate::WatchdogMonitor`]), and never a CON sensor
//! (nor does a replay without the link's columns, NaN there).
//!
//! Each phase has an open and a stuck counter per sensor and a bias
//! counter, up by 2 on evidence, down by 1 on health, within `[0,
//! count_th]` (so one sample cannot isolate: `count_th / 2` samples of
//! evidence are needed); an open or stuck counter that reaches `count_th`
//! isolates that fault on that sensor, latched; the bias counter latches
//! the flag and its phase in [`XCurrentState::unattributed`]. The residual
//! `u` is the largest mismatch `|i_con - i_mon|`, A (its threshold
//! `i_tol_a`), the counter the largest.

use crate::cross::{LinkWatch, bad_count, bits, down, sample_count, track_run, up};
use crate::lane::{Input, LaneParams, MAX_SIGNALS, MonInputs, Monitor, MonitorOutput};
use crate::lane::{ParamInfo, Role, Signal};
use crate::mode::{Isolation, Sensor, SensorFault};
use crate::params::positive;
use crate::persist::count_threshold;
use crate::{Float, ParamError};

/// The cross-lane current monitor's parameters (`[monitor.xcurrent]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct XCurrentParams<F> {
    /// The largest mismatch of two healthy sensors, A (> 0).
    pub i_tol_a: F,
    /// The samples a reading must be unchanged to be stuck (an integer, 2
    /// to 10000).
    pub stuck_samples: F,
    /// The counter value that isolates a fault (an integer, 3 to 1000).
    pub count_th: F,
}

impl<F: Float> XCurrentParams<F> {
    /// The defaults (module doc): 0.1 A, 25 samples, 10.
    #[must_use]
    pub fn default_params() -> Self {
        Self {
            i_tol_a: F::from_f64(0.1),
            stuck_samples: F::from_f64(25.0),
            count_th: F::from_f64(10.0),
        }
    }
}

/// The cross-lane current monitor (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct XCurrentMonitor<F> {
    p: XCurrentParams<F>,
    stuck_samples: u16,
    count_th: u16,
}

/// The cross-lane current monitor's state. Arrays of two are indexed
/// `[con, mon]` ([`crate::Lane`]: CS_x1, CS_x2), arrays of three by phase.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct XCurrentState<F> {
    /// The link's counters at the previous sample.
    pub link: LinkWatch<F>,
    /// The readings at the last fresh, valid sample, per phase `[con, mon]`.
    pub prev: [[Option<F>; 2]; 3],
    /// For how many fresh samples each reading has been unchanged.
    pub run: [[u16; 2]; 3],
    /// Open-sensor counters.
    pub open_count: [[u16; 2]; 3],
    /// Stuck-sensor counters.
    pub stuck_count: [[u16; 2]; 3],
    /// Bias counters (a bias of either sensor: they cannot be told apart).
    pub bias_count: [u16; 3],
    /// Each reading's bad-sample counter (a CON-lane one: over fresh
    /// samples), up 2 on a non-finite reading, down 1 on a finite one, up
    /// to `count_th`.
    pub bad_run: [[u16; 2]; 3],
    /// The phases with a mismatch flagged but not attributed (latched).
    pub unattributed: [bool; 3],
    /// The latched flag: something isolated or flagged.
    pub flag: bool,
    /// What the monitor has isolated (latched).
    pub isolated: Isolation,
}

/// What one sample of one phase shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Evidence {
    /// Nothing: no counter moves.
    Hold,
    /// Sensor `[con, mon][j]` reads exactly 0, its twin a current.
    Open(usize),
    /// Sensor `j` unchanged for `stuck_samples`, its twin moving.
    Stuck(usize),
    /// Both moving, apart.
    Bias,
}

/// The sensors of phase `k`, `[con, mon]`.
fn sensors(k: usize) -> Option<[Sensor; 2]> {
    Some([*Sensor::CS1.get(k)?, *Sensor::CS2.get(k)?])
}

impl<F: Float> XCurrentMonitor<F> {
    /// A validated monitor.
    pub fn new(p: XCurrentParams<F>) -> Result<Self, ParamError> {
        positive("i_tol_a", p.i_tol_a)?;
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
    pub fn params(&self) -> &XCurrentParams<F> {
        &self.p
    }

    /// One sample (module doc).
    #[inline]
    pub fn step(&self, s: &mut XCurrentState<F>, x: &MonInputs<F>) -> MonitorOutput<F> {
        let fresh = s.link.fresh(x);
        let th = self.count_th;
        let mut bad = false;
        let mut u = F::ZERO;
        let mut signals = [F::ZERO; MAX_SIGNALS];
        for k in 0..3 {
            let (Some(&c), Some(&m), Some(names)) =
                (x.i_con_abc_a.get(k), x.i_abc_a.get(k), sensors(k))
            else {
                continue;
            };
            // A sensor lost to non-finite readings: the MON lane's at every
            // sample, the CON lane's at fresh ones (module doc).
            let finite = [c.is_finite(), m.is_finite()];
            if let Some(runs) = s.bad_run.get_mut(k) {
                let lane_fresh = [fresh, true];
                for (((r, &f), &counts), &sensor) in
                    runs.iter_mut().zip(&finite).zip(&lane_fresh).zip(&names)
                {
                    if counts && bad_count(r, f, th) {
                        s.isolated.set_sensor(sensor, SensorFault::Open);
                    }
                }
            }
            if !(finite[0] & finite[1]) {
                bad = true;
                continue;
            }
            let diff = (c - m).abs();
            if let Some(sig) = signals.get_mut(k) {
                *sig = c - m;
            }
            if !fresh {
                continue;
            }
            if diff > u {
                u = diff;
            }
            let (Some(prev), Some(run)) = (s.prev.get_mut(k), s.run.get_mut(k)) else {
                continue;
            };
            let cap = self.stuck_samples;
            for ((r, p), v) in run.iter_mut().zip(prev.iter_mut()).zip([c, m]) {
                track_run(r, p, v, cap);
            }
            let [run_c, run_m] = *run;
            let (Some(open), Some(stuck), Some(bias)) = (
                s.open_count.get_mut(k),
                s.stuck_count.get_mut(k),
                s.bias_count.get_mut(k),
            ) else {
                continue;
            };
            if diff <= self.p.i_tol_a {
                open.iter_mut().chain(stuck.iter_mut()).for_each(down);
                down(bias);
                continue;
            }
            // The mismatch: whose, and how.
            // One class of evidence per sample, the others' counters lose 1.
            let zero = [c, m].map(|v| bits(v) == bits(F::ZERO) || bits(v) == bits(-F::ZERO));
            let n = self.stuck_samples;
            let evidence = match (zero, [run_c, run_m]) {
                ([true, false], [r, _]) if r >= n => Evidence::Open(0),
                ([false, true], [_, r]) if r >= n => Evidence::Open(1),
                (_, [r, 0]) if r >= n => Evidence::Stuck(0),
                (_, [0, r]) if r >= n => Evidence::Stuck(1),
                (_, [0, 0]) => Evidence::Bias,
                // One unchanged (it may be stuck, its run still short), or
                // both: hold.
                _ => Evidence::Hold,
            };
            if evidence != Evidence::Hold {
                for j in 0..2 {
                    if let (Some(o), Some(st)) = (open.get_mut(j), stuck.get_mut(j)) {
                        if evidence == Evidence::Open(j) {
                            up(o, th);
                        } else {
                            down(o);
                        }
                        if evidence == Evidence::Stuck(j) {
                            up(st, th);
                        } else {
                            down(st);
                        }
                    }
                }
                if evidence == Evidence::Bias {
                    up(bias, th);
                } else {
                    down(bias);
                }
            }
            for (j, &sensor) in names.iter().enumerate() {
                if open.get(j).copied().unwrap_or(0) >= th {
                    s.isolated.set_sensor(sensor, SensorFault::Open);
                }
                if stuck.get(j).copied().unwrap_or(0) >= th {
                    s.isolated.set_sensor(sensor, SensorFault::Stuck);
                }
            }
            if *bias >= th
                && let Some(a) = s.unattributed.get_mut(k)
            {
                *a = true;
            }
        }
        s.flag |= !s.isolated.is_none() || s.unattributed.iter().any(|&a| a);
        if let Some(sig) = signals.get_mut(3) {
            *sig = if fresh { F::from_f64(1.0) } else { F::ZERO };
        }
        MonitorOutput {
            signals,
            u: if bad { F::NAN } else { u },
            count: self.count(s),
            flag: s.flag,
        }
    }

    /// The largest counter, the bad-sample counters included.
    fn count(&self, s: &XCurrentState<F>) -> u16 {
        let runs = s.bad_run.iter().flatten().map(|r| (*r).min(self.count_th));
        s.open_count
            .iter()
            .chain(s.stuck_count.iter())
            .flatten()
            .chain(s.bias_count.iter())
            .copied()
            .chain(runs)
            .max()
            .unwrap_or(0)
    }
}

impl<F: Float> Monitor<F> for XCurrentMonitor<F> {
    type State = XCurrentState<F>;
    type Params = XCurrentParams<F>;

    const NAME: &'static str = "xcurrent";
    const LABEL: &'static str = "XCM";
    const SIGNALS: &'static [Signal] = &[
        Signal {
            suffix: "di_a_a",
            doc: "CS_a1 minus CS_a2, A",
        },
        Signal {
            suffix: "di_b_a",
            doc: "CS_b1 minus CS_b2, A",
        },
        Signal {
            suffix: "di_c_a",
            doc: "CS_c1 minus CS_c2, A",
        },
        Signal {
            suffix: "fresh",
            doc: "1 when the link's data are fresh, 0 when the monitor holds",
        },
    ];
    const INPUTS: &'static [Input] = &[
        Input::CurrentA,
        Input::CurrentB,
        Input::CurrentC,
        Input::ConCurrentA,
        Input::ConCurrentB,
        Input::ConCurrentC,
        Input::LinkSeq,
        Input::ConAlive,
    ];
    const PARAMS: &'static [ParamInfo] = &[
        ParamInfo {
            key: "i_tol_a",
            unit: "A",
            doc: "largest mismatch of two healthy current sensors",
        },
        ParamInfo {
            key: "stuck_samples",
            unit: "-",
            doc: "samples a reading must be unchanged to be stuck (an integer)",
        },
        ParamInfo {
            key: "count_th",
            unit: "-",
            doc: "counter value that isolates a fault (an integer)",
        },
    ];
    const LANE_KEYS: &'static [&'static str] = &[];
    const ROLE: Role = Role::Isolator;

    fn default_params() -> XCurrentParams<F> {
        XCurrentParams::default_params()
    }

    fn param(p: &XCurrentParams<F>, key: &str) -> Option<F> {
        Some(match key {
            "i_tol_a" => p.i_tol_a,
            "stuck_samples" => p.stuck_samples,
            "count_th" => p.count_th,
            _ => return None,
        })
    }

    fn set_param(p: &mut XCurrentParams<F>, key: &str, value: F) -> bool {
        let field = match key {
            "i_tol_a" => &mut p.i_tol_a,
            "stuck_samples" => &mut p.stuck_samples,
            "count_th" => &mut p.count_th,
            _ => return false,
        };
        *field = value;
        true
    }

    fn new(_lane: &LaneParams<F>, p: &XCurrentParams<F>) -> Result<Self, ParamError> {
        XCurrentMonitor::new(*p)
    }

    #[inline(always)]
    fn step(&self, state: &mut XCurrentState<F>, x: &MonInputs<F>) -> MonitorOutput<F> {
        XCurrentMonitor::step(self, state, x)
    }

    #[inline(always)]
    fn sample_is_valid(&self, x: &MonInputs<F>) -> bool {
        x.i_abc_a
            .iter()
            .chain(x.i_con_abc_a.iter())
            .all(|v| v.is_finite())
    }

    #[inline(always)]
    fn u_th(&self) -> F {
        self.p.i_tol_a
    }

    #[inline(always)]
    fn lat(&self) -> u16 {
        self.count_th
    }

    #[inline(always)]
    fn flag(state: &XCurrentState<F>) -> bool {
        state.flag
    }

    #[inline(always)]
    fn isolation(state: &XCurrentState<F>) -> Isolation {
        state.isolated
    }

    #[inline(always)]
    fn latch(&self, state: &mut XCurrentState<F>) {
        // Name what the counters had started to see, the open counter
        // (or a run of non-finite readings) first, then the stuck one; a
        // bias stays unattributed.
        for k in 0..3 {
            let Some(names) = sensors(k) else { continue };
            for (j, &sensor) in names.iter().enumerate() {
                let open = state.open_count.get(k).and_then(|o| o.get(j)).copied();
                let stuck = state.stuck_count.get(k).and_then(|o| o.get(j)).copied();
                let run = state.bad_run.get(k).and_then(|o| o.get(j)).copied();
                if open.unwrap_or(0) > 0 || run.unwrap_or(0) > 0 {
                    state.isolated.set_sensor(sensor, SensorFault::Open);
                } else if stuck.unwrap_or(0) > 0 {
                    state.isolated.set_sensor(sensor, SensorFault::Stuck);
                }
            }
            if state.bias_count.get(k).copied().unwrap_or(0) > 0
                && let Some(a) = state.unattributed.get_mut(k)
            {
                *a = true;
            }
        }
        state.flag = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A xorshift64 generator and its near-Gaussian samples (the sum of
    /// twelve uniforms).
    struct Rng(u64);
    impl Rng {
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        fn normal(&mut self) -> f64 {
            (0..12).map(|_| self.uniform()).sum::<f64>() - 6.0
        }
    }

    #[derive(Clone, Copy, PartialEq)]
    enum Fault {
        Bias(f64),
        Stuck,
        Open,
    }

    /// A current sensor: noise 3 mA, quantum 10/4096 A, bias `b`.
    fn sense(rng: &mut Rng, i: f64, b: f64) -> f64 {
        let q = 10.0 / 4096.0;
        ((i + b + 3e-3 * rng.normal()) / q).round() * q
    }

    /// `n` samples of a drive whose coils carry up to 1.5 A, sinusoidal at
    /// an aliased electrical frequency; sensor `[phase, lane]` fails at
    /// sample 200 as `fault`. Returns the state and the first flag's sample.
    fn run(
        n: usize,
        fault: Option<(usize, usize, Fault)>,
        seed: u64,
    ) -> (XCurrentState<f64>, usize) {
        let m = XCurrentMonitor::new(XCurrentParams::default_params()).unwrap();
        let mut s = XCurrentState::default();
        let mut rng = Rng(seed);
        let mut first = usize::MAX;
        let mut frozen = [[0.0; 2]; 3];
        let bias = [[1.5e-3, -2e-3], [0.5e-3, 2e-3], [-1e-3, 1e-3]];
        for j in 0..n {
            let th = 0.77 * j as f64;
            let amp = 1.5 * (0.5 + 0.5 * (j as f64 * 0.01).sin());
            let mut x = MonInputs::ptm(0.0, 0.0, 28.0);
            x.link_seq = (j % 65536) as f64;
            x.con_alive = ((j * 3) % 65536) as f64;
            for k in 0..3 {
                let i = amp * (th - k as f64 * core::f64::consts::TAU / 3.0).sin();
                let mut r = [0.0; 2];
                for lane in 0..2 {
                    let mut b = bias[k][lane];
                    let f = fault.filter(|&(fk, fl, _)| fk == k && fl == lane && j >= 200);
                    if let Some((_, _, Fault::Bias(fb))) = f {
                        b += fb;
                    }
                    r[lane] = sense(&mut rng, i, b);
                    match f {
                        Some((_, _, Fault::Stuck)) => r[lane] = frozen[k][lane],
                        Some((_, _, Fault::Open)) => r[lane] = 0.0,
                        _ => frozen[k][lane] = r[lane],
                    }
                }
                x.i_con_abc_a[k] = r[0];
                x.i_abc_a[k] = r[1];
            }
            if m.step(&mut s, &x).flag && first == usize::MAX {
                first = j;
            }
        }
        (s, first)
    }

    #[test]
    fn a_healthy_noisy_drive_never_flags() {
        for seed in 1..4 {
            let (s, first) = run(100_000, None, seed);
            assert_eq!(first, usize::MAX, "seed {seed}");
            assert!(s.isolated.is_none());
        }
    }

    #[test]
    fn an_open_and_a_stuck_sensor_of_each_phase_and_lane_are_isolated() {
        for k in 0..3 {
            for lane in 0..2 {
                let sensor = sensors(k).unwrap()[lane];
                for (fault, kind, within) in [
                    (Fault::Open, SensorFault::Open, 60),
                    (Fault::Stuck, SensorFault::Stuck, 60),
                ] {
                    let (s, first) = run(1000, Some((k, lane, fault)), 7);
                    let mut want = Isolation::NONE;
                    want.set_sensor(sensor, kind);
                    assert_eq!(s.isolated, want, "{} {kind:?}", sensor.name());
                    assert!(first < 200 + within, "{} {kind:?}: {first}", sensor.name());
                    assert!(first > 200);
                }
            }
        }
    }

    #[test]
    fn a_bias_of_either_sensor_is_flagged_but_not_attributed() {
        for k in 0..3 {
            for lane in 0..2 {
                let (s, first) = run(1000, Some((k, lane, Fault::Bias(0.3))), 11);
                assert!(s.isolated.is_none());
                let mut want = [false; 3];
                want[k] = true;
                assert_eq!(s.unattributed, want);
                assert!(s.flag && first > 200 && first < 230, "{first}");
            }
        }
        // Below the tolerance a bias is not seen.
        let (s, _) = run(5000, Some((1, 0, Fault::Bias(0.05))), 3);
        assert!(!s.flag);
    }

    #[test]
    fn a_stale_link_holds_and_is_never_a_stuck_sensor() {
        let m = XCurrentMonitor::new(XCurrentParams::default_params()).unwrap();
        let mut s = XCurrentState::default();
        let mut x = MonInputs::ptm(0.0, 0.0, 28.0);
        for j in 0..2000 {
            let i = (0.77 * j as f64).sin();
            // The link delivers for 100 samples, then is lost: its data
            // (and counter) hold while the MON lane's sensors move.
            if j < 100 {
                x.link_seq = j as f64;
                x.con_alive = j as f64;
                x.i_con_abc_a = [i, -i, 0.5 * i];
            }
            x.i_abc_a = [i, -i, 0.5 * i];
            let o = m.step(&mut s, &x);
            assert!(!o.flag, "{j}");
            if j >= 100 {
                assert_eq!(o.signals[3], 0.0);
            }
        }
        // A hung CON lane (link counting, alive counter frozen) likewise.
        let mut s = XCurrentState::default();
        for j in 0..2000 {
            let i = (0.77 * j as f64).sin();
            x.link_seq = j as f64;
            x.con_alive = j.min(100) as f64;
            if j < 100 {
                x.i_con_abc_a = [i, -i, 0.5 * i];
            }
            x.i_abc_a = [i, -i, 0.5 * i];
            assert!(!m.step(&mut s, &x).flag);
        }
        assert_eq!(m.count(&s), 0);
    }

    /// A fresh frame at sample `j` with the drive's currents, both lanes
    /// reading them.
    fn drive(j: usize) -> MonInputs<f64> {
        let mut x = MonInputs::ptm(0.0, 0.0, 28.0);
        x.link_seq = (j % 65536) as f64;
        x.con_alive = ((j * 3) % 65536) as f64;
        let th = 0.77 * j as f64;
        let i = [0.0, 1.0, 2.0].map(|k: f64| (th - k * core::f64::consts::TAU / 3.0).sin());
        x.i_con_abc_a = i;
        x.i_abc_a = i;
        x
    }

    #[test]
    fn bad_samples_hold_and_hide_nothing() {
        let m = XCurrentMonitor::new(XCurrentParams::default_params()).unwrap();
        // Every other sample bad, on every sensor in turn: a bad sample is
        // not remembered, and sporadic ones name nothing.
        let mut s = XCurrentState::default();
        for j in 0..5000 {
            let mut x = drive(j);
            if j % 2 == 0 {
                let v = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][j / 2 % 3];
                let k = j / 6 % 3;
                if j / 18 % 2 == 0 {
                    x.i_con_abc_a[k] = v;
                } else {
                    x.i_abc_a[k] = v;
                }
                assert!(m.step(&mut s, &x).u.is_nan());
            } else {
                m.step(&mut s, &x);
            }
        }
        assert!(!s.flag && s.isolated.is_none(), "{s:?}");
        // An open CS_b2 with every other sample NaN is still isolated.
        let mut s = XCurrentState::default();
        let mut x = MonInputs::ptm(0.0, 0.0, 28.0);
        for j in 0..100 {
            let i = 1.0 + 0.1 * (0.77 * j as f64).sin();
            x.link_seq = j as f64;
            x.con_alive = j as f64;
            x.i_con_abc_a = [i, i, i];
            x.i_abc_a = [i, if j % 2 == 0 { f64::NAN } else { 0.0 }, i];
            m.step(&mut s, &x);
        }
        let mut want = Isolation::NONE;
        want.set_sensor(Sensor::CsB2, SensorFault::Open);
        assert_eq!(s.isolated, want);
        x.i_abc_a[1] = f64::NAN;
        assert!(!m.sample_is_valid(&x));
        // A stuck CS_a1 with every third sample of its twin NaN likewise.
        let mut s = XCurrentState::default();
        let frozen = drive(0).i_con_abc_a[0] + 0.5;
        for j in 1..400 {
            let mut x = drive(j);
            x.i_con_abc_a[0] = frozen;
            if j % 3 == 0 {
                x.i_abc_a[0] = f64::NAN;
            }
            m.step(&mut s, &x);
        }
        let mut want = Isolation::NONE;
        want.set_sensor(Sensor::CsA1, SensorFault::Stuck);
        assert_eq!(s.isolated, want);
    }

    #[test]
    fn a_sensor_lost_to_non_finite_readings_is_named_open_in_5_samples() {
        let m = XCurrentMonitor::new(XCurrentParams::default_params()).unwrap();
        for k in 0..3 {
            for lane in 0..2 {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let sensor = sensors(k).unwrap()[lane];
                    let mut s = XCurrentState::default();
                    let mut first = None;
                    for j in 0..300 {
                        let mut x = drive(j);
                        if j >= 100 {
                            let r = if lane == 0 {
                                &mut x.i_con_abc_a
                            } else {
                                &mut x.i_abc_a
                            };
                            r[k] = bad;
                        }
                        if m.step(&mut s, &x).flag && first.is_none() {
                            first = Some(j);
                        }
                    }
                    let mut want = Isolation::NONE;
                    want.set_sensor(sensor, SensorFault::Open);
                    assert_eq!(s.isolated, want, "{} {bad}", sensor.name());
                    assert_eq!(first, Some(104), "{} {bad}", sensor.name());
                    assert!(s.unattributed.iter().all(|a| !a));
                }
            }
        }
        // Four in five, one in two: named all the same (the counter is
        // leaky); one in three: not.
        for (every, bad_of, named) in [(5, 4, true), (2, 1, true), (3, 1, false)] {
            let mut s = XCurrentState::default();
            for j in 0..1000 {
                let mut x = drive(j);
                if j % every < bad_of {
                    x.i_abc_a[2] = f64::NAN;
                }
                m.step(&mut s, &x);
            }
            let got = s.isolated.sensor_fault(Sensor::CsC2);
            assert_eq!(got.is_some(), named, "{bad_of} in {every}");
        }
        // Both sensors of a phase lost: both named.
        let mut s = XCurrentState::default();
        for j in 0..20 {
            let mut x = drive(j);
            x.i_abc_a[1] = f64::NAN;
            x.i_con_abc_a[1] = f64::NAN;
            m.step(&mut s, &x);
        }
        assert_eq!(
            s.isolated.sensor_fault(Sensor::CsB1),
            Some(SensorFault::Open)
        );
        assert_eq!(
            s.isolated.sensor_fault(Sensor::CsB2),
            Some(SensorFault::Open)
        );
        // The latch names a run that had started.
        let mut s = XCurrentState::default();
        s.bad_run[0][0] = 1;
        m.latch(&mut s);
        assert_eq!(
            s.isolated.sensor_fault(Sensor::CsA1),
            Some(SensorFault::Open)
        );
    }

    #[test]
    fn non_finite_con_readings_in_stale_frames_name_no_sensor() {
        let m = XCurrentMonitor::new(XCurrentParams::default_params()).unwrap();
        // The link lost (its counter frozen), the CON lane hung (its alive
        // counter frozen), the link's counters garbage (or a replay without
        // the link's columns): the frame's NaN currents are not the CON
        // sensors' readings of now. The watchdog names those.
        for case in 0..3 {
            let mut s = XCurrentState::default();
            for j in 0..2000 {
                let mut x = drive(j);
                if j >= 100 {
                    x.i_con_abc_a = [f64::NAN; 3];
                    match case {
                        0 => x.link_seq = 99.0,
                        1 => x.con_alive = 297.0,
                        _ => (x.link_seq, x.con_alive) = (f64::NAN, f64::NAN),
                    }
                }
                let o = m.step(&mut s, &x);
                assert!(!o.flag, "case {case} at {j}");
            }
            assert_eq!(s.bad_run, [[0; 2]; 3]);
        }
        // A NaN run that started fresh holds over stale frames, and goes on
        // once the frames are fresh again: 3 fresh, 100 stale, then the
        // first frame of the resumed link, a jump from the frozen counter
        // (stale too), and 2 fresh.
        let mut s = XCurrentState::default();
        for j in 0..111 {
            let mut x = drive(j);
            if j >= 5 {
                x.i_con_abc_a[2] = f64::NAN;
            }
            if (8..108).contains(&j) {
                x.link_seq = 7.0;
            }
            m.step(&mut s, &x);
            let named = s.isolated.sensor_fault(Sensor::CsC1).is_some();
            assert_eq!(named, j >= 110, "{j}");
        }
    }

    #[test]
    fn it_runs_on_f32() {
        let m = XCurrentMonitor::<f32>::new(XCurrentParams::default_params()).unwrap();
        let mut s = XCurrentState::default();
        let mut x = MonInputs::<f32>::ptm(0.0, 0.0, 28.0);
        for j in 0..100u16 {
            let i = 1.0 + 0.1 * (0.77 * f32::from(j)).sin();
            x.link_seq = f32::from(j);
            x.con_alive = f32::from(j);
            x.i_con_abc_a = [0.0, i, i];
            x.i_abc_a = [i, i, i];
            m.step(&mut s, &x);
        }
        assert_eq!(
            s.isolated.sensor_fault(Sensor::CsA1),
            Some(SensorFault::Open)
        );
    }

    #[test]
    fn parameters_are_validated_by_name() {
        let p = XCurrentParams::<f64>::default_params();
        for (key, v) in [
            ("i_tol_a", 0.0),
            ("i_tol_a", f64::NAN),
            ("stuck_samples", 1.0),
            ("stuck_samples", 2.5),
            ("count_th", 0.0),
            ("count_th", 1001.0),
        ] {
            let mut q = p;
            assert!(XCurrentMonitor::<f64>::set_param(&mut q, key, v));
            let e = XCurrentMonitor::new(q).unwrap_err();
            assert_eq!(e.field(), key, "{key}: {e:?}");
        }
        let mut q = p;
        assert!(!XCurrentMonitor::<f64>::set_param(&mut q, "lat", 3.0));
        assert_eq!(XCurrentMonitor::<f64>::param(&q, "i_tol_a"), Some(0.1));
    }

    #[test]
    fn latch_names_what_the_counters_saw() {
        let m = XCurrentMonitor::new(XCurrentParams::<f64>::default_params()).unwrap();
        let mut s = XCurrentState::default();
        s.open_count[2][1] = 2;
        s.bias_count[0] = 4;
        m.latch(&mut s);
        assert!(XCurrentMonitor::<f64>::flag(&s));
        assert_eq!(
            s.isolated.sensor_fault(Sensor::CsC2),
            Some(SensorFault::Open)
        );
        assert_eq!(s.unattributed, [true, false, false]);
        assert_eq!(XCurrentMonitor::<f64>::ROLE, Role::Isolator);
    }
}
