//! The recorded time stamps are the doubles nearest the exact instants
//! (`k t_m`), so logs and summaries print 0.172, not 0.17200000000000001,
//! and the first-flag times are among them.

mod common;
use common::*;
use ema_sim::{Fault, FaultKind, FaultSchedule, Fidelity};

#[test]
fn time_stamps_are_the_nearest_doubles_of_the_sample_instants() {
    let cfg = config(Fidelity::Averaged);
    let mut faults = FaultSchedule::new();
    faults.push(Fault {
        time_s: 0.1,
        kind: FaultKind::Jam,
    });
    let prof = step_profile(0.0, 0.2, 0.05, 1.0);
    let r = run_with(&cfg, &prof, &faults, 1.0);
    let ts = &r.record;
    assert_eq!(ts.len(), 251);
    for (k, &t) in ts.samples.time_s.iter().enumerate() {
        // k * 4 ms, the double nearest it (k / 250, correctly rounded).
        assert_eq!(t, k as f64 / 250.0, "sample {k}");
    }
    assert_eq!(ts.samples.time_s[43].to_string(), "0.172");
    let flag = r.first_flag_s("olm").expect("the jam is flagged");
    assert!(ts.samples.time_s.contains(&flag), "{flag}");
    assert_eq!(r.stats.simulated_s, 1.0);
}
