//! A run's directory: its time series (Parquet or CSV) and `summary.json`,
//! written through an output directory's transaction ([`crate::outdir`]).
//! `ema simulate` writes its `--out` so, and `ema reproduce` each case's
//! `data/CASE/` (inside the campaign's one transaction): the same files,
//! by the same function.

use std::path::{Path, PathBuf};

use ema_sim::Timeseries;

use crate::outdir::OutDir;
use crate::output::{self, Format, OutputError, SUMMARY_FILE, Summary};

/// The files of a run in `dir` (relative to the output directory; empty
/// for the directory itself): the time series in `format`, then the
/// summary.
pub fn run_outputs(dir: &Path, format: Format) -> [PathBuf; 2] {
    [dir.join(format.file_name()), dir.join(SUMMARY_FILE)]
}

/// Stages a run's files into `dir` of `out` (one of the sets of
/// [`run_outputs`] given to [`OutDir::open`]): the time series in
/// `format`, then `summary.json` (pretty-printed). Nothing is in place
/// before `out` is committed.
pub fn stage_run(
    out: &OutDir,
    dir: &Path,
    ts: &Timeseries,
    format: Format,
    summary: &Summary,
) -> Result<(), OutputError> {
    let [ts_path, summary_path] = run_outputs(dir, format);
    match format {
        Format::Parquet => {
            let bytes = output::parquet_bytes(ts)?;
            out.stage(&ts_path, |w| w.write_all(&bytes))?;
        }
        Format::Csv => out.stage(&ts_path, output::csv_encoder(ts)?)?,
    }
    let text = serde_json::to_string_pretty(summary)?;
    out.stage(&summary_path, |w| {
        w.write_all(text.as_bytes())?;
        w.write_all(b"\n")
    })?;
    Ok(())
}
