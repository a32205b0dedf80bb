//! The paper's campaign end to end, as `ema reproduce` runs it: the five
//! cases under both readings of eq. (11), the detection and isolation
//! matrix, the design map if asked, the tables, figures and report. One
//! code path for the command line and the Python bindings.
//!
//! [`prepare`] checks everything and opens the output directory before
//! any simulation; [`run`] runs and writes. An error names the flag it
//! comes from ([`RequestError::flag`]).

use std::path::{Path, PathBuf};

use ema_campaign::cases::Case;
use ema_campaign::family::{self, DesignMap, FamilyGrid};
use ema_campaign::matrix::{MatrixRow, matrix_faults, run_matrix};
use ema_campaign::single::RequestError;
use ema_io::load::{self, ConfigSource};
use ema_io::outdir::OutDir;
use ema_io::profile;
use ema_sim::{CommandProfile, Fidelity, SimConfig};

use crate::info::{campaign_info, other_reading};
use crate::reproduce::{
    CampaignInfo, CampaignOutcome, OutLayout, ReproduceError, SectionData, Sections, run_campaign,
};

/// What `ema reproduce` is asked: its flags.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// The output directory.
    pub out: PathBuf,
    /// The fidelity of every case.
    pub fidelity: Fidelity,
    /// The seed of every case.
    pub seed: u64,
    /// The configuration.
    pub config: Option<ConfigSource>,
    /// The design map's grid, if the map is asked for.
    pub design_map: Option<FamilyGrid>,
    /// The command that asked, for the report.
    pub command_line: String,
}

/// A campaign checked, its output directory open.
#[derive(Debug)]
pub struct Prepared {
    cfg: SimConfig,
    cfg_other: SimConfig,
    cfg_matrix: SimConfig,
    info: CampaignInfo,
    profile: CommandProfile,
    duration_s: f64,
    grid: Option<FamilyGrid>,
    layout: OutLayout,
    out: OutDir,
}

/// Where a campaign's runs report their progress (each 0..=1).
pub struct Progress<'a> {
    /// The design map's run `i`.
    pub map: &'a (dyn Fn(usize, f64) + Sync),
    /// The matrix's run `i` (0: normal operation).
    pub matrix: &'a (dyn Fn(usize, f64) + Sync),
    /// A case, under a variant (`None`: the configuration's reading).
    pub case: &'a (dyn Fn(Option<&'static str>, Case, f64) + Sync),
}

/// What a finished campaign gives.
#[derive(Debug)]
pub struct Reproduction {
    /// Table 2 and the files.
    pub outcome: CampaignOutcome,
    /// The detection and isolation matrix (its first row normal
    /// operation).
    pub matrix: Vec<MatrixRow>,
    /// The matrix's wall time, s.
    pub matrix_wall_s: f64,
    /// The design map, if asked.
    pub map: Option<DesignMap>,
    /// What the campaign ran.
    pub info: CampaignInfo,
}

impl Prepared {
    /// The design map's runs, if it is asked for.
    #[must_use]
    pub fn map_runs(&self) -> Option<usize> {
        self.grid.as_ref().map(family::map_runs)
    }

    /// The matrix's runs.
    #[must_use]
    pub fn matrix_runs(&self) -> usize {
        matrix_faults().len() + 1
    }

    /// The case runs: each case under the configuration's reading
    /// (`None`), then under each variant's.
    #[must_use]
    pub fn case_runs(&self) -> Vec<(Option<&'static str>, Case)> {
        std::iter::once(None)
            .chain(self.info.variant_names().into_iter().map(Some))
            .flat_map(|v| Case::ALL.map(|c| (v, c)))
            .collect()
    }

    /// What the campaign runs.
    #[must_use]
    pub fn info(&self) -> &CampaignInfo {
        &self.info
    }
}

fn flag(flag: &str) -> impl Fn(ema_io::load::SetupError) -> RequestError + '_ {
    move |e| RequestError::new(flag, e)
}

