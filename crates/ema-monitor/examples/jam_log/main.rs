//! Writes a synthetic monitor log to standard output.
//!
//! `cargo run -p ema-monitor --example jam_log > examples/jam-log.csv`
//! writes the shipped example log (10 s, a dropped feedback sample at 3.0 s,
//! a jam at 6.1 s). `jam_log DURATION_S [JAM_AT_S]` writes a longer one, for
//! instance the one-hour log (900,000 rows) of the speed check:
//! `cargo run --release -p ema-monitor --example jam_log -- 3600 3000 > big.csv`.

mod synth;

use std::io::{self, BufWriter, Write};
use std::process::ExitCode;

use synth::LogSpec;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let spec = match parse(&args) {
        Some(spec) => spec,
        None => {
            eprintln!("usage: jam_log [DURATION_S [JAM_AT_S]]");
            return ExitCode::from(2);
        }
    };
    let samples = synth::generate(spec);
    let mut out = BufWriter::new(io::stdout().lock());
    match synth::write_csv(&samples, &mut out).and_then(|()| out.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("jam_log: {e}");
            ExitCode::from(2)
        }
    }
}

fn parse(args: &[String]) -> Option<LogSpec> {
    let num = |s: &String| s.parse::<f64>().ok().filter(|x| x.is_finite() && *x >= 0.0);
    match args {
        [] => Some(LogSpec::EXAMPLE),
        [d] => Some(LogSpec {
            duration_s: num(d)?,
            jam_at_s: None,
            dropout_at_s: None,
        }),
        [d, j] => Some(LogSpec {
            duration_s: num(d)?,
            jam_at_s: Some(num(j)?),
            dropout_at_s: None,
        }),
        _ => None,
    }
}
