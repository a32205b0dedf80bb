//! The TOML configuration file.
//!
//! One file configures everything; each section is optional and every key
//! in it defaults. Unknown keys are errors, so a misspelt key is never
//! silently ignored. The sections are `[plant]` (`ema_plant::PlantConfig`),
//! `[control]` (`ema_control::ControlConfig`) and `[monitor]`:
//!
//! ```toml
//! [monitor]
//! theta_sat = 0.524            # rad, end stroke
//! omega_sat_per_volt = 0.037393 # rad/(s V), eq. (11)
//! alpha_sat = 121.671          # rad/s^2
//! p_a = 41.469                 # rad/s
//! p_v = 207.345                # rad/s
//! t_m = 0.004                  # s
//! supply_min_v = 7.0           # V, supply readings at or below it are bad samples
//! lat = 40
//!
//! [monitor.olm]
//! u_th = 0.004
//!
//! [monitor.ilm]
//! u_th = 0.002
//! ```
//!
//! Reading is in two steps, in the manner of a command line: [`EmaConfig`]
//! is the file as written (all keys optional), and [`EmaConfig::resolve`]
//! fills the defaults and validates every section (the monitors through
//! their builders), so an error names the key at fault (`monitor.p_a`).
//! `ema monitor` uses the `[monitor]` section of the same file that
//! `ema simulate` and `ema reproduce` read whole: a file valid for one
//! command is valid for all.

use std::path::{Path, PathBuf};

use ema_monitor::{Fdl, Float, Ilm, IlmPtm, Olm, OlmPtm, ParamError, PredictorParams, table1};
use serde::Deserialize;

/// The configuration file as written: every section and key optional.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EmaConfig {
    /// `[plant]`: the actuator's physics (default: the reference actuator).
    #[serde(default)]
    pub plant: ema_plant::PlantConfig,
    /// `[control]`: the CON lane (default: designed from the plant).
    #[serde(default)]
    pub control: ema_control::ControlConfig,
    /// `[monitor]`: the two position-tracking monitors.
    #[serde(default)]
    pub monitor: MonitorConfig,
}

/// `[monitor]`: predictor parameters shared by the OLM and the ILM (Table 1),
/// the counter threshold, and one `u_th` per monitor.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonitorConfig {
    /// End stroke `theta_aSAT`, rad.
    pub theta_sat: Option<f64>,
    /// Speed saturation per supply volt, rad/(s V) (eq. (11)).
    pub omega_sat_per_volt: Option<f64>,
    /// Acceleration saturation `alpha_aSAT`, rad/s² (ILM).
    pub alpha_sat: Option<f64>,
    /// Position-loop pole `p_a`, rad/s.
    pub p_a: Option<f64>,
    /// Speed-loop pole `p_v`, rad/s (ILM).
    pub p_v: Option<f64>,
    /// Monitor sample time `T_M`, s.
    pub t_m: Option<f64>,
    /// Supply readings at or below this are bad samples, V (default 7 V;
    /// not in the paper: the input check that keeps a dead supply channel
    /// from freezing the predictors).
    pub supply_min_v: Option<f64>,
    /// Counter threshold `lat_PTM` of both FDLs, 1 to 65535.
    pub lat: Option<i64>,
    /// `[monitor.olm]`.
    #[serde(default)]
    pub olm: ThresholdConfig,
    /// `[monitor.ilm]`.
    #[serde(default)]
    pub ilm: ThresholdConfig,
}

/// `[monitor.olm]` or `[monitor.ilm]`: the monitor's own threshold.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThresholdConfig {
    /// Normalised-error threshold `u_th`.
    pub u_th: Option<f64>,
}

/// The two PTMs, built and validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Monitors<F> {
    /// The outer loop monitor.
    pub olm: OlmPtm<F>,
    /// The inner loop monitor.
    pub ilm: IlmPtm<F>,
}

impl<F: Float> Monitors<F> {
    /// The monitor sample time `t_m`, s.
    pub fn t_m(&self) -> F {
        self.olm.predictor.params().t_m
    }

