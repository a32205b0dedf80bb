//! What a run needs besides the profile and the faults, and what can go wrong.

use crate::Fidelity;

/// Table 1 thresholds and latency.
const OLM_U_TH: f64 = 0.004;
const ILM_U_TH: f64 = 0.002;
const LAT: u16 = 40;

/// Everything a run needs besides the profile and the faults.
#[derive(Debug, Clone)]
pub struct SimConfig {
    /// Physical parameters of the actuator.
    pub plant: ema_plant::PlantParams,
    /// CON-lane parameters.
    pub control: ema_control::ControlParams,
    /// MON-lane monitor parameters.
    pub monitor: MonitorSetup,
    /// How the bridges are resolved in time.
    pub fidelity: Fidelity,
    /// Seeds every random draw (sensor noise); same seed => bit-identical result.
    pub seed: u64,
}

impl SimConfig {
    /// The reference actuator (`PlantParams::default()`), its CON lane
    /// designed for the Table 1 poles (`p_a`, `p_v`) and acceleration at
    /// current limit, and the Table 1 monitors.
    pub fn reference(fidelity: Fidelity, seed: u64) -> Self {
        let plant = ema_plant::PlantParams::default();
        let monitor = MonitorSetup::default();
        let control = crate::design::reference_control(&plant)
            .expect("the built-in reference control design is valid");
        Self {
            plant,
            control,
            monitor,
            fidelity,
            seed,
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
                 `plant.drive.pwm_frequency_hz` ({f_pwm} Hz): the current loop samples once per \
                 PWM period",
                self.control.sample_rate_hz
            )));
        }
        let t_pwm_s = 1.0 / f_pwm;
        let m = &self.monitor;
        let t_m = m.predictor.t_m;
        let ratio = t_m / t_pwm_s;
        let mon = ratio.round();
        if !(t_m.is_finite() && mon >= 1.0 && (ratio - mon).abs() < 1e-6) {
            return Err(SimError::Monitor(format!(
                "key `monitor.t_m`: {t_m} s must be a whole number of PWM periods ({t_pwm_s} s, \
                 `plant.drive.pwm_frequency_hz` = {f_pwm} Hz): the MON lane samples at a PWM \
                 period start"
            )));
        }
        self.monitors()?;
        Ok(mon as u64)
    }

    /// The two PTMs of the MON lane, built through the monitor library's
    /// validating constructors.
    pub(crate) fn monitors(
        &self,
    ) -> Result<(ema_monitor::OlmPtm<f64>, ema_monitor::IlmPtm<f64>), SimError> {
        use ema_monitor::{Fdl, Ilm, IlmPtm, Olm, OlmPtm};
        let m = &self.monitor;
        let err = |e: ema_monitor::ParamError| SimError::Monitor(e.to_string());
        Ok((
            OlmPtm::new(
                Olm::new(m.predictor).map_err(err)?,
                Fdl::new(m.olm_u_th, m.lat).map_err(err)?,
            ),
            IlmPtm::new(
                Ilm::new(m.predictor).map_err(err)?,
                Fdl::new(m.ilm_u_th, m.lat).map_err(err)?,
            ),
        ))
    }
}

/// MON-lane monitor parameters (Table 1 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonitorSetup {
    /// Predictor parameters shared by the OLM and the ILM.
    pub predictor: ema_monitor::PredictorParams<f64>,
    /// OLM threshold `u_th` (Table 1: 0.004).
    pub olm_u_th: f64,
    /// ILM threshold `u_th` (Table 1: 0.002).
    pub ilm_u_th: f64,
    /// Fault-counter threshold `lat` of both monitors (Table 1: 40).
    pub lat: u16,
}

impl Default for MonitorSetup {
    /// Table 1.
    fn default() -> Self {
        Self {
            predictor: ema_monitor::PredictorParams::table1(),
            olm_u_th: OLM_U_TH,
            ilm_u_th: ILM_U_TH,
            lat: LAT,
        }
    }
}

/// Why a run could not start, or (`Diverged`) could not finish.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A monitor parameter was refused by the monitor library.
    #[error("monitor parameter: {0}")]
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
        "the plant model diverged (its state is not finite at t = {time_s} s): a parameter of \
         the configuration makes it unstable; plant.solver.max_substep_s smaller, or the \
         parameters changed from the reference, will tell which"
    )]
    Diverged {
        /// The first monitor sample at which the state was not finite, s.
        time_s: f64,
    },
}
