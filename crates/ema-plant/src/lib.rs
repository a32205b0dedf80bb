//! Physics of the electromechanical actuator (the plant).

mod energy;

pub use energy::EnergyLedger;
