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
        let t = ema_control::DesignTargets::default();
        let control = ema_control::ControlParams::for_plant(
            &plant,
            t.p_a_rad_s,
            t.p_v_rad_s,
            t.alpha_sat_rad_s2,
        )
        .expect("the built-in reference control design is valid");
        Self {
            plant,
            control,
            monitor,
            fidelity,
            seed,
        }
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

/// Why a run could not start. A run that starts always finishes.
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
}
