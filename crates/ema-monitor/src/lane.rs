//! The MON lane as a list of monitors, each driven the same way.
//!
//! A MON-lane monitor is a [`Monitor`]: immutable, validated parameters and
//! a plain-data state, one [`Monitor::step`] per sample on the lane's
//! [`MonInputs`], which returns a [`MonitorOutput`] (its signals, its
//! normalised residual `u`, its counter and its latched flag). A PTM is one
//! ([`crate::Ptm`]); the isolation monitors of the paper's list are others.
//!
//! A lane is a tuple of monitors ([`MonitorList`], implemented for tuples
//! of one to twelve), so flight software gets concrete, statically
//! dispatched code for exactly the monitors it flies, with no heap:
//! [`MonLane`] holds the list and its states. Everything the rest of the
//! toolkit shows of a monitor (its file columns, its configuration section,
//! its metrics, its summary fields and report rows) is generated from the
//! list's [`MonitorInfo`], so adding a monitor is writing its module plus
//! one registration: adding its type to the list ([`StandardLane`] for the
//! project's own MON lane).

use core::fmt::Debug;

use crate::float::Float;
use crate::mode::{Isolation, Mode};
use crate::params::{ParamError, PredictorParams, table1};

/// What the MON lane reads at one sample: the position demand (from the
/// flight-control computer), its own sensors, and what the CON lane sends
/// over the cross-lane data link. A monitor reads only the inputs it
/// declares ([`Monitor::INPUTS`]); a replay of a recorded log fills the
/// others with NaN.
///
/// The link's frames carry a frame counter of the link's own hardware
/// ([`MonInputs::link_seq`]), which counts while the link delivers, and the
/// CON lane's alive counter ([`MonInputs::con_alive`]), which its software
/// increments once per MON sample: a lost link stops the first (the
/// frame's data then holds its last value), a hung CON lane the second.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonInputs<F> {
    /// Deflection demand `theta_ad`, rad.
    pub theta_demand_rad: F,
    /// The MON lane's output-position feedback `theta_aML` (RVDT2), rad.
    pub theta_feedback_rad: F,
    /// Supply voltage `V_s` (SVS), V.
    pub supply_v: F,
    /// The MON lane's phase-line current sensors CS_a2, CS_b2, CS_c2, A.
    pub i_abc_a: [F; 3],
    /// The phase-voltage sensors VS_a, VS_b, VS_c, V.
    pub v_abc_v: [F; 3],
    /// The PSU temperature sensor TS, degC.
    pub psu_temp_c: F,
    /// The CON lane's per-coil current demands, received over the
    /// cross-lane link, A.
    pub i_demand_abc_a: [F; 3],
    /// The CON lane's per-coil voltage demands, received over the
    /// cross-lane link, V.
    pub v_demand_abc_v: [F; 3],
    /// RVDT2's two demodulated secondary voltages `[v_a, v_b]`, V: their
    /// sum is constant, their difference over their sum the position
    /// ([`MonInputs::theta_feedback_rad`]).
    pub rvdt2_v: [F; 2],
    /// The link's frame counter of the last frame received (a whole
    /// number, wrapping at 65536).
    pub link_seq: F,
    /// The CON lane's alive counter in the last frame (a whole number,
    /// wrapping at 65536).
    pub con_alive: F,
    /// The CON lane's current sensors CS_a1, CS_b1, CS_c1, over the link, A.
    pub i_con_abc_a: [F; 3],
    /// RVDT1's two secondary voltages, over the link, V.
    pub rvdt1_v: [F; 2],
    /// The resolver's sine and cosine outputs `[sin, cos]` (unit
    /// amplitude), over the link.
    pub resolver_sc: [F; 2],
}

impl<F: Float> MonInputs<F> {
    /// The three inputs of the PTMs, every other input NaN.
    #[must_use]
    pub fn ptm(theta_demand_rad: F, theta_feedback_rad: F, supply_v: F) -> Self {
        Self {
            theta_demand_rad,
            theta_feedback_rad,
            supply_v,
            i_abc_a: [F::NAN; 3],
            v_abc_v: [F::NAN; 3],
            psu_temp_c: F::NAN,
            i_demand_abc_a: [F::NAN; 3],
            v_demand_abc_v: [F::NAN; 3],
            rvdt2_v: [F::NAN; 2],
            link_seq: F::NAN,
            con_alive: F::NAN,
            i_con_abc_a: [F::NAN; 3],
            rvdt1_v: [F::NAN; 2],
            resolver_sc: [F::NAN; 2],
        }
    }
}

