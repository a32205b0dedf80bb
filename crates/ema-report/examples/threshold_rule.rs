//! The paper's threshold rule on the default actuator: the smallest `u_th`
//! of each monitor without a false alarm in the normal run; the latency of
//! a jam 0.1 s into each move of the first manoeuvre (the rule's other
//! half: every jam caught within 100 ms); and Table 2 replayed at those
//! thresholds next to Table 2 at Table 1's. Offline: each run is simulated
//! once, and the fault detection logic is rerun on its residuals (which do
//! not depend on `u_th`).
//!
//! `cargo run --release -p ema-report --example threshold_rule -- [averaged|switching] [SEED]`

use ema_campaign::cases::Case;
use ema_campaign::metrics::{Table2Row, table2_rows};
use ema_campaign::thresholds::{
    first_flag, jam_instants_s, jam_run, replay, smallest_quiet_threshold,
};
use ema_io::profile::trainer;
use ema_report::report::table2_terminal;
use ema_sim::{Fidelity, SimConfig, SimResult, simulate};
use rayon::prelude::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let fidelity = match args.get(1).map(String::as_str) {
        Some("switching") => Fidelity::Switching,
        _ => Fidelity::Averaged,
    };
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0);
    let cfg = SimConfig::reference(fidelity, seed);
    let profile = trainer();
    let runs: Vec<(Case, SimResult)> = Case::ALL
        .par_iter()
        .map(|&case| {
            let r = simulate(
                &cfg,
                &profile,
                &case.schedule(),
                profile.duration_s(),
                &mut |_| {},
            )
            .expect("the reference campaign runs");
            (case, r)
        })
        .collect();
    let normal = &runs
        .iter()
        .find(|(c, _)| *c == Case::Normal)
        .expect("the normal case")
        .1
        .record;
    let table1: Vec<f64> = normal.monitors.iter().map(|m| m.u_th).collect();
    let rule: Vec<f64> = normal
        .monitors
        .iter()
        .map(|m| {
            smallest_quiet_threshold(&m.u, m.lat).expect("the normal run has a quiet threshold")
        })
        .collect();
    println!(
        "{} fidelity, seed {seed}: the smallest u_th without a false alarm in the normal run",
        fidelity.as_str()
    );
    for (k, m) in normal.monitors.iter().enumerate() {
        println!(
            "  {}: {:.7} (Table 1: {}, {:.2} times as large)",
            m.label,
            rule[k],
            table1[k],
            table1[k] / rule[k]
        );
    }

    // Jams 0.1 s into each move of the first manoeuvre, each run to 1 s
    // after its jam.
    let jams: Vec<(f64, SimResult)> = jam_instants_s()
        .into_par_iter()
        .map(|t_jam| {
            let r = jam_run(&cfg, &profile, t_jam, 1.0).expect("a jam run");
            (t_jam, r)
        })
        .collect();
    println!("\nJams 0.1 s into each move: latency from the jam (the rule asks for <= 100 ms)");
    for (name, u_th) in [("Table 1's", &table1), ("the rule's", &rule)] {
        print!("  at {name:10}");
        for (k, label) in normal.monitors.iter().map(|m| m.label).enumerate() {
            let lat_ms: Vec<String> = jams
                .iter()
                .map(|(t_jam, r)| {
                    let ts = &r.record;
                    let m = &ts.monitors[k];
                    match first_flag(&m.u, u_th[k], m.lat) {
                        Some(i) => format!("{:.0}", 1000.0 * (ts.time_s()[i] - t_jam)),
                        None => "n.d.".to_string(),
                    }
                })
                .collect();
            print!(" {label}: {} ms;", lat_ms.join(", "));
        }
        println!();
    }

    for (name, u_th) in [
        ("Table 1's thresholds", &table1),
        ("the rule's thresholds", &rule),
    ] {
        let rows: Vec<Table2Row> = runs
            .iter()
            .flat_map(|(case, r)| {
                let mut ts = r.record.clone();
                for (m, &th) in ts.monitors.iter_mut().zip(u_th.iter()) {
                    (m.count, m.flag) = replay(&m.u, th, m.lat).expect("a valid threshold");
                    m.u_th = th;
                }
                table2_rows(*case, &ts, &case.schedule(), &profile)
            })
            .collect();
        println!("\nAt {name} (OLM {}, ILM {}):", u_th[0], u_th[1]);
        print!("{}", table2_terminal(&rows));
    }
}
