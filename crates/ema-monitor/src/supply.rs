//! The supply voltage monitor SVM (item 6 of the paper's list): the SVS
//! reading against the bus the phase voltages show, and each phase-voltage
//! sensor (VS) against the other phases and the SVS.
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
//! monitors' faults).
//!
//! The gain alone cannot tell the SVS from one VS: with two phases used,
//! or one phase demanded much more than the others, a VS off by 5 V
//! drags `g` off 1 and the phases still agree on it. So each used phase is
//! also judged on its own against gain 1 (a healthy SVS), within its own
//! tolerance `tol_k = phase_abs_v + phase_rel |vd_k|` (default 0.5 V and
//! 4 %: the bridge's drop and the VS noise are below 0.3 V): **on 1** when
//! `|vs_k - vd_k| <= tol_k`, **off 1** otherwise. Per sample:
//!
//! - **Breakdown** (`supply`): the SVS reads below `v_breakdown_v`
//!   (default 21 V: below MIL-STD-704F's 22 V normal floor) and
//!   `|g - 1| <= gain_tol`: the phase voltages confirm the low bus.
//! - **SVS fault**: `|g - 1| > gain_tol` while the phases agree, two
//!   phases or more are off 1 each on its own, and no phase on 1 is beyond
//!   its tolerance of `g` (a phase that can tell `g` from 1 and says 1
//!   refutes the SVS fault). One phase off 1, however much it weighs in
//!   `g`, is never an SVS fault. Named when its counter isolates: `Open`
//!   if the SVS reads exactly 0, `Stuck` if it has not changed bit for bit
//!   for `n_stuck` samples, `Bias` otherwise.
//! - **SVS open**: the SVS reads exactly 0 (the CON lane cannot normalise
//!   and clamps its duties, so no gain is taken): its own counter. A dead
//!   bus reads its noise around 0 (std 0.05 V, quantum 0.01 V), exactly 0
//!   in fewer than one sample in ten, which never builds the counter.
//! - **SVS stuck**: the reading unchanged bit for bit for `n_stuck`
//!   samples (default 16): with its noise the SVS repeats a reading with
//!   probability about 0.06, so 16 in a row happen once in 1e19 samples.
//!   Its own counter: a frozen SVS is lost even while the bus holds.
//! - **VS fault** (phase `k`, its own counter): phase `k` off 1, reading
//!   at least `v_short_ratio` (default 0.3) of its demand with its sign,
//!   and every other used phase (one at least) on 1 and beyond its
//!   tolerance of the gain `r = vs_k / vd_k` that phase `k` would give the
//!   SVS: the SVS and the other phases agree, phase `k` alone does not.
//!   Health: phase `k` on 1. Named when its counter isolates: `Open` if
//!   the VS reads exactly 0, `Stuck` if it has not changed bit for bit for
//!   `n_stuck` samples, `Bias` otherwise.
//! - **VS open**: the VS reads exactly 0 while its fresh demand is at
//!   least `v_floor_v` (its own counter; health: any other reading). A
//!   shorted coil reads its noise around 0 (std 0.05 V, quantum 0.02 V),
//!   exactly 0 in about one sample in seven, which never builds it.
//! - **VS stuck**: the VS unchanged bit for bit for `n_stuck` samples
//!   while its fresh demand is at least `v_floor_v` and moves (changed
//!   since the last sample); health: a changed reading. A healthy VS
//!   repeats a reading with probability about 0.11 at most (with a steady
//!   voltage; less while it moves), so 16 in a row happen about once in
//!   1e14 samples.
//! - **Health**: `|g - 1| <= gain_tol` at a reading at or above
//!   `v_breakdown_v` (the breakdown and SVS-fault counters down), a
//!   changed reading (the stuck counters), a non-zero reading (the open
//!   counters), a phase on 1 (its VS-fault counter).
//!
//! What else breaks one phase's `vs / vd`, and why it is not taken for a
//! VS fault: a bridge saturated at the supply (its demand at least
//! `v_sat_ratio` of the SVS reading: not used); a shorted coil (its
//! terminals read about 0, below `v_short_ratio` of the demand: held; the
//! current monitor isolates it within a few samples and the coil is then
//! switched off, demanded 0); an open coil (its terminals show the
//! bridge's voltage, `vs = vd`: nothing wrong); corrupted CON outputs
//! (`con_output_error` negates every phase: no phase is on 1, and a phase
//! of the opposite sign is held); a stale link (`link_seq` unchanged or a
//! hung CON lane's `con_alive` unchanged, or either not a counter: finite
//! and in `[0, 65536)`, the watchdog's rule: every gain test holds); the
//! link's latency (the frame carries the demand of the period the VS
//! averages; a lag of a fifth of a sample at full speed stays within the
//! tolerances); an SVS fault (every phase off by the same gain: no phase
//! refutes `r`).
//!
//! Counters go up 2 on evidence, down 1 on health, within `[0, count_th]`
//! (default 50: 25 samples, 100 ms, longer than the bus's normal
//! transients, so a transient dip isolates nothing; `count_th` is at
//! least 3, so one sample never names a fault). The gain tests hold while the link is stale and when
//! no gain can be taken (the actuator at rest demands too little): a
//! breakdown at rest is not isolated until the actuator moves (the PTMs
//! watch the tracking meanwhile), nor is a VS fault.
//!
//! A bad sample (a non-finite SVS, VS or demand) reports a NaN residual,
//! and each judgement takes only the inputs it needs: a phase whose VS or
//! demand is not finite is left out of the gain and of the phase
//! judgements (as a phase not used), so the other phases are still
//! judged; the SVS's open and stuck tests need only a finite SVS (and
//! valid link counters); every gain test needs a finite SVS. What is not
//! judged holds its counter. A non-finite reading is not remembered, so a
//! frozen sensor interleaved with bad samples still counts towards stuck.
//! A sensor that reads no number is isolated as open (`sensor_open:svs`,
//! `sensor_open:vs_k`) by its leaky bad-run counter, up 2 on a non-finite
//! reading, down 1 on a finite one, within `[0, count_th]`, whatever else
//! the sample holds: non-finite for `ceil(count_th / 2)` samples in a row
//! (25, 100 ms, as long as a counter takes from 0), or more often than one
//! sample in three for long enough. A NaN for good never hides a lost
//! sensor, and interleaved bad samples hide no fault (the evidence held
//! stays, and the fault shows again in the next valid samples). A
//! non-finite demand is the link's business, not a sensor's: its phase is
//! left out, and it names no sensor.
//!
//! What it cannot tell apart: an SVS bias below `gain_tol` of the bus
//! (about 2.2 V) is not seen (the CON lane's voltages are then off by less
//! than 8 %); a VS bias below `phase_abs_v + phase_rel |vd|` (0.5 V to
//! about 1.5 V) is not seen either; a stuck SVS that also disagrees is
//! named by whichever counter isolates first (both name the SVS); a
//! breakdown at the moment the SVS also fails is named by the evidence of
//! the gain. One bridge off its demand by a steady voltage (not a fault of
//! the list: the current loop compensates it, so the coil's current
//! follows its demand) reads exactly as a bias of that phase's VS and
//! would be named so. A VS fault is judged only with another phase used
//! on 1: with one coil left (two isolated), or while the actuator demands
//! less than `v_floor_v` of every other phase, it is not named (left
//! unnamed rather than guessed), except open and stuck by their own
//! counters.
//!
//! The residual `u` is `|g - 1|` (threshold `gain_tol`; 0 when no gain is
//! taken, NaN for a bad sample); the signal `gain` is `g`.