    /// The supply floor both monitors share: readings at or below it are
    /// bad samples, V.
    pub fn supply_min_v(&self) -> F {
        self.olm.predictor.params().supply_min_v
    }
}

/// The configuration with defaults filled in and every value validated.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedConfig {
    /// The plant.
    pub plant: ema_plant::PlantParams,
    /// The CON lane (its gains designed from the plant where not set).
    pub control: ema_control::ControlParams,
    /// The monitors, in double precision.
    pub monitor: Monitors<f64>,
}

/// A configuration file that cannot be used.
///
/// Each message is complete in itself (it includes its cause), so the
/// cause is not also chained as `source()`.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file cannot be read.
    #[error("{}: {cause}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        cause: std::io::Error,
    },
    /// The file is not valid TOML, has an unknown key, or a value of the
    /// wrong type; the message gives the line, column and key.
    #[error("{}: {cause}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// Where and why.
        cause: toml::de::Error,
    },
    /// A monitor parameter is refused.
    #[error("key `{key}`: {cause}")]
    Param {
        /// The key at fault, e.g. `monitor.p_a`.
        key: &'static str,
        /// Why.
        cause: ParamError,
    },
    /// `monitor.lat` is outside 1 to 65535.
    #[error("key `monitor.lat`: {value} is out of range (1 to {max})", max = u16::MAX)]
    LatOutOfRange {
        /// The value given.
        value: i64,
    },
    /// A `[plant]` value is refused (the message names the key).
    #[error("{0}")]
    Plant(ema_plant::ConfigError),
    /// A `[control]` value is refused (the message names the key).
    #[error("{0}")]
    Control(ema_control::ConfigError),
}

impl EmaConfig {
    /// Parses the text of a configuration file; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(|cause| ConfigError::Parse {
            path: path.to_path_buf(),
            cause,
        })
    }

    /// Reads and parses a configuration file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|cause| ConfigError::Read {
            path: path.to_path_buf(),
            cause,
        })?;
        Self::parse(&text, path)
    }

    /// Fills the defaults and validates every section, in file order
    /// (plant, control, monitors): `ema simulate` and `ema reproduce` use
    /// all three (`setup::parse_config`), `ema monitor` the monitors.
    pub fn resolve(&self) -> Result<ResolvedConfig, ConfigError> {
        let plant = self.plant.resolve().map_err(ConfigError::Plant)?;
        let control = ema_sim::design::resolve_control(&self.control, &plant)
            .map_err(ConfigError::Control)?;
        Ok(ResolvedConfig {
            plant,
            control,
            monitor: self.monitor.resolve()?,
        })
    }
}

impl MonitorConfig {
    /// The predictor parameters, defaults (Table 1) where a key is absent.
    /// Not validated: [`MonitorConfig::resolve`] does that.
    pub fn params<F: Float>(&self) -> PredictorParams<F> {
        let d = PredictorParams::<f64>::table1();
        let get = |x: Option<f64>, default: f64| F::from_f64(x.unwrap_or(default));
        PredictorParams {
            theta_sat: get(self.theta_sat, d.theta_sat),
            omega_sat_per_volt: get(self.omega_sat_per_volt, d.omega_sat_per_volt),
            alpha_sat: get(self.alpha_sat, d.alpha_sat),
            p_a: get(self.p_a, d.p_a),
            p_v: get(self.p_v, d.p_v),
            t_m: get(self.t_m, d.t_m),
            supply_min_v: get(self.supply_min_v, d.supply_min_v),
        }
    }

