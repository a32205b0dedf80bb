//! `ema montecarlo` and `ema tune` end to end: the runs on the batch
//! runner, their batches committed as they finish, the resumption of a
//! killed campaign, the shards of a cluster campaign and their merge, and
//! the output directory.
//!
//! - **The output directory** is one transaction ([`ema_io::outdir`]):
//!   `runs.csv`, `runs.parquet`, `summary.csv`, `roc.csv`,
//!   `failed_runs.parquet`, `campaign.json`, `figures/roc.svg`,
//!   `figures/detection.svg` and `report.html` appear together at the end,
//!   replacing the earlier campaign's set, or not at all.
//! - **Batches.** While it runs, the campaign keeps its finished runs in
//!   `DIR/.ema-montecarlo/`: its identity (`campaign.json`) and one
//!   `batch-NNNNNN.csv` per [`BATCH_RUNS`] runs of its slice, each written
//!   atomically once all its runs are done (the lock of the output
//!   directory is held throughout: a second campaign into it is refused).
//!   After a kill, `--resume` reads them back (refusing another campaign's:
//!   another seed, configuration, version or shard) and runs only the
//!   rest; the records read back are the runs' exactly, so the result is
//!   an uninterrupted run's. Without `--resume` a campaign starts afresh,
//!   removing only its own batch files. Once the set is committed the
//!   batches are removed.
//! - **Shards** (`--shard K/M`): the K-th of M contiguous slices of the
//!   run indices, `[total (K-1)/M, total K/M)`. **Merging** reads each
//!   shard's `campaign.json` and `runs.csv`, refuses shards of different
//!   campaigns, names missing and duplicated slices, and writes the same
//!   set as a single run: the same bytes of `runs.csv`, `summary.csv` and
//!   `roc.csv`.
//! - **Kept time series.** The runs that miss their expectation are
//!   simulated again at the end (a run is a function of its seed) with
//!   their whole time series, the first [`MAX_KEPT_SERIES`] by index, into
//!   `failed_runs.parquet` (a `run` column first).

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use ema_campaign::batch::{BatchError, run_batch, run_batch_collect};
use ema_campaign::montecarlo::{
    Campaign, MonitorMeta, RocCurve, RunRecord, SummaryRow, roc, roc_csv, summary, summary_csv,
};
use ema_campaign::records::Layout;
use ema_campaign::tune::{TuneResult, TuneRun, analyse, tune_csv, tune_run};
use ema_io::fsio::FileError;
use ema_io::outdir::OutDir;
use ema_io::output::{OutputError, batches_parquet, parquet_batches, run_batch as series_batch};
use ema_sim::SimError;
use serde::{Deserialize, Serialize};

use crate::figures::FigureError;
use crate::mc_figures::{self, McReportInfo};

/// The runs' table.
pub const RUNS_CSV: &str = "runs.csv";
/// The runs' table as Parquet.
pub const RUNS_PARQUET: &str = "runs.parquet";
/// The statistics per class and monitor.
pub const SUMMARY_CSV: &str = "summary.csv";
/// The ROC points.
pub const ROC_CSV: &str = "roc.csv";
/// The kept time series.
pub const FAILED_PARQUET: &str = "failed_runs.parquet";
/// The campaign's identity.
pub const CAMPAIGN_JSON: &str = "campaign.json";
/// The report.
pub const REPORT_HTML: &str = "report.html";
/// The ROC figure.
pub const ROC_SVG: &str = "figures/roc.svg";
/// The detection figure.
pub const DETECTION_SVG: &str = "figures/detection.svg";
/// The directory of a campaign's batches while it runs.
pub const WORK_DIR: &str = ".ema-montecarlo";
/// Runs per committed batch.
pub const BATCH_RUNS: u64 = 50;
/// The most failed runs whose time series are kept.
pub const MAX_KEPT_SERIES: usize = 20;

