//! The PSU temperature monitor PTM-T (item 7 of the paper's list): the TS
//! reading against the MON lane's own thermal model of the PSU.
//!
//! The model is the plant's first-order one: capacitance `c_j_per_k`
//! (200 J/K), resistance to ambient `r_k_per_w` (1.5 K/W), heated by the
//! drive's losses as the MON lane's current sensors give them,
//! `P = k_cond_ohm sum(i^2) + k_sw_w_per_a sum(|i|) + p0_w`: conduction in
//! two on-state switches per bridge (`2 r_on` = 0.06 ohm) and switching
//! (`2 f_pwm t_sw V_bus` = 2 x 20 kHz x 100 ns x 28 V = 0.112 W/A; the
//! nominal bus, so an SVS fault cannot move the model). The MON lane has
//! no ambient sensor: the PSU starts at ambient, so the ambient and the
//! model's initial temperature are the mean of the first `n_init` valid TS
//! readings (a bad sample takes no part; a fixed ambient would take a hot
//! day for a cooling loss).
//!
//! The residual `r = TS - T_model` is low-passed twice: fast (`tau_fast_s`,
//! 0.128 s: TS noise 0.2 degC becomes 0.025) and slow (`tau_slow_s`,
//! 4.1 s). The physics bounds how fast the PSU's temperature can move
//! away from the model: at most the losses over the capacitance, some
//! 5 mK/s at the drive's full current, so the two filters of a real
//! temperature agree within about 0.02 degC. Per valid sample:
//!
//! - **TS step** (`sensor_bias:ts`): `|fast - slow| > step_c` (0.25 degC,
//!   ten times the filtered noise): a step faster than the physics allows.
//!   Health when within half of it.
//! - **TS open**: the TS reads exactly 0 while the model is more than
//!   `open_margin_c` (3 degC) from 0 (near 0 degC an open TS reads the
//!   truth and cannot be told, nor needs to be). Health when it reads
//!   anything else.
//! - **TS stuck**: the reading unchanged bit for bit for `n_stuck` samples
//!   (25): with its noise (0.2 degC, quantum 0.1) a healthy TS repeats a
//!   reading with probability about 0.14, 25 in a row once in 1e21.
//! - **Cooling loss** (`cooling_loss`): the slow residual above `heat_c`
//!   (2 degC: ten TS noise deviations, four times its 0.5 degC bias
//!   spec, and above what a 30 % error of the loss model makes at steady
//!   state, 0.3 degC) with no step in progress (`|fast - slow| <=
//!   step_c / 2`): the PSU heats above the model steadily, as it does
//!   when its cooling degrades. Health when below half of it. Held once
//!   the TS is isolated (a failed TS tells nothing of the PSU).
//!
//! Counters go up 2 on evidence, down 1 on health, within `[0, count_th]`
//! (50: 100 ms; the PSU heats in minutes). A counter that isolates names
//! its fault; the step's counter names the TS `Open` if it reads 0,
//! `Stuck` if frozen, `Bias` otherwise.
//!
//! A bad sample (a TS reading that is no temperature: non-finite, or
//! outside [`TS_RANGE_C`], -60 to +150 degC) holds every counter, is not
//! remembered (a frozen TS interleaved with bad samples still counts as
//! frozen), takes no part in the ambient and reports a NaN residual; a bad
//! current (non-finite, or beyond [`I_MAX_A`], 1000 A) or a loss that
//! comes out non-finite holds the last valid loss in the model (a loss of 0
//! would let the PSU heat above the model and count as a cooling loss), and
//! a model or filter update that would not be finite is not taken: the
//! model's state is always finite, so one hostile sample cannot blind it.
//! Neither can hide a fault: evidence held stays, and the fault shows
//! again in the next valid samples. **A TS lost to bad readings** is named
//! `sensor_open:ts` by a leaky bad-run counter, up 2 on a bad reading, down
//! 1 on a good one, within `[0, count_th]`: a TS bad for `ceil(count_th /
//! 2)` consecutive samples (default 25, 100 ms: as many as an open TS's
//! evidence needs from a counter at 0), or bad more often than one sample
//! in three for long enough, from the first sample on (before the ambient
//! is known too), is isolated open, latched. This monitor owns the TS (no
//! other reads it); the currents it reads are the cross-lane current
//! monitor's to name ([`crate::XCurrentMonitor`]).
//!
//! What it cannot tell apart: a cooling loss from a TS drifting up slower
//! than the physics (both read as heating: it names `cooling_loss`); a
//! TS bias below `step_c` (harmless: below `heat_c`); a cooling loss
//! before the PSU has heated (with the nominal losses, under 1 W, a
//! conductance fallen to 0.1 takes some 20 minutes to heat the PSU 2 degC
//! above the model); a TS that fails during the first `n_init` samples.
//!
//! The residual `u` is the slow residual, degC (threshold `heat_c`); the
//! signals are the model's temperature and the fast residual.

