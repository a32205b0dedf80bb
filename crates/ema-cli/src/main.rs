//! `ema`: the command-line tool. It parses arguments, calls the libraries and
//! maps errors to exit codes; nothing else lives here.

// The doc comments of the argument structs are the command-line help
// (clap), where `[plant]` and `KIND[:ARG]` are literal text, not links.
#![allow(rustdoc::broken_intra_doc_links)]

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod faults;
mod monitor;
mod montecarlo;
mod reproduce;
mod simulate;
#[cfg(test)]
mod third_monitor;

/// Health monitoring of electromechanical flight-control actuators: simulate
/// the actuator with faults, run the position-tracking monitors (OLM, ILM)
/// on it or on a recorded log, and rerun the paper's campaign (Di Rito and
/// Schettini, 2018). Every command's --help says more; the README and docs/
/// of the project explain the model and the files.
#[derive(Debug, Parser)]
#[command(name = "ema", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the monitors on a recorded log: the OLM and ILM position-tracking
    /// monitors, and the current monitor when the log has its columns.
    Monitor(monitor::Args),
    /// Simulate the actuator, with faults, and run the monitors on it.
    Simulate(simulate::Args),
    /// Rerun the paper's test campaign and write Table 2, the figures and a report.
    Reproduce(reproduce::Args),
    /// Inject every fault kind once and write the detection and isolation matrix.
    Faults(faults::Args),
    /// Dispersed runs for normal operation and each fault class: detection
    /// probability, false alarms with confidence bounds, latencies, ROC.
    Montecarlo(montecarlo::Args),
    /// Tune a PTM's threshold u_th over dispersed normal runs and jams.
    Tune(montecarlo::TuneArgs),
}

fn main() -> ExitCode {
    // Ctrl-C or a `kill` during a run: the atomic writes in progress leave
    // no temporary or staged file behind (no result is complete before its
    // rename; an output directory's commit, once begun, is finished first),
    // and the status says the run was interrupted. Installed first, so a
    // signal however early (while the arguments are parsed) exits 130.
    let _ = ctrlc::set_handler(|| {
        ema_io::fsio::remove_temporary_files();
        std::process::exit(130);
    });
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // clap prints help and version to stdout with status 0, usage errors with 2.
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    let outcome = match cli.command {
        Command::Monitor(args) => monitor::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Reproduce(args) => reproduce::run(args),
        Command::Faults(args) => faults::run(args),
        Command::Montecarlo(args) => montecarlo::run(args),
        Command::Tune(args) => montecarlo::tune(args),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("ema: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
