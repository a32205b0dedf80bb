//! The smooth saturating sign that regularises the Coulomb-type torques.
//!
//! A leaf shared by the model's right-hand side (motor friction, gearbox
//! loss), the design quantities (the friction torque) and the stiffness
//! bound (its slope at zero).

/// Smooth, odd, saturating sign: the cubic `x (3 - x^2) / 2` on [-1, 1]
/// and +-1 beyond (continuous with its slope at +-1; slope 1.5 at 0). It
/// regularises Coulomb-type torques through zero speed so that they do not
/// chatter at a fixed step, for a few multiplications (no `tanh`, no
/// division).
#[inline]
pub(crate) fn smooth_sign(x: f64) -> f64 {
    let c = x.clamp(-1.0, 1.0);
    0.5 * c * (3.0 - c * c)
}

/// Slope of [`smooth_sign`] at zero.
pub(crate) const SMOOTH_SIGN_SLOPE: f64 = 1.5;
