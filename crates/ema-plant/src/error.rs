//! The error of a rejected parameter value, and the checks that raise it.
//!
//! A leaf: it imports nothing from the crate, so the schema, the sensors,
//! the validation and the TOML resolution can all use it without importing
//! one another.

/// A rejected parameter value: names the key (`plant.motor.r_phase_ohm`),
/// what was expected (`a finite value > 0`) and what was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid value for `{key}`: expected {expected}, found {found}")]
pub struct ConfigError {
    /// Full key of the parameter, from `plant.`.
    pub key: String,
    /// What the key accepts.
    pub expected: String,
    /// The value found.
    pub found: String,
}

impl ConfigError {
    /// A new error for `key`.
    pub fn new(
        key: impl Into<String>,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> Self {
        Self {
            key: key.into(),
            expected: expected.into(),
            found: found.into(),
        }
    }
}

pub(crate) fn finite(key: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::new(
            key,
            "a finite value",
            ema_num::Num(v).to_string(),
        ))
    }
}

pub(crate) fn positive(key: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::new(
            key,
            "a finite value > 0",
            ema_num::Num(v).to_string(),
        ))
    }
}

pub(crate) fn non_negative(key: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::new(
            key,
            "a finite value >= 0",
            ema_num::Num(v).to_string(),
        ))
    }
}

pub(crate) fn in_range(
    key: &str,
    v: f64,
    lo: f64,
    hi: f64,
    expected: &str,
) -> Result<(), ConfigError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(ConfigError::new(key, expected, ema_num::Num(v).to_string()))
    }
}
