//! The paper's threshold rule on the default actuator: the smallest `u_th`
//! of each monitor without a false alarm in the normal run, and Table 2
//! replayed at those thresholds next to Table 2 at Table 1's. Offline: the
//! five cases are simulated once, and the fault detection logic is rerun
//! on their residuals (which do not depend on `u_th`).
//!
//! `cargo run --release -p ema-campaign --example threshold_rule -- [averaged|switching] [SEED]`

use ema_campaign::faults::Case;
use ema_campaign::metrics::{Monitor, Table2Row, table2_rows};
use ema_campaign::profile::trainer;
use ema_campaign::report::table2_terminal;
use ema_campaign::thresholds::{replay, smallest_quiet_threshold};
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
    let lat = cfg.monitor.lat;
    let table1 = [cfg.monitor.olm_u_th, cfg.monitor.ilm_u_th];
    let normal = &runs
        .iter()
        .find(|(c, _)| *c == Case::Normal)
        .expect("the normal case")
        .1
        .timeseries;
    let rule = Monitor::ALL.map(|m| {
        smallest_quiet_threshold(m.residuals(normal), lat)
            .expect("the normal run has a quiet threshold")
    });
    println!(
        "{} fidelity, seed {seed}: the smallest u_th without a false alarm in the normal run",
        fidelity.as_str()
    );
    for (k, m) in Monitor::ALL.iter().enumerate() {
        println!(
            "  {}: {:.7} (Table 1: {}, {:.2} times as large)",
            m.label(),
            rule[k],
            table1[k],
            table1[k] / rule[k]
        );
    }
    for (name, u_th) in [
        ("Table 1's thresholds", table1),
        ("the rule's thresholds", rule),
    ] {
        let rows: Vec<Table2Row> = runs
            .iter()
            .flat_map(|(case, r)| {
                let mut ts = r.timeseries.clone();
                let (oc, of) = replay(&ts.olm_u, u_th[0], lat).expect("a valid threshold");
                let (ic, ifl) = replay(&ts.ilm_u, u_th[1], lat).expect("a valid threshold");
                (ts.olm_count, ts.olm_flag, ts.ilm_count, ts.ilm_flag) = (oc, of, ic, ifl);
                table2_rows(*case, &ts, &case.schedule(), &profile, lat)
            })
            .collect();
        println!("\nAt {name} (OLM {}, ILM {}):", u_th[0], u_th[1]);
        print!("{}", table2_terminal(&rows));
    }
}
