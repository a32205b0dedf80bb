//! From a configuration file to what a run needs: the [`SimConfig`], and
//! the parameters as used, for `summary.json`.
//!
//! The configuration file is read here and only here ([`load_config`]).

use std::path::{Path, PathBuf};

use ema_monitor::{LaneParams, MonitorList, SpeedLimitReading};
use ema_sim::{Fidelity, MonitorSetup, SimConfig};

use crate::config::{EmaConfig, TomlError, read_config_text};

/// A configuration file that cannot be used; the message names the file
/// and the key.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SetupError {
    /// The file cannot be read.
    #[error("{}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// Not valid TOML, an unknown key or a value of the wrong type (the
    /// message gives the line, column and key): `FILE, line L, column C:
    /// why`.
    #[error("{}", cause.at(path))]
    Parse {
        /// The file.
        path: PathBuf,
        /// Where and why.
        cause: TomlError,
    },
    /// A value is refused (the message names the key).
    #[error("{}: {message}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Which key and why.
        message: String,
    },
}

/// The dispersion model of a campaign on `plant`: the `[dispersion]`
/// section of the configuration text `text` (a `--config` file's, `None`
/// without one), or [`crate::dispersion::Dispersion::builtin`] where it has
/// none; the error names the file and the key.
pub fn dispersion(
    text: Option<&str>,
    path: Option<&Path>,
    plant: &ema_plant::PlantParams,
) -> Result<crate::dispersion::Dispersion, SetupError> {
    let (Some(text), Some(path)) = (text, path) else {
        return Ok(crate::dispersion::Dispersion::builtin());
    };
    let file = parse_file::<ema_monitor::StandardLane<f64>>(text, path)?;
    match &file.dispersion {
        None => Ok(crate::dispersion::Dispersion::builtin()),
        Some(table) => crate::dispersion::Dispersion::from_table(table, plant).map_err(|message| {
            SetupError::Invalid {
                path: path.to_path_buf(),
                message,
            }
        }),
    }
}

/// The reference actuator with the Table 1 monitors.
pub fn reference(fidelity: Fidelity, seed: u64) -> SimConfig {
    SimConfig::reference(fidelity, seed)
}

/// Reads a configuration file (`[plant]`, `[control]`, `[monitor]`) and
/// resolves it over the reference actuator: the control design follows a
/// changed plant unless `[control]` overrides it. Every value is validated;
/// an error names the file and the key.
pub fn load_config(path: &Path, fidelity: Fidelity, seed: u64) -> Result<SimConfig, SetupError> {
    read_config(path, fidelity, seed).map(|(cfg, _)| cfg)
}

/// [`load_config`], and the file's text as read (for `summary.json`, so a
/// run records exactly the configuration it was given).
pub fn read_config(
    path: &Path,
    fidelity: Fidelity,
    seed: u64,
) -> Result<(SimConfig, String), SetupError> {
    read_config_for(path, fidelity, seed)
}

/// [`read_config`] for the MON lane of the monitors `L`.
pub fn read_config_for<L: MonitorList<f64>>(
    path: &Path,
    fidelity: Fidelity,
    seed: u64,
) -> Result<(SimConfig<L>, String), SetupError> {
    let text = read_config_text(path).map_err(|source| SetupError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let cfg = parse_config_for(&text, path, fidelity, seed)?;
    Ok((cfg, text))
}

/// The configuration of a run: the `--config` file's (with its text, for
/// `summary.json`) when one is given, the reference actuator otherwise.
pub fn config_or_reference(
    path: Option<&Path>,
    fidelity: Fidelity,
    seed: u64,
) -> Result<(SimConfig, Option<String>), SetupError> {
    config_or_reference_for(path, fidelity, seed)
}

/// Where a configuration comes from: a file, or a text held in memory (a
/// caller's own table, such as the Python bindings' dict), named `label`
/// in errors as a file is named by its path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ConfigSource {
    /// A TOML file.
    File(PathBuf),
    /// A TOML text.
    Text {
        /// What errors call it.
        label: PathBuf,
        /// The text.
        text: String,
    },
}

impl ConfigSource {
    /// The file, or the label of the text.
    #[must_use]
    pub fn path(&self) -> &Path {
        match self {
            Self::File(path) => path,
            Self::Text { label, .. } => label,
        }
    }

