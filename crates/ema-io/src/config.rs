//! The TOML configuration file.
//!
//! One file configures everything; each section is optional and every key
//! in it defaults. Unknown keys are errors, so a misspelt key is never
//! silently ignored. The sections are `[plant]` (`ema_plant::PlantConfig`),
//! `[control]` (`ema_control::ControlConfig`) and `[monitor]`: the keys the
//! lane's monitors share ([`LaneParams::KEYS`]), and one section per
//! monitor of the lane, named after it, with its own keys (for the
//! project's lane, [`ema_monitor::StandardLane`]):
//!
//! ```toml
//! [monitor]
//! theta_sat = 0.524                # rad, end stroke
//! k_v_omega = 0.037393             # rad/(s V), eq. (11)'s gain K_vw
//! omega_a_sat = 1.047              # rad/s, eq. (11)'s omega_aSAT
//! speed_limit_reading = "per_volt" # or "capped": how eq. (11) reads the two
//! alpha_sat = 121.671              # rad/s^2
//! p_a = 41.469                     # rad/s
//! p_v = 207.345                    # rad/s
//! t_m = 0.004                      # s
//! supply_min_v = 7.0               # V, supply readings at or below it are bad samples
//! lat = 40
//!
//! [monitor.olm]
//! u_th = 0.004
//!
//! [monitor.ilm]
//! u_th = 0.002
//! ```
//!
//! The monitor sections come from the lane's list ([`MonitorList`]): a
//! monitor added to the list has its section, with its keys, and nothing
//! here changes.
//!
//! `speed_limit_reading` says how eq. (11) is read
//! ([`SpeedLimitReading`]): `capped` (the default), `omega_SAT =
//! min(omega_a_sat, k_v_omega V_s)`, or `per_volt`, `omega_SAT =
//! k_v_omega V_s`. Left unset, `k_v_omega` is that reading's default: `omega_a_sat /
//! 28 V` per volt (so 1.047 / 28 = 0.037393, and an `omega_a_sat` given
//! moves it), Table 1's printed 0.733 capped. A key an earlier version
//! read (`omega_sat_per_volt`) is refused with what replaced it.
//!
//! Reading is in two steps, in the manner of a command line: [`EmaConfig`]
//! is the file as written (all keys optional), and [`EmaConfig::resolve`]
//! fills the defaults and validates every section (the monitors through
//! their builders), so an error names the key at fault (`monitor.p_a`).
//! `ema monitor` uses the `[monitor]` section of the same file that
//! `ema simulate` and `ema reproduce` read, and checks it whole as they do
//! ([`crate::load::parse_config_for`]): a file valid for one command is
//! valid for all.

use std::fmt;
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

use ema_monitor::{
    Float, LaneError, LaneParams, MonitorList, ParamError, SpeedLimitReading, StandardLane, table1,
};
use ema_sim::MonitorSetup;
use serde::de::{self, DeserializeSeed, MapAccess, Visitor};
use serde::{Deserialize, Deserializer};

/// The configuration file as written: every section and key optional.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, bound = "")]
pub struct EmaConfig<L: MonitorList<f64> = StandardLane<f64>> {
    /// `[plant]`: the actuator's physics (default: the reference actuator).
    #[serde(default)]
    pub plant: ema_plant::PlantConfig,
    /// `[control]`: the CON lane (default: designed from the plant).
    #[serde(default)]
    pub control: ema_control::ControlConfig,
    /// `[monitor]`: the lane's shared keys and each monitor's section.
    #[serde(default)]
    pub monitor: MonitorConfig<L>,
    /// `[dispersion]`: a campaign's dispersion model, as written (read by
    /// [`crate::dispersion::Dispersion::from_table`]; the runs of one
    /// simulation do not use it).
    #[serde(default)]
    pub dispersion: Option<toml::Table>,
}

impl<L: MonitorList<f64>> Default for EmaConfig<L> {
    fn default() -> Self {
        Self {
            plant: Default::default(),
            control: Default::default(),
            monitor: Default::default(),
            dispersion: None,
        }
    }
}

