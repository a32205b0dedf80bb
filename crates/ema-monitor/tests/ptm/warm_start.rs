//! A restart of the monitors while the actuator moves fast: from rest (note
//! 6, the paper's start) the ILM trails the response and flags a healthy
//! actuator; started on the moving actuator (`Ptm::start_moving`, with the
//! speed from two feedback samples) both monitors follow it.

use ema_monitor::{Float, IlmPtm, OlmPtm, Predictor, Ptm, PtmState};

use crate::synth::{self, LogSpec, T_M_S};

/// The healthy log (no jam, no dropout) and the samples where the actuator
/// moves at 0.9 rad/s or more.
fn healthy_fast_samples() -> (Vec<synth::Sample>, Vec<usize>) {
    let log = synth::generate(LogSpec {
        duration_s: 10.0,
        jam_at_s: None,
        dropout_at_s: None,
    });
    let fast = (1..log.len() - 1)
        .filter(|&k| {
            ((log[k].theta_feedback_rad - log[k - 1].theta_feedback_rad) / T_M_S).abs() >= 0.9
        })
        .collect();
    (log, fast)
}

/// Restarts `ptm` at sample `k` (a reset, then either the next sample at
/// rest or a start on the moving actuator) and runs it to the end; whether
/// it flagged.
fn flags_after_restart<F: Float, P: Predictor<F>>(
    ptm: &Ptm<F, P>,
    log: &[synth::Sample],
    k: usize,
    moving: bool,
) -> bool {
    let mut state = PtmState::default();
    let f = F::from_f64;
    if moving {
        let omega = (log[k].theta_feedback_rad - log[k - 1].theta_feedback_rad) / T_M_S;
        assert!(ptm.start_moving(
            &mut state,
            f(log[k].theta_feedback_rad),
            f(omega),
            f(log[k].supply_voltage_v)
        ));
    }
    log[k + 1..].iter().any(|s| {
        ptm.step(
            &mut state,
            f(s.theta_demand_rad),
            f(s.theta_feedback_rad),
            f(s.supply_voltage_v),
        )
        .flag
    })
}

#[test]
fn a_restart_on_the_moving_actuator_raises_no_false_alarm() {
    let (log, fast) = healthy_fast_samples();
    assert!(fast.len() > 20, "{} fast samples", fast.len());
    let ilm = IlmPtm::<f32>::table1();
    let olm = OlmPtm::<f32>::table1();
    // From rest (the paper's start) the ILM false-alarms somewhere in the
    // fast moves.
    let at_rest = fast
        .iter()
        .filter(|&&k| flags_after_restart(&ilm, &log, k, false))
        .count();
    println!(
        "restarts in fast moves: {} of {} flag the ILM from rest",
        at_rest,
        fast.len()
    );
    assert!(
        at_rest > 0,
        "no false alarm from rest: the test shows nothing"
    );
    // Started on the moving actuator, neither monitor does, anywhere.
    for &k in &fast {
        assert!(
            !flags_after_restart(&ilm, &log, k, true),
            "ILM, restart at {k}"
        );
        assert!(
            !flags_after_restart(&olm, &log, k, true),
            "OLM, restart at {k}"
        );
    }
    // A non-finite estimate, or a supply at the floor, is refused and
    // changes nothing.
    let mut state = PtmState::default();
    assert!(!ilm.start_moving(&mut state, 0.1, f32::NAN, 28.0));
    assert!(!ilm.start_moving(&mut state, 0.1, 0.5, 7.0));
    assert_eq!(state, PtmState::default());
}

/// A glitch in the speed estimate (one RVDT sample 20 mrad off makes
/// 5 rad/s, five times what the actuator can do) cannot start a prediction
/// faster than eq. (11) allows: on an actuator at rest, the restarted
/// monitors decelerate from the speed limit and stay below `lat`. Unlimited,
/// 5 rad/s flagged the ILM and 25 rad/s both.
#[test]
fn a_restart_speed_is_limited_to_the_speed_saturation() {
    let ilm = IlmPtm::<f32>::table1();
    let olm = OlmPtm::<f32>::table1();
    for omega in [5.0f32, 25.0, 1e7, -1e7] {
        for (name, flagged) in [
            ("ILM", rest_after_restart(&ilm, omega)),
            ("OLM", rest_after_restart(&olm, omega)),
        ] {
            assert!(!flagged, "{name}, restart at {omega} rad/s");
        }
    }
    let mut state = PtmState::default();
    assert!(ilm.start_moving(&mut state, 0.0, 1e7, 28.0));
    let limit = 1.047f32 * 1.0001;
    assert!(state.predictor().omega0_rad_s.abs() <= limit);
    assert!(state.predictor().omega_rad_s.abs() <= limit);
}

/// A restart with speed `omega` on an actuator at rest at 0.1 rad under a
/// constant demand: whether the monitor flags in the next 10 s.
fn rest_after_restart<P: Predictor<f32>>(ptm: &Ptm<f32, P>, omega: f32) -> bool {
    let mut state = PtmState::default();
    assert!(ptm.start_moving(&mut state, 0.1, omega, 28.0));
    (0..2500).any(|_| ptm.step(&mut state, 0.1, 0.1, 28.0).flag)
}
