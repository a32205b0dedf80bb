//! `ema faults`: the detection and isolation matrix.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::Context;
use ema_campaign::matrix::{INJECTION_S, matrix_csv, matrix_faults, run_matrix};
use ema_io::outdir::OutDir;
use ema_io::{load, profile};
use ema_report::fault_matrix::{self, MatrixCounts};
use ema_sim::Fidelity;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::simulate::{FidelityArg, print_stdout};

/// The matrix's table, in the output directory.
pub const CSV: &str = "fault_matrix.csv";

/// Every fault kind once on the trainer profile, injected at 10.4 s (each
/// coil open and shorted, each sensor biased, stuck and open, the supply,
/// the cooling, each lane, the link, a jam), and normal operation; writes
/// fault_matrix.csv (what each monitor saw, what was isolated, the final
/// mode) and fault_matrix.svg.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory: fault_matrix.csv, fault_matrix.svg.
    #[arg(long, value_name = "DIR", default_value = "ema-faults")]
    pub out: PathBuf,
    /// Drive fidelity of every run.
    #[arg(long, value_enum, default_value_t = FidelityArg::Switching)]
    pub fidelity: FidelityArg,
    /// Seed of every random draw (the same for every run).
    #[arg(
        long,
        value_name = "N",
        default_value_t = 0,
        allow_hyphen_values = true
    )]
    pub seed: u64,
    /// Configuration file (TOML) with [plant], [control] and [monitor]
    /// sections; missing keys take the reference actuator's values.
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
}

/// Runs `ema faults`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let fidelity = Fidelity::from(args.fidelity);
    let (cfg, _) = load::config_or_reference(args.config.as_deref(), fidelity, args.seed)
        .context("--config")?;
    let profile = profile::trainer();
    ema_sim::run_periods(&cfg, profile.duration_s()).context("--config")?;
    let inputs: Vec<(&str, &Path)> = args
        .config
        .iter()
        .map(|c| ("--config", c.as_path()))
        .collect();
    let outputs = [PathBuf::from(CSV), PathBuf::from(fault_matrix::FILE_NAME)];
    let out = OutDir::open(&args.out, &outputs, &inputs).context("--out")?;

    let n = matrix_faults().len() + 1;
    let bar = ProgressBar::with_draw_target(
        Some(1000 * n as u64),
        if std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    if let Ok(style) = ProgressStyle::with_template(
        "{msg:>8} [{bar:40.cyan/blue}] {percent:>3}% {elapsed_precise} (eta {eta})",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message("faults");
    let done: Vec<AtomicU64> = (0..n).map(|_| AtomicU64::new(0)).collect();
    let progress = |i: usize, f: f64| {
        if let Some(d) = done.get(i) {
            d.store((f.clamp(0.0, 1.0) * 1000.0) as u64, Ordering::Relaxed);
        }
        bar.set_position(done.iter().map(|d| d.load(Ordering::Relaxed)).sum());
    };
    let start = std::time::Instant::now();
    let rows = run_matrix(&cfg, &profile, &progress);
    bar.finish_and_clear();
    let rows = rows.map_err(|(fault, e)| {
        anyhow::Error::new(e).context(match fault {
            Some(f) => format!("fault {f}"),
            None => "normal operation".to_string(),
        })
    })?;
    let wall_s = start.elapsed().as_secs_f64();

    let csv = matrix_csv(&rows);
    let svg = fault_matrix::render(
        &rows,
        &format!("{} fidelity, seed {}", fidelity.as_str(), args.seed),
    );
    out.stage(Path::new(CSV), |w| w.write_all(csv.as_bytes()))?;
    out.stage(Path::new(fault_matrix::FILE_NAME), |w| {
        w.write_all(svg.as_bytes())
    })?;
    out.commit()?;

    let c = MatrixCounts::of(&rows);
    let mut text = format!(
        "{:<28} {:<14} {:<30} {}\n",
        "fault", "final mode", "isolated as", "first flags, s after the injection"
    );
    for r in &rows {
        let flags: Vec<String> = r
            .monitors
            .iter()
            .filter_map(|(name, l)| l.map(|l| format!("{name} {l:.3}")))
            .collect();
        text.push_str(&format!(
            "{:<28} {:<14} {:<30} {}\n",
            r.fault_name(),
            r.final_mode.name(),
            if r.isolated_as.is_empty() {
                "-".to_string()
            } else {
                let mark = if r.correct {
                    ""
                } else if r.indistinguishable {
                    " ="
                } else {
                    " *"
                };
                format!("{}{mark}", r.isolated_as)
            },
            flags.join(", ")
        ));
    }
    text.push_str(&format!(
        "* isolated as another fault; = as one these sensors cannot tell from it (stuck at the open reading)\n\
         {} faults at {INJECTION_S} s: {}\n\
         {} runs in {wall_s:.2} s ({} fidelity, seed {})\nwrote {} and {}\n",
        rows.len() - 1,
        c.sentence(true),
        rows.len(),
        fidelity.as_str(),
        args.seed,
        args.out.join(CSV).display(),
        args.out.join(fault_matrix::FILE_NAME).display(),
    ));
    print_stdout(&text)
}