/// `[monitor]`: the keys the lane's monitors share (Table 1, the sample
/// time, the counter threshold, the supply floor), and each monitor's own
/// keys from its `[monitor.<name>]` section.
#[derive(Debug, Clone, PartialEq)]
pub struct MonitorConfig<L: MonitorList<f64> = StandardLane<f64>> {
    /// The real-valued keys of [`LaneParams::KEYS`] given (the Table 1
    /// parameters, the sample time `t_m`, the supply floor `supply_min_v`),
    /// in file order.
    pub lane: Vec<(&'static str, f64)>,
    /// Counter threshold `lat_PTM` of the monitors, 1 to 65535.
    pub lat: Option<i64>,
    /// The reading of eq. (11), `speed_limit_reading` (default
    /// [`SpeedLimitReading::Capped`]).
    pub reading: Option<SpeedLimitReading>,
    /// Each monitor's own keys as given: `(monitor, key, value)`, in file
    /// order; names and keys checked against the lane when read.
    pub own: Vec<(&'static str, &'static str, f64)>,
    _lane: PhantomData<L>,
}

impl<L: MonitorList<f64>> MonitorConfig<L> {
    /// The value given for the lane's key `key`, if any.
    pub fn get(&self, key: &str) -> Option<f64> {
        self.lane
            .iter()
            .rev()
            .find(|(k, _)| *k == key)
            .map(|&(_, v)| v)
    }
}

impl<L: MonitorList<f64>> Default for MonitorConfig<L> {
    fn default() -> Self {
        Self {
            lane: Vec::new(),
            lat: None,
            reading: None,
            own: Vec::new(),
            _lane: PhantomData,
        }
    }
}

/// The configuration with defaults filled in and every value validated.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedConfig<L: MonitorList<f64> = StandardLane<f64>> {
    /// The plant.
    pub plant: ema_plant::PlantParams,
    /// The CON lane (its gains designed from the plant where not set).
    pub control: ema_control::ControlParams,
    /// The monitors, in double precision.
    pub monitor: MonitorSetup<L>,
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
    #[error("{}", cause.at(path))]
    Parse {
        /// The file.
        path: PathBuf,
        /// Where and why.
        cause: TomlError,
    },
    /// A monitor parameter is refused.
    #[error("key `{key}`: {cause}")]
    Param {
        /// The key at fault, e.g. `monitor.p_a`.
        key: String,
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

impl<L: MonitorList<f64>> EmaConfig<L> {
    /// Parses the text of a configuration file; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: path.to_path_buf(),
            cause: TomlError::new(text, &e),
        })
    }

    /// Reads and parses a configuration file (its links followed as
    /// [`crate::fsio::open_input`] allows, at most
    /// [`crate::fsio::MAX_TEXT_INPUT_BYTES`]).
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = read_config_text(path).map_err(|cause| ConfigError::Read {
            path: path.to_path_buf(),
            cause,
        })?;
        Self::parse(&text, path)
    }

    /// Fills the defaults and validates every section, in file order
    /// (plant, control, monitors). The commands load a file through
    /// `load::parse_config`, which checks the whole configuration beside
    /// (the monitor sample time against the PWM period).
    pub fn resolve(&self) -> Result<ResolvedConfig<L>, ConfigError> {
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

impl<L: MonitorList<f64>> MonitorConfig<L> {
    /// The lane's parameters, defaults (Table 1) where a key is absent:
    /// `k_v_omega` unset is the reading's default for the `omega_a_sat`
    /// given ([`SpeedLimitReading::default_k_v_omega`], in `f64`, so that
    /// `F` rounds it once, as it rounds a value given). Not validated: the
    /// monitors' builders do that.
    pub fn lane<F: Float>(&self) -> Result<LaneParams<F>, ConfigError> {
        let mut lane = LaneParams::<F>::table1();
        let reading = self.reading.unwrap_or_default();
        let omega_a_sat = self.get("omega_a_sat").unwrap_or(table1::OMEGA_A_SAT_RAD_S);
        lane.predictor.speed_limit_reading = reading;
        lane.predictor.k_v_omega = F::from_f64(reading.default_k_v_omega(omega_a_sat));
        for &(key, value) in &self.lane {
            lane.set(key, F::from_f64(value));
        }
        if let Some(v) = self.lat {
            lane.lat = u16::try_from(v).map_err(|_| ConfigError::LatOutOfRange { value: v })?;
        }
        Ok(lane)
    }

    /// The lane's monitors in double precision, built through their
    /// validating builders; an error names the key at fault.
    pub fn resolve(&self) -> Result<MonitorSetup<L>, ConfigError> {
        let lane = self.lane::<f64>()?;
        let params = self.params::<f64, L>();
        MonitorSetup::new(lane, params).map_err(key_of)
    }

    /// The same monitors in the precision `F` (the list `M` has the same
    /// monitors as `L`, in `F`): what the flight build would run. In `f32`
    /// a value beyond its range becomes infinite and is refused as
    /// non-finite.
    pub fn resolve_in<F: Float, M: MonitorList<F>>(&self) -> Result<M, ConfigError> {
        let lane = self.lane::<F>()?;
        M::new(&lane, &self.params::<F, M>()).map_err(key_of)
    }

    /// Each monitor's own parameters: its defaults, with the keys given.
    fn params<F: Float, M: MonitorList<F>>(&self) -> M::Params {
        let mut params = M::default_params();
        for &(monitor, key, value) in &self.own {
            M::set_param(&mut params, monitor, key, F::from_f64(value));
        }
        params
    }
}

/// Reads the configuration file `path` whole: [`crate::fsio::read_text_input`].
pub(crate) fn read_config_text(path: &Path) -> std::io::Result<String> {
    crate::fsio::read_text_input(path, "a TOML configuration file")
}

/// A TOML error in one line: where (line and column, from its span in the
/// text) and what, without the snippet of the file and the caret that the
/// toml crate's own message spreads over five lines. A quoted part of the
/// message (the text of the file, echoed) is cut after
/// [`crate::csvtext::QUOTE_MAX_CHARS`] characters, and control characters
/// are escaped, so the message stays one short line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TomlError {
    /// Line and column, from 1 (the column in characters), if known.
    pub position: Option<(usize, usize)>,
    /// What is wrong.
    pub message: String,
}