use crate::cross::bits;
use crate::lane::{Input, LaneParams, MAX_SIGNALS, MonInputs, Monitor, MonitorOutput};
use crate::lane::{ParamInfo, Role, Signal};
use crate::mode::{Isolation, Sensor, SensorFault};
use crate::params::positive;
use crate::persist::{Evidence, count_threshold, samples, update};
use crate::{Float, ParamError};

/// The largest coil current the loss model takes, A: far beyond any
/// current sensor of a flight-control EMA's drive (the reference
/// actuator's peak is a few amperes); a reading beyond it is no current.
pub const I_MAX_A: f64 = 1000.0;

/// The TS readings that can be a temperature, degC: from -60 to +150
/// (beyond the PSU's storage and junction ranges; MIL-STD-810 cold soak is
/// -51 degC). A reading outside is a bad sample, as a non-finite one is.
pub const TS_RANGE_C: [f64; 2] = [-60.0, 150.0];

/// Whether a TS reading can be a temperature ([`TS_RANGE_C`]; false for
/// a non-finite one).
#[inline(always)]
fn plausible<F: Float>(ts: F) -> bool {
    ts >= F::from_f64(TS_RANGE_C[0]) && ts <= F::from_f64(TS_RANGE_C[1])
}

/// The PSU temperature monitor's parameters (`[monitor.psutemp]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PsuTempParams<F> {
    /// Thermal capacitance of the PSU and its heat sink, J/K (> 0).
    pub c_j_per_k: F,
    /// Thermal resistance to ambient, K/W (> 0).
    pub r_k_per_w: F,
    /// Conduction loss per `sum(i^2)`, ohm (>= 0).
    pub k_cond_ohm: F,
    /// Switching loss per `sum(|i|)`, W/A (>= 0).
    pub k_sw_w_per_a: F,
    /// Constant loss, W (>= 0).
    pub p0_w: F,
    /// TS samples averaged for the ambient (1 to 10000).
    pub n_init: F,
    /// Fast filter's time constant, s (>= t_m).
    pub tau_fast_s: F,
    /// Slow filter's time constant, s (> 4 tau_fast_s).
    pub tau_slow_s: F,
    /// A gap between the filters above this is a TS step, degC (> 0).
    pub step_c: F,
    /// The slow residual above this is heating beyond the model, degC (> step_c).
    pub heat_c: F,
    /// A TS at exactly 0 is open when the model is farther than this from 0, degC (> 0).
    pub open_margin_c: F,
    /// Samples unchanged bit for bit that make the TS stuck (2 to 10000).
    pub n_stuck: F,
    /// The counter value that isolates a fault (an integer, 3 to 1000).
    pub count_th: F,
}

impl<F: Float> PsuTempParams<F> {
    /// The defaults, for the reference actuator's PSU (module doc).
    #[must_use]
    pub fn default_params() -> Self {
        let f = F::from_f64;
        Self {
            c_j_per_k: f(200.0),
            r_k_per_w: f(1.5),
            k_cond_ohm: f(0.06),
            k_sw_w_per_a: f(0.112),
            p0_w: f(0.0),
            n_init: f(64.0),
            tau_fast_s: f(0.128),
            tau_slow_s: f(4.096),
            step_c: f(0.25),
            heat_c: f(2.0),
            open_margin_c: f(3.0),
            n_stuck: f(25.0),
            count_th: f(50.0),
        }
    }
}

