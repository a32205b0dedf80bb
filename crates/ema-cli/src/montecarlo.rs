//! `ema montecarlo` and `ema tune`: dispersed campaigns and the tuning of
//! a PTM's threshold.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use ema_campaign::montecarlo::{NORMAL, SummaryRow};
use ema_io::load::ConfigSource;
use ema_report::mc_figures::McReportInfo;
use ema_report::mc_plan::{McPlan, McRequest, campaign_of, parse_shard, plan};
use ema_report::montecarlo::{
    CAMPAIGN_JSON, McError, REPORT_HTML, RUNS_CSV, SUMMARY_CSV, TUNE_CSV, TUNE_SVG, describe,
    fnv1a64, merge, run_montecarlo, run_tune, shard_identity,
};
use ema_sim::Fidelity;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::simulate::{FidelityArg, flag_error, print_stdout};

/// Dispersed runs for normal operation and for each fault class: each run
/// draws the [dispersion] model (tolerances, sensor errors, load, supply,
/// temperature), a manoeuvre and its fault's size, place and time from its
/// seed; writes runs.csv and runs.parquet (one row a run), summary.csv
/// (detection probability and false-alarm rate with 95 % Clopper-Pearson
/// bounds, latency percentiles), roc.csv, figures/roc.svg,
/// figures/detection.svg, failed_runs.parquet (the time series of the runs
/// that missed their expectation), campaign.json and report.html. The
/// [dispersion] section: `KEY = { dist = "normal", sd = 0.03, min = -0.09,
/// max = 0.09 }` or `{ dist = "uniform", min = .., max = .. }` per
/// quantity (docs/montecarlo.md lists them).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Runs per class (normal operation and each fault kind).
    #[arg(long, value_name = "N", required_unless_present = "merge")]
    pub runs: Option<u64>,
    /// Seed of the campaign: run i has a seed derived from it and i.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 0,
        allow_hyphen_values = true
    )]
    pub seed: u64,
    /// Fault kinds, comma-separated (`all`: every kind; `none`: normal
    /// operation only) [default: open_coil,short_coil,supply,jam].
    #[arg(long, value_name = "KINDS")]
    pub faults: Option<String>,
    /// Drive fidelity of every run.
    #[arg(long, value_enum, default_value_t = FidelityArg::Averaged)]
    pub fidelity: FidelityArg,
    /// Configuration file (TOML): [plant], [control], [monitor] and the
    /// [dispersion] model (without one, the built-in dispersion).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "ema-montecarlo")]
    pub out: PathBuf,
    /// Continues a campaign that was stopped, from its committed batches
    /// (the result equals an uninterrupted run's).
    #[arg(long, conflicts_with = "merge")]
    pub resume: bool,
    /// Runs only the K-th of M slices of the runs (1 <= K <= M).
    #[arg(long, value_name = "K/M", value_parser = shard_arg, conflicts_with = "merge")]
    pub shard: Option<(u64, u64)>,
    /// Merges the output directories of a campaign's shards into --out.
    #[arg(
        long,
        value_name = "DIR",
        num_args = 1..,
        conflicts_with_all = ["runs", "faults", "config", "seed", "fidelity"]
    )]
    pub merge: Vec<PathBuf>,
}

fn shard_arg(s: &str) -> anyhow::Result<(u64, u64)> {
    parse_shard(s).map_err(anyhow::Error::msg)
}