impl TomlError {
    /// The error `e` of parsing `text`.
    pub fn new(text: &str, e: &toml::de::Error) -> Self {
        let position = e.span().map(|span| {
            let mut at = span.start.min(text.len());
            while !text.is_char_boundary(at) {
                at -= 1;
            }
            let before = &text[..at];
            let line_start = before.rfind('\n').map_or(0, |i| i + 1);
            (
                before.matches('\n').count() + 1,
                before[line_start..].chars().count() + 1,
            )
        });
        let message = plain_types(&one_line(e.message()));
        let message = match e.span().and_then(|span| key_at(text, span.start)) {
            Some(key) => format!("key `{}`: {message}", one_line(&key)),
            None => message,
        };
        TomlError { position, message }
    }

    /// `FILE, line L, column C: message` (`FILE: message` without a
    /// position).
    pub fn at(&self, path: &Path) -> String {
        match self.position {
            Some((line, column)) => format!(
                "{}, line {line}, column {column}: {}",
                path.display(),
                self.message
            ),
            None => format!("{}: {}", path.display(), self.message),
        }
    }
}

/// The key whose value starts at the byte `at` of `text`, as a whole key
/// (`monitor.lat`: the table header above it, then the key), when the
/// value follows `key =` on its line: the key of a value of the wrong
/// type, which the toml crate's message does not name.
fn key_at(text: &str, at: usize) -> Option<String> {
    let before = text.get(..at)?;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let (key, rest) = before[line_start..].split_once('=')?;
    let key = key.trim();
    let plain = |k: &str| {
        !k.is_empty()
            && k.split('.').all(|p| {
                !p.trim().is_empty()
                    && p.trim()
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            })
    };
    if !rest.trim().is_empty() || !plain(key) {
        return None;
    }
    let key: Vec<&str> = key.split('.').map(str::trim).collect();
    let table = before[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .and_then(|l| {
            let inner = l.trim_start_matches('[');
            let inner = &inner[..inner.find(']')?];
            plain(inner.trim()).then(|| inner.trim().to_string())
        });
    let key = key.join(".");
    Some(match table {
        Some(t) => format!(
            "{}.{key}",
            t.split('.').map(str::trim).collect::<Vec<_>>().join(".")
        ),
        None => key,
    })
}

/// The toml crate's type names as a user reads them: `expected i64` is
/// `expected an integer`, `expected f64` `expected a number`.
fn plain_types(message: &str) -> String {
    [
        ("expected i64", "expected an integer"),
        ("expected u64", "expected an integer"),
        ("expected u32", "expected an integer"),
        ("expected u16", "expected an integer"),
        ("expected f64", "expected a number"),
    ]
    .iter()
    .fold(message.to_string(), |m, (rust, plain)| {
        m.replace(rust, plain)
    })
}

/// `message` as one short line: line ends and control characters escaped,
/// every quoted part (in `"` or `` ` ``) cut after
/// [`crate::csvtext::QUOTE_MAX_CHARS`] characters with an ellipsis.
fn one_line(message: &str) -> String {
    let message = message.trim();
    let mut out = String::with_capacity(message.len().min(1024));
    let mut quote: Option<char> = None;
    let mut run = 0;
    for c in message.chars() {
        let inside = match quote {
            Some(q) if c == q => {
                quote = None;
                false
            }
            Some(_) => true,
            None => {
                if c == '"' || c == '`' {
                    quote = Some(c);
                    run = 0;
                }
                false
            }
        };
        if inside {
            run += 1;
            if run > crate::csvtext::QUOTE_MAX_CHARS {
                if run == crate::csvtext::QUOTE_MAX_CHARS + 1 {
                    out.push('…');
                }
                continue;
            }
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// The configuration key of a parameter a monitor refused.
fn key_of(e: LaneError) -> ConfigError {
    let field = e.error.field();
    let key = if e.own {
        format!("monitor.{}.{field}", e.monitor)
    } else {
        match e.error {
            // A product with the sample time is named with both of its
            // keys: the user may have changed either.
            ParamError::Unstable(_) | ParamError::UnstableIlmPositionLoop => {
                format!("monitor.{field}` and `monitor.t_m")
            }
            _ => format!("monitor.{field}"),
        }
    };
    ConfigError::Param {
        key,
        cause: e.error,
    }
}

/// The names a key may have, for an unknown key's message.
fn expected(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The keys of `[monitor]` an earlier version read, each with what
/// replaced it: a file written for it is refused with what to write.
pub const RETIRED_MONITOR_KEYS: [(&str, &str); 1] = [(
    "omega_sat_per_volt",
    "write `k_v_omega` (rad/(s V), eq. (11)'s gain K_vw) with `speed_limit_reading = \
     \"per_volt\"` instead: the same value then gives the same speed limit (the default \
     reading is now `capped`); `omega_a_sat` (rad/s) is new",
)];

/// A key that must be one of `names`; gives the one it is.
struct KeyOf<'a> {
    names: &'a [&'static str],
    what: &'a str,
    /// What the message adds for an unknown key (where it belongs).
    hint: Option<&'a dyn Fn(&str) -> String>,
    /// Keys no longer read, each with what replaced it.
    retired: &'a [(&'a str, &'a str)],
}

impl<'de> DeserializeSeed<'de> for KeyOf<'_> {
    type Value = &'static str;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<&'static str, D::Error> {
        d.deserialize_str(self)
    }
}

impl Visitor<'_> for KeyOf<'_> {
    type Value = &'static str;
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "a key of {}", self.what)
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<&'static str, E> {
        if let Some((_, instead)) = self.retired.iter().find(|(old, _)| *old == v) {
            return Err(E::custom(format_args!(
                "`{v}` is no longer a key of {}: {instead}",
                self.what
            )));
        }
        self.names.iter().copied().find(|n| *n == v).ok_or_else(|| {
            E::custom(format_args!(
                "unknown field `{v}` in {}, expected {}{}",
                self.what,
                expected(self.names),
                self.hint.map_or_else(String::new, |h| h(v))
            ))
        })
    }
}