/// The PSU temperature monitor (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PsuTempMonitor<F> {
    p: PsuTempParams<F>,
    /// `t_m / c`, `1 / r`, the filters' gains `t_m / tau`.
    dt_c: F,
    inv_r: F,
    a_fast: F,
    a_slow: F,
    n_init: u16,
    n_stuck: u16,
    count_th: u16,
}

/// The PSU temperature monitor's state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PsuTempState<F> {
    /// Plausible TS samples seen, up to `n_init`.
    pub seen: u16,
    /// Their sum, then (once `seen == n_init`) unused.
    pub sum: F,
    /// The ambient, degC.
    pub ambient: F,
    /// The model's temperature, degC.
    pub model: F,
    /// The last valid loss, W (finite).
    pub power: F,
    /// The fast and slow residuals, degC.
    pub fast: F,
    /// See [`PsuTempState::fast`].
    pub slow: F,
    /// The bits of the last plausible TS reading.
    pub last_ts: Option<u64>,
    /// Valid samples since the TS reading last changed (saturating).
    pub unchanged: u16,
    /// The bad-run counter of the TS (up 2 on a bad reading, down 1 on a
    /// good one, within `[0, count_th]`).
    pub bad_run: u16,
    /// The step (bias), open, stuck and cooling-loss counters.
    pub step_count: u16,
    /// See [`PsuTempState::step_count`].
    pub open_count: u16,
    /// See [`PsuTempState::step_count`].
    pub stuck_count: u16,
    /// See [`PsuTempState::step_count`].
    pub cooling_count: u16,
    /// What the monitor has isolated (latched).
    pub isolated: Isolation,
}

