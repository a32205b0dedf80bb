//! `ema simulate`: one run of the actuator model with faults, the monitors
//! on its MON lane, written to a directory.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use anyhow::Context;
use ema_campaign::cases::Case;
use ema_campaign::single::{self, ProfileSpec, Request};
use ema_io::outdir::OutDir;
use ema_io::output::{self, Format};
use ema_io::rundir;
use ema_monitor::{MonitorList, StandardLane};
use ema_sim::Fidelity;
use indicatif::{ProgressBar, ProgressStyle};

/// A test case preset on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CaseArg {
    /// No fault.
    Normal,
    /// Open coil on phase a at 10.4 s, on phase b at 20.8 s.
    Fm1,
    /// Short coil on phase a at 10.4 s, on phase b at 20.8 s.
    Fm2,
    /// Magnet degraded to 60 % at 10.4 s.
    Fm3,
    /// Supply decreased to 70 % at 10.4 s.
    Fm4,
}

impl From<CaseArg> for Case {
    fn from(c: CaseArg) -> Case {
        match c {
            CaseArg::Normal => Case::Normal,
            CaseArg::Fm1 => Case::Fm1,
            CaseArg::Fm2 => Case::Fm2,
            CaseArg::Fm3 => Case::Fm3,
            CaseArg::Fm4 => Case::Fm4,
        }
    }
}

/// The drive fidelity on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FidelityArg {
    /// Every PWM edge of every bridge resolved.
    Switching,
    /// Duty-cycle average of each bridge, for speed.
    Averaged,
}

impl From<FidelityArg> for Fidelity {
    fn from(f: FidelityArg) -> Fidelity {
        match f {
            FidelityArg::Switching => Fidelity::Switching,
            FidelityArg::Averaged => Fidelity::Averaged,
        }
    }
}

/// The time-series file format on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FormatArg {
    /// Apache Parquet (timeseries.parquet).
    Parquet,
    /// CSV (timeseries.csv).
    Csv,
}

impl From<FormatArg> for Format {
    fn from(f: FormatArg) -> Format {
        match f {
            FormatArg::Parquet => Format::Parquet,
            FormatArg::Csv => Format::Csv,
        }
    }
}

/// A run length: a finite number of seconds > 0.
fn duration_arg(s: &str) -> anyhow::Result<f64> {
    match s.trim().parse::<f64>() {
        Ok(d) if d.is_finite() && d > 0.0 => Ok(d),
        _ => anyhow::bail!("`{s}` must be a finite number of seconds > 0"),
    }
}

/// Arguments of `ema simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Fault schedule of one of the paper's test cases.
    #[arg(long, value_enum, default_value_t = CaseArg::Normal)]
    pub case: CaseArg,
    /// Adds a fault, KIND[:ARG[:ARG]]@TIME_S (e.g. open_coil:a@10.4); repeatable,
    /// added to the --case schedule. `--help` lists the kinds.
    #[arg(long = "fault", value_name = "SPEC", long_help = ema_sim::FaultKind::help())]
    pub faults: Vec<String>,
    /// Position demand: `trainer` (three severe 10.4 s manoeuvres),
    /// `manoeuvre:SEED` (the 31.2 s manoeuvre `ema montecarlo` generates
    /// from SEED) or a CSV file with columns time_s, theta_demand_rad [,
    /// manoeuvre_start].
    #[arg(
        long,
        value_name = "trainer|manoeuvre:SEED|FILE.csv",
        default_value = "trainer"
    )]
    pub profile: String,
    /// Disperses the plant as `ema montecarlo` does for its run of seed
    /// --seed: the configuration's [dispersion] section (the built-in one
    /// without it) drawn from --seed.
    #[arg(long)]
    pub dispersed: bool,
    /// A PTM's flag does not engage the fail-safe mode (the PTMs measured as
    /// Table 2 and `ema montecarlo` measure them; the isolation and the
    /// reconfiguration still act).
    #[arg(long)]
    pub no_fail_safe: bool,
    /// Simulated time, s [default: the profile's length].
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub duration: Option<String>,
    /// Seed of every random draw (sensor noise).
    #[arg(
        long,
        value_name = "N",
        default_value_t = 0,
        allow_hyphen_values = true
    )]
    pub seed: u64,
    /// Drive fidelity.
    #[arg(long, value_enum, default_value_t = FidelityArg::Switching)]
    pub fidelity: FidelityArg,
    /// Configuration file (TOML) with [plant], [control] and [monitor]
    /// sections ([monitor.olm] and [monitor.ilm] for each PTM's u_th,
    /// [monitor.NAME] for an isolator's parameters: coil, xcurrent,
    /// transducer, xposition, supply, psutemp, watchdog, vdemand, jam);
    /// missing keys take the reference actuator's values.
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "ema-out")]
    pub out: PathBuf,
    /// Time-series file format.
    #[arg(long, value_enum, default_value_t = FormatArg::Parquet)]
    pub format: FormatArg,
}

