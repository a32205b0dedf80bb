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
        let ts = &r.timeseries;
        let olm_peak = ts.olm_count.iter().max().copied().unwrap_or(0);
        let ilm_peak = ts.ilm_count.iter().max().copied().unwrap_or(0);
        let u_olm = ts.olm_u.iter().cloned().fold(0.0, f64::max);
        let u_ilm = ts.ilm_u.iter().cloned().fold(0.0, f64::max);
        println!(
            "{}: counter peaks OLM {olm_peak}, ILM {ilm_peak} of 40; residual peaks OLM {u_olm:.5}, ILM {u_ilm:.5}",
            fid.as_str()
        );
        assert_eq!(r.olm_first_flag_s, None);
        assert_eq!(r.ilm_first_flag_s, None);
        assert!(ts.olm_flag.iter().all(|f| !f) && ts.ilm_flag.iter().all(|f| !f));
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
        let olm = r.olm_first_flag_s.map(|t| t - t_jam);
        let ilm = r.ilm_first_flag_s.map(|t| t - t_jam);
        println!("jam at {t_jam} s: OLM latency {olm:?} s, ILM latency {ilm:?} s");
        assert!(olm.is_some_and(|l| (0.0..=0.1).contains(&l)), "OLM {olm:?}");
        assert!(ilm.is_some_and(|l| (0.0..=0.1).contains(&l)), "ILM {ilm:?}");
    }
}