/// One monitor's own section: its keys and numbers.
struct OwnSection<'a> {
    monitor: &'static str,
    keys: &'a [&'static str],
    what: String,
    own: &'a mut Vec<(&'static str, &'static str, f64)>,
}

impl<'de> DeserializeSeed<'de> for OwnSection<'_> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for OwnSection<'_> {
    type Value = ();
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "the section {}", self.what)
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        while let Some(key) = map.next_key_seed(KeyOf {
            names: self.keys,
            what: &self.what,
            hint: None,
            retired: &[],
        })? {
            let value: f64 = map.next_value()?;
            self.own.push((self.monitor, key, value));
        }
        Ok(())
    }
}

impl<'de, L: MonitorList<f64>> Deserialize<'de> for MonitorConfig<L> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_map(MonitorVisitor(PhantomData))
    }
}

struct MonitorVisitor<L>(PhantomData<L>);

impl<'de, L: MonitorList<f64>> Visitor<'de> for MonitorVisitor<L> {
    type Value = MonitorConfig<L>;
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("the section [monitor]")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<MonitorConfig<L>, A::Error> {
        let monitors: Vec<&'static str> = (0..L::LEN).filter_map(L::name).collect();
        let names: Vec<&'static str> = LaneParams::<f64>::KEYS
            .iter()
            .copied()
            .chain(monitors.iter().copied())
            .collect();
        let mut c = MonitorConfig::<L>::default();
        // A monitor's own key given in [monitor]: say which sections have it.
        let hint = |key: &str| {
            let owners: Vec<String> = monitors
                .iter()
                .filter(|m| own_keys::<L>(m).contains(&key))
                .map(|m| format!("[monitor.{m}]"))
                .collect();
            if owners.is_empty() {
                String::new()
            } else {
                format!(" (`{key}` is a key of {})", owners.join(" and "))
            }
        };
        while let Some(key) = map.next_key_seed(KeyOf {
            names: &names,
            what: "[monitor]",
            hint: Some(&hint),
            retired: &RETIRED_MONITOR_KEYS,
        })? {
            match key {
                k if k == LaneParams::<f64>::INTEGER_KEY => c.lat = Some(map.next_value()?),
                k if k == LaneParams::<f64>::READING_KEY => {
                    c.reading = Some(map.next_value::<Reading>()?.0);
                }
                k if LaneParams::<f64>::KEYS.contains(&k) => c.lane.push((k, map.next_value()?)),
                monitor => {
                    let keys: Vec<&'static str> = own_keys::<L>(monitor);
                    map.next_value_seed(OwnSection {
                        monitor,
                        keys: &keys,
                        what: format!("[monitor.{monitor}]"),
                        own: &mut c.own,
                    })?;
                }
            }
        }
        Ok(c)
    }
}

