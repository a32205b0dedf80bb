//! Sensor models: bias, drift, noise, range and quantisation.
//!
//! A sensor is pure: the loop passes the true value, the time and a
//! standard-normal draw from its own seeded generator, so the plant holds no
//! random state and every run is reproducible from its seed. Sensor *faults*
//! (bias, stuck, open) belong to the loop's fault schedule and act on the
//! reading this model returns.

use serde::{Deserialize, Serialize};

use crate::error::{ConfigError, finite, non_negative, positive};
use crate::section::section;

section! {
    /// One sensor's error model:
    /// `reading = quantise(limit(true + bias + drift * t + noise_std * n))`.
    SensorParams,
    /// TOML form of [`SensorParams`] (`[plant.sensors.rvdt2]`, ...).
    SensorConfig {
        /// Constant offset, in the sensor's unit.
        bias: f64,
        /// Offset growing linearly with time, sensor unit per second.
        drift_per_s: f64,
        /// Standard deviation of the white measurement noise, sensor unit.
        noise_std: f64,
        /// Quantisation step (one count of the converter), sensor unit; 0 = none.
        quantum: f64,
        /// Full scale: readings are clipped to `[-range, range]`, or wrapped
        /// into `[-range, range)` when `wrap` is set, sensor unit.
        range: f64,
        /// Angle sensor that wraps (the resolver, `range = pi`) instead of clipping.
        wrap: bool,
    }
}

impl SensorParams {
    /// The reading of a sensor whose measurand is `true_value` at time `t_s`,
    /// with `standard_normal` a draw of N(0, 1). Quantisation rounds to the
    /// nearest count after the range limit.
    #[inline]
    pub fn measure(&self, true_value: f64, t_s: f64, standard_normal: f64) -> f64 {
        let raw =
            true_value + self.bias + self.drift_per_s * t_s + self.noise_std * standard_normal;
        let r = self.range;
        let limited = if self.wrap {
            let span = 2.0 * r;
            raw - span * ema_num::floor((raw + r) * (1.0 / span))
        } else {
            // Not clamp: never panics, whatever the fields hold; the same
            // result as `raw.max(-r).min(r)` (a NaN reads `-r`), with two
            // compares instead of the NaN-aware `max` and `min`.
            let above_min = raw >= -r; // false for NaN
            if !above_min {
                -r
            } else if raw > r {
                r
            } else {
                raw
            }
        };
        // Times the reciprocals rather than divided by `span` and `quantum`:
        // the reciprocals do not depend on the reading, so the divisions
        // leave the reading's chain of dependent operations (measured: 3-8 %
        // of an averaged run). The count differs from the division's only
        // for a reading within one ulp of half a count.
        if self.quantum > 0.0 {
            ema_num::round(limited * (1.0 / self.quantum)) * self.quantum
        } else {
            limited
        }
    }

    fn validate(&self, name: &str) -> Result<(), ConfigError> {
        let key = |field: &str| format!("plant.sensors.{name}.{field}");
        finite(&key("bias"), self.bias)?;
        finite(&key("drift_per_s"), self.drift_per_s)?;
        non_negative(&key("noise_std"), self.noise_std)?;
        non_negative(&key("quantum"), self.quantum)?;
        positive(&key("range"), self.range)?;
        Ok(())
    }
}