/// One input of the MON lane, by the name of its column in a monitor log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Input {
    /// [`MonInputs::theta_demand_rad`].
    Demand,
    /// [`MonInputs::theta_feedback_rad`].
    Feedback,
    /// [`MonInputs::supply_v`].
    Supply,
    /// [`MonInputs::i_abc_a`], phase a (CS_a2).
    CurrentA,
    /// Phase b (CS_b2).
    CurrentB,
    /// Phase c (CS_c2).
    CurrentC,
    /// [`MonInputs::v_abc_v`], phase a (VS_a).
    VoltageA,
    /// Phase b (VS_b).
    VoltageB,
    /// Phase c (VS_c).
    VoltageC,
    /// [`MonInputs::i_demand_abc_a`], phase a.
    CurrentDemandA,
    /// Phase b.
    CurrentDemandB,
    /// Phase c.
    CurrentDemandC,
    /// [`MonInputs::v_demand_abc_v`], phase a.
    VoltageDemandA,
    /// Phase b.
    VoltageDemandB,
    /// Phase c.
    VoltageDemandC,
    /// [`MonInputs::rvdt2_v`], secondary a.
    Rvdt2A,
    /// Secondary b.
    Rvdt2B,
    /// [`MonInputs::link_seq`].
    LinkSeq,
    /// [`MonInputs::con_alive`].
    ConAlive,
    /// [`MonInputs::i_con_abc_a`], phase a (CS_a1).
    ConCurrentA,
    /// Phase b (CS_b1).
    ConCurrentB,
    /// Phase c (CS_c1).
    ConCurrentC,
    /// [`MonInputs::rvdt1_v`], secondary a.
    Rvdt1A,
    /// Secondary b.
    Rvdt1B,
    /// [`MonInputs::resolver_sc`], the sine.
    ResolverSin,
    /// The cosine.
    ResolverCos,
    /// [`MonInputs::psu_temp_c`].
    PsuTemp,
}

impl Input {
    /// Every input, in the order of a log's columns.
    pub const ALL: [Input; 27] = [
        Input::Demand,
        Input::Feedback,
        Input::Supply,
        Input::CurrentA,
        Input::CurrentB,
        Input::CurrentC,
        Input::VoltageA,
        Input::VoltageB,
        Input::VoltageC,
        Input::CurrentDemandA,
        Input::CurrentDemandB,
        Input::CurrentDemandC,
        Input::VoltageDemandA,
        Input::VoltageDemandB,
        Input::VoltageDemandC,
        Input::Rvdt2A,
        Input::Rvdt2B,
        Input::LinkSeq,
        Input::ConAlive,
        Input::ConCurrentA,
        Input::ConCurrentB,
        Input::ConCurrentC,
        Input::Rvdt1A,
        Input::Rvdt1B,
        Input::ResolverSin,
        Input::ResolverCos,
        Input::PsuTemp,
    ];

    /// Its column in a monitor log (`theta_demand_rad`): the sensors'
    /// columns are those `ema simulate` writes.
    #[must_use]
    pub const fn column(self) -> &'static str {
        match self {
            Input::Demand => "theta_demand_rad",
            Input::Feedback => "theta_feedback_rad",
            Input::Supply => "supply_voltage_v",
            Input::CurrentA => "cs_a2_a",
            Input::CurrentB => "cs_b2_a",
            Input::CurrentC => "cs_c2_a",
            Input::VoltageA => "vs_a_v",
            Input::VoltageB => "vs_b_v",
            Input::VoltageC => "vs_c_v",
            Input::CurrentDemandA => "i_a_demand_a",
            Input::CurrentDemandB => "i_b_demand_a",
            Input::CurrentDemandC => "i_c_demand_a",
            Input::VoltageDemandA => "v_a_demand_v",
            Input::VoltageDemandB => "v_b_demand_v",
            Input::VoltageDemandC => "v_c_demand_v",
            Input::Rvdt2A => "rvdt2_va_v",
            Input::Rvdt2B => "rvdt2_vb_v",
            Input::LinkSeq => "link_seq",
            Input::ConAlive => "link_con_alive",
            Input::ConCurrentA => "link_cs_a1_a",
            Input::ConCurrentB => "link_cs_b1_a",
            Input::ConCurrentC => "link_cs_c1_a",
            Input::Rvdt1A => "link_rvdt1_va_v",
            Input::Rvdt1B => "link_rvdt1_vb_v",
            Input::ResolverSin => "link_resolver_sin",
            Input::ResolverCos => "link_resolver_cos",
            Input::PsuTemp => "ts_c",
        }
    }

    /// Sets this input of `inputs` to `value`.
    pub fn set<F>(self, inputs: &mut MonInputs<F>, value: F) {
        let x = inputs;
        let slot = match self {
            Input::Demand => &mut x.theta_demand_rad,
            Input::Feedback => &mut x.theta_feedback_rad,
            Input::Supply => &mut x.supply_v,
            Input::CurrentA => &mut x.i_abc_a[0],
            Input::CurrentB => &mut x.i_abc_a[1],
            Input::CurrentC => &mut x.i_abc_a[2],
            Input::VoltageA => &mut x.v_abc_v[0],
            Input::VoltageB => &mut x.v_abc_v[1],
            Input::VoltageC => &mut x.v_abc_v[2],
            Input::CurrentDemandA => &mut x.i_demand_abc_a[0],
            Input::CurrentDemandB => &mut x.i_demand_abc_a[1],
            Input::CurrentDemandC => &mut x.i_demand_abc_a[2],
            Input::VoltageDemandA => &mut x.v_demand_abc_v[0],
            Input::VoltageDemandB => &mut x.v_demand_abc_v[1],
            Input::VoltageDemandC => &mut x.v_demand_abc_v[2],
            Input::Rvdt2A => &mut x.rvdt2_v[0],
            Input::Rvdt2B => &mut x.rvdt2_v[1],
            Input::LinkSeq => &mut x.link_seq,
            Input::ConAlive => &mut x.con_alive,
            Input::ConCurrentA => &mut x.i_con_abc_a[0],
            Input::ConCurrentB => &mut x.i_con_abc_a[1],
            Input::ConCurrentC => &mut x.i_con_abc_a[2],
            Input::Rvdt1A => &mut x.rvdt1_v[0],
            Input::Rvdt1B => &mut x.rvdt1_v[1],
            Input::ResolverSin => &mut x.resolver_sc[0],
            Input::ResolverCos => &mut x.resolver_sc[1],
            Input::PsuTemp => &mut x.psu_temp_c,
        };
        *slot = value;
    }
}

