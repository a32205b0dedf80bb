//! What a run needs besides the profile and the faults, and what can go wrong.

use ema_monitor::{LaneError, LaneParams, MonitorInfo, MonitorList, StandardLane};

use crate::Fidelity;
use ema_num::Num;

/// Everything a run needs besides the profile and the faults. `L` is the
/// MON lane's list of monitors (default: the project's,
/// [`ema_monitor::StandardLane`]).
#[derive(Debug, Clone)]
pub struct SimConfig<L: MonitorList<f64> = StandardLane<f64>> {
    /// Physical parameters of the actuator.
    pub plant: ema_plant::PlantParams,
    /// CON-lane parameters.
    pub control: ema_control::ControlParams,
    /// The MON lane's monitors and their parameters.
    pub monitor: MonitorSetup<L>,
    /// How the bridges are resolved in time.
    pub fidelity: Fidelity,
    /// Seeds every random draw (sensor noise); same seed => bit-identical result.
    pub seed: u64,
    /// Whether a detector's flag (a PTM's) engages the fail-safe mode
    /// (default true: the MON lane's architecture, [`ema_monitor::mode`]).
    /// False measures each detector as the paper's Table 2 does, on an
    /// actuator that keeps running after another detector's flag; the
    /// isolation and the reconfiguration still act.
    pub fail_safe_on_detection: bool,
}

impl SimConfig {
    /// The reference actuator (`PlantParams::default()`), its CON lane
    /// designed for the Table 1 poles (`p_a`, `p_v`) and acceleration at
    /// current limit, and the Table 1 monitors.
    pub fn reference(fidelity: Fidelity, seed: u64) -> Self {
        SimConfig::reference_with(MonitorSetup::default(), fidelity, seed)
    }
}

impl<L: MonitorList<f64>> SimConfig<L> {
    /// The reference actuator and its CON lane (as
    /// [`SimConfig::reference`]) with the MON lane `monitor`.
    pub fn reference_with(monitor: MonitorSetup<L>, fidelity: Fidelity, seed: u64) -> Self {
        let plant = ema_plant::PlantParams::default();
        let control = crate::design::reference_control(&plant)
            .expect("the built-in reference control design is valid");
        Self {
            plant,
            control,
            monitor,
            fidelity,
            seed,
            fail_safe_on_detection: true,
        }
    }

    /// Checks everything about the configuration that does not depend on
    /// the run (profile, faults, duration): the plant and the control
    /// parameters, the CON-lane rate against the PWM frequency, the
    /// monitor sample time against the PWM period, and the monitors.
    /// [`crate::simulate`] runs it first; a caller that loads a
    /// configuration runs it too, to refuse a bad file before anything
    /// else happens. Returns the number of PWM periods per monitor sample.
    pub fn validate(&self) -> Result<u64, SimError> {
        self.plant.validate()?;
        self.control.validate()?;
        let f_pwm = self.plant.drive.pwm_frequency_hz;
        if (self.control.sample_rate_hz - f_pwm).abs() > 1e-9 * f_pwm {
            return Err(SimError::Input(format!(
                "the CON-lane sample rate ({} Hz) must equal the drive's PWM frequency \
                 `plant.drive.pwm_frequency_hz` ({} Hz): the current loop samples once per \
                 PWM period",
                Num(self.control.sample_rate_hz),
                Num(f_pwm)
            )));
        }
        let t_pwm_s = 1.0 / f_pwm;
        let t_m = self.monitor.t_m();
        let ratio = t_m / t_pwm_s;
        let mon = ratio.round();
        if !(t_m.is_finite() && mon >= 1.0 && (ratio - mon).abs() < 1e-6) {
            return Err(SimError::Monitor(format!(
                "key `monitor.t_m`: {} s must be a whole number of PWM periods ({} s, \
                 `plant.drive.pwm_frequency_hz` = {} Hz): the MON lane samples at a PWM \
                 period start",
                Num(t_m),
                Num(t_pwm_s),
                Num(f_pwm)
            )));
        }
        Ok(mon as u64)
    }
}

/// The MON lane's monitors, built and validated, and the parameters they
/// were built from (Table 1 by default). Immutable: a change is a new
/// [`MonitorSetup::new`], which validates it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonitorSetup<L: MonitorList<f64> = StandardLane<f64>> {
    lane: LaneParams<f64>,
    params: L::Params,
    monitors: L,
}

impl<L: MonitorList<f64>> MonitorSetup<L> {
    /// The monitors of `L` built from the lane's parameters and their own;
    /// the error names the monitor and the parameter.
    pub fn new(lane: LaneParams<f64>, params: L::Params) -> Result<Self, LaneError> {
        Ok(Self {
            monitors: L::new(&lane, &params)?,
            lane,
            params,
        })
    }

    /// The lane's parameters (`[monitor]`).
    pub fn lane(&self) -> &LaneParams<f64> {
        &self.lane
    }

    /// The monitors' own parameters (`[monitor.<name>]`).
    pub fn params(&self) -> &L::Params {
        &self.params
    }

    /// The monitors, built.
    pub fn monitors(&self) -> &L {
        &self.monitors
    }

    /// The monitor sample time `t_m`, s.
    pub fn t_m(&self) -> f64 {
        self.lane.predictor.t_m
    }

    /// What each monitor is, in the lane's order.
    pub fn info(&self) -> Vec<MonitorInfo<f64>> {
        (0..L::LEN).filter_map(|i| self.monitors.info(i)).collect()
    }

    /// The own parameter `key` of the monitor named `monitor`.
    pub fn param(&self, monitor: &str, key: &str) -> Option<f64> {
        L::param(&self.params, monitor, key)
    }
}

impl MonitorSetup {
    /// The project's lane at Table 1 (the default).
    pub fn table1() -> Self {
        Self::default()
    }
}

impl MonitorSetup<ema_monitor::PaperLane<f64>> {
    /// The paper's two monitors at Table 1: what tests and campaigns about
    /// the paper's results describe, whatever the project's lane holds.
    pub fn paper() -> Self {
        Self::default()
    }
}

impl<L: MonitorList<f64>> Default for MonitorSetup<L> {
    /// Table 1, and each monitor's own defaults.
    fn default() -> Self {
        let lane = LaneParams::table1();
        let params = L::default_params();
        Self {
            monitors: L::new(&lane, &params)
                .expect("every registered monitor is valid at its defaults"),
            lane,
            params,
        }
    }
}

/// Why a run could not start, or (`Diverged`) could not finish.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A monitor parameter was refused (the message names the key).
    #[error("{0}")]
    Monitor(String),
    /// A plant parameter is invalid.
    #[error(transparent)]
    Plant(#[from] ema_plant::ConfigError),
    /// A control parameter is invalid.
    #[error(transparent)]
    Control(#[from] ema_control::ConfigError),
    /// The run length, the profile or the fault schedule is unusable (message says why).
    #[error("{0}")]
    Input(String),
    /// The plant's state became non-finite: a configuration that passed
    /// validation still made the model unstable. Nothing is recorded.
    #[error(
        "the plant model diverged (its state is not finite at t = {} s): a parameter of \
         the configuration makes it unstable; plant.solver.max_substep_s smaller, or the \
         parameters changed from the reference, will tell which",
        Num(*time_s)
    )]
    Diverged {
        /// The first monitor sample at which the state was not finite, s.
        time_s: f64,
    },
    /// The run was asked to stop ([`crate::interrupt::request`]).
    #[error("interrupted")]
    Interrupted,
}
