//! The switching and averaged fidelities agree on the lever position
//! within 0.5 % of the full stroke (1.048 rad) RMS over a normal manoeuvre.

mod common;
use common::*;
use ema_sim::Fidelity;

#[test]
fn switching_and_averaged_agree_on_the_position() {
    let prof = normal_manoeuvre();
    let d = prof.duration_s();
    let sw = run(&config(Fidelity::Switching), &prof, d);
    let av = run(&config(Fidelity::Averaged), &prof, d);
    let rms = rms_diff(
        &sw.record.samples.theta_lever_rad,
        &av.record.samples.theta_lever_rad,
    );
    println!(
        "switching vs averaged: lever RMS difference {rms:.3e} rad = {:.4} % of full stroke",
        100.0 * rms / FULL_STROKE_RAD
    );
    assert!(rms < 0.005 * FULL_STROKE_RAD);
    // The switching run resolves the ripple: its currents differ from the
    // averaged ones sample by sample, but not on the mean.
    assert_ne!(sw.record.samples.i_a_a, av.record.samples.i_a_a);
}

/// Both fidelities book the same switching loss: the averaged one the
/// period average of the four leg commutations per bridge of the unipolar
/// PWM, the switching one each edge, and neither any on the isolated bridge
/// of a shorted coil (whose circulating current never passes its switches).
#[test]
fn switching_and_averaged_book_the_same_switching_loss() {
    let prof = normal_manoeuvre();
    let d = prof.duration_s();
    let mut short = ema_sim::FaultSchedule::new();
    short.push(ema_sim::Fault {
        time_s: 0.5 * d,
        kind: ema_sim::FaultKind::ShortCoil {
            phase: ema_sim::Phase::A,
        },
    });
    for faults in [ema_sim::FaultSchedule::new(), short] {
        let sw = run_with(&config(Fidelity::Switching), &prof, &faults, d).energy;
        let av = run_with(&config(Fidelity::Averaged), &prof, &faults, d).energy;
        println!(
            "switching loss: {:.5} J switching, {:.5} J averaged ({} faults)",
            sw.switching_j,
            av.switching_j,
            faults.faults().len()
        );
        assert!(sw.switching_j > 0.0);
        let ratio = sw.switching_j / av.switching_j;
        assert!((ratio - 1.0).abs() < 0.05, "ratio {ratio}");
    }
}