/// What a monitor's flag means to the lane's mode logic ([`crate::mode`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// A detector (a PTM): its flag engages the fail-safe mode.
    Detector,
    /// An isolator: it names the fault ([`Monitor::isolation`]); the mode
    /// follows from what is lost.
    Isolator,
}

/// A named signal a monitor reports besides its residual, counter and flag
/// (a PTM's predicted position): its column suffix and what it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Signal {
    /// The column suffix, unit included (`theta_rad`): the column is
    /// `<monitor>_<suffix>`.
    pub suffix: &'static str,
    /// What it is, with its unit.
    pub doc: &'static str,
}

/// A parameter of a monitor's own, set in `[monitor.<name>]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParamInfo {
    /// The key (`u_th`).
    pub key: &'static str,
    /// Its unit (`-` for a pure number).
    pub unit: &'static str,
    /// What it is.
    pub doc: &'static str,
}

/// The most signals a monitor reports besides `u`, `count` and `flag`.
pub const MAX_SIGNALS: usize = 4;

/// What a monitor reports for one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonitorOutput<F> {
    /// Its signals, in the order of [`Monitor::SIGNALS`] (the rest zero).
    pub signals: [F; MAX_SIGNALS],
    /// The normalised residual it compares with its threshold `u_th`: NaN
    /// for a bad sample, which counts as an exceedance.
    pub u: F,
    /// The persistence counter, in `[0, lat]`.
    pub count: u16,
    /// The latched fault flag.
    pub flag: bool,
}

impl<F: Float> Default for MonitorOutput<F> {
    fn default() -> Self {
        Self {
            signals: [F::ZERO; MAX_SIGNALS],
            u: F::ZERO,
            count: 0,
            flag: false,
        }
    }
}

/// The parameters every monitor of the lane may use: the actuator's
/// performance limits and dynamics as the MON lane knows them (Table 1),
/// the sample time and the counter threshold (`[monitor]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaneParams<F> {
    /// The predictors' parameters, the sample time `t_m` and the supply
    /// floor.
    pub predictor: PredictorParams<F>,
    /// The counter threshold `lat_PTM` (Table 1: 40).
    pub lat: u16,
}

impl<F: Float> LaneParams<F> {
    /// Table 1.
    #[must_use]
    pub fn table1() -> Self {
        Self {
            predictor: PredictorParams::table1(),
            lat: table1::LAT,
        }
    }

    /// The keys of `[monitor]`, in the order of Table 1: every field of
    /// [`PredictorParams`] (the reading of eq. (11) after the two
    /// parameters it reads), and `lat`. [`LaneParams::get`],
    /// [`LaneParams::set`] and [`LaneParams::text`] read and write them by
    /// name, so the configuration file, `summary.json` and Table 1 need no
    /// list of their own.
    pub const KEYS: [&'static str; 10] = [
        "theta_sat",
        "k_v_omega",
        "omega_a_sat",
        Self::READING_KEY,
        "alpha_sat",
        "p_a",
        "p_v",
        "t_m",
        Self::INTEGER_KEY,
        "supply_min_v",
    ];

    /// The key that holds an integer: `lat` (the others are real numbers,
    /// but for [`LaneParams::READING_KEY`]).
    pub const INTEGER_KEY: &'static str = "lat";

    /// The key that holds a name: `speed_limit_reading`, the reading of
    /// eq. (11) ([`crate::SpeedLimitReading::as_str`]: `per_volt` or
    /// `capped`).
    pub const READING_KEY: &'static str = "speed_limit_reading";

    /// The field of a real-valued key.
    fn field_mut(&mut self, key: &str) -> Option<&mut F> {
        let p = &mut self.predictor;
        Some(match key {
            "theta_sat" => &mut p.theta_sat,
            "k_v_omega" => &mut p.k_v_omega,
            "omega_a_sat" => &mut p.omega_a_sat,
            "alpha_sat" => &mut p.alpha_sat,
            "p_a" => &mut p.p_a,
            "p_v" => &mut p.p_v,
            "t_m" => &mut p.t_m,
            "supply_min_v" => &mut p.supply_min_v,
            _ => return None,
        })
    }

    /// The value of the key `key` of [`LaneParams::KEYS`] (`lat` as a
    /// number); `None` for the reading ([`LaneParams::text`]) and for
    /// another key.
    #[must_use]
    pub fn get(&self, key: &str) -> Option<F> {
        if key == Self::INTEGER_KEY {
            return Some(F::from_f64(f64::from(self.lat)));
        }
        let mut copy = *self;
        copy.field_mut(key).map(|v| *v)
    }