use crate::lane::{Input, LaneParams, MAX_SIGNALS, MonInputs, Monitor, MonitorOutput};
use crate::lane::{ParamInfo, Role, Signal};
use crate::mode::{Isolation, Sensor, SensorFault};
use crate::params::positive;
use crate::persist::{Evidence, count_threshold, phase_gain, samples, update};
use crate::{Float, ParamError};

use crate::cross::{LinkWatch, bits, counter_is_valid as counter_ok};

/// What a reading says to its bad-run counter: a non-finite one is
/// evidence (up 2), a finite one health (down 1).
#[inline(always)]
fn bad_evidence(finite: bool) -> Evidence {
    if finite {
        Evidence::Health
    } else {
        Evidence::Fault
    }
}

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
    /// One phase's own tolerance around a gain, absolute part, V (> 0).
    pub phase_abs_v: F,
    /// One phase's own tolerance around a gain, relative part, in (0, 1).
    pub phase_rel: F,
    /// A phase reading less than this fraction of its demand (or the
    /// opposite sign) tells nothing of its VS, in (0, 1).
    pub v_short_ratio: F,
    /// Samples unchanged bit for bit that make a sensor stuck (2 to 10000).
    pub n_stuck: F,
    /// The counter value that isolates a fault (an integer, 3 to 1000).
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
            phase_abs_v: F::from_f64(0.5),
            phase_rel: F::from_f64(0.04),
            v_short_ratio: F::from_f64(0.3),
            n_stuck: F::from_f64(16.0),
            count_th: F::from_f64(50.0),
        }
    }
}