/// Everything a campaign's results depend on: two campaigns with the same
/// identity (but for the shard) give the same runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Identity {
    /// The `ema` version.
    pub version: String,
    /// The build that ran it (a hash of the program): two builds of one
    /// version may run differently, and their batches or shards must not
    /// mix.
    pub build: String,
    /// The campaign's seed.
    pub seed: u64,
    /// Runs per class.
    pub runs: u64,
    /// The classes.
    pub classes: Vec<String>,
    /// The fidelity.
    pub fidelity: String,
    /// The configuration: `builtin`, or a hash of the file's text.
    pub configuration: String,
    /// The dispersed values.
    pub draws: Vec<String>,
    /// The dispersion model in words.
    pub dispersion: Vec<String>,
    /// The monitors.
    pub monitors: Vec<MonitorMeta>,
    /// All runs of the campaign.
    pub total: u64,
    /// The slice, `[K, M]` (`None`: the whole campaign).
    pub shard: Option<[u64; 2]>,
    /// In an output's `campaign.json`: the hash of its `runs.csv`, which a
    /// merge checks (not a signature: it catches an edited or damaged
    /// table, not a forger).
    #[serde(default)]
    pub runs_csv: Option<String>,
}

/// The most runs of a campaign (its records are held in memory to the
/// end, about a kilobyte each).
pub const MAX_TOTAL_RUNS: u64 = 2_000_000;
/// The most shards of a campaign.
pub const MAX_SHARDS: u64 = 100_000;

impl Identity {
    /// The identity of `c` (configuration text `config_text`, slice
    /// `shard`).
    pub fn of(
        c: &Campaign,
        config_text: Option<&str>,
        shard: Option<(u64, u64)>,
        build: &str,
    ) -> Self {
        Self {
            version: env!("CARGO_PKG_VERSION").to_string(),
            build: build.to_string(),
            seed: c.seed,
            runs: c.runs,
            classes: c.classes.clone(),
            fidelity: c.fidelity().as_str().to_string(),
            configuration: config_text.map_or_else(|| "builtin".to_string(), fnv1a),
            draws: c.draw_names(),
            dispersion: c.dispersion.describe(),
            monitors: c.monitor_meta(),
            total: c.total(),
            shard: shard.map(|(k, m)| [k, m]),
            runs_csv: None,
        }
    }

    /// Why it cannot be a campaign's identity, if it cannot (an identity
    /// read from a file is checked so before anything is done with it).
    pub fn check(&self) -> Result<(), String> {
        let n = self.classes.len() as u64;
        if self.classes.first().map(String::as_str) != Some(ema_campaign::montecarlo::NORMAL)
            || self.classes[1..].iter().any(|c| {
                !ema_sim::FaultKind::KINDS
                    .iter()
                    .any(|k| k.name == c.as_str())
            })
            || (1..self.classes.len()).any(|i| self.classes[..i].contains(&self.classes[i]))
        {
            return Err("its classes are not `none` and distinct fault kinds".into());
        }
        if self.runs.checked_mul(n) != Some(self.total) || self.total > MAX_TOTAL_RUNS {
            return Err(format!(
                "its total ({}) is not runs ({}) times classes ({n}), at most {MAX_TOTAL_RUNS}",
                self.total, self.runs
            ));
        }
        if let Some([k, m]) = self.shard
            && !((1..=MAX_SHARDS).contains(&m) && (1..=m).contains(&k))
        {
            return Err(format!(
                "its shard {k}/{m} is not 1 <= K <= M <= {MAX_SHARDS}"
            ));
        }
        if self.draws.len() > 10_000 || self.monitors.len() > 1000 {
            return Err("it lists too many values or monitors".into());
        }
        Ok(())
    }

    /// Its shard as written: `K/M`, or `the whole campaign`.
    fn shard_text(&self) -> String {
        self.shard
            .map_or_else(|| "the whole campaign".into(), |[k, m]| format!("{k}/{m}"))
    }

    /// The run indices of its slice.
    pub fn range(&self) -> Range<u64> {
        shard_range(self.total, self.shard.map(|[k, m]| (k, m)))
    }

    fn layout(&self) -> Layout {
        Layout {
            draws: self.draws.clone(),
            monitors: self
                .monitors
                .iter()
                .map(|m| (m.name.clone(), m.detector))
                .collect(),
        }
    }

    /// How `other` differs from it, but for the shard (empty: the same
    /// campaign).
    fn differences(&self, other: &Identity) -> Vec<&'static str> {
        let mut d = Vec::new();
        if self.version != other.version || self.build != other.build {
            d.push("version or build");
        }
        if self.seed != other.seed {
            d.push("seed");
        }
        if self.runs != other.runs || self.total != other.total {
            d.push("runs");
        }
        if self.classes != other.classes {
            d.push("fault classes");
        }
        if self.fidelity != other.fidelity {
            d.push("fidelity");
        }
        if self.configuration != other.configuration
            || self.draws != other.draws
            || self.dispersion != other.dispersion
            || self.monitors != other.monitors
        {
            d.push("configuration");
        }
        d
    }
}

