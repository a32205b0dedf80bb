//! Halving the plant's integration sub-step (averaged fidelity, the
//! default 50 us, one sub-step per PWM period, against 25 us and 12.5 us) changes the
//! lever position by less than 1 urad at any MON sample over a normal
//! manoeuvre (one RVDT count is 18 urad), and the change shrinks as the
//! step does (the scheme converges). The
//! sensors are noise-free and unquantised here: the closed loop would
//! otherwise amplify a sub-microradian integration difference into a flip
//! of one RVDT count, which no step size removes.

mod common;
use common::*;
use ema_sim::Fidelity;

fn lever_with_substep(h_s: f64) -> Vec<f64> {
    let mut cfg = config(Fidelity::Averaged);
    cfg.plant.solver.max_substep_s = h_s;
    cfg.plant.sensors.remove_noise_and_quantisation();
    let prof = normal_manoeuvre();
    run(&cfg, &prof, prof.duration_s())
        .record
        .samples
        .theta_lever_rad
}

#[test]
fn halving_the_substep_changes_the_position_by_less_than_1_urad() {
    let a = lever_with_substep(50e-6);
    let b = lever_with_substep(25e-6);
    let c = lever_with_substep(12.5e-6);
    let max_ab = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let max_bc = b
        .iter()
        .zip(&c)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    println!(
        "max |theta(50 us) - theta(25 us)| = {max_ab:.3e} rad; max |theta(25 us) - theta(12.5 us)| = {max_bc:.3e} rad"
    );
    assert!(max_ab < 1e-6, "{max_ab}");
    assert!(max_bc < 1e-6, "{max_bc}");
    assert!(
        max_bc < 0.5 * max_ab,
        "no convergence: {max_ab} then {max_bc}"
    );
}
