//! The energy ledger: where the supply's energy goes.

use serde::{Deserialize, Serialize};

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

impl EnergyLedger {
    /// Sum of every term the supply's energy goes to: losses, load work and
    /// stored-energy change (everything but `supply_j` and `residual_j`), J.
    pub fn sinks_j(&self) -> f64 {
        self.source_resistance_j
            + self.copper_j
            + self.conduction_j
            + self.switching_j
            + self.diode_j
            + self.friction_j
            + self.gearbox_j
            + self.structural_damping_j
            + self.load_work_j
            + self.stored_change_j
    }

    /// Every term, J, in the order of the fields: `supply_j`, the nine
    /// losses and the load work (the energy *flows*, the first ten), then
    /// `stored_change_j` and `residual_j`. For comparisons and digests that
    /// must see every term.
    pub fn terms_j(&self) -> [f64; 12] {
        [
            self.supply_j,
            self.source_resistance_j,
            self.copper_j,
            self.conduction_j,
            self.switching_j,
            self.diode_j,
            self.friction_j,
            self.gearbox_j,
            self.structural_damping_j,
            self.load_work_j,
            self.stored_change_j,
            self.residual_j,
        ]
    }

    /// Brings `residual_j = supply_j - sinks_j()` up to date.
    pub fn close(&mut self) {
        self.residual_j = self.supply_j - self.sinks_j();
    }

    /// `|residual| / |supply|` (0 when no energy was supplied): the
    /// integration error relative to the energy handled.
    pub fn relative_residual(&self) -> f64 {
        if self.supply_j == 0.0 {
            0.0
        } else {
            (self.residual_j / self.supply_j).abs()
        }
    }
}