impl<F: Float> PsuTempMonitor<F> {
    /// A validated monitor at the sample time `t_m`, s.
    pub fn new(p: PsuTempParams<F>, t_m: F) -> Result<Self, ParamError> {
        positive("t_m", t_m)?;
        positive("c_j_per_k", p.c_j_per_k)?;
        positive("r_k_per_w", p.r_k_per_w)?;
        if t_m >= p.r_k_per_w * p.c_j_per_k {
            return Err(ParamError::Unstable("r_k_per_w"));
        }
        for (key, v) in [
            ("k_cond_ohm", p.k_cond_ohm),
            ("k_sw_w_per_a", p.k_sw_w_per_a),
            ("p0_w", p.p0_w),
        ] {
            if !v.is_finite() {
                return Err(ParamError::NonFinite(key));
            }
            if v < F::ZERO {
                return Err(ParamError::Negative(key));
            }
        }
        let n_init = samples("n_init", p.n_init, 10_000)?;
        positive("tau_fast_s", p.tau_fast_s)?;
        if p.tau_fast_s < t_m {
            return Err(ParamError::Range("tau_fast_s", "at least t_m"));
        }
        positive("tau_slow_s", p.tau_slow_s)?;
        if p.tau_slow_s <= F::from_f64(4.0) * p.tau_fast_s {
            return Err(ParamError::Range("tau_slow_s", "above 4 tau_fast_s"));
        }
        positive("step_c", p.step_c)?;
        positive("heat_c", p.heat_c)?;
        if p.heat_c <= p.step_c {
            return Err(ParamError::Range("heat_c", "above step_c"));
        }
        positive("open_margin_c", p.open_margin_c)?;
        let n_stuck = samples("n_stuck", p.n_stuck, 10_000)?;
        if n_stuck < 2 {
            return Err(ParamError::Range("n_stuck", "at least 2"));
        }
        let count_th = count_threshold("count_th", p.count_th)?;
        Ok(Self {
            p,
            dt_c: t_m / p.c_j_per_k,
            inv_r: F::from_f64(1.0) / p.r_k_per_w,
            a_fast: t_m / p.tau_fast_s,
            a_slow: t_m / p.tau_slow_s,
            n_init,
            n_stuck,
            count_th,
        })
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &PsuTempParams<F> {
        &self.p
    }

    /// One sample (module doc).
    #[inline]
    pub fn step(&self, s: &mut PsuTempState<F>, x: &MonInputs<F>) -> MonitorOutput<F> {
        let p = &self.p;
        let ts = x.psu_temp_c;
        // The loss, held over a bad current (non-finite or beyond
        // `I_MAX_A`) and over a loss that is not a finite number.
        if x.i_abc_a.iter().all(|i| i.abs() <= F::from_f64(I_MAX_A)) {
            let (mut sq, mut ab) = (F::ZERO, F::ZERO);
            for &i in &x.i_abc_a {
                sq = sq + i * i;
                ab = ab + i.abs();
            }
            let power = p.k_cond_ohm * sq + p.k_sw_w_per_a * ab + p.p0_w;
            if power.is_finite() {
                s.power = power;
            }
        }
        let ready = s.seen >= self.n_init;
        if ready {
            let model = s.model + self.dt_c * (s.power - (s.model - s.ambient) * self.inv_r);
            if model.is_finite() {
                s.model = model;
            }
        }
        let finite = plausible(ts);
        let ev = if finite {
            Evidence::Health
        } else {
            Evidence::Fault
        };
        if update(&mut s.bad_run, ev, self.count_th) {
            s.isolated.set_sensor(Sensor::Ts, SensorFault::Open);
        }
        let (mut step, mut open, mut stuck, mut cooling) = (
            Evidence::Hold,
            Evidence::Hold,
            Evidence::Hold,
            Evidence::Hold,
        );
        if finite {
            let b = bits(ts);
            if s.last_ts == Some(b) {
                s.unchanged = s.unchanged.saturating_add(1);
            } else {
                s.unchanged = 0;
            }
            s.last_ts = Some(b);
            if s.unchanged.saturating_add(1) >= self.n_stuck {
                stuck = Evidence::Fault;
            } else if s.unchanged == 0 {
                stuck = Evidence::Health;
            }
            if !ready {
                s.sum = s.sum + ts;
                s.seen += 1;
                if s.seen >= self.n_init {
                    let t0 = s.sum / F::from_u16(self.n_init);
                    s.ambient = t0;
                    s.model = t0;
                }
            } else {
                let r = ts - s.model;
                let fast = s.fast + self.a_fast * (r - s.fast);
                let slow = s.slow + self.a_slow * (r - s.slow);
                if fast.is_finite() && slow.is_finite() {
                    (s.fast, s.slow) = (fast, slow);
                }
                let gap = (s.fast - s.slow).abs();
                let half = F::from_f64(0.5);
                step = if gap > p.step_c {
                    Evidence::Fault
                } else if gap <= half * p.step_c {
                    Evidence::Health
                } else {
                    Evidence::Hold
                };
                open = if ts != F::ZERO {
                    Evidence::Health
                } else if s.model.abs() > p.open_margin_c {
                    Evidence::Fault
                } else {
                    Evidence::Hold
                };
                let ts_ok = s.isolated.sensor_fault(Sensor::Ts).is_none();
                cooling = if !ts_ok {
                    Evidence::Hold
                } else if s.slow > p.heat_c && gap <= half * p.step_c {
                    Evidence::Fault
                } else if s.slow < half * p.heat_c {
                    Evidence::Health
                } else {
                    Evidence::Hold
                };
            }
        }
        if update(&mut s.open_count, open, self.count_th) {
            s.isolated.set_sensor(Sensor::Ts, SensorFault::Open);
        }
        if update(&mut s.stuck_count, stuck, self.count_th) {
            s.isolated.set_sensor(Sensor::Ts, SensorFault::Stuck);
        }
        if update(&mut s.step_count, step, self.count_th) {
            let kind = if ts == F::ZERO {
                SensorFault::Open
            } else if s.unchanged.saturating_add(1) >= self.n_stuck {
                SensorFault::Stuck
            } else {
                SensorFault::Bias
            };
            s.isolated.set_sensor(Sensor::Ts, kind);
        }
        if update(&mut s.cooling_count, cooling, self.count_th) {
            s.isolated.cooling_loss = true;
        }
        let mut signals = [F::ZERO; MAX_SIGNALS];
        for (o, v) in signals.iter_mut().zip([s.model, s.fast]) {
            *o = v;
        }
        MonitorOutput {
            signals,
            u: if finite { s.slow } else { F::NAN },
            count: s
                .step_count
                .max(s.open_count)
                .max(s.stuck_count)
                .max(s.cooling_count)
                .max(s.bad_run),
            flag: !s.isolated.is_none(),
        }
    }

    fn field<'a>(p: &'a mut PsuTempParams<F>, key: &str) -> Option<&'a mut F> {
        Some(match key {
            "c_j_per_k" => &mut p.c_j_per_k,
            "r_k_per_w" => &mut p.r_k_per_w,
            "k_cond_ohm" => &mut p.k_cond_ohm,
            "k_sw_w_per_a" => &mut p.k_sw_w_per_a,
            "p0_w" => &mut p.p0_w,
            "n_init" => &mut p.n_init,
            "tau_fast_s" => &mut p.tau_fast_s,
            "tau_slow_s" => &mut p.tau_slow_s,
            "step_c" => &mut p.step_c,
            "heat_c" => &mut p.heat_c,
            "open_margin_c" => &mut p.open_margin_c,
            "n_stuck" => &mut p.n_stuck,
            "count_th" => &mut p.count_th,
            _ => return None,
        })
    }
}

