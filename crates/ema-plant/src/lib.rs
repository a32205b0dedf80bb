//! Physics of the electromechanical actuator (the plant): the
//! phase-isolated permanent-magnet motor, its three H-bridges and supply,
//! the gearbox, the first vibrational mode, the hinge freeplay, the surface
//! and its aerodynamic hinge moment, the end stops, the PSU temperature and
//! the sensor error models.
//!
//! The plant owns no time and knows no software: [`step`] advances a
//! [`PlantState`] by the interval it is given with the bridge states the
//! loop decided, under the [`PlantFaults`] the loop's schedule sets, and
//! books every energy flow into an [`EnergyLedger`]. Parameters
//! ([`PlantParams`], default = the reference actuator of `docs/actuator.md`)
//! are validated once, from TOML through [`PlantConfig::resolve`] or with
//! [`PlantParams::validate`].

mod config;
mod design;
mod energy;
mod error;
mod model;
mod params;
mod section;
mod sensing;
mod sensors;
mod smooth;
mod stability;
mod validate;

pub use config::PlantConfig;
pub use design::IMPACT_SPEED_FACTOR;
pub use energy::EnergyLedger;
pub use error::ConfigError;
pub use model::{
    Bridge, PlantFaults, PlantOutputs, PlantState, PreparedPlant, back_emf_v, bridge_isolated,
    bus_current_a, electrical_angle, electromagnetic_torque_nm, outputs, step, stored_energy_j,
    switching_edge,
};
pub use params::{
    AeroConfig, AeroParams, DriveConfig, DriveParams, GearboxConfig, GearboxParams, MotorConfig,
    MotorParams, PlantParams, Scheme, SolverConfig, SolverParams, StructureConfig, StructureParams,
    SupplyConfig, SupplyParams, ThermalConfig, ThermalParams,
};
pub use sensing::line_currents_a;
pub use sensors::{
    Phase, SENSOR_COUNT, SensorConfig, SensorId, SensorParams, SensorsConfig, SensorsParams,
    UnknownPhase, UnknownSensor,
};
pub use stability::{MAX_FIRST_MODE_GROWTH, MAX_STABILITY_FRACTION, RK4_REAL_STABILITY_LIMIT};
