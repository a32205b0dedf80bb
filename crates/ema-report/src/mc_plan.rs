//! A Monte Carlo campaign from its request: the flags of `ema montecarlo`
//! (and `ema tune`) checked and resolved into the campaign, its identity
//! and the lines of its report, for the command line and the Python
//! bindings alike. An error names the flag it comes from.

use ema_campaign::montecarlo::{Campaign, DEFAULT_FAULTS};
use ema_campaign::single::RequestError;
use ema_io::load::{self, ConfigSource};
use ema_sim::{FaultKind, Fidelity};

use crate::mc_figures::McReportInfo;
use crate::montecarlo::{Identity, MAX_SHARDS, MAX_TOTAL_RUNS};

/// What a campaign is asked to be: the flags of `ema montecarlo` but for
/// `--out`, `--resume` and `--merge`.
#[derive(Debug, Clone, PartialEq)]
pub struct McRequest {
    /// Runs per class.
    pub runs: u64,
    /// The campaign's seed.
    pub seed: u64,
    /// The fault kinds, as `--faults` takes them (`None`: the default
    /// kinds).
    pub faults: Option<String>,
    /// The fidelity of every run.
    pub fidelity: Fidelity,
    /// The configuration.
    pub config: Option<ConfigSource>,
    /// The slice `(K, M)` to run.
    pub shard: Option<(u64, u64)>,
}

/// A campaign ready to run.
#[derive(Debug, Clone)]
pub struct McPlan {
    /// The campaign.
    pub campaign: Campaign,
    /// Its identity.
    pub identity: Identity,
    /// The lines of its report.
    pub info: McReportInfo,
}

/// The fault kinds of `--faults`: a comma-separated list, `all` or
/// `none` (`None`: the default kinds).
pub fn fault_kinds(arg: Option<&str>) -> Result<Vec<String>, String> {
    Ok(match arg.map(str::trim) {
        None => DEFAULT_FAULTS.iter().map(|s| s.to_string()).collect(),
        Some("none") => Vec::new(),
        Some("all") => FaultKind::KINDS
            .iter()
            .map(|k| k.name.to_string())
            .collect(),
        Some(list) => list
            .split(',')
            .map(|s| {
                let s = s.trim();
                if s.is_empty() {
                    Err(format!("an empty kind in `{list}`"))
                } else {
                    Ok(s.to_string())
                }
            })
            .collect::<Result<_, _>>()?,
    })
}

/// `--shard K/M` as written: two whole numbers (their bounds, `1 <= K <=
/// M <= MAX_SHARDS`, are [`plan`]'s to check).
pub fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let (k, m) = s
        .split_once('/')
        .ok_or_else(|| "expected K/M, such as 3/10".to_string())?;
    let k = k
        .parse::<u64>()
        .map_err(|_| format!("K in K/M must be a whole number, found `{k}`"))?;
    let m = m
        .parse::<u64>()
        .map_err(|_| format!("M in K/M must be a whole number, found `{m}`"))?;
    Ok((k, m))
}

/// The campaign of `runs` per class of the kinds `faults` on the
/// configuration `config`, and the configuration's text.
pub fn campaign_of(
    runs: u64,
    seed: u64,
    faults: Option<&str>,
    fidelity: Fidelity,
    config: Option<&ConfigSource>,
) -> Result<(Campaign, Option<String>), RequestError> {
    let flag = |e| RequestError::new("--config", e);
    let (cfg, text) = load::config_from(config, fidelity, 0).map_err(flag)?;
    let dispersion = load::dispersion(text.as_deref(), config.map(ConfigSource::path), &cfg.plant)
        .map_err(flag)?;
    ema_sim::run_periods(&cfg, ema_campaign::manoeuvre::MANOEUVRE_S)
        .map_err(|e| RequestError::new("--config", e))?;
    let kinds = fault_kinds(faults).map_err(|e| RequestError::new("--faults", e))?;
    let c = Campaign::new(
        runs,
        seed,
        &kinds,
        &cfg,
        dispersion,
        config.map(|p| p.path().display().to_string()),
    )
    .map_err(|e| RequestError::new("--faults", e))?;
    Ok((c, text))
}

/// Checks and resolves `req`: the campaign, its identity (of the build
/// `build`) and its report's lines (`command_line` the command that made
/// it).
pub fn plan(req: &McRequest, build: &str, command_line: String) -> Result<McPlan, RequestError> {
    if req.runs == 0 || req.runs > MAX_TOTAL_RUNS {
        return Err(RequestError::new(
            "--runs",
            format!(
                "expected 1 to {MAX_TOTAL_RUNS} runs per class, found {}",
                req.runs
            ),
        ));
    }
    if let Some((k, m)) = req.shard
        && (m == 0 || k == 0 || k > m || m > MAX_SHARDS)
    {
        return Err(RequestError::new(
            "--shard",
            format!("expected 1 <= K <= M <= {MAX_SHARDS}, found {k}/{m}"),
        ));
    }
    let (c, text) = campaign_of(
        req.runs,
        req.seed,
        req.faults.as_deref(),
        req.fidelity,
        req.config.as_ref(),
    )?;
    if c.total() > MAX_TOTAL_RUNS {
        return Err(RequestError::new(
            "--runs",
            format!(
                "{} runs per class of {} classes is {} runs, more than {MAX_TOTAL_RUNS}: run \
                 several campaigns with other seeds",
                req.runs,
                c.classes.len(),
                c.total()
            ),
        ));
    }
    let identity = Identity::of(&c, text.as_deref(), req.shard, build);
    let range = identity.range();
    let info = McReportInfo {
        version: env!("CARGO_PKG_VERSION").to_string(),
        command_line,
        campaign: format!(
            "{} runs per class of {} ({} runs{}), seed {}, {} fidelity, {}",
            req.runs,
            c.classes.join(", "),
            c.total(),
            req.shard.map_or(String::new(), |(k, m)| format!(
                "; this is slice {k}/{m}: runs {}..{}",
                range.start, range.end
            )),
            req.seed,
            req.fidelity.as_str(),
            req.config
                .as_ref()
                .map_or("the reference actuator".to_string(), |p| format!(
                    "configuration {}",
                    p.path().display()
                ))
        ),
        dispersion: if c.draw_names().is_empty() {
            "nothing".into()
        } else {
            c.draw_names().join(", ")
        },
    };
    Ok(McPlan {
        campaign: c,
        identity,
        info,
    })
}