const fn info(key: &'static str, unit: &'static str, doc: &'static str) -> ParamInfo {
    ParamInfo { key, unit, doc }
}

impl<F: Float> Monitor<F> for PsuTempMonitor<F> {
    type State = PsuTempState<F>;
    type Params = PsuTempParams<F>;

    const NAME: &'static str = "psutemp";
    const LABEL: &'static str = "PTM-T";
    const SIGNALS: &'static [Signal] = &[
        Signal {
            suffix: "model_c",
            doc: "the model's PSU temperature, degC",
        },
        Signal {
            suffix: "fast_c",
            doc: "TS over the model, fast filter, degC",
        },
    ];
    const INPUTS: &'static [Input] = &[
        Input::PsuTemp,
        Input::CurrentA,
        Input::CurrentB,
        Input::CurrentC,
    ];
    const PARAMS: &'static [ParamInfo] = &[
        info("c_j_per_k", "J/K", "thermal capacitance of the PSU"),
        info(
            "r_k_per_w",
            "K/W",
            "thermal resistance of the PSU to ambient",
        ),
        info(
            "k_cond_ohm",
            "ohm",
            "conduction loss per sum of squared coil currents",
        ),
        info(
            "k_sw_w_per_a",
            "W/A",
            "switching loss per sum of absolute coil currents",
        ),
        info("p0_w", "W", "constant loss"),
        info("n_init", "-", "TS samples averaged for the ambient"),
        info("tau_fast_s", "s", "fast residual filter's time constant"),
        info("tau_slow_s", "s", "slow residual filter's time constant"),
        info(
            "step_c",
            "degC",
            "gap between the filters above which the TS stepped",
        ),
        info(
            "heat_c",
            "degC",
            "slow residual above which the PSU heats beyond the model",
        ),
        info(
            "open_margin_c",
            "degC",
            "model farther from 0 than this: a TS at 0 is open",
        ),
        info(
            "n_stuck",
            "-",
            "samples unchanged bit for bit that make the TS stuck",
        ),
        info(
            "count_th",
            "-",
            "counter value that isolates a fault (an integer)",
        ),
    ];
    const LANE_KEYS: &'static [&'static str] = &["t_m"];
    const ROLE: Role = Role::Isolator;

    fn default_params() -> PsuTempParams<F> {
        PsuTempParams::default_params()
    }

    fn param(p: &PsuTempParams<F>, key: &str) -> Option<F> {
        let mut q = *p;
        Self::field(&mut q, key).map(|v| *v)
    }

    fn set_param(p: &mut PsuTempParams<F>, key: &str, value: F) -> bool {
        match Self::field(p, key) {
            Some(v) => {
                *v = value;
                true
            }
            None => false,
        }
    }

    fn new(lane: &LaneParams<F>, p: &PsuTempParams<F>) -> Result<Self, ParamError> {
        PsuTempMonitor::new(*p, lane.predictor.t_m)
    }

    #[inline(always)]
    fn step(&self, state: &mut PsuTempState<F>, x: &MonInputs<F>) -> MonitorOutput<F> {
        PsuTempMonitor::step(self, state, x)
    }

    #[inline(always)]
    fn sample_is_valid(&self, x: &MonInputs<F>) -> bool {
        plausible(x.psu_temp_c)
    }

    #[inline(always)]
    fn u_th(&self) -> F {
        self.p.heat_c
    }

    #[inline(always)]
    fn lat(&self) -> u16 {
        self.count_th
    }

    #[inline(always)]
    fn flag(state: &PsuTempState<F>) -> bool {
        !state.isolated.is_none()
    }

    #[inline(always)]
    fn isolation(state: &PsuTempState<F>) -> Isolation {
        state.isolated
    }

    #[inline(always)]
    fn latch(&self, state: &mut PsuTempState<F>) {
        // Name what has started to count (a run of non-finite readings as
        // an open TS); with nothing counted, the TS.
        if state.cooling_count
            > state
                .step_count
                .max(state.open_count)
                .max(state.stuck_count)
        {
            state.isolated.cooling_loss = true;
        } else if state.open_count > 0 || state.bad_run > 0 {
            state.isolated.set_sensor(Sensor::Ts, SensorFault::Open);
        } else if state.stuck_count > 0 {
            state.isolated.set_sensor(Sensor::Ts, SensorFault::Stuck);
        } else {
            state.isolated.set_sensor(Sensor::Ts, SensorFault::Bias);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::persist::testing::Rng;

    const T_M: f64 = 0.004;

    fn monitor() -> PsuTempMonitor<f64> {
        PsuTempMonitor::new(PsuTempParams::default_params(), T_M).unwrap()
    }

    /// What the TS reads, given the true temperature.
    #[derive(Clone, Copy)]
    enum Ts {
        Ok,
        Bias(f64),
        Stuck,
        Open,
    }

    /// A plant PSU at 25 degC ambient heated by 1.6 A sinusoidal coil
    /// currents with losses `loss` times the model's; from sample
    /// `fault_at` its conductance is `cool` of nominal and its TS reads
    /// `ts`. Returns the state and the first flagged sample.
    fn run(
        n: u32,
        fault_at: u32,
        loss: f64,
        cool: f64,
        ts: Ts,
    ) -> (PsuTempState<f64>, Option<u32>) {
        let m = monitor();
        let mut s = PsuTempState::default();
        let mut rng = Rng(0x7e57);
        let mut t = 40.0; // a hot day
        let mut frozen = None;
        let mut first = None;
        for k in 0..n {
            let th = 0.03 * f64::from(k);
            let i =
                [0.0, 1.0, 2.0].map(|j: f64| 1.6 * (th - j * core::f64::consts::TAU / 3.0).sin());
            let i_read = i.map(|x| rng.sensor(x, 3e-3, 1e-4));
            let p = loss
                * (0.06 * i.iter().map(|x| x * x).sum::<f64>()
                    + 0.112 * i.iter().map(|x| x.abs()).sum::<f64>());
            let g = if k >= fault_at { cool } else { 1.0 } / 1.5;
            t += T_M / 200.0 * (p - (t - 40.0) * g);
            let read = rng.sensor(t + 0.3, 0.2, 0.1);
            let read = match (k >= fault_at, ts) {
                (false, _) | (true, Ts::Ok) => read,
                (true, Ts::Bias(b)) => read + b,
                (true, Ts::Stuck) => *frozen.get_or_insert(read),
                (true, Ts::Open) => 0.0,
            };
            let x = MonInputs {
                i_abc_a: i_read,
                psu_temp_c: read,
                ..MonInputs::ptm(0.0, 0.0, 28.0)
            };
            let o = m.step(&mut s, &x);
            if o.flag && first.is_none() {
                first = Some(k);
            }
        }
        (s, first)
    }

    fn ts(f: SensorFault) -> Isolation {
        let mut i = Isolation::NONE;
        i.set_sensor(Sensor::Ts, f);
        i
    }

    #[test]
    fn a_healthy_psu_with_noise_and_a_loss_model_30_percent_off_never_flags() {
        for loss in [0.7, 1.0, 1.3] {
            let (s, first) = run(400_000, u32::MAX, loss, 1.0, Ts::Ok);
            assert_eq!(first, None, "loss x{loss}: {s:?}");
        }
    }

    #[test]
    fn a_cooling_loss_is_isolated_once_the_psu_heats() {
        // Conductance to 0.1 from the start: the PSU heats 2 degC above
        // the model in about 20 minutes of full current (0.57 W).
        let (s, first) = run(400_000, 1_000, 1.0, 0.1, Ts::Ok);
        let want = Isolation {
            cooling_loss: true,
            ..Isolation::NONE
        };
        assert_eq!(s.isolated, want);
        let t = first.unwrap();
        assert!((250_000..350_000).contains(&t), "{t}");
    }

    #[test]
    fn ts_bias_stuck_and_open_are_isolated_as_such() {
        for (fault, want) in [
            (Ts::Bias(0.5), SensorFault::Bias),
            (Ts::Bias(-3.0), SensorFault::Bias),
            (Ts::Bias(20.0), SensorFault::Bias),
            (Ts::Stuck, SensorFault::Stuck),
            (Ts::Open, SensorFault::Open),
        ] {
            // Long after the fault too: no cooling loss from a failed TS.
            let (s, first) = run(20_000, 1_000, 1.0, 1.0, fault);
            assert_eq!(s.isolated, ts(want), "{want:?}");
            let t = first.unwrap();
            assert!((1_000..1_100).contains(&t), "{want:?} at {t}");
        }
    }

    #[test]
    fn bad_samples_hold_and_do_not_hide_a_stuck_ts() {
        let m = monitor();
        let mut s = PsuTempState::default();
        let mut rng = Rng(11);
        for k in 0..5_000 {
            let mut x = MonInputs {
                i_abc_a: [0.5, -0.2, -0.3],
                psu_temp_c: rng.sensor(25.0, 0.2, 0.1),
                ..MonInputs::ptm(0.0, 0.0, 28.0)
            };
            match k % 3 {
                0 => x.psu_temp_c = f64::NAN,
                1 => x.i_abc_a[1] = f64::NAN,
                _ => {}
            }
            let o = m.step(&mut s, &x);
            assert_eq!(o.u.is_nan(), k % 3 == 0);
        }
        assert!(s.isolated.is_none(), "{s:?}");
        assert!(s.power > 0.1);
        for k in 0..200 {
            let x = MonInputs {
                i_abc_a: [0.5, -0.2, -0.3],
                psu_temp_c: if k % 3 == 0 { f64::NAN } else { 25.1 },
                ..MonInputs::ptm(0.0, 0.0, 28.0)
            };
            m.step(&mut s, &x);
        }
        assert_eq!(s.isolated, ts(SensorFault::Stuck));
    }

    #[test]
    fn a_ts_lost_to_non_finite_readings_is_named_open_in_25_samples() {
        let m = monitor();
        // Lost after the ambient is known, and from the first sample.
        for (at, bad) in [
            (5_000, f64::NAN),
            (5_000, f64::NEG_INFINITY),
            (0, f64::INFINITY),
        ] {
            let mut s = PsuTempState::default();
            let mut rng = Rng(13);
            let mut first = None;
            for k in 0..10_000 {
                let x = MonInputs {
                    i_abc_a: [0.5, -0.2, -0.3],
                    psu_temp_c: if k >= at {
                        bad
                    } else {
                        rng.sensor(25.0, 0.2, 0.1)
                    },
                    ..MonInputs::ptm(0.0, 0.0, 28.0)
                };
                if m.step(&mut s, &x).flag && first.is_none() {
                    first = Some(k);
                }
            }
            assert_eq!(s.isolated, ts(SensorFault::Open), "{bad} at {at}");
            assert_eq!(first, Some(at + 24), "{bad} at {at}");
        }
        // The bad-run counter is leaky: 24 in a row then a good reading,
        // or 4 bad in every 5, is a lost TS; 1 bad in 3 is not.
        for (period, bad_of, named) in [(25, 24, true), (5, 4, true), (3, 1, false)] {
            let mut s = PsuTempState::default();
            let mut rng = Rng(14);
            for k in 0..20_000 {
                let x = MonInputs {
                    i_abc_a: [0.5, -0.2, -0.3],
                    psu_temp_c: if k % period < bad_of {
                        f64::NAN
                    } else {
                        rng.sensor(25.0, 0.2, 0.1)
                    },
                    ..MonInputs::ptm(0.0, 0.0, 28.0)
                };
                m.step(&mut s, &x);
            }
            let want = if named {
                ts(SensorFault::Open)
            } else {
                Isolation::NONE
            };
            assert_eq!(s.isolated, want, "{bad_of} of {period}: {s:?}");
        }
        let mut s = PsuTempState {
            bad_run: 1,
            ..PsuTempState::default()
        };
        m.latch(&mut s);
        assert_eq!(s.isolated, ts(SensorFault::Open));
    }

    /// A 5 mK/s rise of the TS over the model (no current: the model
    /// stays at the ambient) in f32, with `spike` hostile samples: the
    /// first flagged sample and what is isolated.
    fn rise(spike: bool) -> (PsuTempState<f32>, Option<u32>) {
        let m = PsuTempMonitor::<f32>::new(PsuTempParams::default_params(), 0.004).unwrap();
        let mut s = PsuTempState::default();
        let mut first = None;
        let mut rng = Rng(0x5eed);
        for k in 0..150_000_u32 {
            let t = 0.004 * f64::from(k);
            let mut x = MonInputs {
                i_abc_a: [0.0; 3],
                psu_temp_c: rng.sensor(25.0 + 5e-3 * (t - 1.0).max(0.0), 0.2, 0.1) as f32,
                ..MonInputs::ptm(0.0, 0.0, 28.0)
            };
            if spike {
                match k {
                    // Start-up: two TS readings that are no temperature.
                    3 | 4 => x.psu_temp_c = 3e38,
                    // Running: a current whose square overflows, currents
                    // beyond `I_MAX_A`, TS readings of either sign at the
                    // top of the range.
                    1_000 => x.i_abc_a = [2e19, 0.0, 0.0],
                    1_001 => x.i_abc_a = [1e4, -1e4, 1e4],
                    2_000 => x.psu_temp_c = 3e38,
                    2_001 => x.psu_temp_c = -3e38,
                    2_002 => x.psu_temp_c = f32::MAX,
                    _ => {}
                }
            }
            let o = m.step(&mut s, &x);
            assert!(
                s.model.is_finite()
                    && s.ambient.is_finite()
                    && s.fast.is_finite()
                    && s.slow.is_finite()
                    && s.power.is_finite(),
                "{k}: {s:?}"
            );
            if o.flag && first.is_none() {
                first = Some(k);
            }
        }
        (s, first)
    }

    #[test]
    fn hostile_finite_samples_never_poison_the_model() {
        let want = Isolation {
            cooling_loss: true,
            ..Isolation::NONE
        };
        let (control, at) = rise(false);
        assert_eq!(control.isolated, want, "{control:?}");
        let (spiked, at_spiked) = rise(true);
        assert_eq!(spiked.isolated, want, "{spiked:?}");
        assert!((spiked.ambient - 25.0).abs() < 0.1, "{spiked:?}");
        let (a, b) = (at.unwrap(), at_spiked.unwrap());
        assert!(a.abs_diff(b) < 2_000, "{a} {b}");
    }

    #[test]
    fn parameters_are_validated_by_name() {
        let p = PsuTempParams::<f64>::default_params();
        for (key, v) in [
            ("c_j_per_k", 0.0),
            ("r_k_per_w", f64::NAN),
            ("k_cond_ohm", -0.1),
            ("p0_w", f64::INFINITY),
            ("n_init", 0.5),
            ("tau_fast_s", 0.001),
            ("tau_slow_s", 0.2),
            ("step_c", 0.0),
            ("heat_c", 0.1),
            ("open_margin_c", -1.0),
            ("n_stuck", 1.0),
            ("count_th", 5000.0),
            ("count_th", 2.0),
        ] {
            let mut q = p;
            assert!(PsuTempMonitor::<f64>::set_param(&mut q, key, v));
            let e = PsuTempMonitor::new(q, T_M).unwrap_err();
            assert_eq!(e.field(), key, "{key}: {e:?}");
        }
        let e = PsuTempMonitor::new(p, f64::NAN).unwrap_err();
        assert_eq!(e.field(), "t_m");
        let lane = LaneParams::<f32>::table1();
        assert!(
            <PsuTempMonitor<f32> as Monitor<f32>>::new(&lane, &PsuTempParams::default_params())
                .is_ok()
        );
    }
}
