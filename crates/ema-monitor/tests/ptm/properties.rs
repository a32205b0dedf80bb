//! Invariants of the PTMs over random demands, feedbacks, supply voltages,
//! end strokes, thresholds and both readings of eq. (11), non-finite
//! samples included.

use ema_monitor::{
    Fdl, Float, Ilm, IlmPtm, Olm, OlmPtm, PredictorParams, PtmState, SpeedLimitReading,
};
use proptest::prelude::*;

/// A sample value: mostly finite, sometimes NaN or ±inf.
fn value(range: core::ops::Range<f64>) -> impl Strategy<Value = f64> {
    prop_oneof![
        20 => range,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
    ]
}

/// (demand rad, feedback rad, supply V); demands beyond the end strokes,
/// and supplies from a negative (faulty) reading, a bad sample like any
/// below the 7 V floor, to well above nominal.
fn samples() -> impl Strategy<Value = Vec<(f64, f64, f64)>> {
    prop::collection::vec(
        (value(-1.5..1.5), value(-1.5..1.5), value(-5.0..40.0)),
        1..400,
    )
}

#[derive(Debug, Clone, Copy)]
struct Setup {
    theta_sat: f64,
    u_th: f64,
    lat: u16,
    reading: SpeedLimitReading,
}

fn setup() -> impl Strategy<Value = Setup> {
    (
        0.05..1.0_f64,
        1e-4..0.2_f64,
        3..=80_u16,
        prop::sample::select(SpeedLimitReading::ALL.to_vec()),
    )
        .prop_map(|(theta_sat, u_th, lat, reading)| Setup {
            theta_sat,
            u_th,
            lat,
            reading,
        })
}

/// Checks the FDL invariants on one output, given the previous flag and the
/// number of exceedances so far; returns the updated pair.
fn check_fdl<F: Float>(
    out: &ema_monitor::PtmOutput<F>,
    u_th: F,
    lat: u16,
    prev_flag: bool,
    exceedances: u32,
) -> Result<(bool, u32), TestCaseError> {
    let exceedances = exceedances + u32::from(out.u > u_th || !out.u.is_finite());
    prop_assert!(out.count <= lat, "count {} above lat {lat}", out.count);
    prop_assert!(out.flag || !prev_flag, "the flag fell without a reset");
    if out.flag {
        prop_assert!(
            exceedances >= u32::from(lat).div_ceil(2),
            "flag after {exceedances} exceedances, lat {lat}"
        );
    }
    Ok((out.flag, exceedances))
}

fn olm_invariants<F: Float>(s: Setup, xs: &[(f64, f64, f64)]) -> Result<(), TestCaseError> {
    let params = PredictorParams {
        theta_sat: F::from_f64(s.theta_sat),
        ..PredictorParams::table1_read(s.reading)
    };
    let fdl = Fdl::new(F::from_f64(s.u_th), s.lat).unwrap();
    let ptm = OlmPtm::new(Olm::new(params).unwrap(), fdl);
    let mut state = PtmState::default();
    let (mut flag, mut exceedances) = (false, 0);
    for &(d, fb, v) in xs {
        let (d, fb, v) = (F::from_f64(d), F::from_f64(fb), F::from_f64(v));
        let out = ptm.step(&mut state, d, fb, v);
        (flag, exceedances) = check_fdl(&out, fdl.u_th(), s.lat, flag, exceedances)?;
        prop_assert!(
            out.theta_rad.abs() <= params.theta_sat,
            "theta {:?}",
            out.theta_rad
        );
        prop_assert_eq!(out.theta_rad, state.predictor().theta_rad);
        prop_assert_eq!((out.count, out.flag), (state.count(), state.flag()));
        // A bad sample: a non-finite input, a demand beyond twice the stroke,
        // or a supply at or below the floor.
        let valid = d.is_finite()
            && d.abs() <= F::from_f64(ema_monitor::DEMAND_RANGE_FACTOR) * params.theta_sat
            && fb.is_finite()
            && v.is_finite()
            && v > params.supply_min_v;
        prop_assert_eq!(out.u.is_finite(), valid);
        if valid {
            let omega_max = params.omega_sat(v);
            prop_assert!(state.predictor().omega_rad_s.abs() <= omega_max);
            if s.reading == SpeedLimitReading::Capped {
                prop_assert!(omega_max <= params.omega_a_sat);
            }
        }
    }
    ptm.reset(&mut state);
    prop_assert_eq!(state, PtmState::default());
    Ok(())
}