/// Checks `req` and opens its output directory (nothing is simulated).
pub fn prepare(req: &Request) -> Result<Prepared, RequestError> {
    let (mut cfg, config_toml) =
        load::config_from(req.config.as_ref(), req.fidelity, req.seed).map_err(flag("--config"))?;
    // The same file with eq. 11 read the other way, for the second Table 2.
    let other = cfg.monitor.lane().predictor.speed_limit_reading.other();
    let mut cfg_other = load::with_speed_limit_reading_for(
        config_toml.as_deref(),
        req.config
            .as_ref()
            .map_or(Path::new(""), ConfigSource::path),
        other,
        req.fidelity,
        req.seed,
    )
    .map_err(flag("--config"))?;
    // The detection and isolation matrix runs the actuator as it flies:
    // a PTM's flag engages the fail-safe mode.
    let cfg_matrix = cfg.clone();
    // Table 2 measures each PTM as the paper does: one PTM's flag does not
    // put the actuator the other watches into fail-safe (the isolation and
    // the reconfiguration after a coil fault still act).
    ema_campaign::cases::for_table2(&mut cfg);
    ema_campaign::cases::for_table2(&mut cfg_other);
    let profile = profile::trainer();
    let duration_s = profile.duration_s();
    // What the configuration allows over the campaign's run length, before
    // the output directory is touched.
    ema_sim::run_periods(&cfg, duration_s).map_err(|e| RequestError::new("--config", e))?;
    // The design map's designs, checked as well before anything is
    // touched.
    if let Some(grid) = &req.design_map {
        family::designs(grid, req.seed, &profile)
            .map_err(|e| RequestError::new("--design-map", e))?;
    }
    let mut info = campaign_info(
        &cfg,
        env!("CARGO_PKG_VERSION").to_string(),
        req.command_line.clone(),
    );
    info.cases.config_toml = config_toml;
    info.variants.push(other_reading(&cfg, &cfg_other));
    let sections = Sections {
        design_map: req.design_map.is_some(),
        fault_matrix: true,
    };
    let inputs: Vec<(&str, &Path)> = req
        .config
        .as_ref()
        .and_then(ConfigSource::file)
        .map(|c| ("--config", c))
        .into_iter()
        .collect();
    let (layout, out) = OutLayout::prepare(&req.out, &inputs, &info.variant_names(), sections)
        .map_err(|e| RequestError::new("--out", e))?;
    Ok(Prepared {
        cfg,
        cfg_other,
        cfg_matrix,
        info,
        profile,
        duration_s,
        grid: req.design_map.clone(),
        layout,
        out,
    })
}

fn campaign_error(e: ReproduceError) -> RequestError {
    match e {
        ReproduceError::File(_) => RequestError::new("--out", e),
        other => RequestError::new("simulation", other),
    }
}

/// Runs the campaign `p` and writes its files.
pub fn run(p: Prepared, progress: &Progress<'_>) -> Result<Reproduction, RequestError> {
    let Prepared {
        cfg,
        cfg_other,
        cfg_matrix,
        info,
        profile,
        duration_s,
        grid,
        layout,
        out,
    } = p;
    let seed = cfg.seed;
    // The design map first (all its runs together).
    let map = match &grid {
        Some(grid) => Some(
            family::run_family(grid, seed, &profile, progress.map)
                .map_err(|e| RequestError::new("--design-map", e))?,
        ),
        None => None,
    };
    // The detection and isolation matrix.
    let start = std::time::Instant::now();
    let matrix = run_matrix(&cfg_matrix, &profile, progress.matrix).map_err(|(fault, e)| {
        RequestError::new(
            match fault {
                Some(f) => format!("fault matrix: fault {f}"),
                None => "fault matrix: normal operation".to_string(),
            },
            e,
        )
    })?;
    let matrix_wall_s = start.elapsed().as_secs_f64();
    let outcome = run_campaign(
        &info,
        &profile,
        &layout,
        out,
        |variant, _case, schedule, tick| {
            let cfg = if variant.is_some() { &cfg_other } else { &cfg };
            ema_sim::simulate(cfg, &profile, schedule, duration_s, tick)
        },
        progress.case,
        SectionData {
            design_map: map.as_ref(),
            fault_matrix: Some(&matrix),
        },
    )
    .map_err(campaign_error)?;
    Ok(Reproduction {
        outcome,
        matrix,
        matrix_wall_s,
        map,
        info,
    })
}