    /// The value of the key that holds a name,
    /// [`LaneParams::READING_KEY`] (`per_volt`); `None` for another key.
    #[must_use]
    pub fn text(&self, key: &str) -> Option<&'static str> {
        (key == Self::READING_KEY).then(|| self.predictor.speed_limit_reading.as_str())
    }

    /// Sets the real-valued key `key` of [`LaneParams::KEYS`] to `value`;
    /// `false` (and nothing set) for `lat` and the reading (an integer and
    /// a name: set [`LaneParams::lat`] and
    /// [`PredictorParams::speed_limit_reading`]) and for another key. Not
    /// validated: the monitors' builders do that.
    pub fn set(&mut self, key: &str, value: F) -> bool {
        match self.field_mut(key) {
            Some(v) => {
                *v = value;
                true
            }
            None => false,
        }
    }
}

/// A MON-lane monitor: validated, immutable parameters, a plain-data state,
/// one step per sample.
///
/// Its step never fails, never panics, never allocates and runs in bounded
/// time, and a bad sample (an input that is not finite, or out of its
/// physical range) can never hide a fault: for a PTM ([`Role::Detector`])
/// it counts as an exceedance; an isolator holds what it cannot judge of
/// it (the evidence counted stays, none is taken from the bad input) and
/// names a signal it owns lost after a bounded run of bad samples.
pub trait Monitor<F: Float>: Copy + Debug {
    /// Its state: plain data, `Default` is the state after a reset.
    type State: Copy + Default + Debug;
    /// Its own parameters, `[monitor.<NAME>]` ([`Monitor::PARAMS`]).
    type Params: Copy + Debug + PartialEq;

    /// Lower-case name: the prefix of its file columns, its configuration
    /// section `[monitor.<NAME>]` and its summary keys (`olm`).
    const NAME: &'static str;
    /// Its name as the paper writes it (`OLM`).
    const LABEL: &'static str;
    /// The signals it reports besides `u`, `count` and `flag`.
    const SIGNALS: &'static [Signal];
    /// The inputs it reads.
    const INPUTS: &'static [Input];
    /// Its own parameters' keys.
    const PARAMS: &'static [ParamInfo];
    /// The keys of [`LaneParams`] it uses.
    const LANE_KEYS: &'static [&'static str];

    /// Its own parameters' defaults.
    fn default_params() -> Self::Params;
    /// The value of its own parameter `key` in `params`.
    fn param(params: &Self::Params, key: &str) -> Option<F>;
    /// Sets its own parameter `key`; `false` if it has no such key.
    fn set_param(params: &mut Self::Params, key: &str, value: F) -> bool;
    /// Builds it, validating every parameter it uses; the error names the
    /// parameter.
    fn new(lane: &LaneParams<F>, params: &Self::Params) -> Result<Self, ParamError>;

    /// One sample.
    fn step(&self, state: &mut Self::State, inputs: &MonInputs<F>) -> MonitorOutput<F>;
    /// Whether [`Monitor::step`] takes this sample as valid (a bad one
    /// counts as an exceedance for a PTM, and is held by an isolator).
    fn sample_is_valid(&self, inputs: &MonInputs<F>) -> bool;
    /// Its threshold on `u`.
    fn u_th(&self) -> F;
    /// Its counter threshold.
    fn lat(&self) -> u16;
    /// Its latched flag in `state`.
    fn flag(state: &Self::State) -> bool;
    /// Raises and latches its flag (a detected fault restored after a
    /// restart).
    fn latch(&self, state: &mut Self::State);
    /// What its flag means to the mode logic (default: a detector, as a PTM).
    const ROLE: Role = Role::Detector;
    /// What it has isolated in `state` (default: nothing; an isolator
    /// names its faults).
    fn isolation(_state: &Self::State) -> Isolation {
        Isolation::NONE
    }
    /// Clears its state: the only way the flag falls.
    fn reset(&self, state: &mut Self::State) {
        *state = Self::State::default();
    }
}

/// What the toolkit shows of one monitor of a lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonitorInfo<F> {
    /// [`Monitor::NAME`].
    pub name: &'static str,
    /// [`Monitor::LABEL`].
    pub label: &'static str,
    /// [`Monitor::SIGNALS`].
    pub signals: &'static [Signal],
    /// [`Monitor::INPUTS`].
    pub inputs: &'static [Input],
    /// [`Monitor::PARAMS`].
    pub params: &'static [ParamInfo],
    /// [`Monitor::LANE_KEYS`].
    pub lane_keys: &'static [&'static str],
    /// Its threshold on `u`.
    pub u_th: F,
    /// Its counter threshold.
    pub lat: u16,
    /// What its flag means to the mode logic.
    pub role: Role,
}

impl<F: Float> MonitorInfo<F> {
    /// The description of the monitor `m`.
    #[must_use]
    pub fn of<M: Monitor<F>>(m: &M) -> Self {
        Self {
            name: M::NAME,
            label: M::LABEL,
            signals: M::SIGNALS,
            inputs: M::INPUTS,
            params: M::PARAMS,
            lane_keys: M::LANE_KEYS,
            u_th: m.u_th(),
            lat: m.lat(),
            role: M::ROLE,
        }
    }
}