fn ilm_invariants<F: Float>(s: Setup, xs: &[(f64, f64, f64)]) -> Result<(), TestCaseError> {
    let params = PredictorParams {
        theta_sat: F::from_f64(s.theta_sat),
        ..PredictorParams::table1_read(s.reading)
    };
    let fdl = Fdl::new(F::from_f64(s.u_th), s.lat).unwrap();
    let ptm = IlmPtm::new(Ilm::new(params).unwrap(), fdl);
    let mut state = PtmState::default();
    let (mut flag, mut exceedances) = (false, 0);
    for &(d, fb, v) in xs {
        let (d, fb, v) = (F::from_f64(d), F::from_f64(fb), F::from_f64(v));
        let out = ptm.step(&mut state, d, fb, v);
        (flag, exceedances) = check_fdl(&out, fdl.u_th(), s.lat, flag, exceedances)?;
        let p = state.predictor();
        prop_assert!(
            out.theta_rad.abs() <= params.theta_sat,
            "theta {:?}",
            out.theta_rad
        );
        prop_assert_eq!(out.theta_rad, p.theta_rad);
        prop_assert_eq!((out.count, out.flag), (state.count(), state.flag()));
        prop_assert!(p.alpha_rad_s2.abs() <= params.alpha_sat);
        prop_assert!(p.omega0_rad_s.is_finite());
        // A bad sample: a non-finite input, a demand beyond twice the stroke,
        // or a supply at or below the floor.
        let valid = d.is_finite()
            && d.abs() <= F::from_f64(ema_monitor::DEMAND_RANGE_FACTOR) * params.theta_sat
            && fb.is_finite()
            && v.is_finite()
            && v > params.supply_min_v;
        prop_assert_eq!(out.u.is_finite(), valid);
        if valid {
            let omega_max = params.omega_sat(v);
            prop_assert!(p.omega_rad_s.abs() <= omega_max);
            if s.reading == SpeedLimitReading::Capped {
                prop_assert!(omega_max <= params.omega_a_sat);
            }
        }
    }
    ptm.reset(&mut state);
    prop_assert_eq!(state, PtmState::default());
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn olm_invariants_f64(s in setup(), xs in samples()) {
        olm_invariants::<f64>(s, &xs)?;
    }

    #[test]
    fn olm_invariants_f32(s in setup(), xs in samples()) {
        olm_invariants::<f32>(s, &xs)?;
    }

    #[test]
    fn ilm_invariants_f64(s in setup(), xs in samples()) {
        ilm_invariants::<f64>(s, &xs)?;
    }

    #[test]
    fn ilm_invariants_f32(s in setup(), xs in samples()) {
        ilm_invariants::<f32>(s, &xs)?;
    }

    /// The flag needs ceil(lat / 2) exceedances: with every sample bad, it
    /// rises at exactly that sample.
    #[test]
    fn all_bad_samples_flag_at_the_shortest_latency(lat in 3..=200_u16,
        bad in prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
        which in 0..3_usize,
    ) {
        let ptm = OlmPtm::new(Olm::<f64>::table1(), Fdl::new(0.004, lat).unwrap());
        let mut state = PtmState::default();
        let mut flag_at = None;
        for k in 0..usize::from(lat) {
            let mut x = [0.0, 0.0, 28.0];
            x[which] = bad;
            let out = ptm.step(&mut state, x[0], x[1], x[2]);
            if out.flag && flag_at.is_none() {
                flag_at = Some(k + 1);
            }
        }
        prop_assert_eq!(flag_at, Some(usize::from(lat).div_ceil(2)));
    }
}