    /// Builds both monitors in the precision `F` through their validating
    /// builders; an error names the key at fault. (In `f32` a value beyond
    /// its range becomes infinite and is refused as non-finite.)
    pub fn resolve<F: Float>(&self) -> Result<Monitors<F>, ConfigError> {
        let params = self.params::<F>();
        let lat = match self.lat {
            None => table1::LAT,
            Some(v) => u16::try_from(v).map_err(|_| ConfigError::LatOutOfRange { value: v })?,
        };
        let olm = Olm::new(params).map_err(predictor_key)?;
        let ilm = Ilm::new(params).map_err(predictor_key)?;
        let fdl = |u_th: Option<f64>, default: f64, key: &'static str| {
            Fdl::new(F::from_f64(u_th.unwrap_or(default)), lat).map_err(|cause| {
                ConfigError::Param {
                    key: if cause == ParamError::ZeroLatency {
                        "monitor.lat"
                    } else {
                        key
                    },
                    cause,
                }
            })
        };
        let olm_fdl = fdl(self.olm.u_th, table1::U_TH_OLM, "monitor.olm.u_th")?;
        let ilm_fdl = fdl(self.ilm.u_th, table1::U_TH_ILM, "monitor.ilm.u_th")?;
        Ok(Monitors {
            olm: OlmPtm::new(olm, olm_fdl),
            ilm: IlmPtm::new(ilm, ilm_fdl),
        })
    }
}

/// The key of a refused predictor parameter.
fn predictor_key(cause: ParamError) -> ConfigError {
    // A product with the sample time is named with both of its keys: the
    // user may have changed either.
    let key = match (cause, cause.field()) {
        (ParamError::Unstable(_) | ParamError::UnstableIlmPositionLoop, "p_a") => {
            "monitor.p_a` and `monitor.t_m"
        }
        (ParamError::Unstable(_), "p_v") => "monitor.p_v` and `monitor.t_m",
        (_, field) => plain_key(field),
    };
    ConfigError::Param { key, cause }
}

