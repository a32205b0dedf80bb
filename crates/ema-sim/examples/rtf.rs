//! Runs `SECONDS` (default 5) of a smooth manoeuvre in the fidelity given
//! as the first argument (`averaged` or `switching`) and prints the run's
//! statistics. `cargo run --release -p ema-sim --example rtf -- switching 5`

use ema_sim::{CommandProfile, FaultSchedule, Fidelity, SimConfig, simulate};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let fidelity = match args.get(1).map(String::as_str) {
        Some("switching") => Fidelity::Switching,
        _ => Fidelity::Averaged,
    };
    let seconds: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5.0);
    let n = (seconds * 1000.0) as usize;
    let time_s: Vec<f64> = (0..=n).map(|k| k as f64 * 1e-3).collect();
    let theta_demand_rad = time_s
        .iter()
        .map(|&t| 0.1 * (2.0 * std::f64::consts::PI * 0.5 * t).sin())
        .collect();
    let prof = CommandProfile {
        time_s,
        theta_demand_rad,
        manoeuvre_starts_s: vec![0.0],
    };
    let cfg = SimConfig::reference(fidelity, 1);
    match simulate(&cfg, &prof, &FaultSchedule::new(), seconds, &mut |_| {}) {
        Ok(r) => println!("{}: {:?}", fidelity.as_str(), r.stats),
        Err(e) => eprintln!("error: {e}"),
    }
}