/// Generates [`SensorId`], [`SensorsParams`] and [`SensorsConfig`] from one
/// list: a sensor is added here and nowhere else.
macro_rules! sensors {
    ( $( $(#[$fm:meta])* $name:ident => $variant:ident ),* $(,)? ) => {
        /// Every sensor of the actuator system (paper, Figure 2). Its name
        /// on the command line and in files is [`SensorId::as_str`]; its
        /// index in [`SensorId::ALL`] is `id as usize`.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
        #[serde(rename_all = "snake_case")]
        pub enum SensorId {
            $( $(#[$fm])* $variant, )*
        }

        impl SensorId {
            /// All sensors, in a fixed order (`ALL[id as usize] == id`).
            pub const ALL: [SensorId; SENSOR_COUNT] = [ $( SensorId::$variant, )* ];

            /// The name used on the command line and in configuration keys
            /// (`svs`, `cs_a1`, `rvdt2`, ...).
            pub const fn as_str(self) -> &'static str {
                match self {
                    $( SensorId::$variant => stringify!($name), )*
                }
            }
        }

        /// The sensors of the actuator system, each with its error model,
        /// named as on the command line.
        #[derive(Debug, Clone, Copy, PartialEq, Serialize)]
        pub struct SensorsParams {
            $( $(#[$fm])* pub $name: SensorParams, )*
        }

        /// TOML form of [`SensorsParams`] (`[plant.sensors.*]`).
        #[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct SensorsConfig {
            $( $(#[$fm])* pub $name: Option<SensorConfig>, )*
        }

        impl SensorsConfig {
            /// `base` with every field set in this config replaced.
            pub fn apply(&self, base: &SensorsParams) -> SensorsParams {
                SensorsParams {
                    $( $name: self.$name.as_ref().map_or(base.$name, |c| c.apply(&base.$name)), )*
                }
            }
        }

        impl SensorsParams {
            /// Checks every sensor; the error names the key.
            pub fn validate(&self) -> Result<(), ConfigError> {
                $( self.$name.validate(stringify!($name))?; )*
                Ok(())
            }

            /// The error model of the sensor `id`.
            pub fn get(&self, id: SensorId) -> &SensorParams {
                match id {
                    $( SensorId::$variant => &self.$name, )*
                }
            }

            /// The error model of the sensor `id`, to change it (a
            /// campaign's dispersion of the sensor errors).
            pub fn get_mut(&mut self, id: SensorId) -> &mut SensorParams {
                match id {
                    $( SensorId::$variant => &mut self.$name, )*
                }
            }

            /// The sensor named `name` on the command line (`svs`, `cs_a1`, ...).
            pub fn by_name(&self, name: &str) -> Option<&SensorParams> {
                name.parse::<SensorId>().ok().map(|id| self.get(id))
            }

            /// Removes every sensor's noise and quantisation (biases, drifts
            /// and ranges stay): for tests of the continuous dynamics, whose
            /// results a quantised reading would otherwise flip by a count.
            pub fn remove_noise_and_quantisation(&mut self) {
                $(
                    self.$name.noise_std = 0.0;
                    self.$name.quantum = 0.0;
                )*
            }

            /// The sensor names, in declaration order.
            pub const NAMES: [&'static str; SENSOR_COUNT] = [ $( stringify!($name), )* ];
        }
    };
}

/// The number of sensors.
pub const SENSOR_COUNT: usize = 14;

sensors! {
    /// Supply voltage sensor (bus voltage at the drive input), V.
    svs => Svs,
    /// PSU temperature sensor, degC.
    ts => Ts,
    /// CON-lane current sensor, phase a, A.
    cs_a1 => CsA1,
    /// CON-lane current sensor, phase b, A.
    cs_b1 => CsB1,
    /// CON-lane current sensor, phase c, A.
    cs_c1 => CsC1,
    /// MON-lane current sensor, phase a, A.
    cs_a2 => CsA2,
    /// MON-lane current sensor, phase b, A.
    cs_b2 => CsB2,
    /// MON-lane current sensor, phase c, A.
    cs_c2 => CsC2,
    /// Phase-voltage sensor (coil terminal voltage), phase a, V.
    vs_a => VsA,
    /// Phase-voltage sensor (coil terminal voltage), phase b, V.
    vs_b => VsB,
    /// Phase-voltage sensor (coil terminal voltage), phase c, V.
    vs_c => VsC,
    /// Motor-shaft resolver: mechanical angle, wrapped to [-pi, pi), rad.
    resolver => Resolver,
    /// Output-lever RVDT of the CON lane, rad.
    rvdt1 => Rvdt1,
    /// Output-lever RVDT of the MON lane, rad.
    rvdt2 => Rvdt2,
}

impl SensorId {
    /// The names, comma-separated, for messages and help texts.
    pub fn names() -> String {
        SensorsParams::NAMES.join(", ")
    }
}

impl std::fmt::Display for SensorId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The name is not a sensor's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown sensor `{0}`")]
pub struct UnknownSensor(pub String);

impl std::str::FromStr for SensorId {
    type Err = UnknownSensor;
    fn from_str(s: &str) -> Result<Self, UnknownSensor> {
        SensorId::ALL
            .into_iter()
            .find(|id| id.as_str() == s)
            .ok_or_else(|| UnknownSensor(s.to_string()))
    }
}

/// A motor phase (coil and its H-bridge); its index in `[a, b, c]` arrays
/// is `phase as usize`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// Phase a.
    A,
    /// Phase b.
    B,
    /// Phase c.
    C,
}

impl Phase {
    /// The three phases, in order.
    pub const ALL: [Phase; 3] = [Phase::A, Phase::B, Phase::C];

    /// Index 0, 1, 2 of the phase in `[a, b, c]` arrays.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// `a`, `b` or `c`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Phase::A => "a",
            Phase::B => "b",
            Phase::C => "c",
        }
    }
}

impl std::str::FromStr for Phase {
    type Err = UnknownPhase;
    fn from_str(s: &str) -> Result<Self, UnknownPhase> {
        Phase::ALL
            .into_iter()
            .find(|p| p.as_str() == s)
            .ok_or_else(|| UnknownPhase(s.to_string()))
    }
}

/// The name is not a phase's (`a`, `b` or `c`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown phase `{0}`: expected a, b or c")]
pub struct UnknownPhase(pub String);

const fn sensor(
    bias: f64,
    drift_per_s: f64,
    noise_std: f64,
    quantum: f64,
    range: f64,
) -> SensorParams {
    SensorParams {
        bias,
        drift_per_s,
        noise_std,
        quantum,
        range,
        wrap: false,
    }
}

/// 12-bit current converter over +-5 A.
const CS_QUANTUM_A: f64 = 10.0 / 4096.0;
/// 12-bit phase-voltage converter over +-40 V.
const VS_QUANTUM_V: f64 = 80.0 / 4096.0;
/// 16-bit RVDT converter over +-0.6 rad.
const RVDT_QUANTUM_RAD: f64 = 1.2 / 65536.0;
/// 14-bit resolver-to-digital converter over one mechanical turn.
const RESOLVER_QUANTUM_RAD: f64 = 2.0 * std::f64::consts::PI / 16384.0;

impl Default for SensorsParams {
    fn default() -> Self {
        Self {
            svs: sensor(0.02, 0.0, 0.05, 0.01, 60.0),
            ts: sensor(0.5, 0.0, 0.2, 0.1, 150.0),
            cs_a1: sensor(2.0e-3, 1.0e-5, 3.0e-3, CS_QUANTUM_A, 5.0),
            cs_b1: sensor(-1.5e-3, -1.0e-5, 3.0e-3, CS_QUANTUM_A, 5.0),
            cs_c1: sensor(1.0e-3, 1.0e-5, 3.0e-3, CS_QUANTUM_A, 5.0),
            cs_a2: sensor(-2.0e-3, -1.0e-5, 3.0e-3, CS_QUANTUM_A, 5.0),
            cs_b2: sensor(1.5e-3, 1.0e-5, 3.0e-3, CS_QUANTUM_A, 5.0),
            cs_c2: sensor(-1.0e-3, -1.0e-5, 3.0e-3, CS_QUANTUM_A, 5.0),
            vs_a: sensor(0.02, 0.0, 0.05, VS_QUANTUM_V, 40.0),
            vs_b: sensor(-0.02, 0.0, 0.05, VS_QUANTUM_V, 40.0),
            vs_c: sensor(0.01, 0.0, 0.05, VS_QUANTUM_V, 40.0),
            resolver: SensorParams {
                bias: 0.0,
                drift_per_s: 0.0,
                noise_std: 5.0e-5,
                quantum: RESOLVER_QUANTUM_RAD,
                range: std::f64::consts::PI,
                wrap: true,
            },
            rvdt1: sensor(5.0e-5, 2.0e-7, 2.0e-5, RVDT_QUANTUM_RAD, 0.6),
            rvdt2: sensor(-5.0e-5, -2.0e-7, 2.0e-5, RVDT_QUANTUM_RAD, 0.6),
        }
    }
}