/// A progress bar of `n` runs on standard error, hidden when it is not a
/// terminal.
fn runs_bar(message: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(
        Some(0),
        if std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    if let Ok(style) = ProgressStyle::with_template(
        "{msg:>8} [{bar:40.cyan/blue}] {pos}/{len} runs {elapsed_precise} (eta {eta})",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(message.to_string());
    bar
}

/// The build of this program: a hash of its executable (two builds of one
/// version may run differently; a campaign's batches and shards must come
/// from one).
fn build_id() -> String {
    let bytes = std::env::current_exe()
        .and_then(std::fs::read)
        .unwrap_or_default();
    format!("{:016x}", fnv1a64(&bytes))
}

fn command_line() -> String {
    let mut v: Vec<String> = std::env::args().collect();
    if let Some(first) = v.first_mut() {
        *first = "ema".into();
    }
    v.join(" ")
}

/// The summary as the terminal shows it: the detectors and `any`.
fn summary_text(rows: &[SummaryRow], detectors: &[String]) -> String {
    let mut s = format!(
        "{:<17} {:<5} {:>6} {:>7}  {:<28} {:>9} {:>9} {:>9}\n",
        "class", "mon.", "runs", "flagged", "probability [95 % CI]", "upper95", "p50 s", "p99 s"
    );
    let pct = |x: f64| format!("{:.1}%", 100.0 * x);
    let secs = |x: Option<f64>| x.map_or_else(|| "-".to_string(), |v| format!("{v:.3}"));
    for r in rows
        .iter()
        .filter(|r| r.monitor == "any" || detectors.contains(&r.monitor))
    {
        s.push_str(&format!(
            "{:<17} {:<5} {:>6} {:>7}  {:<28} {:>9} {:>9} {:>9}\n",
            r.class,
            r.monitor,
            r.runs,
            r.flagged,
            format!(
                "{} [{}, {}]",
                pct(r.probability),
                pct(r.ci95.0),
                pct(r.ci95.1)
            ),
            r.upper95.map_or_else(|| "-".to_string(), pct),
            secs(r.latency_s[0]),
            secs(r.latency_s[2]),
        ));
    }
    s.push_str(&format!(
        "({}: false alarms of a normal run; a fault class: detections at or after the fault)\n",
        NORMAL
    ));
    s
}

fn map_err(e: McError) -> anyhow::Error {
    match e {
        McError::Run { .. } => anyhow::Error::new(e).context("simulation"),
        McError::File(_) => anyhow::Error::new(e).context("--out"),
        McError::Input(_) => anyhow::Error::new(e).context("--merge"),
        other => anyhow::Error::new(other),
    }
}

/// Runs `ema montecarlo`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let start = std::time::Instant::now();
    let version = env!("CARGO_PKG_VERSION").to_string();
    if !args.merge.is_empty() {
        let (campaign, dispersion) = shard_identity(&args.merge)
            .map_or_else(|| (String::new(), String::new()), |id| describe(&id));
        let info = McReportInfo {
            version,
            command_line: command_line(),
            campaign: format!("{campaign}; merged from {} shards", args.merge.len()),
            dispersion,
        };
        let bar = runs_bar("merging");
        let out = merge(&args.merge, &args.out, &info);
        bar.finish_and_clear();
        let out = out.map_err(map_err)?;
        let detectors = out.detectors.clone();
        return print_stdout(&format!(
            "{}{} runs from {} shards in {:.2} s\nwrote {}, {}, {} and the rest in {}\n",
            summary_text(&out.summary, &detectors),
            out.records.len(),
            args.merge.len(),
            start.elapsed().as_secs_f64(),
            RUNS_CSV,
            SUMMARY_CSV,
            REPORT_HTML,
            args.out.display()
        ));
    }
    let request = McRequest {
        runs: args.runs.unwrap_or(0),
        seed: args.seed,
        faults: args.faults.clone(),
        fidelity: Fidelity::from(args.fidelity),
        config: args.config.clone().map(ConfigSource::File),
        shard: args.shard,
    };
    let McPlan {
        campaign: c,
        identity: id,
        info,
    } = plan(&request, &build_id(), command_line()).map_err(flag_error)?;
    let inputs: Vec<(&str, &Path)> = args
        .config
        .iter()
        .map(|p| ("--config", p.as_path()))
        .collect();
    let bar = runs_bar("runs");
    let progress = |done: u64, total: u64| {
        bar.set_length(total);
        bar.set_position(done);
    };
    let out = run_montecarlo(&c, &id, &args.out, args.resume, &inputs, &info, &progress);
    bar.finish_and_clear();
    let out = out.map_err(map_err)?;
    for n in &out.notes {
        eprintln!("ema: note: {n}");
    }
    let wall = start.elapsed().as_secs_f64();
    let detectors = out.detectors.clone();
    let failed = out.records.iter().filter(|r| !r.met).count();
    print_stdout(&format!(
        "{}{} runs ({} run now, {} resumed) in {wall:.2} s wall; {} missed their expectation\n\
         wrote {}, {}, {} and the rest in {} (identity: {})\n",
        summary_text(&out.summary, &detectors),
        out.records.len(),
        out.ran,
        out.records.len() as u64 - out.ran,
        failed,
        RUNS_CSV,
        SUMMARY_CSV,
        REPORT_HTML,
        args.out.display(),
        CAMPAIGN_JSON
    ))
}

/// Which PTM `ema tune` tunes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MonitorArg {
    /// The open-loop model.
    Olm,
    /// The in-loop model.
    Ilm,
}