/// FNV-1a (64 bits) of `bytes`: the hash of a configuration, a table, a
/// batch, and of the program for its build id (not a signature: it
/// catches a change or damage, not a forger).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// [`fnv1a64`] of a text, as `fnv1a64:<hex>`.
fn fnv1a(text: &str) -> String {
    format!("fnv1a64:{:016x}", fnv1a64(text.as_bytes()))
}

/// The run indices of the K-th of M slices of `total` runs (all without a
/// shard).
pub fn shard_range(total: u64, shard: Option<(u64, u64)>) -> Range<u64> {
    match shard {
        None => 0..total,
        Some((k, m)) => {
            let at = |j: u64| (u128::from(total) * u128::from(j) / u128::from(m)) as u64;
            at(k - 1)..at(k)
        }
    }
}

/// Why a campaign stopped.
#[derive(Debug, thiserror::Error)]
pub enum McError {
    /// A file of the output directory could not be read or written.
    #[error(transparent)]
    File(#[from] FileError),
    /// An input of `--merge` could not be read (the file, then why).
    #[error(transparent)]
    Input(FileError),
    /// A run failed.
    #[error("run {index}: {cause}")]
    Run {
        /// The run.
        index: u64,
        /// Why (in the message, so not also chained as its source).
        cause: SimError,
    },
    /// A figure could not be drawn.
    #[error(transparent)]
    Figure(#[from] FigureError),
    /// A Parquet file could not be encoded or read.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The input is refused (another campaign's batches or shards, a
    /// missing slice): the message says which and why.
    #[error("{0}")]
    Refused(String),
}

/// The files of a campaign's output directory.
pub fn outputs() -> Vec<PathBuf> {
    [
        RUNS_CSV,
        RUNS_PARQUET,
        SUMMARY_CSV,
        ROC_CSV,
        FAILED_PARQUET,
        ROC_SVG,
        DETECTION_SVG,
        CAMPAIGN_JSON,
        REPORT_HTML,
    ]
    .iter()
    .map(PathBuf::from)
    .collect()
}

/// What a finished campaign reports to its caller.
#[derive(Debug, Clone)]
pub struct McOutcome {
    /// Every record, by index.
    pub records: Vec<RunRecord>,
    /// The summary.
    pub summary: Vec<SummaryRow>,
    /// The ROC curves.
    pub roc: Vec<RocCurve>,
    /// Runs done now (the others were resumed).
    pub ran: u64,
    /// The lane's detectors.
    pub detectors: Vec<String>,
    /// What the caller should be told (a campaign discarded, nothing to
    /// resume).
    pub notes: Vec<String>,
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> McError + '_ {
    move |source| {
        McError::File(FileError {
            path: path.to_path_buf(),
            source,
        })
    }
}

/// The work directory of `out`, created if need be: a real directory.
fn work_dir(out: &Path) -> Result<PathBuf, McError> {
    let w = out.join(WORK_DIR);
    match std::fs::symlink_metadata(&w) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(McError::Refused(format!(
                "{}: is not a directory (a campaign keeps its batches there)",
                w.display()
            )));
        }
        Err(_) => std::fs::create_dir(&w).map_err(io_err(&w))?,
    }
    Ok(w)
}

fn batch_name(b: u64) -> String {
    format!("batch-{b:06}.csv")
}

/// Whether `name` is one of a campaign's own files in its work directory.
fn is_work_file(name: &str) -> bool {
    let batch = |n: &str| {
        n.len() == 16
            && n.starts_with("batch-")
            && n.ends_with(".csv")
            && n[6..12].bytes().all(|b| b.is_ascii_digit())
    };
    name == CAMPAIGN_JSON
        || name == "campaign.json.part"
        || batch(name)
        || name.strip_suffix(".part").is_some_and(batch)
}

/// Reads one of the campaign's own files in its work directory: a
/// regular file (not a link, a pipe or a device) of at most 16 MB.
fn read_work(path: &Path) -> Result<String, McError> {
    let m = std::fs::symlink_metadata(path).map_err(io_err(path))?;
    if !m.file_type().is_file() || m.len() > 16 << 20 {
        return Err(McError::Refused(format!(
            "{}: is not a campaign's file (a regular file, not a link, of at most 16 MB)",
            path.display()
        )));
    }
    std::fs::read_to_string(path).map_err(io_err(path))
}

