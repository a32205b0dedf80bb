//! The supply voltage monitor SVM (item 6 of the paper's list): the SVS
//! reading against the bus the phase voltages show.
//!
//! The CON lane computes each bridge's duty as its voltage demand over
//! the SVS reading, so a coil's terminal voltage (VS, averaged over the
//! PWM period) is `v_k = vd_k * V_bus / V_svs`: the common gain
//! `g = sum(vs vd) / sum(vd^2)`, over the phases whose demand is at least
//! `v_floor_v` and below `v_sat_ratio` of the SVS reading (beyond it the
//! bridge saturates), is the true bus over the SVS reading. It is taken
//! when at least two phases are used, `sqrt(sum(vd^2)) >= v_norm_min_v`
//! (the bridges' on-state drop, about 0.1 V, and the VS noise then move
//! `g` by less than 0.05) and the phases agree on it: `g > 0` and every
//! phase within `agree_abs_v + agree_rel |vd|` of `g vd` (a shorted coil,
//! a VS fault or corrupted CON outputs break the agreement, and are other
//! monitors' faults). Per sample:
//!
//! - **Breakdown** (`supply`): the SVS reads below `v_breakdown_v`
//!   (default 21 V: below MIL-STD-704F's 22 V normal floor) and
//!   `|g - 1| <= gain_tol`: the phase voltages confirm the low bus.
//! - **SVS fault**: `|g - 1| > gain_tol` while the phases agree (whatever
//!   the level: a low reading the phases contradict, or a reading the
//!   phases contradict). Named when its counter isolates: `Open` if the
//!   SVS reads exactly 0, `Stuck` if it has not changed bit for bit for
//!   `n_stuck` samples, `Bias` otherwise.
//! - **SVS open**: the SVS reads exactly 0 (the CON lane cannot normalise
//!   and clamps its duties, so no gain is taken): its own counter. A dead
//!   bus reads its noise around 0 (std 0.05 V, quantum 0.01 V), exactly 0
//!   in fewer than one sample in ten, which never builds the counter.
//! - **SVS stuck**: the reading unchanged bit for bit for `n_stuck`
//!   samples (default 16): with its noise the SVS repeats a reading with
//!   probability about 0.06, so 16 in a row happen once in 1e19 samples.
//!   Its own counter: a frozen SVS is lost even while the bus holds.
//! - **Health**: `|g - 1| <= gain_tol` at a reading at or above
//!   `v_breakdown_v` (all counters down), a changed reading (the stuck
//!   counter), a non-zero reading (the open counter).
//!
//! Counters go up 2 on evidence, down 1 on health, within `[0, count_th]`
//! (default 50: 25 samples, 100 ms, longer than the bus's normal
//! transients, so a transient dip isolates nothing). The gain tests hold
//! while the link is stale (`link_seq` unchanged, or not a number: the
//! demands are old) and when no gain can be taken (the actuator at rest
//! demands too little): a breakdown at rest is not isolated until the
//! actuator moves (the PTMs watch the tracking meanwhile).
//!
//! A bad sample (a non-finite SVS, VS or demand) holds every counter and
//! reports a NaN residual; a non-finite SVS is not remembered, so a frozen
//! SVS interleaved with bad samples still counts towards stuck. It cannot
//! hide a fault: the evidence held stays, and the fault shows again in the
//! next valid samples; the PTMs count their own bad samples as exceedances.
//!
//! What it cannot tell apart: an SVS bias below `gain_tol` of the bus
//! (about 2.2 V) is not seen (the CON lane's voltages are then off by less
//! than 8 %); a stuck SVS that also disagrees is named by whichever
//! counter isolates first (both name the SVS); a breakdown at the moment
//! the SVS also fails is named by the evidence of the gain.
//!
//! The residual `u` is `|g - 1|` (threshold `gain_tol`; 0 when no gain is
//! taken, NaN for a bad sample); the signal `gain` is `g`.

use crate::lane::{Input, LaneParams, MAX_SIGNALS, MonInputs, Monitor, MonitorOutput};
use crate::lane::{ParamInfo, Role, Signal};
use crate::mode::{Isolation, Sensor, SensorFault};
use crate::params::positive;
use crate::persist::{Evidence, bits, count_threshold, phase_gain, samples, update};
use crate::{Float, ParamError};

