//! CON-lane software of the actuator control unit (the DSP).
//!
//! Discrete-time field-oriented control with the three nested regulators of
//! the paper's equations (4)-(6): a position loop (eq. 6) producing a motor
//! speed demand, a speed loop (eq. 5) producing a q-axis current demand,
//! and a dq0 current loop (the FOC form of eq. 4) producing the three coil
//! voltages and the bridge duties. It sees only its measurements
//! ([`ConMeasurements`]: CS_a1/b1/c1, the resolver, RVDT1 and its
//! secondaries, the SVS, and RVDT2 over the cross-lane link) and the
//! position demand, never the plant state.
//!
//! Parameters ([`ControlParams`]) are validated once; the state
//! ([`ControlState`]) is plain data; [`ControlParams::step`] is one
//! current-loop sample and cannot fail.

mod command;
mod controller;
mod params;
pub mod pi;
pub mod reconfig;
pub mod transforms;
pub mod watchdog;

pub use command::{BridgeCommand, LaneCommand};
pub use controller::{ConMeasurements, ConOutput, ControlState, MAX_LEVER_RAD, RVDT1_HOLD_SAMPLES};
pub use params::{ConfigError, ControlConfig, ControlParams, DesignTargets, PlantDesign};
pub use pi::PiGains;
pub use watchdog::MonWatchdog;
