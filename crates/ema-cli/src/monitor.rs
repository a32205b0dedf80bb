//! `ema monitor`: the MON lane's monitors on a recorded log (the PTMs on
//! every log, the current monitor when the log has its columns).

use std::io;
use std::path::PathBuf;

use anyhow::Context;
use ema_io::config::EmaConfig;
use ema_io::load;
use ema_io::monitor_log::{self, LogError};

/// Arguments of `ema monitor`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Monitor log (CSV): a header with the columns time_s,
    /// theta_demand_rad, theta_feedback_rad, supply_voltage_v in any order
    /// (others ignored; without theta_feedback_rad, theta_rvdt2_rad as
    /// `ema simulate` writes it), then one row per monitor sample, spaced
    /// by t_m. A non-finite value, or a supply at or below supply_min_v
    /// (7 V), is a bad sample: it counts as an exceedance.
    #[arg(long, value_name = "LOG.csv")]
    pub input: PathBuf,
    /// Output CSV, written atomically; standard output when absent. Never the
    /// input file. Columns: time_s, then per monitor its prediction, u,
    /// count and flag (olm_theta_rad, olm_u, olm_count, olm_flag, then the
    /// ILM's; coil_u, coil_count, coil_flag when the log has the current
    /// monitor's columns). A summary line per monitor goes to standard
    /// error.
    #[arg(long, value_name = "OUT.csv")]
    pub output: Option<PathBuf>,
    /// Configuration (TOML): [monitor] sets what the monitors share (the
    /// Table 1 parameters, t_m = 0.004 s, lat = 40), [monitor.olm] and
    /// [monitor.ilm] each PTM's u_th, [monitor.NAME] an isolator's
    /// parameters (coil, xcurrent, transducer, xposition, supply, psutemp,
    /// watchdog, vdemand, jam); missing keys take Table 1's
    /// values. The same file as for `ema simulate`, checked whole as it
    /// checks it ([plant] and [control] too).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
}

/// Runs `ema monitor`: one output row per input row, then one summary line
/// per monitor on standard error.
pub fn run(args: Args) -> anyhow::Result<()> {
    run_with::<ema_monitor::StandardLane<f64>>(args)
}

/// Runs `ema monitor` with the MON lane of the monitors `L`.
pub(crate) fn run_with<L: ema_monitor::MonitorList<f64>>(args: Args) -> anyhow::Result<()> {
    // The file is checked whole, as `ema simulate` checks it (the monitor
    // sample time against the PWM period, too): a file valid for one
    // command is valid for all. Fidelity and seed change nothing of that.
    let monitors: ema_sim::MonitorSetup<L> = match &args.config {
        Some(path) => {
            load::read_config_for::<L>(path, ema_sim::Fidelity::Averaged, 0)
                .context("--config")?
                .0
                .monitor
        }
        None => EmaConfig::<L>::default().resolve()?.monitor,
    };
    let summary = match &args.output {
        Some(output) => {
            // Nor may the output replace the --config (the --input is
            // checked where the log is opened).
            let inputs: Vec<(&str, &std::path::Path)> = args
                .config
                .iter()
                .map(|c| ("--config", c.as_path()))
                .collect();
            ema_io::fsio::check_not_inputs(std::slice::from_ref(output), &inputs)
                .context("--output")?;
            monitor_log::run_to_file(&args.input, output, &monitors)?
        }
        None => match monitor_log::run_to_writer(&args.input, &monitors, io::stdout().lock()) {
            // The reader of standard output has gone (`| head`): stop quietly.
            Err(LogError::Write(e)) if e.kind() == io::ErrorKind::BrokenPipe => return Ok(()),
            other => other?,
        },
    };
    if summary.samples == 0 {
        eprintln!(
            "warning: {}: the log has a header and no samples",
            args.input.display()
        );
    } else if summary.bad_samples > 0 {
        eprintln!(
            "warning: {}: {} of {} samples are bad (a value that is not finite, or a supply at or \
             below supply_min_v = {} V); each counts as an exceedance",
            args.input.display(),
            summary.bad_samples,
            summary.samples,
            ema_num::Num(monitors.lane().predictor.supply_min_v)
        );
    }
    for m in &summary.monitors {
        eprintln!("{}: {m}", m.label);
    }
    Ok(())
}
