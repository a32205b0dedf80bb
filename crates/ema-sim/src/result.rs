//! What a run returns: the MON-rate time series, the energy ledger and the
//! run statistics. The library returns data; the campaign layer decides how
//! to write it.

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

/// Energy flows over the run, J. Over any run, `supply` equals the sum of
/// every other term (losses, load work, stored-energy change and the
/// residual), and the residual is the integration error.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyLedger {
    /// Energy delivered by the ideal source (before its internal resistance), J.
    pub supply_j: f64,
    /// Loss in the source's internal resistance, J.
    pub source_resistance_j: f64,
    /// Copper loss in the coils, J.
    pub copper_j: f64,
    /// MOSFET conduction loss, J.
    pub conduction_j: f64,
    /// MOSFET switching loss, J.
    pub switching_j: f64,
    /// Body-diode conduction loss, J.
    pub diode_j: f64,
    /// Motor Coulomb and viscous friction loss, J.
    pub friction_j: f64,
    /// Gearbox loss, J.
    pub gearbox_j: f64,
    /// Damping loss in the first mode and the end stops, J.
    pub structural_damping_j: f64,
    /// Work done on the aerodynamic load, J.
    pub load_work_j: f64,
    /// Change of stored energy (inductive, kinetic, elastic), J.
    pub stored_change_j: f64,
    /// `supply` minus every other term, J.
    pub residual_j: f64,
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
