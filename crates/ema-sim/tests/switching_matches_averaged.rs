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
        &sw.timeseries.theta_lever_rad,
        &av.timeseries.theta_lever_rad,
    );
    println!(
        "switching vs averaged: lever RMS difference {rms:.3e} rad = {:.4} % of full stroke",
        100.0 * rms / FULL_STROKE_RAD
    );
    assert!(rms < 0.005 * FULL_STROKE_RAD);
    // The switching run resolves the ripple: its currents differ from the
    // averaged ones sample by sample, but not on the mean.
    assert_ne!(sw.timeseries.i_a_a, av.timeseries.i_a_a);
}