/// A monitor refused when a lane is built: which monitor, and why.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LaneError {
    /// The monitor's [`Monitor::NAME`].
    pub monitor: &'static str,
    /// Whether the parameter at fault is one of its own
    /// ([`Monitor::PARAMS`]) rather than one of the lane's.
    pub own: bool,
    /// Why.
    pub error: ParamError,
}

impl core::fmt::Display for LaneError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}: {}", self.monitor, self.error)
    }
}

impl core::error::Error for LaneError {}

/// A list of monitors: a tuple of one to twelve [`Monitor`]s.
pub trait MonitorList<F: Float>: Copy + Debug {
    /// The states, one per monitor.
    type States: Copy + Default + Debug;
    /// The outputs of one sample, one per monitor (`[MonitorOutput<F>; N]`).
    type Outputs: Copy + Default + Debug + AsRef<[MonitorOutput<F>]>;
    /// The own parameters, one per monitor.
    type Params: Copy + Debug + PartialEq;
    /// The number of monitors.
    const LEN: usize;

    /// The defaults of every monitor's own parameters.
    fn default_params() -> Self::Params;
    /// Every monitor built from the lane's parameters and its own; the
    /// error names the monitor and the parameter.
    fn new(lane: &LaneParams<F>, params: &Self::Params) -> Result<Self, LaneError>;
    /// The value of the own parameter `key` of the monitor `monitor`.
    fn param(params: &Self::Params, monitor: &str, key: &str) -> Option<F>;
    /// Sets the own parameter `key` of the monitor `monitor`; `false` if
    /// the list has no such monitor, or it no such key.
    fn set_param(params: &mut Self::Params, monitor: &str, key: &str, value: F) -> bool;
    /// The description of the monitor at `index`.
    fn info(&self, index: usize) -> Option<MonitorInfo<F>>;
    /// The name of the monitor at `index` ([`Monitor::NAME`]).
    fn name(index: usize) -> Option<&'static str>;
    /// The own parameters of the monitor at `index` ([`Monitor::PARAMS`]).
    fn own_params(index: usize) -> Option<&'static [ParamInfo]>;
    /// One sample of every monitor, in order.
    fn step(&self, states: &mut Self::States, inputs: &MonInputs<F>) -> Self::Outputs;
    /// Whether every monitor takes the sample as valid.
    fn sample_is_valid(&self, inputs: &MonInputs<F>) -> bool;
    /// Whether any monitor's flag is raised.
    fn any_flag(states: &Self::States) -> bool;
    /// True when a detector's flag is raised (a PTM: it engages the
    /// fail-safe mode).
    fn detected(states: &Self::States) -> bool;
    /// What the isolators have isolated, together.
    fn isolation(states: &Self::States) -> Isolation;
    /// Raises and latches every detector's flag ([`MonLane::latch`]).
    fn latch(&self, states: &mut Self::States);
    /// Clears every monitor's state through its own [`Monitor::reset`].
    fn reset(&self, states: &mut Self::States);
}

macro_rules! monitor_list {
    ($n:literal; $($i:tt $m:ident),+) => {
        impl<F: Float, $($m: Monitor<F>),+> MonitorList<F> for ($($m,)+) {
            type States = ($($m::State,)+);
            type Outputs = [MonitorOutput<F>; $n];
            type Params = ($($m::Params,)+);
            const LEN: usize = $n;

            fn default_params() -> Self::Params {
                ($($m::default_params(),)+)
            }

            fn new(lane: &LaneParams<F>, params: &Self::Params) -> Result<Self, LaneError> {
                Ok(($(
                    $m::new(lane, &params.$i).map_err(|error| LaneError {
                        monitor: $m::NAME,
                        own: $m::PARAMS.iter().any(|p| p.key == error.field()),
                        error,
                    })?,
                )+))
            }

            fn param(params: &Self::Params, monitor: &str, key: &str) -> Option<F> {
                $( if monitor == $m::NAME { return $m::param(&params.$i, key); } )+
                None
            }

            fn set_param(params: &mut Self::Params, monitor: &str, key: &str, value: F) -> bool {
                $( if monitor == $m::NAME { return $m::set_param(&mut params.$i, key, value); } )+
                false
            }

            fn info(&self, index: usize) -> Option<MonitorInfo<F>> {
                match index {
                    $( $i => Some(MonitorInfo::of(&self.$i)), )+
                    _ => None,
                }
            }

            fn name(index: usize) -> Option<&'static str> {
                match index {
                    $( $i => Some($m::NAME), )+
                    _ => None,
                }
            }

            fn own_params(index: usize) -> Option<&'static [ParamInfo]> {
                match index {
                    $( $i => Some($m::PARAMS), )+
                    _ => None,
                }
            }

            #[inline(always)]
            fn step(&self, states: &mut Self::States, inputs: &MonInputs<F>) -> Self::Outputs {
                [$( self.$i.step(&mut states.$i, inputs), )+]
            }

            #[inline(always)]
            fn sample_is_valid(&self, inputs: &MonInputs<F>) -> bool {
                true $( & self.$i.sample_is_valid(inputs) )+
            }

            fn any_flag(states: &Self::States) -> bool {
                false $( | $m::flag(&states.$i) )+
            }

            #[inline(always)]
            fn detected(states: &Self::States) -> bool {
                false $( | (matches!($m::ROLE, Role::Detector) & $m::flag(&states.$i)) )+
            }

            #[inline(always)]
            fn isolation(states: &Self::States) -> Isolation {
                Isolation::NONE $( .union(&$m::isolation(&states.$i)) )+
            }

            fn latch(&self, states: &mut Self::States) {
                $(
                    if matches!($m::ROLE, Role::Detector) {
                        self.$i.latch(&mut states.$i);
                    }
                )+
            }

            fn reset(&self, states: &mut Self::States) {
                $( self.$i.reset(&mut states.$i); )+
            }
        }
    };
}