/// The value of `speed_limit_reading`: a reading's name.
struct Reading(SpeedLimitReading);

impl<'de> Deserialize<'de> for Reading {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_str(ReadingVisitor)
    }
}

struct ReadingVisitor;

impl Visitor<'_> for ReadingVisitor {
    type Value = Reading;
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&readings())
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<Reading, E> {
        SpeedLimitReading::from_name(v).map(Reading).ok_or_else(|| {
            E::custom(format_args!(
                "unknown reading `{v}` of eq. (11), expected {}",
                readings()
            ))
        })
    }
}

/// The readings' names, for a message: "`per_volt` or `capped`".
fn readings() -> String {
    SpeedLimitReading::ALL
        .map(|r| format!("`{}`", r.as_str()))
        .join(" or ")
}

/// The own keys of the monitor named `monitor` in the list `L`.
fn own_keys<L: MonitorList<f64>>(monitor: &str) -> Vec<&'static str> {
    (0..L::LEN)
        .find(|&i| L::name(i) == Some(monitor))
        .and_then(L::own_params)
        .map(|params| params.iter().map(|p| p.key).collect())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use ema_monitor::{IlmPtm, OlmPtm, PredictorParams, SpeedLimitReading};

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
        assert_eq!(r.monitor.monitors().0.fdl.lat(), 30);
        let e = resolve_err("[plant.motor]\nr_phase_ohm = -1.0\n");
        assert!(e.contains("plant.motor.r_phase_ohm"), "{e}");
        let e = parse("[plant.motr]\nx = 1\n").unwrap_err().to_string();
        assert!(e.contains("motr"), "{e}");
    }

    #[test]
    fn empty_file_gives_table1() {
        let r = parse("").unwrap().resolve().unwrap();
        assert_eq!(r.monitor.monitors().0, OlmPtm::<f64>::table1());
        assert_eq!(r.monitor.monitors().1, IlmPtm::<f64>::table1());
        assert_eq!(r.monitor.t_m(), 0.004);
        let r = parse("[monitor]\n")
            .unwrap()
            .monitor
            .resolve_in::<f32, StandardLane<f32>>()
            .unwrap();
        assert_eq!(r.1, IlmPtm::<f32>::table1());
    }

    #[test]
    fn every_key_is_read() {
        let c = parse(
            "[monitor]\ntheta_sat = 0.5\nk_v_omega = 0.04\nomega_a_sat = 0.9\n\
             speed_limit_reading = \"capped\"\nalpha_sat = 100\n\
             p_a = 40.0\np_v = 200.0\nt_m = 0.002\nsupply_min_v = 5\nlat = 30\n\
             [monitor.olm]\nu_th = 0.005\n[monitor.ilm]\nu_th = 0.003\n",
        )
        .unwrap();
        let m = *c.resolve().unwrap().monitor.monitors();
        let p = m.1.predictor.params();
        assert_eq!(
            *p,
            PredictorParams {
                theta_sat: 0.5,
                k_v_omega: 0.04,
                omega_a_sat: 0.9,
                speed_limit_reading: SpeedLimitReading::Capped,
                alpha_sat: 100.0,
                p_a: 40.0,
                p_v: 200.0,
                t_m: 0.002,
                supply_min_v: 5.0,
            }
        );
        assert_eq!(m.0.predictor.params(), p);
        assert_eq!((m.0.fdl.u_th(), m.0.fdl.lat()), (0.005, 30));
        assert_eq!((m.1.fdl.u_th(), m.1.fdl.lat()), (0.003, 30));
    }

    /// Eq. (11)'s reading: per volt by default, `k_v_omega` unset at the
    /// reading's default (per volt from the `omega_a_sat` given), set as
    /// given under either; the defaults bit for bit those of Table 1.
    #[test]
    fn the_speed_limit_reading_and_its_defaults() {
        let lane = |text: &str| {
            parse(text)
                .unwrap()
                .monitor
                .lane::<f64>()
                .unwrap()
                .predictor
        };
        // The default: capped, Table 1 as printed.
        let c = lane("");
        assert_eq!(c, PredictorParams::table1());
        assert_eq!(c.speed_limit_reading, SpeedLimitReading::Capped);
        assert_eq!(lane("[monitor]\nspeed_limit_reading = \"capped\"\n"), c);
        assert_eq!(c, PredictorParams::table1_read(SpeedLimitReading::Capped));
        assert_eq!((c.k_v_omega, c.omega_a_sat), (0.733, 1.047));
        assert_eq!(c.omega_sat(19.6), 1.047);
        let p = lane("[monitor]\nspeed_limit_reading = \"per_volt\"\n");
        assert_eq!(p.speed_limit_reading, SpeedLimitReading::PerVolt);
        assert_eq!(p.k_v_omega.to_bits(), (1.047_f64 / 28.0).to_bits());
        assert_eq!(p.omega_sat(28.0), 1.047);
        // omega_a_sat moves the default gain per volt, not capped.
        let m = lane("[monitor]\nomega_a_sat = 1.4\nspeed_limit_reading = \"per_volt\"\n");
        assert_eq!((m.k_v_omega, m.omega_a_sat), (1.4 / 28.0, 1.4));
        let m = lane("[monitor]\nomega_a_sat = 1.4\n");
        assert_eq!((m.k_v_omega, m.omega_a_sat), (0.733, 1.4));
        // A gain given is the gain used, under either reading, wherever it
        // stands in the file.
        for reading in ["per_volt", "capped"] {
            let m = lane(&format!(
                "[monitor]\nk_v_omega = 0.04\nspeed_limit_reading = \"{reading}\"\n"
            ));
            assert_eq!(m.k_v_omega, 0.04);
            assert_eq!(m.speed_limit_reading.as_str(), reading);
        }
        // In f32, as Table 1 in f32.
        let f = parse("[monitor]\nspeed_limit_reading = \"capped\"\n")
            .unwrap()
            .monitor
            .resolve_in::<f32, StandardLane<f32>>()
            .unwrap();
        assert_eq!(
            *f.0.predictor.params(),
            PredictorParams::<f32>::table1_read(SpeedLimitReading::Capped)
        );
    }

    #[test]
    fn a_bad_reading_and_a_retired_key_are_refused_with_what_to_write() {
        let e = parse("[monitor]\nspeed_limit_reading = \"fast\"\n")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "test.toml, line 2, column 23: key `monitor.speed_limit_reading`: unknown reading \
             `fast` of eq. (11), expected `per_volt` or `capped`"
        );
        let e = parse("[monitor]\nspeed_limit_reading = 1\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("key `monitor.speed_limit_reading`: invalid type: integer `1`, expected `per_volt` or `capped`"),
            "{e}"
        );
        let e = parse("[monitor]\np_a = 40.0\nomega_sat_per_volt = 0.037393\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(
                "test.toml, line 3, column 1: `omega_sat_per_volt` is no longer a key of \
                 [monitor]: write `k_v_omega` (rad/(s V), eq. (11)'s gain K_vw) with `speed_limit_reading"
            ),
            "{e}"
        );
        assert!(e.contains("`omega_a_sat` (rad/s) is new"), "{e}");
        assert!(!e.contains('\n'), "{e}");
    }

    #[test]
    fn unknown_keys_are_refused_with_their_name_and_line() {
        for (text, key) in [
            ("[monitor]\np_a = 40.0\np_x = 1.0\n", "p_x"),
            ("[monitor.olm]\nu_th = 0.1\nlat = 3\n", "lat"),
            ("[monitr]\n", "monitr"),
        ] {
            let e = parse(text).unwrap_err().to_string();
            assert!(e.starts_with("test.toml, line "), "{e}");
            assert!(!e.contains('\n'), "one line: {e}");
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
            resolve_err("[monitor]\nk_v_omega = -0.1\n"),
            "key `monitor.k_v_omega`: parameter `k_v_omega` must be positive"
        );
        assert_eq!(
            resolve_err("[monitor]\nomega_a_sat = 0\nspeed_limit_reading = \"capped\"\n"),
            "key `monitor.omega_a_sat`: parameter `omega_a_sat` must be positive"
        );
        // Per volt, the default k_v_omega comes from omega_a_sat: the error
        // names the key given.
        assert_eq!(
            resolve_err("[monitor]\nomega_a_sat = nan\n"),
            "key `monitor.omega_a_sat`: parameter `omega_a_sat` must be finite"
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
            "key `monitor.lat`: parameter `lat` must be an integer from 3 to 1000"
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
            c.monitor.resolve_in::<f32, StandardLane<f32>>(),
            Err(ConfigError::Param { ref key, .. }) if key == "monitor.p_v"
        ));
    }

    /// A TOML error is one line, `FILE, line L, column C: message`: no
    /// snippet of the file, no caret, a long echoed string cut, control
    /// characters escaped; the column counts characters.
    #[test]
    fn a_monitor_s_key_in_monitor_says_where_it_belongs() {
        let e = parse("[monitor]\nu_th = 0.003\n").unwrap_err().to_string();
        assert!(
            e.contains("(`u_th` is a key of [monitor.olm] and [monitor.ilm])"),
            "{e}"
        );
        let e = parse("[monitor]\nlat = 40.5\n").unwrap_err().to_string();
        assert!(
            e.contains("expected an integer") && !e.contains("i64"),
            "{e}"
        );
    }

    #[test]
    fn toml_errors_are_one_short_line() {
        let long = "x".repeat(5000);
        let text = format!("[monitor]\n# é\nlat = \"{long}\"\n");
        let e = parse(&text).unwrap_err().to_string();
        assert!(
            e.starts_with("test.toml, line 3, column 7: key `monitor.lat`: invalid type: string"),
            "{e}"
        );
        assert!(!e.contains('\n') && e.chars().count() < 200, "{e}");
        let text = format!("[monitor]\n\"{long}\" = 1\n");
        let e = parse(&text).unwrap_err().to_string();
        assert!(
            e.starts_with("test.toml, line 2, column 1: unknown field `xxx"),
            "{e}"
        );
        assert!(!e.contains('\n') && e.chars().count() < 400, "{e}");
        let e = parse("[monitor]\nlat = 1\n    ééé = 2\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("test.toml, line 3, column 5: "), "{e}");
        assert_eq!(one_line("a\tb `cc`"), "a\\tb `cc`");
    }

    #[test]
    fn wrong_types_are_parse_errors() {
        let e = parse("[monitor]\nlat = 40.5\n").unwrap_err().to_string();
        assert!(
            e.contains("lat") && e.starts_with("test.toml, line 2, column 7: "),
            "{e}"
        );
        let e = parse("[monitor]\np_a = \"fast\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2"), "{e}");
    }
}
