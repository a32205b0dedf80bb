//! The TOML form of the plant parameters and its resolution into
//! [`PlantParams`].
//!
//! Every field is optional (a missing field keeps the reference actuator's
//! value) and every level rejects unknown keys, so a typo is an error, not a
//! silently ignored line. [`PlantConfig::resolve`] merges the file over the
//! defaults and validates the result once; the hot path never checks again.

use serde::Deserialize;

use crate::error::ConfigError;
use crate::params::{
    AeroConfig, DriveConfig, GearboxConfig, MotorConfig, PlantParams, SolverConfig,
    StructureConfig, SupplyConfig, ThermalConfig,
};
use crate::sensors::SensorsConfig;

/// The `[plant]` table of a configuration file: every section optional.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantConfig {
    /// `[plant.motor]`.
    pub motor: Option<MotorConfig>,
    /// `[plant.drive]`.
    pub drive: Option<DriveConfig>,
    /// `[plant.supply]`.
    pub supply: Option<SupplyConfig>,
    /// `[plant.gearbox]`.
    pub gearbox: Option<GearboxConfig>,
    /// `[plant.structure]`.
    pub structure: Option<StructureConfig>,
    /// `[plant.aero]`.
    pub aero: Option<AeroConfig>,
    /// `[plant.sensors.<name>]`.
    pub sensors: Option<SensorsConfig>,
    /// `[plant.thermal]`.
    pub thermal: Option<ThermalConfig>,
    /// `[plant.solver]`.
    pub solver: Option<SolverConfig>,
}

impl PlantConfig {
    /// The reference actuator with every value given here replaced, validated.
    pub fn resolve(&self) -> Result<PlantParams, ConfigError> {
        let d = PlantParams::default();
        let p = PlantParams {
            motor: self.motor.map_or(d.motor, |c| c.apply(&d.motor)),
            drive: self.drive.map_or(d.drive, |c| c.apply(&d.drive)),
            supply: self.supply.map_or(d.supply, |c| c.apply(&d.supply)),
            gearbox: self.gearbox.map_or(d.gearbox, |c| c.apply(&d.gearbox)),
            structure: self
                .structure
                .map_or(d.structure, |c| c.apply(&d.structure)),
            aero: self.aero.map_or(d.aero, |c| c.apply(&d.aero)),
            sensors: self.sensors.map_or(d.sensors, |c| c.apply(&d.sensors)),
            thermal: self.thermal.map_or(d.thermal, |c| c.apply(&d.thermal)),
            solver: self.solver.map_or(d.solver, |c| c.apply(&d.solver)),
        };
        p.validate()?;
        Ok(p)
    }
}