/// The supply monitor's parameters (`[monitor.supply]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupplyParams<F> {
    /// An SVS reading below this is a low bus, V (> 0).
    pub v_breakdown_v: F,
    /// A phase demanded less tells nothing of the gain, V (> 0).
    pub v_floor_v: F,
    /// A phase demanded this fraction of the SVS reading or more is
    /// saturated, in (0, 1].
    pub v_sat_ratio: F,
    /// The least `sqrt(sum(vd^2))` for a gain, V (>= `v_floor_v`).
    pub v_norm_min_v: F,
    /// The tolerance on the gain `|g - 1|`, in (0, 1).
    pub gain_tol: F,
    /// The phases' agreement, absolute part, V (> 0).
    pub agree_abs_v: F,
    /// The phases' agreement, relative part, in (0, 1).
    pub agree_rel: F,
    /// Samples unchanged bit for bit that make the SVS stuck (2 to 10000).
    pub n_stuck: F,
    /// The counter value that isolates a fault (an integer, 1 to 1000).
    pub count_th: F,
}

impl<F: Float> SupplyParams<F> {
    /// The defaults (module doc).
    #[must_use]
    pub fn default_params() -> Self {
        Self {
            v_breakdown_v: F::from_f64(21.0),
            v_floor_v: F::from_f64(1.0),
            v_sat_ratio: F::from_f64(0.95),
            v_norm_min_v: F::from_f64(6.0),
            gain_tol: F::from_f64(0.08),
            agree_abs_v: F::from_f64(0.5),
            agree_rel: F::from_f64(0.1),
            n_stuck: F::from_f64(16.0),
            count_th: F::from_f64(50.0),
        }
    }
}

/// The supply voltage monitor (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupplyMonitor<F> {
    p: SupplyParams<F>,
    n_stuck: u16,
    count_th: u16,
}

/// The supply monitor's state.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SupplyState {
    /// The bits of the last finite SVS reading and of the last valid
    /// `link_seq`.
    pub last_svs: Option<u64>,
    /// See [`SupplyState::last_svs`].
    pub last_seq: Option<u64>,
    /// The bits of the last valid `con_alive`.
    pub last_alive: Option<u64>,
    /// Valid samples since the SVS reading last changed (saturating).
    pub unchanged: u16,
    /// The breakdown counter.
    pub supply_count: u16,
    /// The SVS-fault counter (the gain).
    pub svs_count: u16,
    /// The SVS-open counter.
    pub open_count: u16,
    /// The SVS-stuck counter.
    pub stuck_count: u16,
    /// What the monitor has isolated (latched).
    pub isolated: Isolation,
}

