//! The paper's test campaign, case by case: the five cases in parallel, each
//! case's data staged as soon as it finishes, then Table 2 and the margins.
//! The figures, tables and report made of them are `ema-report`'s.

use std::error::Error;
use std::path::PathBuf;

use ema_io::fsio::FileError;
use ema_io::outdir::OutDir;
use ema_io::output::{Format, OutputError, RunDescription, Summary};
use ema_io::rundir;
use ema_sim::{CommandProfile, FaultSchedule, Fidelity, SimResult};
use rayon::prelude::*;

use crate::cases::Case;
use crate::metrics::{Margin, Table2Row, margins, table2_rows};

/// What every case's `summary.json` says of the campaign besides the run.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseContext {
    /// The profile's name in each case's `summary.json` (`trainer`).
    pub profile_name: String,
    /// The drive fidelity of the runs.
    pub fidelity: Fidelity,
    /// The seed of every run (the same for every case, so the cases differ
    /// by their faults only).
    pub seed: u64,
    /// The plant, control and monitor parameters as used.
    pub configuration: serde_json::Value,
    /// The text of the `--config` file, as read (`None` without one).
    pub config_toml: Option<String>,
}

/// Why the campaign stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CampaignError {
    /// A file or directory could not be written.
    #[error(transparent)]
    File(#[from] FileError),
    /// A time series or summary could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A case's simulation failed.
    #[error("case {case}")]
    Run {
        /// The case.
        case: &'static str,
        /// What went wrong.
        #[source]
        source: Box<dyn Error + Send + Sync>,
    },
}

/// One finished case.
#[derive(Debug, Clone)]
pub struct CaseResult {
    /// The case.
    pub case: Case,
    /// Its fault schedule.
    pub schedule: FaultSchedule,
    /// What the run gave.
    pub result: SimResult,
}

/// Runs the five cases of the paper on `profile` (its whole length), one
/// per core. `runner` runs one case: it is given the case, its fault
/// schedule and a progress callback (fraction done, 0..=1). As each case
/// finishes, its time series (Parquet) and `summary.json` are staged into
/// `case_dir(case)` of `out` (a directory relative to it, whose
/// [`rundir::run_outputs`] in Parquet were given to [`OutDir::open`];
/// the same files as `ema simulate` writes, by the same function), while
/// the other cases still run; they are in place once `out` is committed.
/// `progress` is told each case's progress. The results come in the order
/// of [`Case::ALL`].
pub fn run_cases<R, E>(
    context: &CaseContext,
    profile: &CommandProfile,
    out: &OutDir,
    case_dir: &(dyn Fn(Case) -> PathBuf + Sync),
    runner: R,
    progress: &(dyn Fn(Case, f64) + Sync),
) -> Result<Vec<CaseResult>, CampaignError>
where
    R: Fn(Case, &FaultSchedule, &mut dyn FnMut(f64)) -> Result<SimResult, E> + Sync,
    E: Into<Box<dyn Error + Send + Sync>>,
{
    let duration_s = profile.duration_s();
    let finished: Vec<Result<CaseResult, CampaignError>> = Case::ALL
        .par_iter()
        .map(|&case| {
            let schedule = case.schedule();
            let mut tick = |f: f64| progress(case, f);
            let result = runner(case, &schedule, &mut tick).map_err(|e| CampaignError::Run {
                case: case.as_str(),
                source: e.into(),
            })?;
            let summary = Summary::new(
                &RunDescription {
                    case: Some(case.as_str()),
                    profile_name: &context.profile_name,
                    profile,
                    duration_s,
                    fidelity: context.fidelity,
                    seed: context.seed,
                    configuration: &context.configuration,
                    config_toml: context.config_toml.as_deref(),
                    faults: &schedule,
                },
                &result,
            );
            rundir::stage_run(
                out,
                &case_dir(case),
                &result.timeseries,
                Format::Parquet,
                &summary,
            )?;
            progress(case, 1.0);
            Ok(CaseResult {
                case,
                schedule,
                result,
            })
        })
        .collect();
    finished.into_iter().collect()
}

/// Table 2 of the finished cases, in their order.
pub fn table2(cases: &[CaseResult], profile: &CommandProfile, lat: u16) -> Vec<Table2Row> {
    cases
        .iter()
        .flat_map(|f| table2_rows(f.case, &f.result.timeseries, &f.schedule, profile, lat))
        .collect()
}

/// The margins of the finished cases, in the order of [`table2`]. `u_th`
/// is `[OLM, ILM]`.
pub fn all_margins(cases: &[CaseResult], u_th: [f64; 2], lat: u16) -> Vec<Margin> {
    cases
        .iter()
        .flat_map(|f| margins(f.case, &f.result.timeseries, &f.schedule, u_th, lat))
        .collect()
}
