//! CON-lane software of the actuator control unit.
