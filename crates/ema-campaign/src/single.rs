//! One run as `ema simulate` makes it, from its request to its result and
//! `summary.json`: one code path for the command line and for any other
//! caller (the Python bindings to come), so that both give the same bytes.
//!
//! [`prepare`] checks everything before the simulation (the faults, the
//! run length, the configuration and its dispersion, the profile) and
//! gathers the warnings a user should see; [`run`] simulates and builds
//! the summary. An error names the flag it comes from
//! ([`RequestError::flag`]: `--fault`, `--config`, ...), as the command
//! line shows it.

use std::path::PathBuf;

use ema_io::load::ConfigSource;
use ema_io::output::{RunDescription, Summary};
use ema_io::{load, profile};
use ema_monitor::MonitorList;
use ema_sim::{CommandProfile, Fault, FaultSchedule, Fidelity, SimConfig, SimResult, Timeseries};

use crate::cases::Case;

/// The command of a run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ProfileSpec {
    /// The trainer profile.
    Trainer,
    /// The manoeuvre a campaign generates from this seed
    /// ([`crate::manoeuvre::generate`]).
    Manoeuvre(u64),
    /// A CSV file.
    Csv(PathBuf),
}

impl ProfileSpec {
    /// `trainer`, `manoeuvre:SEED` or a CSV file's path.
    pub fn parse(s: &str) -> Result<Self, RequestError> {
        if s == "trainer" {
            return Ok(Self::Trainer);
        }
        if let Some(seed) = s.strip_prefix("manoeuvre:") {
            return seed.parse().map(Self::Manoeuvre).map_err(|_| {
                RequestError::new(
                    format!("--profile {s}"),
                    format!(
                        "expected manoeuvre:SEED with SEED a whole number from 0 to {}",
                        u64::MAX
                    ),
                )
            });
        }
        Ok(Self::Csv(PathBuf::from(s)))
    }
}

/// What a run is asked to be: the flags of `ema simulate`.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// The paper's case whose faults it injects.
    pub case: Case,
    /// More faults, as `--fault` specs.
    pub faults: Vec<String>,
    /// The command.
    pub profile: ProfileSpec,
    /// The run length, s (`None`: the profile's).
    pub duration_s: Option<f64>,
    /// The seed.
    pub seed: u64,
    /// The fidelity.
    pub fidelity: Fidelity,
    /// The configuration (a file, or a text).
    pub config: Option<ConfigSource>,
    /// Whether the plant is dispersed as a campaign's run of this seed.
    pub dispersed: bool,
    /// Whether a PTM's flag leaves the fail-safe mode off.
    pub no_fail_safe: bool,
}

/// A request that cannot run: the flag at fault and why.
#[derive(Debug, thiserror::Error)]
#[error("{flag}")]
pub struct RequestError {
    /// The flag, as the command line names it (`--config`, `--profile
    /// FILE (its length is the run length)`).
    pub flag: String,
    /// Why.
    #[source]
    pub cause: Box<dyn std::error::Error + Send + Sync>,
}

impl RequestError {
    /// The error `cause` of the flag `flag`.
    pub fn new(
        flag: impl Into<String>,
        cause: impl Into<Box<dyn std::error::Error + Send + Sync>>,
    ) -> Self {
        Self {
            flag: flag.into(),
            cause: cause.into(),
        }
    }
}

/// A request checked and resolved, ready to run.
#[derive(Debug, Clone)]
pub struct Prepared<L: MonitorList<f64>> {
    /// The configuration (dispersed where asked).
    pub cfg: SimConfig<L>,
    /// The configuration file's text.
    pub config_toml: Option<String>,
    /// The command.
    pub profile: CommandProfile,
    /// The command as `summary.json` names it.
    pub profile_name: String,
    /// The case.
    pub case: Case,
    /// Whether faults were added to the case's.
    pub extra_faults: bool,
    /// Every fault.
    pub schedule: FaultSchedule,
    /// The run length, s.
    pub duration_s: f64,
    /// What the user should be told (a demand beyond the stroke, faults
    /// that overlap or come after the end).
    pub warnings: Vec<String>,
}