/// Reads an input of `--merge`: a regular file (links followed) of at
/// most `max` bytes.
fn read_input(path: &Path, max: u64) -> Result<Vec<u8>, McError> {
    let err = |source| {
        McError::Input(FileError {
            path: path.to_path_buf(),
            source,
        })
    };
    let m = std::fs::metadata(path).map_err(err)?;
    if !m.is_file() || m.len() > max {
        return Err(McError::Refused(format!(
            "{}: is not a shard's file (a regular file of at most {} MB)",
            path.display(),
            max >> 20
        )));
    }
    std::fs::read(path).map_err(err)
}

fn input_text(path: &Path, max: u64) -> Result<String, McError> {
    String::from_utf8(read_input(path, max)?)
        .map_err(|_| McError::Refused(format!("{}: is not UTF-8 text", path.display())))
}

/// Writes one of the campaign's files in its work directory, atomically
/// and without following a link: `NAME.part` is created anew (a stale one
/// removed first), synced, and renamed over `NAME` (a link there is
/// replaced, never followed).
fn write_work(path: &Path, bytes: &[u8]) -> Result<(), McError> {
    use std::io::Write;
    let part = path.with_extension(format!(
        "{}.part",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    if std::fs::symlink_metadata(&part).is_ok() {
        std::fs::remove_file(&part).map_err(io_err(&part))?;
    }
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&part)
        .map_err(io_err(&part))?;
    f.write_all(bytes)
        .and_then(|()| f.sync_all())
        .map_err(io_err(&part))?;
    drop(f);
    std::fs::rename(&part, path).map_err(io_err(path))?;
    Ok(())
}

/// The trailer line that seals a batch: the hash of the text before it.
const SEAL: &str = "# fnv1a64:";

fn seal(text: &str) -> String {
    format!(
        "{text}{SEAL}{}\n",
        fnv1a(text).trim_start_matches("fnv1a64:")
    )
}

/// The text of a sealed batch, if its seal holds.
fn unseal<'a>(text: &'a str, file: &Path) -> Result<&'a str, McError> {
    let refused = || {
        McError::Refused(format!(
            "{}: its seal does not hold (the batch was changed or damaged): remove it to \
             run its runs again",
            file.display()
        ))
    };
    let body_end = text.trim_end_matches('\n').rfind('\n').map_or(0, |i| i + 1);
    let (body, last) = text.split_at(body_end);
    let hash = last.trim_end().strip_prefix(SEAL).ok_or_else(refused)?;
    if format!("fnv1a64:{hash}") != fnv1a(body) {
        return Err(refused());
    }
    Ok(body)
}

/// The batches of the slice `range`: each `[start, end)`.
fn batches(range: &Range<u64>) -> Vec<Range<u64>> {
    let mut v = Vec::new();
    let mut s = range.start;
    while s < range.end {
        let e = (s + BATCH_RUNS).min(range.end);
        v.push(s..e);
        s = e;
    }
    v
}