/// Tunes a PTM's threshold u_th by the paper's rule over dispersed runs:
/// the smallest u_th with no false alarm on N normal runs that detects
/// each of N jams (injected in motion) within 100 ms. Writes tune.csv
/// (false alarms and worst jam latency against u_th) and tune.svg.
#[derive(Debug, clap::Args)]
pub struct TuneArgs {
    /// The PTM to tune.
    #[arg(long, value_enum)]
    pub monitor: MonitorArg,
    /// Normal runs, and jam runs.
    #[arg(long, value_name = "N", default_value_t = 100)]
    pub runs: u64,
    /// Seed of the campaign.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 0,
        allow_hyphen_values = true
    )]
    pub seed: u64,
    /// Drive fidelity of every run.
    #[arg(long, value_enum, default_value_t = FidelityArg::Averaged)]
    pub fidelity: FidelityArg,
    /// Configuration file (TOML), with its [dispersion] model.
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "ema-tune")]
    pub out: PathBuf,
}

/// The most runs a tuning keeps in memory (each its residual series).
const MAX_TUNE_RUNS: u64 = 20_000;

/// Runs `ema tune`.
pub fn tune(args: TuneArgs) -> anyhow::Result<()> {
    let start = std::time::Instant::now();
    if args.runs == 0 || args.runs > MAX_TUNE_RUNS {
        anyhow::bail!(
            "--runs: expected 1 to {MAX_TUNE_RUNS} runs per class, found {}",
            args.runs
        );
    }
    let fidelity = Fidelity::from(args.fidelity);
    let (c, _) = campaign_of(
        args.runs,
        args.seed,
        Some("jam"),
        fidelity,
        args.config.clone().map(ConfigSource::File).as_ref(),
    )
    .map_err(flag_error)?;
    let monitor = match args.monitor {
        MonitorArg::Olm => "olm",
        MonitorArg::Ilm => "ilm",
    };
    let inputs: Vec<(&str, &Path)> = args
        .config
        .iter()
        .map(|p| ("--config", p.as_path()))
        .collect();
    let bar = runs_bar("tuning");
    let progress = |done: u64, total: u64| {
        bar.set_length(total);
        bar.set_position(done);
    };
    let t = run_tune(&c, monitor, &args.out, &inputs, &progress);
    bar.finish_and_clear();
    let t = t.map_err(map_err)?;
    let m = monitor.to_uppercase();
    let verdict = match t.chosen {
        Some(u) => format!(
            "{m}: u_th = {u} (Table 1 / configured: {}), the smallest with no false alarm that \
             detects every jam within 100 ms; the rule holds on [{}, {}): {:.0} % of headroom \
             above it\n",
            t.configured_u_th,
            t.u_min,
            t.u_max,
            100.0 * (t.u_max / u - 1.0)
        ),
        None => format!(
            "{m}: no u_th meets the rule on these runs: every threshold without a false alarm \
             (>= {}) misses a jam's 100 ms (that needs < {}); Table 1 / configured: {}\n",
            t.u_min, t.u_max, t.configured_u_th
        ),
    };
    // The runs that set the two edges, to look at or replay (`ema
    // simulate` with the command `runs.csv` of `ema montecarlo --runs N
    // --faults jam` with the same seed records for that index).
    let edges = format!(
        "the floor set by run {} ({}), the ceiling by run {} (a jam); each replays as run i of \
         `ema montecarlo --runs {} --faults jam --seed {}`\n",
        t.u_min_run.map_or("-".into(), |i| i.to_string()),
        t.u_min_run.map_or("-", |i| if c.class_of(i) == NORMAL {
            "normal operation"
        } else {
            "a jam, before it"
        }),
        t.u_max_run.map_or("-".into(), |i| i.to_string()),
        args.runs,
        args.seed
    );
    print_stdout(&format!(
        "{verdict}{edges}{} normal runs and {} jams in {:.2} s; wrote {} and {} in {}\n",
        t.runs.0,
        t.runs.1,
        start.elapsed().as_secs_f64(),
        TUNE_CSV,
        TUNE_SVG,
        args.out.display()
    ))
}
