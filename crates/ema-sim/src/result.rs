//! What a run returns: the MON-rate time series, the energy ledger and the
//! run statistics. The library returns data; the campaign layer decides how
//! to write it.

use ema_plant::EnergyLedger;
use serde::{Deserialize, Serialize};

/// One row per MON-lane sample (`t_m`), one vector per column. Column names
/// are the field names, which are also the file column names.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // each field is documented by its name and unit suffix
pub struct Timeseries {
    pub time_s: Vec<f64>,
    pub theta_demand_rad: Vec<f64>,
    /// True surface deflection (after freeplay and the first mode), rad.
    pub theta_surface_rad: Vec<f64>,
    /// True output-lever (gearbox output) rotation, rad.
    pub theta_lever_rad: Vec<f64>,
    pub theta_rvdt1_rad: Vec<f64>,
    pub theta_rvdt2_rad: Vec<f64>,
    /// True motor shaft speed, rad/s.
    pub motor_speed_rad_s: Vec<f64>,
    /// True coil currents, A.
    pub i_a_a: Vec<f64>,
    pub i_b_a: Vec<f64>,
    pub i_c_a: Vec<f64>,
    /// Supply voltage as the MON lane measures it (SVS), V.
    pub supply_voltage_v: Vec<f64>,
    /// Aerodynamic hinge moment on the surface, N m.
    pub hinge_moment_nm: Vec<f64>,
    pub olm_theta_rad: Vec<f64>,
    pub olm_u: Vec<f64>,
    pub olm_count: Vec<u32>,
    pub olm_flag: Vec<bool>,
    pub ilm_theta_rad: Vec<f64>,
    pub ilm_u: Vec<f64>,
    pub ilm_count: Vec<u32>,
    pub ilm_flag: Vec<bool>,
}

impl Timeseries {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// True when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }
}

/// Statistics of one run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RunStats {
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Wall-clock time of the run, s.
    pub wall_s: f64,
    /// `simulated_s / wall_s`.
    pub real_time_factor: f64,
    /// Number of plant integration steps taken.
    pub plant_steps: u64,
}

/// Everything a run returns.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SimResult {
    /// The MON-rate time series.
    pub timeseries: Timeseries,
    /// The energy ledger over the whole run.
    pub energy: EnergyLedger,
    /// Time of the first OLM flag, s, if it rose.
    pub olm_first_flag_s: Option<f64>,
    /// Time of the first ILM flag, s, if it rose.
    pub ilm_first_flag_s: Option<f64>,
    /// Run statistics.
    pub stats: RunStats,
}