monitor_list!(1; 0 A);
monitor_list!(2; 0 A, 1 B);
monitor_list!(3; 0 A, 1 B, 2 C);
monitor_list!(4; 0 A, 1 B, 2 C, 3 D);
monitor_list!(5; 0 A, 1 B, 2 C, 3 D, 4 E);
monitor_list!(6; 0 A, 1 B, 2 C, 3 D, 4 E, 5 G);
monitor_list!(7; 0 A, 1 B, 2 C, 3 D, 4 E, 5 G, 6 H);
monitor_list!(8; 0 A, 1 B, 2 C, 3 D, 4 E, 5 G, 6 H, 7 I);
monitor_list!(9; 0 A, 1 B, 2 C, 3 D, 4 E, 5 G, 6 H, 7 I, 8 J);
monitor_list!(10; 0 A, 1 B, 2 C, 3 D, 4 E, 5 G, 6 H, 7 I, 8 J, 9 K);
monitor_list!(11; 0 A, 1 B, 2 C, 3 D, 4 E, 5 G, 6 H, 7 I, 8 J, 9 K, 10 M);
monitor_list!(12; 0 A, 1 B, 2 C, 3 D, 4 E, 5 G, 6 H, 7 I, 8 J, 9 K, 10 M, 11 N);

/// A lane of monitors and their states, as the MON lane runs it.
#[derive(Debug, Clone, Copy)]
pub struct MonLane<F: Float, L: MonitorList<F>> {
    monitors: L,
    states: L::States,
    mode: Mode,
    isolation: Isolation,
}

impl<F: Float, L: MonitorList<F>> MonLane<F, L> {
    /// The lane of `monitors`, each at its initial state.
    #[must_use]
    pub fn new(monitors: L) -> Self {
        Self {
            monitors,
            states: L::States::default(),
            mode: Mode::Normal,
            isolation: Isolation::NONE,
        }
    }

    /// The monitors.
    #[must_use]
    pub fn monitors(&self) -> &L {
        &self.monitors
    }

    /// The states, one per monitor.
    #[must_use]
    pub fn states(&self) -> &L::States {
        &self.states
    }

    /// One sample of every monitor, then of the isolation (latched: what
    /// the isolators name joins what the lane has isolated, and a
    /// sensor's first isolation stands, whichever monitor names it later)
    /// and of the mode logic ([`Mode::next`]).
    #[inline(always)]
    pub fn step(&mut self, inputs: &MonInputs<F>) -> L::Outputs {
        let out = self.monitors.step(&mut self.states, inputs);
        self.isolation = self.isolation.union(&L::isolation(&self.states));
        self.mode = self.mode.next(L::detected(&self.states), &self.isolation);
        out
    }

    /// The mode after the last sample.
    #[must_use]
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// What the lane has isolated (latched, [`MonLane::step`]).
    #[must_use]
    pub fn isolation(&self) -> Isolation {
        self.isolation
    }

    /// Whether any monitor's flag is raised (latched).
    #[must_use]
    pub fn fault(&self) -> bool {
        L::any_flag(&self.states)
    }

    /// Raises and latches the detectors' (PTMs') flags: a detected fault
    /// restored from non-volatile memory after a restart
    /// ([`crate::Ptm::latch`]); the mode becomes fail-safe. The isolators
    /// are left as they are: what they had named is restored by
    /// [`MonLane::restore_isolation`].
    pub fn latch(&mut self) {
        self.monitors.latch(&mut self.states);
        self.mode = self.mode.next(L::detected(&self.states), &self.isolation);
    }

    /// Restores what the lane had isolated before a restart (from
    /// non-volatile memory, as [`MonLane::isolation`] gave it): it joins
    /// what is isolated now, and the mode follows.
    pub fn restore_isolation(&mut self, isolation: &Isolation) {
        self.isolation = self.isolation.union(isolation);
        self.mode = self.mode.next(L::detected(&self.states), &self.isolation);
    }

    /// Clears every monitor, each through its own [`Monitor::reset`] (with
    /// the actuator at rest: see [`crate::Ptm::step`]), and the lane's
    /// isolation.
    pub fn reset(&mut self) {
        self.monitors.reset(&mut self.states);
        self.mode = Mode::Normal;
        self.isolation = Isolation::NONE;
    }

    /// The states, to change them (a warm restart:
    /// [`crate::Ptm::start_moving`]).
    pub fn states_mut(&mut self) -> &mut L::States {
        &mut self.states
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Fdl, Olm, OlmPtm, Ptm, PtmState, Sensor, SensorFault, StandardLane};

