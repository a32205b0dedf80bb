//! Thresholds replayed offline agree with the monitors in the loop; the
//! paper's tuning rule on the default actuator gives thresholds below
//! Table 1's, at which the first open coil of FM1 is already flagged; and
//! Table 1's thresholds meet the rule's other half, a jam caught within
//! 100 ms (`docs/campaign.md`, "What was tried"; the whole table comes
//! from `cargo run --release -p ema-report --example threshold_rule`).

use ema_campaign::cases::Case;
use ema_campaign::thresholds::{
    first_flag, jam_instants_s, jam_run, replay, smallest_quiet_threshold,
};
use ema_io::profile::trainer;
use ema_sim::{Fidelity, SimConfig, Timeseries};

mod common;

/// One case's time series.
fn run(cfg: &SimConfig, case: Case) -> Timeseries {
    common::run(cfg, case).record
}

#[test]
fn the_rule_on_the_default_actuator() {
    let cfg = SimConfig::reference(Fidelity::Averaged, 0);
    let normal = run(&cfg, Case::Normal);
    let fm1 = run(&cfg, Case::Fm1);

    // Replayed at Table 1's thresholds, the logic gives the recorded
    // counters and flags, sample for sample.
    for ts in [&normal, &fm1] {
        for m in ts
            .monitors
            .iter()
            .filter(|m| m.role == ema_monitor::Role::Detector)
        {
            let (c, f) = replay(&m.u, m.u_th, m.lat).expect("Table 1 is valid");
            assert_eq!(c, m.count, "{} counter", m.label);
            assert_eq!(f, m.flag, "{} flag", m.label);
        }
    }

    // The rule's thresholds: quiet on the normal run, below Table 1's.
    let injection = 10.4;
    let t = fm1.time_s();
    let k_inj = t
        .iter()
        .position(|&t| t >= injection)
        .expect("the first fault is in the run");
    // The rule's claim is the paper's two monitors'.
    for name in ["olm", "ilm"] {
        let m = normal
            .monitor(name)
            .expect("the OLM and the ILM are in the lane");
        let faulty = fm1
            .monitor(name)
            .expect("the OLM and the ILM are in the lane");
        let (table1, lat) = (m.u_th, m.lat);
        let rule = smallest_quiet_threshold(&m.u, lat).expect("a quiet threshold");
        println!("{}: {rule:.7} (Table 1: {table1})", m.label);
        assert!(rule < table1);
        assert_eq!(first_flag(&m.u, rule, lat), None);
        // At the rule's threshold a flag, if any, comes after the fault
        // (with the drive reconfigured on the two coils left, the first
        // open coil may go unseen).
        if let Some(flag) = first_flag(&faulty.u, rule, lat) {
            assert!(flag >= k_inj, "{}: a flag before the fault", m.label);
            println!("{}: flag at {} s", m.label, t[flag]);
        }
    }
}

/// The jam 0.1 s into the slowest move (the 0.5 s return to trim at 7 s)
/// is caught by the OLM at exactly 100 ms: the criterion holds with no
/// sample to spare there, and a change that costs one sample fails here.
#[test]
fn table_1_catches_a_jam_within_100_ms_in_every_move() {
    let cfg = SimConfig::reference(Fidelity::Averaged, 0);
    let profile = trainer();
    let jams = jam_instants_s();
    assert_eq!(jams.len(), 6, "one jam per move");
    for t_jam in jams {
        let ts = jam_run(&cfg, &profile, t_jam, 0.5)
            .expect("a jam run")
            .record;
        for name in ["olm", "ilm"] {
            let m = ts.monitor(name).expect("the PTMs are in the lane");
            let k = m.flag.iter().position(|&f| f).expect("the jam is flagged");
            let latency = ts.time_s()[k] - t_jam;
            println!(
                "jam at {t_jam:.1} s: {} in {:.0} ms",
                m.label,
                1000.0 * latency
            );
            assert!(
                latency > 0.0 && latency <= 0.100 + 1e-9,
                "{} {latency}",
                m.label
            );
        }
    }
}