/// Runs the campaign `c` of identity `id` into `out` (`inputs`: the input
/// files, which no output may be), resuming its batches when `resume`;
/// `progress` is told the runs done and the runs of the slice. `info` goes
/// into the report.
pub fn run_montecarlo(
    c: &Campaign,
    id: &Identity,
    out: &Path,
    resume: bool,
    inputs: &[(&str, &Path)],
    info: &McReportInfo,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<McOutcome, McError> {
    let dir = OutDir::open(out, &outputs(), inputs)?;
    let work = work_dir(out)?;
    let layout = id.layout();
    let range = id.range();
    let all = batches(&range);
    let mut done: Vec<Option<Vec<RunRecord>>> = vec![None; all.len()];
    let id_path = work.join(CAMPAIGN_JSON);
    let mut notes = Vec::new();
    // What the work directory holds: an interrupted campaign's identity.
    let previous = if std::fs::symlink_metadata(&id_path).is_ok() {
        let text = read_work(&id_path)?;
        let p = serde_json::from_str::<Identity>(&text).map_err(|e| {
            McError::Refused(format!(
                "{}: not a campaign's identity ({e})",
                id_path.display()
            ))
        })?;
        p.check().map_err(|e| {
            McError::Refused(format!(
                "{}: not a campaign's identity: {e}",
                id_path.display()
            ))
        })?;
        Some(p)
    } else {
        None
    };
    match (resume, previous) {
        (true, Some(p)) => {
            let mut diff = id.differences(&p);
            if p.shard != id.shard {
                diff.push("shard");
            }
            if !diff.is_empty() {
                return Err(McError::Refused(format!(
                    "{}: holds the batches of another campaign (its {} {}); run without \
                     --resume to start this one afresh",
                    out.display(),
                    diff.join(", "),
                    if diff.len() == 1 { "differs" } else { "differ" }
                )));
            }
            for (k, b) in all.iter().enumerate() {
                let p = work.join(batch_name(k as u64));
                if std::fs::symlink_metadata(&p).is_err() {
                    continue;
                }
                let text = read_work(&p)?;
                let body = unseal(&text, &p)?;
                let recs = layout
                    .parse_csv(body, &p.display().to_string())
                    .map_err(McError::Refused)?;
                let want: Vec<u64> = b.clone().collect();
                if recs.iter().map(|r| r.index).collect::<Vec<_>>() != want {
                    return Err(McError::Refused(format!(
                        "{}: does not hold the runs {}..{} of this slice",
                        p.display(),
                        b.start,
                        b.end
                    )));
                }
                for r in &recs {
                    Campaign::check_record(id.seed, &id.classes, r)
                        .map_err(|e| McError::Refused(format!("{}: {e}", p.display())))?;
                }
                done[k] = Some(recs);
            }
        }
        (true, None) => notes.push(format!(
            "nothing to resume in {}: the campaign starts afresh",
            out.display()
        )),
        (false, previous) => {
            // Afresh: an interrupted campaign's own files go (only where
            // its identity says the directory is a campaign's).
            if previous.is_some() {
                let mut n = 0;
                let entries = std::fs::read_dir(&work).map_err(io_err(&work))?;
                for e in entries.flatten() {
                    let name = e.file_name().to_string_lossy().to_string();
                    if is_work_file(&name)
                        && name != CAMPAIGN_JSON
                        && e.file_type().is_ok_and(|t| t.is_file())
                    {
                        std::fs::remove_file(e.path()).map_err(io_err(&e.path()))?;
                        n += usize::from(name.ends_with(".csv"));
                    }
                }
                if n > 0 {
                    notes.push(format!(
                        "discarded the {n} committed batches of an interrupted campaign in {} \
                         (--resume continues one)",
                        out.display()
                    ));
                }
            }
        }
    }
    let id_json = serde_json::to_string_pretty(id).unwrap_or_default();
    write_work(&id_path, id_json.as_bytes())?;

    let todo: Vec<u64> = all
        .iter()
        .zip(&done)
        .filter(|(_, d)| d.is_none())
        .flat_map(|(b, _)| b.clone())
        .collect();
    let slice_runs = range.end - range.start;
    let finished = AtomicU64::new(slice_runs - todo.len() as u64);
    progress(finished.load(Ordering::Relaxed), slice_runs);
    let mut pending: Vec<Vec<RunRecord>> = vec![Vec::new(); all.len()];
    let outcome = run_batch(
        &todo,
        |_, &i, _| c.execute(i, false).map(|(r, _)| r),
        |_, rec: RunRecord| -> Result<(), McError> {
            let k = ((rec.index - range.start) / BATCH_RUNS) as usize;
            pending[k].push(rec);
            let b = &all[k];
            if pending[k].len() as u64 == b.end - b.start {
                let mut recs = std::mem::take(&mut pending[k]);
                recs.sort_by_key(|r| r.index);
                let text = seal(&layout.csv(&recs));
                write_work(&work.join(batch_name(k as u64)), text.as_bytes())?;
                done[k] = Some(recs);
            }
            let n = finished.fetch_add(1, Ordering::Relaxed) + 1;
            progress(n, slice_runs);
            Ok(())
        },
        &|_, _| {},
    );
    outcome.map_err(|e| match e {
        BatchError::Run(i, source) => McError::Run {
            index: todo[i],
            cause: source,
        },
        BatchError::Reduce(_, e) => e,
    })?;
    let records: Vec<RunRecord> = done.into_iter().flatten().flatten().collect();
    let kept = kept_series(c, &records)?;
    let result = finish(&dir, id, &layout, records, kept, info)?;
    dir.commit()?;
    // The set is in place: the batches are done with.
    if let Ok(entries) = std::fs::read_dir(&work) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if is_work_file(&name) && e.file_type().is_ok_and(|t| t.is_file()) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    let _ = std::fs::remove_dir(&work);
    Ok(McOutcome {
        ran: todo.len() as u64,
        notes,
        ..result
    })
}

/// The time series of the first [`MAX_KEPT_SERIES`] runs of `records`
/// that missed their expectation, simulated again, as record batches.
fn kept_series(
    c: &Campaign,
    records: &[RunRecord],
) -> Result<Vec<arrow_array::RecordBatch>, McError> {
    let failed: Vec<u64> = records
        .iter()
        .filter(|r| !r.met)
        .map(|r| r.index)
        .take(MAX_KEPT_SERIES)
        .collect();
    let series = run_batch_collect(
        &failed,
        |_, &i, _| {
            let s = c.setup(i);
            let schedule: ema_sim::FaultSchedule = s.fault.iter().copied().collect();
            ema_sim::simulate(
                &s.cfg,
                &s.profile,
                &schedule,
                s.profile.duration_s(),
                &mut |_| {},
            )
            .map(|r| (i, r.record))
        },
        |_, _| Ok::<_, ()>(()),
        &|_, _| {},
    )
    .map_err(|e| match e {
        BatchError::Run(i, source) => McError::Run {
            index: failed[i],
            cause: source,
        },
        BatchError::Reduce(..) => unreachable!("the keeper refuses nothing"),
    })?;
    series
        .iter()
        .map(|(i, ts)| series_batch(ts, *i).map_err(McError::from))
        .collect()
}

/// Stages every output of the records.
fn finish(
    dir: &OutDir,
    id: &Identity,
    layout: &Layout,
    records: Vec<RunRecord>,
    kept: Vec<arrow_array::RecordBatch>,
    info: &McReportInfo,
) -> Result<McOutcome, McError> {
    let names: Vec<&str> = id.monitors.iter().map(|m| m.name.as_str()).collect();
    let rows = summary(&records, &id.classes, &names);
    let curves = roc(&records, &id.classes, &id.monitors);
    let detectors: Vec<String> = id
        .monitors
        .iter()
        .filter(|m| m.detector)
        .map(|m| m.name.clone())
        .collect();
    let roc_svg = mc_figures::roc_svg(
        &curves,
        &format!(
            "ROC of the PTMs over {} runs (u_th varied, counter threshold fixed)",
            records.len()
        ),
    )?;
    let det_svg = mc_figures::detection_svg(&rows, &detectors)?;
    let stage = |rel: &str, bytes: &[u8]| dir.stage(Path::new(rel), |w| w.write_all(bytes));
    let runs_csv = layout.csv(&records);
    stage(RUNS_CSV, runs_csv.as_bytes())?;
    stage(RUNS_PARQUET, &layout.parquet(&records)?)?;
    stage(SUMMARY_CSV, summary_csv(&rows).as_bytes())?;
    stage(ROC_CSV, roc_csv(&curves).as_bytes())?;
    stage(FAILED_PARQUET, &batches_parquet(&kept)?)?;
    stage(ROC_SVG, roc_svg.as_bytes())?;
    stage(DETECTION_SVG, det_svg.as_bytes())?;
    let sealed = Identity {
        runs_csv: Some(fnv1a(&runs_csv)),
        ..id.clone()
    };
    let id_json = serde_json::to_string_pretty(&sealed).unwrap_or_default();
    stage(CAMPAIGN_JSON, id_json.as_bytes())?;
    let html = mc_figures::report_html(
        info,
        &rows,
        &detectors,
        &records,
        &roc_svg,
        &det_svg,
        MAX_KEPT_SERIES,
    );
    stage(REPORT_HTML, html.as_bytes())?;
    Ok(McOutcome {
        records,
        summary: rows,
        roc: curves,
        ran: 0,
        detectors,
        notes: Vec::new(),
    })
}

/// Merges the shard outputs `shards` into `out`: the same set as the
/// campaign run whole.
pub fn merge(shards: &[PathBuf], out: &Path, info: &McReportInfo) -> Result<McOutcome, McError> {
    if shards.is_empty() {
        return Err(McError::Refused("--merge: no shard directory given".into()));
    }
    let mut parts: Vec<(Identity, PathBuf)> = Vec::new();
    for d in shards {
        let p = d.join(CAMPAIGN_JSON);
        let text = input_text(&p, 1 << 20)?;
        let id: Identity = serde_json::from_str(&text).map_err(|e| {
            McError::Refused(format!("{}: not a campaign's identity ({e})", p.display()))
        })?;
        id.check().map_err(|e| {
            McError::Refused(format!("{}: not a campaign's identity: {e}", p.display()))
        })?;
        parts.push((id, d.clone()));
    }
    let first = parts[0].0.clone();
    for (id, d) in &parts[1..] {
        let diff = first.differences(id);
        if !diff.is_empty() {
            return Err(McError::Refused(format!(
                "{} and {}: shards of different campaigns (their {} {})",
                parts[0].1.display(),
                d.display(),
                diff.join(", "),
                if diff.len() == 1 { "differs" } else { "differ" }
            )));
        }
    }
    let Some([_, m]) = first.shard else {
        return Err(McError::Refused(format!(
            "{}: is a whole campaign, not a shard",
            parts[0].1.display()
        )));
    };
    if parts.len() as u64 > 2 * m + 1 {
        return Err(McError::Refused(format!(
            "--merge: {} directories for {m} slices",
            parts.len()
        )));
    }
    let mut seen = vec![0usize; m as usize + 1];
    for (id, d) in &parts {
        match id.shard {
            Some([k, mm]) if mm == m => seen[k as usize] += 1,
            _ => {
                return Err(McError::Refused(format!(
                    "{}: is not a slice of {m} ({})",
                    d.display(),
                    id.shard_text()
                )));
            }
        }
    }
    let list = |f: &dyn Fn(usize) -> bool| -> Vec<String> {
        (1..=m)
            .filter(|&k| f(seen[k as usize]))
            .map(|k| format!("{k}/{m}"))
            .take(20)
            .collect()
    };
    let (missing, twice) = (list(&|n| n == 0), list(&|n| n > 1));
    if !missing.is_empty() || !twice.is_empty() {
        let mut why = Vec::new();
        if !missing.is_empty() {
            why.push(format!("missing slices {}", missing.join(", ")));
        }
        if !twice.is_empty() {
            why.push(format!("slices given twice {}", twice.join(", ")));
        }
        return Err(McError::Refused(format!("--merge: {}", why.join("; "))));
    }
    let inputs: Vec<PathBuf> = parts
        .iter()
        .flat_map(|(_, d)| {
            [RUNS_CSV, CAMPAIGN_JSON, FAILED_PARQUET]
                .iter()
                .map(|f| d.join(f))
                .collect::<Vec<_>>()
        })
        .collect();
    let input_refs: Vec<(&str, &Path)> = inputs.iter().map(|p| ("--merge", p.as_path())).collect();
    let dir = OutDir::open(out, &outputs(), &input_refs)?;
    parts.sort_by_key(|(id, _)| id.shard.map_or(0, |[k, _]| k));
    let whole = Identity {
        shard: None,
        runs_csv: None,
        ..first.clone()
    };
    let layout = whole.layout();
    let mut records = Vec::new();
    let mut kept = Vec::new();
    let mut kept_runs = 0usize;
    for (id, d) in &parts {
        let p = d.join(RUNS_CSV);
        let text = input_text(&p, 4 << 30)?;
        if id.runs_csv.as_deref() != Some(fnv1a(&text).as_str()) {
            return Err(McError::Refused(format!(
                "{}: is not the table its campaign.json records (changed or damaged)",
                p.display()
            )));
        }
        let recs = layout
            .parse_csv(&text, &p.display().to_string())
            .map_err(McError::Refused)?;
        let want: Vec<u64> = id.range().collect();
        if recs.iter().map(|r| r.index).collect::<Vec<_>>() != want {
            return Err(McError::Refused(format!(
                "{}: does not hold exactly the runs of its slice",
                p.display()
            )));
        }
        for r in &recs {
            Campaign::check_record(id.seed, &id.classes, r)
                .map_err(|e| McError::Refused(format!("{}: {e}", p.display())))?;
        }
        // The kept series: the first failed runs over all slices.
        let failed_here: Vec<u64> = recs.iter().filter(|r| !r.met).map(|r| r.index).collect();
        let room = MAX_KEPT_SERIES.saturating_sub(kept_runs);
        if room > 0 && !failed_here.is_empty() {
            let last = failed_here[failed_here.len().min(room) - 1];
            let fp = d.join(FAILED_PARQUET);
            let bytes = read_input(&fp, 4 << 30)?;
            let named = |e: OutputError| McError::Refused(format!("{}: {e}", fp.display()));
            for b in parquet_batches(bytes).map_err(named)? {
                let runs = b
                    .column_by_name("run")
                    .and_then(|c| c.as_any().downcast_ref::<arrow_array::UInt64Array>())
                    .ok_or_else(|| {
                        McError::Refused(format!("{}: has no run column", fp.display()))
                    })?;
                let n = runs.values().iter().take_while(|&&r| r <= last).count();
                if n > 0 {
                    kept.push(b.slice(0, n));
                }
            }
            kept_runs += failed_here.len().min(room);
        }
        records.extend(recs);
    }
    let result = finish(&dir, &whole, &layout, records, kept, info)?;
    dir.commit()?;
    Ok(result)
}

/// What a report says of the campaign of `id` (its runs, classes, seed,
/// fidelity, configuration and dispersion).
pub fn describe(id: &Identity) -> (String, String) {
    (
        format!(
            "{} runs per class of {} ({} runs), seed {}, {} fidelity, configuration {}",
            id.runs,
            id.classes.join(", "),
            id.total,
            id.seed,
            id.fidelity,
            id.configuration
        ),
        id.dispersion.join("; "),
    )
}

/// The identity the shards in `dirs` record (the first's), for a merge's
/// report.
pub fn shard_identity(dirs: &[PathBuf]) -> Option<Identity> {
    let p = dirs.first()?.join(CAMPAIGN_JSON);
    serde_json::from_str(&input_text(&p, 1 << 20).ok()?).ok()
}

/// The tuning files.
pub const TUNE_CSV: &str = "tune.csv";
/// The tuning figure.
pub const TUNE_SVG: &str = "tune.svg";

/// Runs the tuning campaign `c` (its classes normal operation and `jam`)
/// for the detector `monitor` into `out`; `progress` is told the runs done.
pub fn run_tune(
    c: &Campaign,
    monitor: &str,
    out: &Path,
    inputs: &[(&str, &Path)],
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<TuneResult, McError> {
    let metas = c.monitor_meta();
    let detectors: Vec<&MonitorMeta> = metas.iter().filter(|m| m.detector).collect();
    let Some(pos) = detectors.iter().position(|m| m.name == monitor) else {
        return Err(McError::Refused(format!(
            "--monitor {monitor}: not a detector of the lane (expected one of {})",
            detectors
                .iter()
                .map(|m| m.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    };
    let meta = detectors[pos].clone();
    let outputs = [PathBuf::from(TUNE_CSV), PathBuf::from(TUNE_SVG)];
    let dir = OutDir::open(out, &outputs, inputs)?;
    let items: Vec<u64> = (0..c.total()).collect();
    let n = AtomicU64::new(0);
    let runs: Vec<TuneRun> = run_batch_collect(
        &items,
        |_, &i, _| tune_run(c, i, pos, meta.lat),
        |_, _| {
            progress(n.fetch_add(1, Ordering::Relaxed) + 1, c.total());
            Ok::<_, ()>(())
        },
        &|_, _| {},
    )
    .map_err(|e| match e {
        BatchError::Run(i, source) => McError::Run {
            index: items[i],
            cause: source,
        },
        BatchError::Reduce(..) => unreachable!("the keeper refuses nothing"),
    })?;
    let result = analyse(&runs, monitor, meta.lat, meta.u_th);
    let svg = mc_figures::tune_svg(&result)?;
    dir.stage(Path::new(TUNE_CSV), |w| {
        w.write_all(tune_csv(&result).as_bytes())
    })?;
    dir.stage(Path::new(TUNE_SVG), |w| w.write_all(svg.as_bytes()))?;
    dir.commit()?;
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_tile_the_runs() {
        for total in [0u64, 1, 7, 100, 1001] {
            for m in 1..=9u64 {
                let mut next = 0;
                for k in 1..=m {
                    let r = shard_range(total, Some((k, m)));
                    assert_eq!(r.start, next);
                    next = r.end;
                }
                assert_eq!(next, total);
            }
        }
        assert_eq!(batches(&(3..120)).len(), 3);
        assert!(is_work_file("batch-000001.csv") && !is_work_file("batch-1.csv"));
        assert!(!is_work_file("runs.csv"));
    }

    #[test]
    fn a_changed_batch_breaks_its_seal() {
        let p = Path::new("batch-000000.csv");
        let text = seal("run,seed\n0,1\n");
        assert_eq!(unseal(&text, p).unwrap(), "run,seed\n0,1\n");
        for bad in [
            text.replace("0,1", "0,2"),
            text.replace("# fnv1a64:", "#"),
            "run,seed\n0,1\n".to_string(),
            String::new(),
            format!("{text}1,1\n"),
        ] {
            assert!(unseal(&bad, p).is_err(), "{bad:?}");
        }
    }
}
