//! Physics of the electromechanical actuator (the plant).