    /// The file, if the configuration is one.
    #[must_use]
    pub fn file(&self) -> Option<&Path> {
        match self {
            Self::File(path) => Some(path),
            Self::Text { .. } => None,
        }
    }

    /// The TOML text: the file's as read, or the text.
    pub fn read(&self) -> Result<String, SetupError> {
        match self {
            Self::File(path) => read_config_text(path).map_err(|source| SetupError::Read {
                path: path.clone(),
                source,
            }),
            Self::Text { text, .. } => Ok(text.clone()),
        }
    }
}

/// [`config_or_reference_for`] from a file or a text: the configuration
/// and its text, or the reference actuator without one.
pub fn config_from<L: MonitorList<f64>>(
    source: Option<&ConfigSource>,
    fidelity: Fidelity,
    seed: u64,
) -> Result<(SimConfig<L>, Option<String>), SetupError> {
    match source {
        Some(source) => {
            let text = source.read()?;
            let cfg = parse_config_for(&text, source.path(), fidelity, seed)?;
            Ok((cfg, Some(text)))
        }
        None => Ok((
            SimConfig::reference_with(MonitorSetup::default(), fidelity, seed),
            None,
        )),
    }
}

/// [`config_or_reference`] for the MON lane of the monitors `L`.
pub fn config_or_reference_for<L: MonitorList<f64>>(
    path: Option<&Path>,
    fidelity: Fidelity,
    seed: u64,
) -> Result<(SimConfig<L>, Option<String>), SetupError> {
    match path {
        Some(path) => read_config_for(path, fidelity, seed).map(|(cfg, text)| (cfg, Some(text))),
        None => Ok((
            SimConfig::reference_with(MonitorSetup::default(), fidelity, seed),
            None,
        )),
    }
}

/// [`load_config`] on the text of the file; `path` names it in errors.
pub fn parse_config(
    text: &str,
    path: &Path,
    fidelity: Fidelity,
    seed: u64,
) -> Result<SimConfig, SetupError> {
    parse_config_for(text, path, fidelity, seed)
}

/// [`parse_config`] for the MON lane of the monitors `L`.
pub fn parse_config_for<L: MonitorList<f64>>(
    text: &str,
    path: &Path,
    fidelity: Fidelity,
    seed: u64,
) -> Result<SimConfig<L>, SetupError> {
    resolve_file(parse_file(text, path)?, path, fidelity, seed)
}

/// The configuration of `text`, a `--config` file's text as read (`None`:
/// the reference actuator, as [`config_or_reference`] gives it), with
/// eq. (11) read as `reading`, as if its `[monitor]` section said
/// `speed_limit_reading = "<reading>"`: `k_v_omega`, unless the file sets
/// it, then takes that reading's default. What `ema reproduce` runs its
/// second Table 2 on. `path` names the file in errors.
pub fn with_speed_limit_reading_for<L: MonitorList<f64>>(
    text: Option<&str>,
    path: &Path,
    reading: SpeedLimitReading,
    fidelity: Fidelity,
    seed: u64,
) -> Result<SimConfig<L>, SetupError> {
    let mut file = parse_file::<L>(text.unwrap_or(""), path)?;
    file.monitor.reading = Some(reading);
    resolve_file(file, path, fidelity, seed)
}

/// The file as written.
fn parse_file<L: MonitorList<f64>>(text: &str, path: &Path) -> Result<EmaConfig<L>, SetupError> {
    toml::from_str(text).map_err(|e| SetupError::Parse {
        path: path.to_path_buf(),
        cause: TomlError::new(text, &e),
    })
}

