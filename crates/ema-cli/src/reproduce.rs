//! `ema reproduce`: the paper's test campaign end to end.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::Context;
use ema_campaign::cases::Case;
use ema_campaign::family::FamilyGrid;
use ema_io::load::ConfigSource;
use ema_report::fault_matrix::MatrixCounts;
use ema_report::paper;
use ema_report::report::table2_terminal_under;
use ema_sim::Fidelity;
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::simulate::{FidelityArg, flag_error, print_stdout};

/// Arguments of `ema reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory: table1.csv, table2.csv, table2.md (and
    /// table2_capped.csv, table2_capped.md: Table 2 under the other reading
    /// of eq. 11, table2_per_volt.* for a configuration that reads it
    /// capped), fault_matrix.csv (the detection and isolation matrix, as
    /// `ema faults` writes it), figures/, data/, report.html.
    #[arg(long, value_name = "DIR", default_value = "ema-report")]
    pub out: PathBuf,
    /// Drive fidelity of every case.
    #[arg(long, value_enum, default_value_t = FidelityArg::Switching)]
    pub fidelity: FidelityArg,
    /// Seed of every random draw (the same for every case).
    #[arg(
        long,
        value_name = "N",
        default_value_t = 0,
        allow_hyphen_values = true
    )]
    pub seed: u64,
    /// Configuration file (TOML) with [plant], [control] and [monitor]
    /// sections ([monitor.olm] and [monitor.ilm] for each PTM's u_th,
    /// [monitor.NAME] for an isolator's parameters: coil, xcurrent,
    /// transducer, xposition, supply, psutemp, watchdog, vdemand, jam);
    /// missing keys take the reference actuator's values.
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Also map the design family around the reference actuator (whatever
    /// --config): 36 designs, six voltage margins (the flux linkage) by six
    /// phase inductances, each
    /// with its CON lane designed for it and the five cases run in averaged
    /// fidelity (180 runs); writes design_map.csv, figures/design_map.svg
    /// and a section of the report.
    #[arg(long)]
    pub design_map: bool,
    /// The design map's grid instead of the standard one: flux factors (of
    /// the reference actuator's flux linkage) and inductances (H), as
    /// `1,0.8:0.28` (for tests and quick looks).
    #[arg(
        long,
        value_name = "FLUX,...:L,...",
        hide = true,
        requires = "design_map"
    )]
    pub design_map_grid: Option<String>,
}

/// The grid of `--design-map-grid`: `FLUX,...:L,...`.
fn parse_grid(text: &str) -> anyhow::Result<FamilyGrid> {
    let list = |part: &str, what: &str| -> anyhow::Result<Vec<f64>> {
        let values = part
            .split(',')
            .map(|v| {
                v.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite() && *x > 0.0)
                    .with_context(|| format!("{what} `{}` is not a number > 0", v.trim()))
            })
            .collect::<anyhow::Result<Vec<f64>>>()?;
        Ok(values)
    };
    let (flux, l) = text
        .split_once(':')
        .context("the grid is `FLUX,...:L,...` (flux factors, then inductances in H)")?;
    Ok(FamilyGrid {
        flux_factors: list(flux, "a flux factor")?,
        l_phase_h: list(l, "an inductance")?,
    })
}