    #[test]
    fn the_standard_lane_is_the_paper_s_two_monitors_and_the_isolators() {
        let lane = StandardLane::<f64>::new(
            &LaneParams::table1(),
            &StandardLane::<f64>::default_params(),
        )
        .unwrap();
        assert_eq!(lane.0, OlmPtm::<f64>::table1());
        assert_eq!(lane.1, crate::IlmPtm::<f64>::table1());
        assert_eq!(StandardLane::<f64>::LEN, 11);
        assert_eq!(
            core::array::from_fn::<_, 12, _>(StandardLane::<f64>::name),
            [
                Some("olm"),
                Some("ilm"),
                Some("coil"),
                Some("xcurrent"),
                Some("transducer"),
                Some("xposition"),
                Some("supply"),
                Some("psutemp"),
                Some("watchdog"),
                Some("vdemand"),
                Some("jam"),
                None
            ]
        );
        let olm = lane.info(0).unwrap();
        assert_eq!(
            (olm.name, olm.label, olm.u_th, olm.lat),
            ("olm", "OLM", 0.004, 40)
        );
        assert_eq!(olm.signals[0].suffix, "theta_rad");
        assert_eq!(lane.info(1).unwrap().u_th, 0.002);
        assert_eq!(lane.info(1).unwrap().role, Role::Detector);
        for k in 2..11 {
            assert_eq!(lane.info(k).unwrap().role, Role::Isolator, "{k}");
        }
        assert!(lane.info(11).is_none());
    }

    #[test]
    fn the_lane_s_mode_follows_its_detectors_and_isolators() {
        let lane = StandardLane::<f64>::new(
            &LaneParams::table1(),
            &StandardLane::<f64>::default_params(),
        )
        .unwrap();
        let mut l = MonLane::new(lane);
        // Every input the lane reads, finite: at rest with no current
        // demand, the link's frames arriving, the transducers at their
        // centre, the TS and the SVS noisy (a sensor that never changes is
        // stuck).
        let mut x = MonInputs::ptm(0.0, 0.0, 28.0);
        x.i_abc_a = [0.0; 3];
        x.i_con_abc_a = [0.0; 3];
        x.v_abc_v = [0.0; 3];
        x.i_demand_abc_a = [0.0; 3];
        x.v_demand_abc_v = [0.0; 3];
        x.rvdt1_v = [3.0; 2];
        x.rvdt2_v = [3.0; 2];
        x.resolver_sc = [0.0, 1.0];
        let mut j = 0_u16;
        let mut step = |l: &mut MonLane<f64, StandardLane<f64>>, x: &mut MonInputs<f64>| {
            j += 1;
            x.link_seq = f64::from(j);
            x.con_alive = f64::from(j);
            x.psu_temp_c = 25.0 + 0.1 * f64::from(j % 3);
            x.supply_v = 28.0 + 0.01 * f64::from(j % 3);
            l.step(x);
        };
        for _ in 0..100 {
            step(&mut l, &mut x);
        }
        assert_eq!(l.mode(), Mode::Normal, "{:?}", l.isolation());
        assert!(l.isolation().is_none());
        // Coil b demanded 1 A at 10 V and carrying nothing, its terminals
        // at the bridge's voltage, while coil a carries its 0.5 A: open,
        // fail-operative.
        x.i_demand_abc_a = [0.5, 1.0, -0.5];
        x.v_demand_abc_v = [5.0, 10.0, -5.0];
        x.v_abc_v = [5.0, 10.0, -5.0];
        x.i_abc_a = [0.5, 0.0, -0.5];
        x.i_con_abc_a = x.i_abc_a;
        for _ in 0..10 {
            step(&mut l, &mut x);
        }
        assert_eq!(l.mode(), Mode::FailOperative);
        let mut want = Isolation::NONE;
        want.set_open_coil(1);
        assert_eq!(l.isolation(), want);
        // Then the feedback leaves the demand: the PTMs engage fail-safe.
        x.theta_feedback_rad = 0.1;
        for _ in 0..40 {
            step(&mut l, &mut x);
        }
        assert_eq!(l.mode(), Mode::FailSafe);
        l.reset();
        assert_eq!(l.mode(), Mode::Normal);
        assert!(l.isolation().is_none());
        // The lane on the PTMs' inputs alone (every other input NaN): a
        // monitor never lets a non-finite sample hide a fault, so the lane
        // names what it cannot read, as lost (here within 25 samples).
        let x = MonInputs::ptm(0.0, 0.0, 28.0);
        for _ in 0..25 {
            l.step(&x);
        }
        let i = l.isolation();
        assert!(i.link_loss);
        for s in [
            Sensor::CsA2,
            Sensor::CsB2,
            Sensor::CsC2,
            Sensor::Rvdt2,
            Sensor::Ts,
        ] {
            assert_eq!(i.sensor_fault(s), Some(SensorFault::Open), "{}", s.name());
        }
        for s in [Sensor::CsA1, Sensor::Rvdt1, Sensor::Resolver] {
            assert_eq!(
                i.sensor_fault(s),
                None,
                "{}: the link's frames are stale",
                s.name()
            );
        }
        // A restart: the lane cleared, the PTMs' flag and the isolation
        // restored from what the lane gave before it; latching invents
        // no isolation.
        l.reset();
        l.latch();
        assert_eq!(l.mode(), Mode::FailSafe);
        assert!(l.isolation().is_none(), "{:?}", l.isolation());
        l.reset();
        l.restore_isolation(&i);
        assert_eq!(l.isolation(), i);
        assert_eq!(l.mode(), Mode::FailSafe, "RVDT2 and the link lost");
        l.reset();
        l.restore_isolation(&want);
        assert_eq!(l.mode(), Mode::FailOperative);
        assert_eq!(l.isolation(), want);
    }