/// The file resolved and the whole configuration checked.
fn resolve_file<L: MonitorList<f64>>(
    file: EmaConfig<L>,
    path: &Path,
    fidelity: Fidelity,
    seed: u64,
) -> Result<SimConfig<L>, SetupError> {
    let resolved = file.resolve().map_err(|e| SetupError::Invalid {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let cfg = SimConfig {
        plant: resolved.plant,
        control: resolved.control,
        monitor: resolved.monitor,
        fidelity,
        seed,
        fail_safe_on_detection: true,
    };
    // What only the whole configuration can tell (the monitor sample time
    // against the PWM period, the CON-lane rate), before anything is run
    // or written.
    cfg.validate().map_err(|e| SetupError::Invalid {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    Ok(cfg)
}

/// The monitor parameters as a JSON object, keyed as in the configuration
/// file: the lane's keys, then one object per monitor with its own keys
/// (the monitor library has no serde).
pub fn monitor_json<L: MonitorList<f64>>(m: &MonitorSetup<L>) -> serde_json::Value {
    let lane = m.lane();
    let mut out = serde_json::Map::new();
    for key in LaneParams::<f64>::KEYS {
        // `lat` as the integer it is, the reading as its name, the others
        // as numbers.
        let value = if key == LaneParams::<f64>::INTEGER_KEY {
            serde_json::json!(lane.lat)
        } else if let Some(name) = lane.text(key) {
            serde_json::json!(name)
        } else {
            serde_json::json!(lane.get(key))
        };
        out.insert(key.to_string(), value);
    }
    for info in m.info() {
        let own: serde_json::Map<String, serde_json::Value> = info
            .params
            .iter()
            .map(|k| {
                (
                    k.key.to_string(),
                    serde_json::json!(m.param(info.name, k.key)),
                )
            })
            .collect();
        out.insert(info.name.to_string(), serde_json::Value::Object(own));
    }
    serde_json::Value::Object(out)
}

/// The parameters of a run as used: `plant`, `control`, `monitor`,
/// `fidelity` (for `summary.json`).
pub fn configuration_json<L: MonitorList<f64>>(cfg: &SimConfig<L>) -> serde_json::Value {
    serde_json::json!({
        "plant": serde_json::to_value(&cfg.plant).unwrap_or(serde_json::Value::Null),
        "control": serde_json::to_value(cfg.control).unwrap_or(serde_json::Value::Null),
        "monitor": monitor_json(&cfg.monitor),
        "fidelity": cfg.fidelity.as_str(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<SimConfig, SetupError> {
        parse_config(text, Path::new("c.toml"), Fidelity::Averaged, 3)
    }

    #[test]
    fn empty_file_is_the_reference() {
        let cfg = parse("").unwrap();
        let r = reference(Fidelity::Averaged, 3);
        assert_eq!(cfg.plant, r.plant);
        assert_eq!(cfg.control, r.control);
        assert_eq!(cfg.monitor, r.monitor);
        assert_eq!(cfg.seed, 3);
    }

    /// `summary.json`'s `monitor`: every key of `[monitor]`, eq. (11)'s
    /// reading by its name.
    #[test]
    fn the_monitor_keys_as_json() {
        let j = monitor_json(
            &parse("[monitor]\nspeed_limit_reading = \"per_volt\"\n")
                .unwrap()
                .monitor,
        );
        assert_eq!(j["k_v_omega"], 1.047 / 28.0);
        assert_eq!(j["omega_a_sat"], 1.047);
        assert_eq!(j["speed_limit_reading"], "per_volt");
        assert_eq!(j["lat"], 40);
        assert!(j.get("omega_sat_per_volt").is_none());
        let keys: Vec<&String> = j.as_object().unwrap().keys().collect();
        assert_eq!(
            keys[..10],
            LaneParams::<f64>::KEYS
                .map(String::from)
                .iter()
                .collect::<Vec<_>>()[..]
        );
        let j = monitor_json(
            &parse("[monitor]\nspeed_limit_reading = \"capped\"\n")
                .unwrap()
                .monitor,
        );
        assert_eq!(j["speed_limit_reading"], "capped");
        assert_eq!(j["k_v_omega"], 0.733);
    }

    /// The same file under the other reading: as if it said so; a gain it
    /// sets is kept.
    #[test]
    fn a_file_under_the_other_reading() {
        let under = |text: Option<&str>, r| {
            with_speed_limit_reading_for::<ema_monitor::StandardLane<f64>>(
                text,
                Path::new("c.toml"),
                r,
                Fidelity::Averaged,
                3,
            )
            .unwrap()
        };
        let capped = under(None, SpeedLimitReading::Capped);
        let p = capped.monitor.lane().predictor;
        assert_eq!(
            p,
            ema_monitor::PredictorParams::table1_read(SpeedLimitReading::Capped)
        );
        assert_eq!(capped.plant, reference(Fidelity::Averaged, 3).plant);
        let text = "[monitor]\nlat = 30\nspeed_limit_reading = \"capped\"\n";
        let back = under(Some(text), SpeedLimitReading::PerVolt);
        assert_eq!(
            back.monitor.lane().predictor,
            ema_monitor::PredictorParams::table1_read(SpeedLimitReading::PerVolt)
        );
        assert_eq!(back.monitor.lane().lat, 30);
        let kept = under(
            Some("[monitor]\nk_v_omega = 0.05\n"),
            SpeedLimitReading::Capped,
        );
        assert_eq!(kept.monitor.lane().predictor.k_v_omega, 0.05);
        let e = with_speed_limit_reading_for::<ema_monitor::StandardLane<f64>>(
            Some("[monitor]\nlat = 0\n"),
            Path::new("c.toml"),
            SpeedLimitReading::Capped,
            Fidelity::Averaged,
            3,
        )
        .unwrap_err();
        assert!(e.to_string().contains("lat"), "{e}");
    }

    #[test]
    fn sections_are_applied() {
        let cfg = parse("[monitor]\nlat = 50\n[monitor.ilm]\nu_th = 0.003\n").unwrap();
        assert_eq!(cfg.monitor.lane().lat, 50);
        assert_eq!(cfg.monitor.param("ilm", "u_th"), Some(0.003));
        assert_eq!(cfg.monitor.param("olm", "u_th"), Some(0.004));
    }

    #[test]
    fn errors_name_the_file_and_key() {
        let e = |t: &str| parse(t).unwrap_err().to_string();
        let m = e("[monitr]\nlat = 1\n");
        assert_eq!(
            m,
            "c.toml, line 1, column 2: unknown field `monitr`, expected one of `plant`, \
             `control`, `monitor`, `dispersion`"
        );
        let m = e("[monitor]\np_a = -1.0\n");
        assert!(m.starts_with("c.toml: ") && m.contains("p_a"), "{m}");
        let m = e("[monitor]\nlat = 0\n");
        assert!(m.contains("lat"), "{m}");
        let m = e("[plant.motor]\nr_phase_ohm = -2.0\n");
        assert!(m.contains("plant.motor.r_phase_ohm"), "{m}");
        let m = e("[plant]\nmotr = 1\n");
        assert!(m.contains("motr"), "{m}");
        let m = e("[monitor\n");
        assert!(m.starts_with("c.toml, line 1, column "), "{m}");
        assert!(
            !m.contains('\n') && !m.contains('^'),
            "one line, no snippet: {m}"
        );
        let m = e("[monitor]\nlat = \"x\"\n");
        assert_eq!(
            m,
            "c.toml, line 2, column 7: key `monitor.lat`: invalid type: string \"x\", expected an integer"
        );
        // Refused when the file is read, not when a run starts: a sample
        // time that is not a whole number of PWM periods, a threshold of a
        // whole stroke.
        let m = e("[monitor]\nt_m = 0.00402\n");
        assert!(
            m.starts_with("c.toml: ") && m.contains("monitor.t_m"),
            "{m}"
        );
        let m = e("[monitor.olm]\nu_th = 4\n");
        assert!(
            m.contains("monitor.olm.u_th") && m.contains("below 1"),
            "{m}"
        );
        // A number echoed from the file is written short, from every
        // section (not 330 digits for 1e-300, nor 309 for -1e308).
        for (text, key) in [
            ("[monitor]\nt_m = 1e-300\n", "monitor.t_m"),
            (
                "[control]\nflux_linkage_wb = -1e308\n",
                "control.flux_linkage_wb",
            ),
            (
                "[plant.supply]\nnominal_voltage_v = 1e-300\n",
                "plant.supply.nominal_voltage_v",
            ),
            ("[plant.drive]\npwm_frequency_hz = 1e300\n", "plant.drive"),
        ] {
            let m = e(text);
            assert!(m.contains(key), "{text}: {m}");
            assert!(m.len() < 400 && !m.contains("00000000"), "{text}: {m}");
        }
        let err = load_config(Path::new("no/such.toml"), Fidelity::Averaged, 0).unwrap_err();
        assert_eq!(err.to_string(), "no/such.toml");
        assert!(std::error::Error::source(&err).is_some(), "the I/O error");
    }
}