/// The command line as typed, the program by its file name (`ema`), each
/// argument quoted for a POSIX shell where needed.
fn command_line() -> String {
    let mut args = std::env::args_os();
    let program = args
        .next()
        .and_then(|p| {
            std::path::Path::new(&p)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
        })
        .unwrap_or_else(|| "ema".to_string());
    std::iter::once(program)
        .chain(args.map(|a| {
            let s = a.to_string_lossy().into_owned();
            let plain = !s.is_empty()
                && s.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_./=:@,+%".contains(c));
            if plain {
                s
            } else {
                format!("'{}'", s.replace('\'', "'\\''"))
            }
        }))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Runs `ema reproduce`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let fidelity = Fidelity::from(args.fidelity);
    // The design map's grid, checked before anything else is.
    let grid = match &args.design_map_grid {
        Some(text) => parse_grid(text).context("--design-map-grid")?,
        None => FamilyGrid::standard(),
    };
    // A bad --config or an unwritable --out is reported before any
    // simulation.
    let prepared = paper::prepare(&paper::Request {
        out: args.out.clone(),
        fidelity,
        seed: args.seed,
        config: args.config.clone().map(ConfigSource::File),
        design_map: args.design_map.then_some(grid),
        command_line: command_line(),
    })
    .map_err(flag_error)?;

    let multi = MultiProgress::with_draw_target(if std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    });
    let style = ProgressStyle::with_template(
        "{msg:>15} [{bar:40.cyan/blue}] {percent:>3}% {elapsed_precise} (eta {eta})",
    )
    .map(|s| s.progress_chars("=> "))
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    // One bar for the design map's runs together, one for the matrix's,
    // one per case run.
    let group = |message: &str, n: usize| {
        let bar = multi.add(ProgressBar::new(1000 * n as u64));
        bar.set_style(style.clone());
        bar.set_message(message.to_string());
        let done: Vec<AtomicU64> = (0..n).map(|_| AtomicU64::new(0)).collect();
        (bar, done)
    };
    let map_bar = prepared.map_runs().map(|n| group("map", n));
    let matrix_bar = group("faults", prepared.matrix_runs());
    let bars: Vec<((Option<&'static str>, Case), ProgressBar)> = prepared
        .case_runs()
        .into_iter()
        .map(|(v, c)| {
            let bar = multi.add(ProgressBar::new(1000));
            bar.set_style(style.clone());
            bar.set_message(match v {
                None => c.as_str().to_string(),
                Some(v) => format!("{} {v}", c.as_str()),
            });
            ((v, c), bar)
        })
        .collect();
    let tick = |group: Option<&(ProgressBar, Vec<AtomicU64>)>, i: usize, f: f64| {
        if let Some((bar, done)) = group
            && let Some(d) = done.get(i)
        {
            d.store((f.clamp(0.0, 1.0) * 1000.0) as u64, Ordering::Relaxed);
            bar.set_position(done.iter().map(|d| d.load(Ordering::Relaxed)).sum());
        }
    };
    let case = |variant: Option<&'static str>, case: Case, f: f64| {
        if let Some((_, bar)) = bars.iter().find(|(run, _)| *run == (variant, case)) {
            bar.set_position((f.clamp(0.0, 1.0) * 1000.0) as u64);
        }
    };
    let outcome = paper::run(
        prepared,
        &paper::Progress {
            map: &|i, f| tick(map_bar.as_ref(), i, f),
            matrix: &|i, f| tick(Some(&matrix_bar), i, f),
            case: &case,
        },
    );
    for bar in map_bar
        .iter()
        .chain(std::iter::once(&matrix_bar))
        .map(|(b, _)| b)
        .chain(bars.iter().map(|(_, b)| b))
    {
        bar.finish_and_clear();
    }
    let paper::Reproduction {
        outcome,
        matrix,
        matrix_wall_s,
        map,
        info,
    } = outcome.map_err(flag_error)?;
    let mut tables = table2_terminal_under(&outcome.rows, &info.table2_under);
    for v in &info.variants {
        if let Some((_, rows)) = outcome.variant_rows.iter().find(|(n, _)| *n == v.name) {
            tables.push('\n');
            tables.push_str(&table2_terminal_under(rows, &v.under));
        }
    }
    let c = MatrixCounts::of(&matrix);
    let text = format!(
        "{tables}fault matrix: {} faults in {:.2} s: {}\n\
         {} cases{} in {:.2} s (simulations {:.2} s, tables, figures and report {:.2} s; {} fidelity, seed {})\nreport: {}\n",
        matrix.len() - 1,
        matrix_wall_s,
        c.sentence(false),
        outcome.runs.len(),
        if info.variants.is_empty() {
            String::new()
        } else {
            format!(" under {} readings of eq. 11", info.variants.len() + 1)
        },
        outcome.wall_s,
        outcome.cases_wall_s,
        outcome.wall_s - outcome.cases_wall_s,
        fidelity.as_str(),
        args.seed,
        outcome.report_path.display()
    );
    let text = match &map {
        Some(map) => format!(
            "{text}design map: {} designs x {} cases in {:.2} s (averaged fidelity, seed {}); criteria of the paper's pattern met (of 6):\n{}",
            map.points.len(),
            Case::ALL.len(),
            map.wall_s,
            map.seed,
            map.markdown()
        ),
        None => text,
    };
    print_stdout(&text)
}