impl<F: Float> SupplyMonitor<F> {
    /// A validated monitor.
    pub fn new(p: SupplyParams<F>) -> Result<Self, ParamError> {
        let one = F::from_f64(1.0);
        positive("v_breakdown_v", p.v_breakdown_v)?;
        positive("v_floor_v", p.v_floor_v)?;
        positive("v_sat_ratio", p.v_sat_ratio)?;
        if p.v_sat_ratio > one {
            return Err(ParamError::Range("v_sat_ratio", "at most 1"));
        }
        positive("v_norm_min_v", p.v_norm_min_v)?;
        if p.v_norm_min_v < p.v_floor_v {
            return Err(ParamError::Range("v_norm_min_v", "at least v_floor_v"));
        }
        positive("gain_tol", p.gain_tol)?;
        if p.gain_tol >= one {
            return Err(ParamError::Range("gain_tol", "below 1"));
        }
        positive("agree_abs_v", p.agree_abs_v)?;
        positive("agree_rel", p.agree_rel)?;
        if p.agree_rel >= one {
            return Err(ParamError::Range("agree_rel", "below 1"));
        }
        let n_stuck = samples("n_stuck", p.n_stuck, 10_000)?;
        if n_stuck < 2 {
            return Err(ParamError::Range("n_stuck", "at least 2"));
        }
        let count_th = count_threshold("count_th", p.count_th)?;
        Ok(Self {
            p,
            n_stuck,
            count_th,
        })
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &SupplyParams<F> {
        &self.p
    }

    /// One sample (module doc).
    #[inline]
    pub fn step(&self, s: &mut SupplyState, x: &MonInputs<F>) -> MonitorOutput<F> {
        let p = &self.p;
        let svs = x.supply_v;
        let finite = svs.is_finite()
            && x.v_abc_v
                .iter()
                .chain(x.v_demand_abc_v.iter())
                .all(|v| v.is_finite());
        // Fresh: the link delivered a new frame (its counter moved) and the
        // CON lane wrote it (its alive counter moved): a hung CON lane's
        // resent buffer is not a demand of now.
        let seq_ok = x.link_seq.is_finite() && x.con_alive.is_finite();
        let fresh = seq_ok
            && s.last_seq.is_some_and(|b| b != bits(x.link_seq))
            && s.last_alive.is_some_and(|b| b != bits(x.con_alive));
        if seq_ok {
            s.last_seq = Some(bits(x.link_seq));
            s.last_alive = Some(bits(x.con_alive));
        }
        // The SVS alone: open and stuck, judged only with the monitor's
        // inputs whole (a replayed log with the supply column alone, often
        // a constant, tells nothing of the sensor).
        let (mut open, mut stuck) = (Evidence::Hold, Evidence::Hold);
        if finite && seq_ok {
            let b = bits(svs);
            if s.last_svs == Some(b) {
                s.unchanged = s.unchanged.saturating_add(1);
            } else {
                s.unchanged = 0;
            }
            s.last_svs = Some(b);
            if svs == F::ZERO {
                open = Evidence::Fault;
            } else {
                open = Evidence::Health;
                if s.unchanged.saturating_add(1) >= self.n_stuck {
                    stuck = Evidence::Fault;
                } else if s.unchanged == 0 {
                    stuck = Evidence::Health;
                }
            }
        }
        // The gain.
        let (mut supply, mut svs_ev, mut g_out) = (Evidence::Hold, Evidence::Hold, F::ZERO);
        let mut u = F::ZERO;
        if finite && fresh && svs > F::ZERO {
            let pg = phase_gain(
                &x.v_abc_v,
                &x.v_demand_abc_v,
                p.v_floor_v,
                p.v_sat_ratio * svs,
                p.agree_abs_v,
                p.agree_rel,
            );
            if pg.agree && pg.vd2 >= p.v_norm_min_v * p.v_norm_min_v {
                g_out = pg.g;
                u = (pg.g - F::from_f64(1.0)).abs();
                let consistent = u <= p.gain_tol;
                let low = svs < p.v_breakdown_v;
                (supply, svs_ev) = match (consistent, low) {
                    (true, true) => (Evidence::Fault, Evidence::Hold),
                    (true, false) => (Evidence::Health, Evidence::Health),
                    (false, _) => (Evidence::Hold, Evidence::Fault),
                };
            }
        }
        if update(&mut s.open_count, open, self.count_th) {
            s.isolated.set_sensor(Sensor::Svs, SensorFault::Open);
        }
        if update(&mut s.stuck_count, stuck, self.count_th) {
            s.isolated.set_sensor(Sensor::Svs, SensorFault::Stuck);
        }
        if update(&mut s.svs_count, svs_ev, self.count_th) {
            let kind = if svs == F::ZERO {
                SensorFault::Open
            } else if s.unchanged.saturating_add(1) >= self.n_stuck {
                SensorFault::Stuck
            } else {
                SensorFault::Bias
            };
            s.isolated.set_sensor(Sensor::Svs, kind);
        }
        if update(&mut s.supply_count, supply, self.count_th) {
            s.isolated.supply = true;
        }
        let mut signals = [F::ZERO; MAX_SIGNALS];
        if let Some(v) = signals.first_mut() {
            *v = g_out;
        }
        MonitorOutput {
            signals,
            u: if finite { u } else { F::NAN },
            count: s
                .supply_count
                .max(s.svs_count)
                .max(s.open_count)
                .max(s.stuck_count),
            flag: !s.isolated.is_none(),
        }
    }
}

impl<F: Float> Monitor<F> for SupplyMonitor<F> {
    type State = SupplyState;
    type Params = SupplyParams<F>;