    /// The lane latches what was isolated: a sensor's first isolation
    /// stands, whichever monitor names it later or in another way.
    #[test]
    fn the_lane_keeps_a_sensor_s_first_isolation() {
        let mut a = Isolation::NONE;
        a.set_sensor(Sensor::Rvdt2, SensorFault::Stuck);
        let mut b = Isolation::NONE;
        b.set_sensor(Sensor::Rvdt2, SensorFault::Open);
        let lane = StandardLane::<f64>::new(
            &LaneParams::table1(),
            &StandardLane::<f64>::default_params(),
        )
        .unwrap();
        let mut l = MonLane::new(lane);
        l.restore_isolation(&a);
        l.restore_isolation(&b);
        assert_eq!(
            l.isolation().sensor_fault(Sensor::Rvdt2),
            Some(SensorFault::Stuck)
        );
        let x = MonInputs::ptm(0.0, 0.0, 28.0);
        for _ in 0..30 {
            l.step(&x);
        }
        // The transducer monitor names RVDT2 open now; the lane keeps it
        // stuck.
        assert_eq!(
            l.isolation().sensor_fault(Sensor::Rvdt2),
            Some(SensorFault::Stuck)
        );
    }

    #[test]
    fn the_lane_s_keys_by_name() {
        let mut lane = LaneParams::<f64>::table1();
        let reading = LaneParams::<f64>::READING_KEY;
        for key in LaneParams::<f64>::KEYS {
            assert_eq!(lane.get(key).is_some(), key != reading, "{key}");
            assert_eq!(lane.text(key).is_some(), key == reading, "{key}");
            assert_eq!(lane.set(key, 1.5), key != "lat" && key != reading, "{key}");
        }
        assert_eq!(lane.text(reading), Some("capped"));
        lane.predictor.speed_limit_reading = crate::SpeedLimitReading::PerVolt;
        assert_eq!(lane.text(reading), Some("per_volt"));
        assert_eq!(lane.get("k_v_omega"), Some(1.5));
        assert_eq!(lane.get("omega_a_sat"), Some(1.5));
        assert_eq!(lane.get("p_v"), Some(1.5));
        assert_eq!(lane.predictor.t_m, 1.5);
        assert_eq!(lane.get("lat"), Some(40.0));
        assert_eq!(lane.get("u_th"), None);
        assert!(!lane.set("u_th", 1.0));
    }

    #[test]
    fn own_parameters_by_name_and_errors_by_monitor() {
        let mut p = StandardLane::<f64>::default_params();
        assert!(StandardLane::<f64>::set_param(&mut p, "ilm", "u_th", 0.003));
        assert!(!StandardLane::<f64>::set_param(&mut p, "ilm", "lat", 3.0));
        assert!(!StandardLane::<f64>::set_param(&mut p, "xlm", "u_th", 3.0));
        assert_eq!(StandardLane::<f64>::param(&p, "ilm", "u_th"), Some(0.003));
        assert_eq!(StandardLane::<f64>::param(&p, "olm", "u_th"), Some(0.004));
        let lane = StandardLane::<f64>::new(&LaneParams::table1(), &p).unwrap();
        assert_eq!(lane.1.fdl.u_th(), 0.003);
        StandardLane::<f64>::set_param(&mut p, "olm", "u_th", 2.0);
        let e = StandardLane::<f64>::new(&LaneParams::table1(), &p).unwrap_err();
        assert_eq!((e.monitor, e.own), ("olm", true));
        let mut lane_p = LaneParams::<f64>::table1();
        lane_p.predictor.p_v = -1.0;
        let e =
            StandardLane::<f64>::new(&lane_p, &StandardLane::<f64>::default_params()).unwrap_err();
        assert_eq!((e.monitor, e.own, e.error.field()), ("ilm", false, "p_v"));
    }

    /// The lane's step is each monitor's own step on the same inputs.
    #[test]
    fn the_lane_steps_each_monitor_as_alone() {
        let olm = Ptm::new(Olm::<f64>::table1(), Fdl::new(0.004, 40).unwrap());
        let mut lane = MonLane::new((olm, olm));
        let mut alone = PtmState::default();
        for k in 0..200 {
            let demand = if k < 10 { 0.0 } else { 0.2 };
            let feedback = 0.0005 * f64::from(k);
            let out = lane.step(&MonInputs::ptm(demand, feedback, 28.0));
            let own = olm.step(&mut alone, demand, feedback, 28.0);
            for o in out {
                assert_eq!(o.signals[0], own.theta_rad);
                assert_eq!(
                    (o.u.to_bits(), o.count, o.flag),
                    (own.u.to_bits(), own.count, own.flag)
                );
            }
        }
        assert_eq!(lane.fault(), alone.flag());
        lane.reset();
        assert!(!lane.fault());
        lane.latch();
        assert!(lane.fault());
    }
}
