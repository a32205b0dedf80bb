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
    // The other sensors, as read at the MON sample instant (each with its
    // error model and its injected faults), so every sensor of the system
    // and every sensor fault shows in the record: the CON lane's current
    // sensors and resolver (the readings its current loop used in that
    // period), and the MON lane's current, phase-voltage and PSU
    // temperature sensors (sampled by the MON lane at `t_m`).
    /// CON-lane current sensor CS_a1 (phase-line current), A.
    pub cs_a1_a: Vec<f64>,
    /// CON-lane current sensor CS_b1, A.
    pub cs_b1_a: Vec<f64>,
    /// CON-lane current sensor CS_c1, A.
    pub cs_c1_a: Vec<f64>,
    /// Resolver reading (motor shaft angle, wrapped to [-pi, pi)), rad.
    pub resolver_rad: Vec<f64>,
    /// MON-lane current sensor CS_a2 (phase-line current), A.
    pub cs_a2_a: Vec<f64>,
    /// MON-lane current sensor CS_b2, A.
    pub cs_b2_a: Vec<f64>,
    /// MON-lane current sensor CS_c2, A.
    pub cs_c2_a: Vec<f64>,
    /// Phase-voltage sensor VS_a (coil terminal voltage, period average), V.
    pub vs_a_v: Vec<f64>,
    /// Phase-voltage sensor VS_b, V.
    pub vs_b_v: Vec<f64>,
    /// Phase-voltage sensor VS_c, V.
    pub vs_c_v: Vec<f64>,
    /// PSU temperature sensor TS, degC.
    pub ts_c: Vec<f64>,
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