    const NAME: &'static str = "supply";
    const LABEL: &'static str = "SVM";
    const SIGNALS: &'static [Signal] = &[Signal {
        suffix: "gain",
        doc: "phase voltages over the demands: the bus over the SVS reading, -",
    }];
    const INPUTS: &'static [Input] = &[
        Input::Supply,
        Input::VoltageA,
        Input::VoltageB,
        Input::VoltageC,
        Input::VoltageDemandA,
        Input::VoltageDemandB,
        Input::VoltageDemandC,
        Input::LinkSeq,
        Input::ConAlive,
    ];
    const PARAMS: &'static [ParamInfo] = &[
        ParamInfo {
            key: "v_breakdown_v",
            unit: "V",
            doc: "SVS reading below which the bus is low",
        },
        ParamInfo {
            key: "v_floor_v",
            unit: "V",
            doc: "phase voltage demand below which a phase tells nothing of the gain",
        },
        ParamInfo {
            key: "v_sat_ratio",
            unit: "-",
            doc: "demand at this fraction of the SVS reading or more: a saturated bridge",
        },
        ParamInfo {
            key: "v_norm_min_v",
            unit: "V",
            doc: "least root-sum-square demand for a gain",
        },
        ParamInfo {
            key: "gain_tol",
            unit: "-",
            doc: "tolerance on the gain of the phase voltages over the demands",
        },
        ParamInfo {
            key: "agree_abs_v",
            unit: "V",
            doc: "phases' agreement on a common gain, absolute part",
        },
        ParamInfo {
            key: "agree_rel",
            unit: "-",
            doc: "phases' agreement on a common gain, relative part",
        },
        ParamInfo {
            key: "n_stuck",
            unit: "-",
            doc: "samples unchanged bit for bit that make the SVS stuck",
        },
        ParamInfo {
            key: "count_th",
            unit: "-",
            doc: "counter value that isolates a fault (an integer)",
        },
    ];
    const LANE_KEYS: &'static [&'static str] = &[];
    const ROLE: Role = Role::Isolator;

    fn default_params() -> SupplyParams<F> {
        SupplyParams::default_params()
    }

    fn param(p: &SupplyParams<F>, key: &str) -> Option<F> {
        let mut q = *p;
        Self::field(&mut q, key).map(|v| *v)
    }

    fn set_param(p: &mut SupplyParams<F>, key: &str, value: F) -> bool {
        match Self::field(p, key) {
            Some(v) => {
                *v = value;
                true
            }
            None => false,
        }
    }

    fn new(_lane: &LaneParams<F>, p: &SupplyParams<F>) -> Result<Self, ParamError> {
        SupplyMonitor::new(*p)
    }

    #[inline(always)]
    fn step(&self, state: &mut SupplyState, x: &MonInputs<F>) -> MonitorOutput<F> {
        SupplyMonitor::step(self, state, x)
    }

    #[inline(always)]
    fn sample_is_valid(&self, x: &MonInputs<F>) -> bool {
        x.supply_v.is_finite()
            && x.v_abc_v
                .iter()
                .chain(x.v_demand_abc_v.iter())
                .all(|v| v.is_finite())
    }

    #[inline(always)]
    fn u_th(&self) -> F {
        self.p.gain_tol
    }

    #[inline(always)]
    fn lat(&self) -> u16 {
        self.count_th
    }

    #[inline(always)]
    fn flag(state: &SupplyState) -> bool {
        !state.isolated.is_none()
    }

    #[inline(always)]
    fn isolation(state: &SupplyState) -> Isolation {
        state.isolated
    }

    #[inline(always)]
    fn latch(&self, state: &mut SupplyState) {
        // Name what has started to count; with nothing counted, the SVS
        // (a wrong SVS is the fault a restart must not forget).
        if state.supply_count > state.svs_count.max(state.open_count).max(state.stuck_count) {
            state.isolated.supply = true;
        } else if state.open_count > 0 {
            state.isolated.set_sensor(Sensor::Svs, SensorFault::Open);
        } else if state.stuck_count > 0 {
            state.isolated.set_sensor(Sensor::Svs, SensorFault::Stuck);
        } else {
            state.isolated.set_sensor(Sensor::Svs, SensorFault::Bias);
        }
    }
}