/// The supply monitor (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupplyMonitor<F> {
    p: SupplyParams<F>,
    n_stuck: u16,
    count_th: u16,
}

/// The supply monitor's state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SupplyState<F> {
    /// The bits of the last finite SVS reading.
    pub last_svs: Option<u64>,
    /// The link's counters, for the freshness of its frames (the rule of
    /// every cross-lane monitor).
    pub link: LinkWatch<F>,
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
    /// The SVS's bad-run counter (up 2 on a non-finite reading, down 1 on
    /// a finite one, within `[0, count_th]`).
    pub svs_bad: u16,
    /// Per phase `[a, b, c]`: the bits of the last finite VS reading.
    pub last_vs: [Option<u64>; 3],
    /// Per phase: the bits of the last finite voltage demand.
    pub last_vd: [Option<u64>; 3],
    /// Per phase: valid samples since the VS reading last changed
    /// (saturating).
    pub vs_unchanged: [u16; 3],
    /// Per phase: the VS-fault counter (one phase against the others).
    pub vs_count: [u16; 3],
    /// Per phase: the VS-open counter.
    pub vs_open_count: [u16; 3],
    /// Per phase: the VS-stuck counter.
    pub vs_stuck_count: [u16; 3],
    /// Per phase: the VS's bad-run counter (as [`SupplyState::svs_bad`]).
    pub vs_bad: [u16; 3],
    /// What the monitor has isolated (latched).
    pub isolated: Isolation,
}

