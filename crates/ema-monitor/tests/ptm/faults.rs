//! Faults the PTMs must see, and f32/f64 agreement on when they see them.

use ema_monitor::{Fdl, IlmPtm, Olm, OlmPtm, PredictorParams, Ptm, PtmState};

use crate::synth::{self, LogSpec, T_M_S};
use crate::{Trace, run};

fn jam_log(jam_at_s: f64) -> Vec<synth::Sample> {
    synth::generate(LogSpec {
        duration_s: 12.0,
        jam_at_s: Some(jam_at_s),
        dropout_at_s: None,
    })
}

fn all_four(log: &[synth::Sample]) -> [Trace; 4] {
    [
        run(&OlmPtm::<f64>::table1(), log),
        run(&IlmPtm::<f64>::table1(), log),
        run(&OlmPtm::<f32>::table1(), log),
        run(&IlmPtm::<f32>::table1(), log),
    ]
}

/// A jam (the output freezes, the RVDT keeps reading the frozen position)
/// during a move is detected within 100 ms by both monitors, in f32 as in
/// f64, at the same sample. Moves start every 1.5 s; the jams fall 60 ms to
/// 400 ms into them.
#[test]
fn stuck_feedback_during_a_move_is_detected() {
    for jam_at_s in [1.56, 3.1, 4.7, 6.2, 7.9, 10.6] {
        let log = jam_log(jam_at_s);
        let jam = (jam_at_s / T_M_S).round() as usize;
        let [olm, ilm, olm32, ilm32] = all_four(&log);
        for (name, t) in [("OLM", &olm), ("ILM", &ilm)] {
            let peak = t.peak_before(jam);
            assert!(
                peak < 16,
                "{name}: counter peak {peak} before the jam at {jam_at_s} s"
            );
            let flag = t
                .flag_at
                .unwrap_or_else(|| panic!("{name} missed the jam at {jam_at_s} s"));
            assert!(
                (jam + 19..=jam + 25).contains(&flag),
                "{name}: jam at sample {jam}, flag at {flag}"
            );
        }
        assert_eq!(
            olm32.flag_at, olm.flag_at,
            "OLM f32 vs f64, jam at {jam_at_s} s"
        );
        assert_eq!(
            ilm32.flag_at, ilm.flag_at,
            "ILM f32 vs f64, jam at {jam_at_s} s"
        );
    }
}

/// Without a fault no monitor alarms over the whole manoeuvre sequence, in
/// either precision.
#[test]
fn normal_operation_raises_no_flag() {
    let log = synth::generate(LogSpec {
        duration_s: 24.0,
        jam_at_s: None,
        dropout_at_s: None,
    });
    for t in all_four(&log) {
        assert_eq!(t.flag_at, None);
        assert!(
            t.peak_before(log.len()) < 12,
            "peak {}",
            t.peak_before(log.len())
        );
    }
}

/// A hand-built stuck feedback: the demand ramps at 0.5 rad/s from rest
/// and the feedback never moves from 0. The OLM's prediction leaves the
/// feedback at once and the counter climbs by 2 a sample.
#[test]
fn stuck_feedback_on_a_ramp_flags_at_the_shortest_latency() {
    fn flag_at<P: ema_monitor::Predictor<f64>>(ptm: &Ptm<f64, P>) -> Option<usize> {
        let mut s = PtmState::default();
        (0..200).find(|&k| ptm.step(&mut s, 0.5 * T_M_S * k as f64, 0.0, 28.0).flag)
    }
    fn flag_at_f32<P: ema_monitor::Predictor<f32>>(ptm: &Ptm<f32, P>) -> Option<usize> {
        let mut s = PtmState::default();
        (0..200).find(|&k| ptm.step(&mut s, 0.5 * 0.004 * k as f32, 0.0, 28.0).flag)
    }
    let olm = flag_at(&OlmPtm::table1()).unwrap();
    let ilm = flag_at(&IlmPtm::table1()).unwrap();
    assert_eq!(flag_at_f32(&OlmPtm::table1()), Some(olm));
    assert_eq!(flag_at_f32(&IlmPtm::table1()), Some(ilm));
    // 20 exceedances are needed; the second-order ILM starts from rest and
    // needs a few samples more to leave its threshold.
    assert!((20..=30).contains(&olm), "OLM {olm}");
    assert!((20..=40).contains(&ilm), "ILM {ilm}");
}

/// NaN and ±inf count as exceedances wherever they appear, and a run of
/// them with a healthy feedback between cannot let the counter decay to
/// zero faster than it would with real exceedances.
#[test]
fn non_finite_inputs_count_as_exceedances() {
    let ptm = OlmPtm::new(
        Olm::new(PredictorParams::<f64>::table1()).unwrap(),
        Fdl::new(0.004, 40).unwrap(),
    );
    let mut s = PtmState::default();
    ptm.step(&mut s, 0.0, 0.0, 28.0);
    let bad = [
        (f64::NAN, 0.0, 28.0),
        (0.0, f64::NAN, 28.0),
        (0.0, 0.0, f64::NAN),
        (f64::INFINITY, 0.0, 28.0),
        (0.0, f64::NEG_INFINITY, 28.0),
        (0.0, 0.0, f64::INFINITY),
    ];
    for (k, &(d, fb, v)) in bad.iter().enumerate() {
        let out = ptm.step(&mut s, d, fb, v);
        assert!(out.u.is_nan());
        assert_eq!(out.count, 2 * (k as u16 + 1));
    }
    // Alternating bad and good samples: +2 -1 each pair, so it flags.
    let mut flagged = false;
    for _ in 0..40 {
        ptm.step(&mut s, 0.0, f64::NAN, 28.0);
        flagged |= ptm.step(&mut s, 0.0, 0.0, 28.0).flag;
    }
    assert!(flagged);
}
