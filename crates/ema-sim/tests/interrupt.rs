//! An interrupt request stops the runs under way, and only them. One test
//! in a process of its own: a request reaches every run of the process.

mod common;
use common::*;
use ema_sim::{FaultSchedule, Fidelity, SimError, interrupt};

#[test]
fn a_request_stops_the_runs_under_way_and_no_later_one() {
    let before = interrupt::epoch();
    assert!(!interrupt::since(before));
    let cfg = config(Fidelity::Averaged);
    let prof = step_profile(0.0, 0.1, 0.05, 3600.0);
    let (started_tx, started_rx) = std::sync::mpsc::channel();
    let long = std::thread::spawn(move || {
        let mut told = false;
        let mut progress = |_f: f64| {
            if !told {
                told = true;
                let _ = started_tx.send(());
            }
        };
        ema_sim::simulate(&cfg, &prof, &FaultSchedule::new(), 3600.0, &mut progress)
    });
    started_rx.recv().unwrap();
    let start = std::time::Instant::now();
    interrupt::request();
    assert!(interrupt::since(before));
    let r = long.join().unwrap();
    assert!(matches!(r, Err(SimError::Interrupted)), "{r:?}");
    // An hour of simulated time stopped at once (a run notes the request
    // about every 0.1 s of simulated time).
    assert!(start.elapsed().as_secs_f64() < 5.0);
    // A run started after the request runs to its end.
    assert!(!interrupt::since(interrupt::epoch()));
    let cfg = config(Fidelity::Averaged);
    let r = run_with(
        &cfg,
        &step_profile(0.0, 0.1, 0.05, 0.5),
        &FaultSchedule::new(),
        0.5,
    );
    assert_eq!(r.record.len(), 126);
}
