//! The MON lane in closed loop: both monitors stay silent in normal
//! operation on the smooth test manoeuvre, and a jam during a move is
//! detected by both within 100 ms of the jam.

mod common;
use common::*;
use ema_sim::{Fault, FaultKind, FaultSchedule, Fidelity};

#[test]
fn monitors_are_silent_in_normal_operation() {
    let prof = normal_manoeuvre();
    for fid in [Fidelity::Averaged, Fidelity::Switching] {
        let r = run(&config(fid), &prof, prof.duration_s());
        let ts = &r.record;
        let olm_peak = ts
            .monitor("olm")
            .unwrap()
            .count
            .iter()
            .max()
            .copied()
            .unwrap_or(0);
        let ilm_peak = ts
            .monitor("ilm")
            .unwrap()
            .count
            .iter()
            .max()
            .copied()
            .unwrap_or(0);
        let u_olm = ts
            .monitor("olm")
            .unwrap()
            .u
            .iter()
            .cloned()
            .fold(0.0, f64::max);
        let u_ilm = ts
            .monitor("ilm")
            .unwrap()
            .u
            .iter()
            .cloned()
            .fold(0.0, f64::max);
        println!(
            "{}: counter peaks OLM {olm_peak}, ILM {ilm_peak} of 40; residual peaks OLM {u_olm:.5}, ILM {u_ilm:.5}",
            fid.as_str()
        );
        assert_eq!(r.first_flag_s("olm"), None);
        assert_eq!(r.first_flag_s("ilm"), None);
        assert!(
            ts.monitor("olm").unwrap().flag.iter().all(|f| !f)
                && ts.monitor("ilm").unwrap().flag.iter().all(|f| !f)
        );
    }
}

#[test]
fn jam_during_a_move_is_detected_within_100_ms() {
    let prof = normal_manoeuvre();
    for t_jam in [0.70, 1.33, 2.5] {
        let faults: FaultSchedule = [Fault {
            time_s: t_jam,
            kind: FaultKind::Jam,
        }]
        .into_iter()
        .collect();
        let r = run_with(&config(Fidelity::Averaged), &prof, &faults, t_jam + 0.3);
        let olm = r.first_flag_s("olm").map(|t| t - t_jam);
        let ilm = r.first_flag_s("ilm").map(|t| t - t_jam);
        println!("jam at {t_jam} s: OLM latency {olm:?} s, ILM latency {ilm:?} s");
        assert!(olm.is_some_and(|l| (0.0..=0.1).contains(&l)), "OLM {olm:?}");
        assert!(ilm.is_some_and(|l| (0.0..=0.1).contains(&l)), "ILM {ilm:?}");
    }
}