/// Checks and resolves `req` (nothing is simulated).
pub fn prepare<L: MonitorList<f64>>(req: &Request) -> Result<Prepared<L>, RequestError> {
    let extra: Vec<Fault> = req
        .faults
        .iter()
        .map(|s| s.parse::<Fault>())
        .collect::<Result<_, _>>()
        .map_err(|e| RequestError::new("--fault", e))?;
    if let Some(d) = req.duration_s
        && !(d.is_finite() && d > 0.0)
    {
        return Err(RequestError::new(
            "--duration",
            format!("`{d}` must be a finite number of seconds > 0"),
        ));
    }
    let (mut cfg, config_toml) =
        load::config_from::<L>(req.config.as_ref(), req.fidelity, req.seed)
            .map_err(|e| RequestError::new("--config", e))?;
    if req.dispersed {
        let d = load::dispersion(
            config_toml.as_deref(),
            req.config.as_ref().map(ConfigSource::path),
            &cfg.plant,
        )
        .map_err(|e| RequestError::new("--config", e))?;
        let values = crate::montecarlo::draw_dispersion(&d, req.seed);
        cfg.plant = d.apply(&cfg.plant, &values);
    }
    if req.no_fail_safe {
        cfg.fail_safe_on_detection = false;
    }
    let (profile, profile_name) = match &req.profile {
        ProfileSpec::Trainer => (profile::trainer(), "trainer".to_string()),
        ProfileSpec::Manoeuvre(seed) => (
            crate::manoeuvre::generate(*seed),
            format!("manoeuvre:{seed}"),
        ),
        ProfileSpec::Csv(path) => (
            profile::load_csv(path).map_err(|e| RequestError::new("--profile", e))?,
            path.display().to_string(),
        ),
    };
    let mut warnings = Vec::new();
    let theta_sat = cfg.plant.structure.theta_sat_rad;
    if let Some(peak) = profile::beyond_end_stroke(&profile, theta_sat) {
        warnings.push(format!(
            "--profile demands up to {} rad, beyond the end stroke ±{theta_sat:.3} rad: the \
             actuator will sit on its end stop there",
            if peak.abs() < 1e6 {
                format!("{peak:.3}")
            } else {
                ema_num::Num(peak).to_string()
            }
        ));
    }
    let mut schedule: FaultSchedule = req.case.schedule();
    for f in &extra {
        schedule.push(*f);
    }
    for w in schedule.overlaps() {
        warnings.push(w.to_string());
    }
    let duration_s = req.duration_s.unwrap_or_else(|| profile.duration_s());
    // The run length comes from --duration or from the profile: a length
    // the loop would refuse is that flag's error, found now.
    ema_sim::run_periods(&cfg, duration_s).map_err(|e| {
        RequestError::new(
            match req.duration_s {
                Some(_) => "--duration".to_string(),
                None => format!("--profile {profile_name} (its length is the run length)"),
            },
            e,
        )
    })?;
    for f in schedule.faults().iter().filter(|f| f.time_s >= duration_s) {
        warnings.push(format!(
            "the fault {} is at or after the end of the run ({} s): it is not injected",
            f.message(),
            ema_num::Num(duration_s)
        ));
    }
    Ok(Prepared {
        cfg,
        config_toml,
        profile,
        profile_name,
        case: req.case,
        extra_faults: !extra.is_empty(),
        schedule,
        duration_s,
        warnings,
    })
}

/// Runs `p` (its progress, 0..=1, to `progress`) and builds its
/// `summary.json`.
pub fn run<L: MonitorList<f64>>(
    p: &Prepared<L>,
    progress: &mut dyn FnMut(f64),
) -> Result<(SimResult<Timeseries>, Summary), RequestError> {
    let result = ema_sim::simulate(&p.cfg, &p.profile, &p.schedule, p.duration_s, progress)
        .map_err(|e| RequestError::new("simulation", e))?;
    let configuration = load::configuration_json(&p.cfg);
    let summary = Summary::new(
        &RunDescription {
            case: (p.case != Case::Normal || !p.extra_faults).then_some(p.case.as_str()),
            profile_name: &p.profile_name,
            profile: &p.profile,
            duration_s: p.duration_s,
            fidelity: p.cfg.fidelity,
            seed: p.cfg.seed,
            configuration: &configuration,
            config_toml: p.config_toml.as_deref(),
            faults: &p.schedule,
        },
        &result,
    );
    Ok((result, summary))
}
