//! The paper's test campaign, case by case: the five cases in parallel, each
//! case's data staged as soon as it finishes, then Table 2 and the margins.
//! A campaign may run the five cases again under variants of its
//! configuration (the other reading of eq. 11), in the same batch, for a
//! Table 2 of each. The figures, tables and report made of them are
//! `ema-report`'s.

use std::error::Error;
use std::path::PathBuf;

use crate::batch::{BatchError, run_batch_collect};
use crate::cases::Case;
use crate::metrics::{Margin, Table2Row, margins, table2_rows};
use ema_io::fsio::FileError;
use ema_io::outdir::OutDir;
use ema_io::output::{Format, OutputError, RunDescription, Summary};
use ema_io::rundir;
use ema_sim::{CommandProfile, FaultSchedule, Fidelity, SimResult};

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
    #[error("case {case}{}", variant.map_or_else(String::new, |v| format!(" ({v})")))]
    Run {
        /// The case.
        case: &'static str,
        /// The variant it ran under (`None`: the configuration itself).
        variant: Option<&'static str>,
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

/// The five cases of a campaign, finished.
#[derive(Debug, Clone)]
pub struct CampaignRuns {
    /// Under the configuration, in the order of [`Case::ALL`]: their data
    /// is staged.
    pub cases: Vec<CaseResult>,
    /// Under each variant, by its name, in the order given: for their
    /// Table 2 (nothing of them is written).
    pub variants: Vec<(&'static str, Vec<CaseResult>)>,
}

/// Runs the five cases of the paper on `profile` (its whole length) on
/// the batch runner, one per core: under the configuration, and again
/// under each of `variants` (their names, `capped` say), all in one
/// batch. `runner` runs one case: it is given the variant (`None`: the
/// configuration itself), the case, its fault schedule and a progress
/// callback (fraction done, 0..=1). As each case under the configuration
/// finishes, its time series (Parquet) and `summary.json` are staged into
/// `case_dir(case)` of `out` (a directory relative to it, whose
/// [`rundir::run_outputs`] in Parquet were given to [`OutDir::open`]; the
/// same files as `ema simulate` writes, by the same function), while the
/// other cases still run; they are in place once `out` is committed. A
/// variant's runs are kept for their Table 2 only. `progress` is told each
/// run's progress. The results come in the order of [`Case::ALL`].
pub fn run_cases<R, E>(
    context: &CaseContext,
    profile: &CommandProfile,
    out: &OutDir,
    case_dir: &(dyn Fn(Case) -> PathBuf + Sync),
    variants: &[&'static str],
    runner: R,
    progress: &(dyn Fn(Option<&'static str>, Case, f64) + Sync),
) -> Result<CampaignRuns, CampaignError>
where
    R: Fn(Option<&'static str>, Case, &FaultSchedule, &mut dyn FnMut(f64)) -> Result<SimResult, E>
        + Sync,
    E: Into<Box<dyn Error + Send + Sync>> + Send,
{
    let duration_s = profile.duration_s();
    // The configuration's cases first, then each variant's.
    let runs: Vec<(Option<&'static str>, Case)> = std::iter::once(None)
        .chain(variants.iter().copied().map(Some))
        .flat_map(|v| Case::ALL.map(|c| (v, c)))
        .collect();
    let results = run_batch_collect(
        &runs,
        |_, &(variant, case), tick| -> Result<CaseResult, Box<dyn Error + Send + Sync>> {
            let schedule = case.schedule();
            let result = runner(variant, case, &schedule, tick).map_err(Into::into)?;
            Ok(CaseResult {
                case,
                schedule,
                result,
            })
        },
        |i, done: &CaseResult| {
            let variant = runs[i].0;
            if variant.is_none() {
                let summary = Summary::new(
                    &RunDescription {
                        case: Some(done.case.as_str()),
                        profile_name: &context.profile_name,
                        profile,
                        duration_s,
                        fidelity: context.fidelity,
                        seed: context.seed,
                        configuration: &context.configuration,
                        config_toml: context.config_toml.as_deref(),
                        faults: &done.schedule,
                    },
                    &done.result,
                );
                rundir::stage_run(
                    out,
                    &case_dir(done.case),
                    &done.result.record,
                    Format::Parquet,
                    &summary,
                )?;
            }
            progress(variant, done.case, 1.0);
            Ok::<_, CampaignError>(())
        },
        &|i, f| progress(runs[i].0, runs[i].1, f),
    )
    .map_err(|e| match e {
        BatchError::Run(i, source) => CampaignError::Run {
            case: runs[i].1.as_str(),
            variant: runs[i].0,
            source,
        },
        BatchError::Reduce(_, e) => e,
    })?;
    // In the order of `runs`: five per configuration.
    let n = Case::ALL.len();
    let mut results = results.into_iter();
    let cases: Vec<CaseResult> = results.by_ref().take(n).collect();
    let variants = variants
        .iter()
        .map(|&name| (name, results.by_ref().take(n).collect()))
        .collect();
    Ok(CampaignRuns { cases, variants })
}

/// Table 2 of the finished cases, in their order (every monitor of the
/// lane).
pub fn table2(cases: &[CaseResult], profile: &CommandProfile) -> Vec<Table2Row> {
    cases
        .iter()
        .flat_map(|f| table2_rows(f.case, &f.result.record, &f.schedule, profile))
        .collect()
}

/// The margins of the finished cases, in the order of [`table2`].
pub fn all_margins(cases: &[CaseResult]) -> Vec<Margin> {
    cases
        .iter()
        .flat_map(|f| margins(f.case, &f.result.record, &f.schedule))
        .collect()
}