impl<F: Float> SupplyMonitor<F> {
    fn field<'a>(p: &'a mut SupplyParams<F>, key: &str) -> Option<&'a mut F> {
        Some(match key {
            "v_breakdown_v" => &mut p.v_breakdown_v,
            "v_floor_v" => &mut p.v_floor_v,
            "v_sat_ratio" => &mut p.v_sat_ratio,
            "v_norm_min_v" => &mut p.v_norm_min_v,
            "gain_tol" => &mut p.gain_tol,
            "agree_abs_v" => &mut p.agree_abs_v,
            "agree_rel" => &mut p.agree_rel,
            "n_stuck" => &mut p.n_stuck,
            "count_th" => &mut p.count_th,
            _ => return None,
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::persist::testing::Rng;

    const TAU: f64 = core::f64::consts::TAU;

    /// A drive sample: the true bus `v_bus`, the SVS reading `svs` (before
    /// its noise), demands of amplitude `amp` at angle `th`; the terminal
    /// voltages `vd * v_bus / svs` (with the bridges' drop and clamped to
    /// the bus), all with the sensors' noise and quanta.
    pub(crate) fn drive(
        rng: &mut Rng,
        k: u32,
        v_bus: f64,
        svs: Option<f64>,
        amp: f64,
        sign: f64,
    ) -> MonInputs<f64> {
        let th = 0.05 * f64::from(k);
        let vd = [0.0, 1.0, 2.0].map(|j: f64| amp * (th - j * TAU / 3.0).sin());
        let i = vd.map(|v| 0.1 * v);
        let svs_read = svs.unwrap_or_else(|| rng.sensor(v_bus + 0.02, 0.05, 0.01));
        let svs_used = svs_read.max(1e-9);
        let mut v = [0.0; 3];
        for j in 0..3 {
            let duty = (vd[j] / svs_used).clamp(-1.0, 1.0);
            let vt = sign * duty * v_bus - 0.06 * i[j];
            v[j] = rng.sensor(vt, 0.05, 80.0 / 4096.0);
        }
        MonInputs {
            supply_v: svs_read,
            v_abc_v: v,
            v_demand_abc_v: vd,
            i_abc_a: i,
            link_seq: f64::from(k % 65536),
            con_alive: f64::from(k % 65536),
            ..MonInputs::ptm(0.0, 0.0, svs_read)
        }
    }

    fn monitor() -> SupplyMonitor<f64> {
        SupplyMonitor::new(SupplyParams::default_params()).unwrap()
    }

    /// `n` samples, the fault from sample 100 on: `f(rng, k)` gives the
    /// sample.
    fn run(
        n: u32,
        mut f: impl FnMut(&mut Rng, u32, bool) -> MonInputs<f64>,
    ) -> (SupplyState, Option<u32>) {
        let m = monitor();
        let mut s = SupplyState::default();
        let mut rng = Rng(0x5eed);
        let mut first = None;
        for k in 0..n {
            let o = m.step(&mut s, &f(&mut rng, k, k >= 100));
            if o.flag && first.is_none() {
                first = Some(k);
            }
        }
        (s, first)
    }

    fn svs(f: SensorFault) -> Isolation {
        let mut i = Isolation::NONE;
        i.set_sensor(Sensor::Svs, f);
        i
    }

    #[test]
    fn a_healthy_drive_with_noise_never_flags() {
        for (bus, amp) in [(28.0, 20.0), (22.0, 8.0), (29.0, 3.0), (28.0, 0.5)] {
            let (s, first) = run(50_000, |r, k, _| drive(r, k, bus, None, amp, 1.0));
            assert_eq!(first, None, "bus {bus} amp {amp}: {s:?}");
        }
        // Demands beyond the bus saturate their bridges: no SVS fault.
        let (_, first) = run(20_000, |r, k, _| drive(r, k, 28.0, None, 40.0, 1.0));
        assert_eq!(first, None);
    }

    #[test]
    fn a_breakdown_is_isolated_as_supply() {
        let (s, first) = run(300, |r, k, f| {
            drive(r, k, if f { 19.6 } else { 28.0 }, None, 12.0, 1.0)
        });
        let want = Isolation {
            supply: true,
            ..Isolation::NONE
        };
        assert_eq!(s.isolated, want);
        let t = first.unwrap();
        assert!((124..140).contains(&t), "at {t}");
    }

    #[test]
    fn svs_bias_stuck_and_open_are_isolated_as_such() {
        // Reads 4 V more, or 9 V less (below the breakdown level: the
        // phases contradict it).
        for b in [4.0, -9.0] {
            let (s, first) = run(400, |r, k, f| {
                let svs = f.then(|| r.sensor(28.0 + b, 0.05, 0.01));
                drive(r, k, 28.0, svs, 12.0, 1.0)
            });
            assert_eq!(s.isolated, svs(SensorFault::Bias), "bias {b}");
            assert!(first.unwrap() < 140);
        }
        // Stuck: at 28.02 while the bus holds, and while it breaks down.
        for bus in [28.0, 19.6] {
            let (s, first) = run(400, |r, k, f| {
                let v = if f { bus } else { 28.0 };
                drive(r, k, v, f.then_some(28.02), 12.0, 1.0)
            });
            assert_eq!(s.isolated, svs(SensorFault::Stuck), "stuck, bus {bus}");
            assert!(first.unwrap() < 160);
        }
        let (s, first) = run(400, |r, k, f| {
            drive(r, k, 28.0, f.then_some(0.0), 12.0, 1.0)
        });
        assert_eq!(s.isolated, svs(SensorFault::Open));
        assert!(first.unwrap() < 130);
    }

    #[test]
    fn what_is_not_the_supply_isolates_nothing() {
        // Corrupted CON outputs (the opposite of the demands), a stale
        // link with the bus falling, a shorted coil: no common positive
        // gain, or no fresh demand.
        let (s, _) = run(2_000, |r, k, f| {
            drive(r, k, 28.0, None, 12.0, if f { -1.0 } else { 1.0 })
        });
        assert!(s.isolated.is_none(), "{s:?}");
        let (s, _) = run(2_000, |r, k, f| {
            let mut x = drive(r, k, 28.0, None, 12.0, 1.0);
            if f {
                x.v_abc_v[1] = r.sensor(0.0, 0.05, 80.0 / 4096.0);
            }
            x
        });
        assert!(s.isolated.is_none(), "{s:?}");
        let (s, _) = run(2_000, |r, k, f| {
            let mut x = drive(r, k, 28.0, None, 12.0, 1.0);
            if f {
                x.link_seq = 99.0;
                x.v_demand_abc_v = [5.0, -2.0, -3.0];
            }
            x
        });
        assert!(s.isolated.is_none(), "{s:?}");
    }

    #[test]
    fn bad_samples_hold_and_do_not_hide_a_stuck_svs() {
        let m = monitor();
        let mut s = SupplyState::default();
        let mut rng = Rng(3);
        for k in 0..2_000 {
            let mut x = drive(&mut rng, k, 28.0, None, 12.0, 1.0);
            if k % 3 == 0 {
                x.supply_v = f64::NAN;
            } else if k % 3 == 1 {
                x.v_abc_v[0] = f64::INFINITY;
            }
            let o = m.step(&mut s, &x);
            assert_eq!(o.u.is_nan(), k % 3 != 2);
        }
        assert!(s.isolated.is_none());
        for k in 0..200 {
            let mut x = drive(&mut rng, k, 28.0, Some(27.5), 12.0, 1.0);
            if k % 2 == 0 {
                x.supply_v = f64::NAN;
            }
            m.step(&mut s, &x);
        }
        assert_eq!(s.isolated, svs(SensorFault::Stuck));
    }

    #[test]
    fn parameters_are_validated_by_name() {
        let p = SupplyParams::<f64>::default_params();
        for (key, v) in [
            ("v_breakdown_v", 0.0),
            ("v_floor_v", f64::NAN),
            ("v_sat_ratio", 1.5),
            ("v_norm_min_v", 0.5),
            ("gain_tol", 1.0),
            ("agree_abs_v", -1.0),
            ("agree_rel", 2.0),
            ("n_stuck", 1.0),
            ("n_stuck", 3.5),
            ("count_th", 0.0),
        ] {
            let mut q = p;
            assert!(SupplyMonitor::<f64>::set_param(&mut q, key, v));
            let e = SupplyMonitor::new(q).unwrap_err();
            assert_eq!(e.field(), key, "{key}: {e:?}");
        }
        assert_eq!(SupplyMonitor::<f64>::param(&p, "gain_tol"), Some(0.08));
        assert!(SupplyMonitor::<f32>::new(SupplyParams::default_params()).is_ok());
    }
}