impl<F> SupplyState<F> {
    /// The largest of the counters of one phase's VS, and the phase.
    #[inline(always)]
    fn vs_max(&self) -> (u16, usize) {
        let mut best = (0, 0);
        for (k, ((&c, &o), &t)) in self
            .vs_count
            .iter()
            .zip(&self.vs_open_count)
            .zip(&self.vs_stuck_count)
            .enumerate()
        {
            let m = c.max(o).max(t);
            if m > best.0 {
                best = (m, k);
            }
        }
        best
    }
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
        positive("phase_abs_v", p.phase_abs_v)?;
        positive("phase_rel", p.phase_rel)?;
        if p.phase_rel >= one {
            return Err(ParamError::Range("phase_rel", "below 1"));
        }
        positive("v_short_ratio", p.v_short_ratio)?;
        if p.v_short_ratio >= one {
            return Err(ParamError::Range("v_short_ratio", "below 1"));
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
    pub fn step(&self, s: &mut SupplyState<F>, x: &MonInputs<F>) -> MonitorOutput<F> {
        let p = &self.p;
        let svs = x.supply_v;
        // A sensor that reads no number is lost by a leaky bad-run
        // counter (up 2 on a non-finite reading, down 1 on a finite one, at
        // `count_th`: `ceil(count_th / 2)` in a row), whatever the link
        // delivers.
        let svs_ok = svs.is_finite();
        if update(&mut s.svs_bad, bad_evidence(svs_ok), self.count_th) {
            s.isolated.set_sensor(Sensor::Svs, SensorFault::Open);
        }
        for ((bad, &v), &sensor) in s.vs_bad.iter_mut().zip(&x.v_abc_v).zip(&Sensor::VS) {
            if update(bad, bad_evidence(v.is_finite()), self.count_th) {
                s.isolated.set_sensor(sensor, SensorFault::Open);
            }
        }
        // Each phase judged on its own inputs: a phase whose VS or demand
        // is not finite is left out (as a phase not used), the others are
        // still judged.
        let mut ph_ok = [false; 3];
        for ((o, &v), &d) in ph_ok.iter_mut().zip(&x.v_abc_v).zip(&x.v_demand_abc_v) {
            *o = v.is_finite() && d.is_finite();
        }
        let finite = svs_ok && ph_ok.iter().all(|&o| o);
        // Fresh: the link delivered a new frame (its counter moved) and the
        // CON lane wrote it (its alive counter moved): a hung CON lane's
        // resent buffer is not a demand of now. A counter is valid as the
        // watchdog's rule has it: finite and in `[0, 65536)`.
        let seq_ok = counter_ok(x.link_seq) && counter_ok(x.con_alive);
        let fresh = s.link.fresh(x);
        // The SVS alone: open and stuck, judged with a finite SVS and valid
        // link counters (a replayed log with the supply column alone, often
        // a constant, tells nothing of the sensor).
        let (mut open, mut stuck) = (Evidence::Hold, Evidence::Hold);
        let (mut vs_open, mut vs_stuck) = ([Evidence::Hold; 3], [Evidence::Hold; 3]);
        if svs_ok && seq_ok {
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
        if seq_ok {
            // Each VS alone, with its VS and demand finite: open (exactly 0)
            // and stuck (unchanged) tell something only while its fresh
            // demand is not small, and a stuck VS only while that demand
            // moves.
            for ((((((last, last_d), n), (o, t)), &v), &d), &ok) in s
                .last_vs
                .iter_mut()
                .zip(s.last_vd.iter_mut())
                .zip(s.vs_unchanged.iter_mut())
                .zip(vs_open.iter_mut().zip(vs_stuck.iter_mut()))
                .zip(&x.v_abc_v)
                .zip(&x.v_demand_abc_v)
                .zip(&ph_ok)
            {
                if !ok {
                    continue;
                }
                let b = bits(v);
                *n = if *last == Some(b) {
                    n.saturating_add(1)
                } else {
                    0
                };
                *last = Some(b);
                let moved = last_d.is_some_and(|l| l != bits(d));
                *last_d = Some(bits(d));
                let demanded = fresh && d.abs() >= p.v_floor_v;
                if v == F::ZERO {
                    if demanded {
                        *o = Evidence::Fault;
                    }
                } else {
                    *o = Evidence::Health;
                    if *n == 0 {
                        *t = Evidence::Health;
                    } else if demanded && moved && n.saturating_add(1) >= self.n_stuck {
                        *t = Evidence::Fault;
                    }
                }
            }
        }
        // The gain, and each phase against the others.
        let (mut supply, mut svs_ev, mut g_out) = (Evidence::Hold, Evidence::Hold, F::ZERO);
        let mut vs_ev = [Evidence::Hold; 3];
        let mut u = F::ZERO;
        if svs_ok && fresh && svs > F::ZERO {
            let one = F::from_f64(1.0);
            // A phase whose VS or demand is not finite is demanded 0 here
            // (below `v_floor_v`: not used).
            let (mut vs, mut vd) = ([F::ZERO; 3], [F::ZERO; 3]);
            for ((((a, b), &v), &d), &ok) in vs
                .iter_mut()
                .zip(vd.iter_mut())
                .zip(&x.v_abc_v)
                .zip(&x.v_demand_abc_v)
                .zip(&ph_ok)
            {
                if ok {
                    (*a, *b) = (v, d);
                }
            }
            let pg = phase_gain(
                &vs,
                &vd,
                p.v_floor_v,
                p.v_sat_ratio * svs,
                p.agree_abs_v,
                p.agree_rel,
            );
            // Each phase used on its own: `tol` its tolerance, `ok1`
            // within it of gain 1 (the SVS's), `off1` beyond it.
            let mut tol = [F::ZERO; 3];
            let mut ok1 = [false; 3];
            let mut off1 = [false; 3];
            for ((((t, (o, f)), &used), &v), &d) in tol
                .iter_mut()
                .zip(ok1.iter_mut().zip(off1.iter_mut()))
                .zip(&pg.used)
                .zip(&vs)
                .zip(&vd)
            {
                *t = p.phase_abs_v + p.phase_rel * d.abs();
                if used {
                    *o = (v - d).abs() <= *t;
                    *f = !*o;
                }
            }
            // Whether every used phase but `k` is within its tolerance of
            // gain 1 and beyond it of gain `r` (at least one such phase).
            let others_refute = |k: usize, r: F| {
                let mut n = 0;
                for (j, ((((&used, &o), &t), &v), &d)) in pg
                    .used
                    .iter()
                    .zip(&ok1)
                    .zip(&tol)
                    .zip(&vs)
                    .zip(&vd)
                    .enumerate()
                {
                    if j == k || !used {
                        continue;
                    }
                    if !o || (v - r * d).abs() <= t {
                        return false;
                    }
                    n += 1;
                }
                n > 0
            };
            if pg.agree && pg.vd2 >= p.v_norm_min_v * p.v_norm_min_v {
                g_out = pg.g;
                u = (pg.g - one).abs();
                let consistent = u <= p.gain_tol;
                let low = svs < p.v_breakdown_v;
                // An SVS fault needs two phases or more each off gain 1 on
                // its own, and no phase within its tolerance of 1 that
                // refutes the common gain: one phase off (a VS fault) is
                // not the SVS, however much it weighs in `g`.
                let n_off = off1.iter().filter(|&&f| f).count();
                let refuted = ok1
                    .iter()
                    .zip(&tol)
                    .zip(&vs)
                    .zip(&vd)
                    .any(|(((&o, &t), &v), &d)| o && (v - pg.g * d).abs() > t);
                (supply, svs_ev) = match (consistent, low) {
                    (true, true) => (Evidence::Fault, Evidence::Hold),
                    (true, false) => (Evidence::Health, Evidence::Health),
                    (false, _) if n_off >= 2 && !refuted => (Evidence::Hold, Evidence::Fault),
                    (false, _) => (Evidence::Hold, Evidence::Hold),
                };
            }
            // One VS against the others: its phase off gain 1, reading at
            // least `v_short_ratio` of its demand with its sign (not a
            // shorted coil, not an inverted output), and every other used
            // phase on gain 1 and off the gain `r` this phase would give
            // the SVS (the SVS is consistent with the others, so the phase
            // is wrong). Health: the phase within its tolerance of 1.
            for (k, ((((e, &used), (&o, &f)), &v), &d)) in vs_ev
                .iter_mut()
                .zip(&pg.used)
                .zip(ok1.iter().zip(&off1))
                .zip(&vs)
                .zip(&vd)
                .enumerate()
            {
                if !used {
                    continue;
                }
                if o {
                    *e = Evidence::Health;
                } else if f {
                    let r = v / d;
                    if r >= p.v_short_ratio && others_refute(k, r) {
                        *e = Evidence::Fault;
                    }
                }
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
        for (((((c, co), ct), (&e, (&eo, &et))), (&v, &n)), &sensor) in s
            .vs_count
            .iter_mut()
            .zip(s.vs_open_count.iter_mut())
            .zip(s.vs_stuck_count.iter_mut())
            .zip(vs_ev.iter().zip(vs_open.iter().zip(&vs_stuck)))
            .zip(x.v_abc_v.iter().zip(&s.vs_unchanged))
            .zip(&Sensor::VS)
        {
            if update(co, eo, self.count_th) {
                s.isolated.set_sensor(sensor, SensorFault::Open);
            }
            if update(ct, et, self.count_th) {
                s.isolated.set_sensor(sensor, SensorFault::Stuck);
            }
            if update(c, e, self.count_th) {
                let kind = if v == F::ZERO {
                    SensorFault::Open
                } else if n.saturating_add(1) >= self.n_stuck {
                    SensorFault::Stuck
                } else {
                    SensorFault::Bias
                };
                s.isolated.set_sensor(sensor, kind);
            }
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
                .max(s.stuck_count)
                .max(s.vs_max().0),
            flag: !s.isolated.is_none(),
        }
    }
}

impl<F: Float> Monitor<F> for SupplyMonitor<F> {
    type State = SupplyState<F>;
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
            key: "phase_abs_v",
            unit: "V",
            doc: "one phase's own tolerance around a gain, absolute part",
        },
        ParamInfo {
            key: "phase_rel",
            unit: "-",
            doc: "one phase's own tolerance around a gain, relative part",
        },
        ParamInfo {
            key: "v_short_ratio",
            unit: "-",
            doc: "phase voltage below this fraction of its demand: tells nothing of its VS",
        },
        ParamInfo {
            key: "n_stuck",
            unit: "-",
            doc: "samples unchanged bit for bit that make the SVS or a VS stuck",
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
    fn step(&self, state: &mut SupplyState<F>, x: &MonInputs<F>) -> MonitorOutput<F> {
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
    fn flag(state: &SupplyState<F>) -> bool {
        !state.isolated.is_none()
    }

    #[inline(always)]
    fn isolation(state: &SupplyState<F>) -> Isolation {
        state.isolated
    }

    #[inline(always)]
    fn latch(&self, state: &mut SupplyState<F>) {
        // Name what has started to count; with nothing counted, the SVS
        // (a wrong SVS is the fault a restart must not forget).
        let svs = state.svs_count.max(state.open_count).max(state.stuck_count);
        let (vs, k) = state.vs_max();
        if state.supply_count > svs.max(vs) {
            state.isolated.supply = true;
        } else if vs > svs {
            let at = |c: &[u16; 3]| c.get(k).copied().unwrap_or(0);
            let kind = if at(&state.vs_open_count) >= vs {
                SensorFault::Open
            } else if at(&state.vs_stuck_count) >= vs {
                SensorFault::Stuck
            } else {
                SensorFault::Bias
            };
            if let Some(&sensor) = Sensor::VS.get(k) {
                state.isolated.set_sensor(sensor, kind);
            }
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
            "phase_abs_v" => &mut p.phase_abs_v,
            "phase_rel" => &mut p.phase_rel,
            "v_short_ratio" => &mut p.v_short_ratio,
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
        f: impl FnMut(&mut Rng, u32, bool) -> MonInputs<f64>,
    ) -> (SupplyState<f64>, Option<u32>) {
        run_seeded(0x5eed, n, f)
    }

    /// [`run`] with the noise of seed `seed`.
    fn run_seeded(
        seed: u64,
        n: u32,
        mut f: impl FnMut(&mut Rng, u32, bool) -> MonInputs<f64>,
    ) -> (SupplyState<f64>, Option<u32>) {
        let m = monitor();
        let mut s = SupplyState::default();
        let mut rng = Rng(seed);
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

    fn vs(k: usize, f: SensorFault) -> Isolation {
        let mut i = Isolation::NONE;
        i.set_sensor(Sensor::VS[k], f);
        i
    }

    /// A drive with phase c demanded almost nothing (below the floor):
    /// two phases used, one of them often dominant.
    fn drive2(rng: &mut Rng, k: u32, v_bus: f64, svs: Option<f64>, amp: f64) -> MonInputs<f64> {
        let mut x = drive(rng, k, v_bus, svs, amp, 1.0);
        x.v_demand_abc_v[2] = 0.3 * x.v_demand_abc_v[2] / amp;
        x.v_abc_v[2] = rng.sensor(x.v_demand_abc_v[2], 0.05, 80.0 / 4096.0);
        x
    }

    const SEEDS: [u64; 4] = [1, 2, 0xdead, 0x5eed_0001];

    #[test]
    fn healthy_drives_at_several_seeds_name_no_vs() {
        for seed in SEEDS {
            for (bus, amp) in [(28.0, 20.0), (22.0, 8.0), (29.0, 3.0)] {
                let (s, first) =
                    run_seeded(seed, 20_000, |r, k, _| drive(r, k, bus, None, amp, 1.0));
                assert_eq!(first, None, "seed {seed} bus {bus} amp {amp}: {s:?}");
                let (s, first) = run_seeded(seed, 20_000, |r, k, _| drive2(r, k, bus, None, amp));
                assert_eq!(
                    first, None,
                    "two phases, seed {seed} bus {bus} amp {amp}: {s:?}"
                );
            }
            // The terminal voltages a little behind the demands (the link's
            // latency, a fifth of a sample), at speed.
            let (s, first) = run_seeded(seed, 20_000, |r, k, _| {
                let mut x = drive(r, k, 28.0, None, 20.0, 1.0);
                let late = drive(&mut Rng(r.0), k, 28.0, Some(x.supply_v), 20.0, 1.0);
                let th = 0.05 * f64::from(k) + 0.01;
                let tau = core::f64::consts::TAU;
                x.v_demand_abc_v = [0.0, 1.0, 2.0].map(|j: f64| 20.0 * (th - j * tau / 3.0).sin());
                x.v_abc_v = late.v_abc_v;
                x
            });
            assert_eq!(first, None, "late, seed {seed}: {s:?}");
        }
    }

    #[test]
    fn a_vs_bias_is_the_vs_not_the_svs() {
        for seed in SEEDS {
            // Three phases used, each phase, both signs.
            for k in 0..3 {
                for b in [5.0, -5.0] {
                    let (s, first) = run_seeded(seed, 400, |r, n, f| {
                        let mut x = drive(r, n, 28.0, None, 12.0, 1.0);
                        if f {
                            x.v_abc_v[k] += b;
                        }
                        x
                    });
                    assert_eq!(
                        s.isolated,
                        vs(k, SensorFault::Bias),
                        "seed {seed} k {k} b {b}"
                    );
                    assert!(first.unwrap() < 225, "{first:?}");
                }
            }
            // Two phases used (the supply monitor's old misisolation): the
            // biased phase often dominates the common gain.
            for k in 0..2 {
                let (s, first) = run_seeded(seed, 600, |r, n, f| {
                    let mut x = drive2(r, n, 28.0, None, 12.0);
                    if f {
                        x.v_abc_v[k] += 5.0;
                    }
                    x
                });
                assert_eq!(
                    s.isolated,
                    vs(k, SensorFault::Bias),
                    "two phases, seed {seed} k {k}"
                );
                assert!(first.unwrap() < 225, "{first:?}");
            }
            // An SVS bias is still the SVS's, on two phases as on three.
            let (s, _) = run_seeded(seed, 600, |r, n, f| {
                let svs = f.then(|| r.sensor(33.0, 0.05, 0.01));
                drive2(r, n, 28.0, svs, 12.0)
            });
            assert_eq!(
                s.isolated,
                svs(SensorFault::Bias),
                "two phases, seed {seed}"
            );
        }
    }

    #[test]
    fn a_vs_stuck_or_open_is_named_so() {
        for seed in SEEDS {
            let mut held = None;
            let (s, first) = run_seeded(seed, 400, |r, n, f| {
                let mut x = drive(r, n, 28.0, None, 12.0, 1.0);
                if f {
                    x.v_abc_v[1] = *held.get_or_insert(x.v_abc_v[1]);
                }
                x
            });
            assert_eq!(s.isolated, vs(1, SensorFault::Stuck), "seed {seed}");
            assert!(first.unwrap() < 160, "{first:?}");
            let (s, first) = run_seeded(seed, 400, |r, n, f| {
                let mut x = drive(r, n, 28.0, None, 12.0, 1.0);
                if f {
                    x.v_abc_v[2] = 0.0;
                }
                x
            });
            assert_eq!(s.isolated, vs(2, SensorFault::Open), "seed {seed}");
            assert!(first.unwrap() < 160, "{first:?}");
        }
        // A frozen VS while its demand stands still tells nothing.
        let (s, _) = run(2_000, |r, n, f| {
            let mut x = drive(r, n, 28.0, None, 12.0, 1.0);
            if f {
                x.v_demand_abc_v = [6.0, -3.0, -3.0];
                x.v_abc_v = [6.0, r.sensor(-3.0, 0.05, 0.02), -3.0];
            }
            x
        });
        assert!(s.isolated.is_none(), "{s:?}");
    }

    #[test]
    fn what_breaks_one_phase_is_not_named_a_vs_fault() {
        // One phase applying the opposite of its demand, or reading about
        // 0 (a shorted coil), at several seeds; a stale link while one
        // phase's voltage jumps.
        for seed in SEEDS {
            for k in 0..3 {
                let (s, _) = run_seeded(seed, 2_000, |r, n, f| {
                    let mut x = drive(r, n, 28.0, None, 12.0, 1.0);
                    if f {
                        x.v_abc_v[k] = -x.v_abc_v[k];
                    }
                    x
                });
                assert!(s.isolated.is_none(), "inverted {k}, seed {seed}: {s:?}");
                let (s, _) = run_seeded(seed, 2_000, |r, n, f| {
                    let mut x = drive(r, n, 28.0, None, 12.0, 1.0);
                    if f {
                        x.v_abc_v[k] = r.sensor(0.02, 0.05, 80.0 / 4096.0);
                    }
                    x
                });
                assert!(s.isolated.is_none(), "shorted {k}, seed {seed}: {s:?}");
            }
            let (s, _) = run_seeded(seed, 2_000, |r, n, f| {
                let mut x = drive(r, n, 28.0, None, 12.0, 1.0);
                if f {
                    x.link_seq = 7.0;
                    x.v_abc_v[0] += 5.0;
                }
                x
            });
            assert!(s.isolated.is_none(), "stale, seed {seed}: {s:?}");
        }
    }

    #[test]
    fn a_sensor_that_reads_no_number_for_good_is_open() {
        let m = monitor();
        let n_bad = 25;
        // The SVS, then each VS: open after `n_bad` bad samples in a row.
        for sensor in [None, Some(0), Some(1), Some(2)] {
            let mut s = SupplyState::default();
            let mut rng = Rng(11);
            for k in 0..300u32 {
                let mut x = drive(&mut rng, k, 28.0, None, 12.0, 1.0);
                if k >= 100 {
                    match sensor {
                        None => x.supply_v = f64::NAN,
                        Some(j) => x.v_abc_v[j] = f64::NAN,
                    }
                }
                m.step(&mut s, &x);
                let want = match sensor {
                    None => svs(SensorFault::Open),
                    Some(j) => vs(j, SensorFault::Open),
                };
                let got = if k + 1 >= 100 + n_bad {
                    want
                } else {
                    Isolation::NONE
                };
                assert_eq!(s.isolated, got, "{sensor:?} at {k}");
            }
        }
        // A bad run one short of it, then one bad sample in three (the
        // leaky counter's break-even), and bad demands (the link's, for
        // good), name nothing.
        let mut s = SupplyState::default();
        let mut rng = Rng(12);
        for k in 0..5_000u32 {
            let mut x = drive(&mut rng, k, 28.0, None, 12.0, 1.0);
            if (100..100 + n_bad - 1).contains(&k) || (k >= 1_000 && k % 3 == 0) {
                x.supply_v = f64::NAN;
                x.v_abc_v[1] = f64::INFINITY;
            }
            if k >= 3_000 {
                x.v_demand_abc_v = [f64::NAN; 3];
            }
            m.step(&mut s, &x);
        }
        assert!(s.isolated.is_none(), "{s:?}");
    }

    #[test]
    fn interleaved_bad_samples_hide_no_fault() {
        // A VS bias with its own VS, or the SVS, not a number every third
        // sample (more often, the sensor is named lost); an SVS bias with a
        // VS bad every third sample.
        for bad in [Some(1), None] {
            let (s, _) = run(1_000, |r, n, f| {
                let mut x = drive(r, n, 28.0, None, 12.0, 1.0);
                if f {
                    x.v_abc_v[1] += 5.0;
                }
                if n % 3 == 0 {
                    match bad {
                        Some(j) => x.v_abc_v[j] = f64::NAN,
                        None => x.supply_v = f64::NAN,
                    }
                }
                x
            });
            assert_eq!(s.isolated, vs(1, SensorFault::Bias), "{bad:?}");
        }
        let (s, _) = run(1_000, |r, n, f| {
            let svs = f.then(|| r.sensor(33.0, 0.05, 0.01));
            let mut x = drive(r, n, 28.0, svs, 12.0, 1.0);
            if n % 3 == 0 {
                x.v_abc_v[2] = f64::NAN;
            }
            x
        });
        assert_eq!(s.isolated, svs(SensorFault::Bias));
    }

    #[test]
    fn one_non_finite_phase_does_not_blind_the_others() {
        // The SVS frozen at 28.0 V with VS_a not a number for good: VS_a
        // open, the SVS stuck.
        let (s, _) = run(2_000, |r, n, f| {
            let mut x = drive(r, n, 28.0, f.then_some(28.0), 12.0, 1.0);
            if f {
                x.v_abc_v[0] = f64::NAN;
            }
            x
        });
        let mut want = svs(SensorFault::Stuck);
        want.set_sensor(Sensor::VS[0], SensorFault::Open);
        assert_eq!(s.isolated, want, "{s:?}");
        // A VS bias of phase b with the demand of phase a not a number for
        // good: b is still judged against c and the SVS.
        let (s, _) = run(2_000, |r, n, f| {
            let mut x = drive(r, n, 28.0, None, 12.0, 1.0);
            if f {
                x.v_demand_abc_v[0] = f64::NAN;
                x.v_abc_v[1] += 5.0;
            }
            x
        });
        assert_eq!(s.isolated, vs(1, SensorFault::Bias), "{s:?}");
        // An SVS bias with VS_c not a number for good: two phases judge it.
        let (s, _) = run(2_000, |r, n, f| {
            let svs = f.then(|| r.sensor(33.0, 0.05, 0.01));
            let mut x = drive(r, n, 28.0, svs, 12.0, 1.0);
            if f {
                x.v_abc_v[2] = f64::NAN;
            }
            x
        });
        let mut want = svs(SensorFault::Bias);
        want.set_sensor(Sensor::VS[2], SensorFault::Open);
        assert_eq!(s.isolated, want, "{s:?}");
    }

    #[test]
    fn a_garbage_link_is_never_fresh() {
        // Link counters that move but are out of `[0, 65536)`: no VS fault,
        // no SVS fault, no breakdown judged (every gain test holds).
        for garbage in [|j: f64| -1.0 - j, |j: f64| 65_536.0 + j] {
            let (s, _) = run(2_000, |r, n, f| {
                let svs = f.then(|| r.sensor(33.0, 0.05, 0.01));
                let mut x = drive(r, n, 28.0, svs, 12.0, 1.0);
                x.link_seq = garbage(f64::from(n));
                x.con_alive = x.link_seq;
                x
            });
            assert!(s.isolated.is_none(), "{s:?}");
            assert_eq!(s.svs_count, 0, "{s:?}");
        }
    }

    #[test]
    fn a_sensor_bad_four_samples_in_five_is_named_open() {
        for sensor in [None, Some(0), Some(2)] {
            let (s, _) = run(2_000, |r, n, f| {
                let mut x = drive(r, n, 28.0, None, 12.0, 1.0);
                if f && n % 5 != 0 {
                    match sensor {
                        None => x.supply_v = f64::NAN,
                        Some(j) => x.v_abc_v[j] = f64::NAN,
                    }
                }
                x
            });
            let want = match sensor {
                None => svs(SensorFault::Open),
                Some(j) => vs(j, SensorFault::Open),
            };
            assert_eq!(s.isolated, want, "{sensor:?}: {s:?}");
        }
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
            ("phase_abs_v", 0.0),
            ("phase_rel", 1.0),
            ("v_short_ratio", -0.1),
            ("n_stuck", 1.0),
            ("n_stuck", 3.5),
            ("count_th", 0.0),
            ("count_th", 2.0),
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