/// A progress bar on standard error, hidden when it is not a terminal.
pub fn progress_bar(message: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(1000);
    if let Ok(style) = ProgressStyle::with_template(
        "{msg:>12} [{bar:40.cyan/blue}] {percent:>3}% {elapsed_precise} (eta {eta})",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(message.to_string());
    bar
}

/// Prints `text` on standard output; a reader that has gone away (`| head`)
/// is not an error: the files are written already.
pub fn print_stdout(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e).context("standard output"),
        _ => Ok(()),
    }
}

/// A request's error as the command line shows it: the flag, then why
/// (every command's library request error: `simulate`, `reproduce`,
/// `montecarlo`).
pub fn flag_error(e: single::RequestError) -> anyhow::Error {
    anyhow::Error::from_boxed(e.cause).context(e.flag)
}

/// Runs `ema simulate` on the project's MON lane.
pub fn run(args: Args) -> anyhow::Result<()> {
    run_with::<StandardLane<f64>>(args)
}

/// Runs `ema simulate` on the MON lane of the monitors `L`.
pub(crate) fn run_with<L: MonitorList<f64>>(args: Args) -> anyhow::Result<()> {
    let fidelity = Fidelity::from(args.fidelity);
    // Everything is validated before the simulation starts.
    let duration = args
        .duration
        .as_deref()
        .map(duration_arg)
        .transpose()
        .context("--duration")?;
    let request = Request {
        case: Case::from(args.case),
        faults: args.faults.clone(),
        profile: ProfileSpec::parse(&args.profile).map_err(flag_error)?,
        duration_s: duration,
        seed: args.seed,
        fidelity,
        config: args.config.clone().map(ema_io::load::ConfigSource::File),
        dispersed: args.dispersed,
        no_fail_safe: args.no_fail_safe,
    };
    let prepared = single::prepare::<L>(&request).map_err(flag_error)?;
    for w in &prepared.warnings {
        eprintln!("ema: warning: {w}");
    }
    let duration_s = prepared.duration_s;
    let format = Format::from(args.format);
    // The output directory, locked for this run, checked against what an
    // earlier run wrote there (nothing of the user's is replaced), before
    // the simulation; its files appear together at the commit, replacing
    // the earlier run's set (the other format's time series too). Nor may
    // an output replace an input the run read.
    let here = Path::new("");
    let profile_path = match &request.profile {
        ProfileSpec::Csv(p) => Some(p.clone()),
        _ => None,
    };
    let inputs: Vec<(&str, &Path)> = args
        .config
        .iter()
        .map(|c| ("--config", c.as_path()))
        .chain(profile_path.iter().map(|p| ("--profile", p.as_path())))
        .collect();
    let out =
        OutDir::open(&args.out, &rundir::run_outputs(here, format), &inputs).context("--out")?;

    let bar = progress_bar("simulating");
    let run = single::run(&prepared, &mut |f| {
        bar.set_position((f.clamp(0.0, 1.0) * 1000.0) as u64);
    });
    bar.finish_and_clear();
    let (result, summary) = run.map_err(flag_error)?;
    rundir::stage_run(&out, here, &result.record, format, &summary)?;
    out.commit()?;
    let ts_path = args.out.join(format.file_name());
    let summary_path = args.out.join(output::SUMMARY_FILE);

    let flag =
        |t: Option<f64>| t.map_or_else(|| "no flag".to_string(), |t| format!("flag at {t:.3} s"));
    // A fault after the end, or one that repeats an earlier one (it
    // changes nothing: warned of above), is not injected.
    let n = summary.faults.iter().filter(|f| f.injected).count();
    let rows = result.record.len();
    let flags = result
        .first_flags
        .iter()
        .map(|f| format!("{} {}", f.label, flag(f.time_s)))
        .collect::<Vec<_>>()
        .join(", ");
    let text = format!(
        "simulated {} s ({}, seed {}, {n} fault{} injected): {flags}\n\
wall time {:.2} s ({:.1} x real time); energy from the supply {:.3} J, balance residual {:.3e} J\n\
wrote {} ({rows} row{}) and {}\n",
        ema_num::Num(duration_s),
        fidelity.as_str(),
        args.seed,
        if n == 1 { "" } else { "s" },
        result.stats.wall_s,
        result.stats.real_time_factor,
        result.energy.supply_j,
        result.energy.residual_j,
        ts_path.display(),
        if rows == 1 { "" } else { "s" },
        summary_path.display()
    );
    print_stdout(&text)
}