/// `monitor.<field>` for a predictor parameter.
fn plain_key(field: &str) -> &'static str {
    match field {
        "theta_sat" => "monitor.theta_sat",
        "omega_sat_per_volt" => "monitor.omega_sat_per_volt",
        "alpha_sat" => "monitor.alpha_sat",
        "p_a" => "monitor.p_a",
        "p_v" => "monitor.p_v",
        "t_m" => "monitor.t_m",
        "supply_min_v" => "monitor.supply_min_v",
        _ => "monitor",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<EmaConfig, ConfigError> {
        EmaConfig::parse(text, Path::new("test.toml"))
    }

    fn resolve_err(text: &str) -> String {
        parse(text).unwrap().resolve().unwrap_err().to_string()
    }

    #[test]
    fn one_file_for_every_command() {
        // The sections `ema simulate` reads are valid here too, and their
        // values are checked; only the monitors are returned.
        let text = "[plant.motor]\nr_phase_ohm = 12.0\n[control]\nk_w_i = 0.2\n\
                    [monitor]\nlat = 30\n";
        let r = parse(text).unwrap().resolve().unwrap();
        assert_eq!(r.monitor.olm.fdl.lat(), 30);
        let e = resolve_err("[plant.motor]\nr_phase_ohm = -1.0\n");
        assert!(e.contains("plant.motor.r_phase_ohm"), "{e}");
        let e = parse("[plant.motr]\nx = 1\n").unwrap_err().to_string();
        assert!(e.contains("motr"), "{e}");
    }

    #[test]
    fn empty_file_gives_table1() {
        let r = parse("").unwrap().resolve().unwrap();
        assert_eq!(r.monitor.olm, OlmPtm::<f64>::table1());
        assert_eq!(r.monitor.ilm, IlmPtm::<f64>::table1());
        assert_eq!(r.monitor.t_m(), 0.004);
        let r = parse("[monitor]\n")
            .unwrap()
            .monitor
            .resolve::<f32>()
            .unwrap();
        assert_eq!(r.ilm, IlmPtm::<f32>::table1());
    }

    #[test]
    fn every_key_is_read() {
        let c = parse(
            "[monitor]\ntheta_sat = 0.5\nomega_sat_per_volt = 0.04\nalpha_sat = 100\n\
             p_a = 40.0\np_v = 200.0\nt_m = 0.002\nsupply_min_v = 5\nlat = 30\n\
             [monitor.olm]\nu_th = 0.005\n[monitor.ilm]\nu_th = 0.003\n",
        )
        .unwrap();
        let m = c.resolve().unwrap().monitor;
        let p = m.ilm.predictor.params();
        assert_eq!(
            *p,
            PredictorParams {
                theta_sat: 0.5,
                omega_sat_per_volt: 0.04,
                alpha_sat: 100.0,
                p_a: 40.0,
                p_v: 200.0,
                t_m: 0.002,
                supply_min_v: 5.0,
            }
        );
        assert_eq!(m.olm.predictor.params(), p);
        assert_eq!((m.olm.fdl.u_th(), m.olm.fdl.lat()), (0.005, 30));
        assert_eq!((m.ilm.fdl.u_th(), m.ilm.fdl.lat()), (0.003, 30));
    }

    #[test]
    fn unknown_keys_are_refused_with_their_name_and_line() {
        for (text, key) in [
            ("[monitor]\np_a = 40.0\np_x = 1.0\n", "p_x"),
            ("[monitor.olm]\nu_th = 0.1\nlat = 3\n", "lat"),
            ("[monitr]\n", "monitr"),
        ] {
            let e = parse(text).unwrap_err().to_string();
            assert!(e.starts_with("test.toml: "), "{e}");
            assert!(e.contains(&format!("`{key}`")), "{e}");
            assert!(e.contains("line"), "{e}");
        }
    }

    #[test]
    fn bad_values_name_their_key() {
        assert_eq!(
            resolve_err("[monitor]\np_a = -1.0\n"),
            "key `monitor.p_a`: parameter `p_a` must be positive"
        );
        assert!(
            resolve_err("[monitor]\np_a = 600.0\n")
                .starts_with("key `monitor.p_a` and `monitor.t_m`: p_a * t_m must be below 2")
        );
        assert!(
            resolve_err("[monitor]\np_a = 300.0\n")
                .starts_with("key `monitor.p_a` and `monitor.t_m`: p_a * t_m must be below 1")
        );
        assert!(
            resolve_err("[monitor]\np_v = 600.0\n")
                .starts_with("key `monitor.p_v` and `monitor.t_m`: p_v * t_m must be below 2")
        );
        assert_eq!(
            resolve_err("[monitor]\nt_m = nan\n"),
            "key `monitor.t_m`: parameter `t_m` must be finite"
        );
        assert_eq!(
            resolve_err("[monitor]\nalpha_sat = 0\n"),
            "key `monitor.alpha_sat`: parameter `alpha_sat` must be positive"
        );
        assert_eq!(
            resolve_err("[monitor]\ntheta_sat = inf\n"),
            "key `monitor.theta_sat`: parameter `theta_sat` must be finite"
        );
        assert_eq!(
            resolve_err("[monitor]\nomega_sat_per_volt = -0.1\n"),
            "key `monitor.omega_sat_per_volt`: parameter `omega_sat_per_volt` must be positive"
        );
        assert_eq!(
            resolve_err("[monitor.ilm]\nu_th = 0\n"),
            "key `monitor.ilm.u_th`: parameter `u_th` must be positive"
        );
        assert_eq!(
            resolve_err("[monitor.olm]\nu_th = -inf\n"),
            "key `monitor.olm.u_th`: parameter `u_th` must be finite"
        );
        assert_eq!(
            resolve_err("[monitor]\nlat = 0\n"),
            "key `monitor.lat`: parameter `lat` must be at least 1"
        );
        assert_eq!(
            resolve_err("[monitor]\nlat = -3\n"),
            "key `monitor.lat`: -3 is out of range (1 to 65535)"
        );
        assert_eq!(
            resolve_err("[monitor]\nlat = 70000\n"),
            "key `monitor.lat`: 70000 is out of range (1 to 65535)"
        );
        // Out of f32 range: refused as non-finite in single precision only.
        let c = parse("[monitor]\np_v = 1e300\n").unwrap();
        assert!(matches!(
            c.monitor.resolve::<f32>(),
            Err(ConfigError::Param {
                key: "monitor.p_v",
                ..
            })
        ));
    }

    #[test]
    fn wrong_types_are_parse_errors() {
        let e = parse("[monitor]\nlat = 40.5\n").unwrap_err().to_string();
        assert!(e.contains("lat") && e.contains("line 2"), "{e}");
        let e = parse("[monitor]\np_a = \"fast\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2"), "{e}");
    }
}
