//! Outer loop monitor (OLM): the first-order predictor of eqs. (9)-(12).

use crate::float::Float;
use crate::params::{ParamError, PredictorParams, SpeedLimit};
use crate::predictor::Predictor;

/// The OLM predictor, eqs. (9)-(12): the speed loop is assumed ideal
/// (eq. (7)), so the predicted output speed is the position loop's demand
/// `p_a (theta_d - theta)`, saturated at eq. (11)'s `omega_SAT` (`K_vw V_s`,
/// or `min(omega_aSAT, K_vw V_s)` read capped: [`crate::SpeedLimitReading`]),
/// integrated to a position limited to the end strokes.
///
/// Holds validated parameters only; the state is an [`OlmState`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Olm<F> {
    params: PredictorParams<F>,
    /// Eq. (11) of `params`, ready for the step.
    speed_limit: SpeedLimit<F>,
}

/// State of the OLM: the prediction of the last valid sample, which the
/// next sample integrates from (note 1: `y[k] = y[k-1] + T_M u[k-1]`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct OlmState<F> {
    /// Predicted output position `theta_aOLM`, rad.
    pub theta_rad: F,
    /// Predicted output speed `omega_aOLM` (eq. (9)), rad/s.
    pub omega_rad_s: F,
}

impl<F: Float> Olm<F> {
    /// Builds an OLM, checking the parameters it uses: `theta_sat`,
    /// `omega_a_sat`, `k_v_omega`, `p_a`, `t_m` finite and positive, and
    /// `p_a * t_m < 2`. `alpha_sat` and `p_v` are not used and not checked.
    pub fn new(params: PredictorParams<F>) -> Result<Self, ParamError> {
        params.validate_olm()?;
        Ok(Self::of(params))
    }

    /// The predictor of `params`, validated or not.
    fn of(params: PredictorParams<F>) -> Self {
        Self {
            params,
            speed_limit: SpeedLimit::of(&params),
        }
    }

    /// The OLM with the parameters of Table 1.
    #[must_use]
    pub fn table1() -> Self {
        Self::of(PredictorParams::table1())
    }

    /// The validated parameters.
    #[must_use]
    pub fn params(&self) -> &PredictorParams<F> {
        &self.params
    }
}

impl<F: Float> Predictor<F> for Olm<F> {
    type State = OlmState<F>;

    const NAME: &'static str = "olm";
    const LABEL: &'static str = "OLM";
    const TABLE1_U_TH: f64 = crate::table1::U_TH_OLM;
    const LANE_KEYS: &'static [&'static str] = &[
        "theta_sat",
        "k_v_omega",
        "omega_a_sat",
        "speed_limit_reading",
        "p_a",
        "t_m",
        "lat",
        "supply_min_v",
    ];

    fn build(params: PredictorParams<F>) -> Result<Self, ParamError> {
        Self::new(params)
    }

    #[inline(always)]
    fn theta_sat(&self) -> F {
        self.params.theta_sat
    }

    #[inline(always)]
    fn supply_min_v(&self) -> F {
        self.params.supply_min_v
    }

    /// Note 6: at the first sample the predicted position is the measured
    /// one and the predicted speed is zero.
    #[inline(always)]
    fn initial_state(&self, theta_feedback: F) -> OlmState<F> {
        OlmState {
            theta_rad: theta_feedback,
            omega_rad_s: F::ZERO,
        }
    }

    /// A prediction started on a moving actuator: the speed at
    /// `omega_rad_s`, within eq. (11)'s `±omega_SAT` at `supply_v`.
    #[inline(always)]
    fn moving_state(&self, theta_feedback: F, omega_rad_s: F, supply_v: F) -> OlmState<F> {
        let omega_sat = self.speed_limit.at(supply_v);
        OlmState {
            theta_rad: theta_feedback,
            omega_rad_s: omega_rad_s.clamp_sym(omega_sat),
        }
    }

    #[inline(always)]
    fn position(&self, state: &OlmState<F>) -> F {
        state.theta_rad
    }

    /// One OLM sample, in the order of note 7:
    ///
    /// 1. eq. (10), a *limited* forward-Euler integrator (notes 1, 2):
    ///    `theta = clamp(theta_prev + T_M omega_prev, ±theta_SAT)`;
    /// 2. eqs. (9), (11), a plain clamp:
    ///    `omega = clamp(p_a (theta_d - theta), ±omega_SAT)`, `omega_SAT =
    ///    K_vw V_s` (read capped, at most `omega_aSAT`), where a negative
    ///    supply reading gives a zero speed limit;
    /// 3. eq. (12): the prediction is `theta`.
    ///
    /// `theta_feedback` is not used: the OLM is open loop on the feedback
    /// once initialised.
    #[inline(always)]
    fn predict(
        &self,
        state: &mut OlmState<F>,
        theta_demand: F,
        _theta_feedback: F,
        supply_v: F,
    ) -> F {
        let p = &self.params;
        let theta = (state.theta_rad + p.t_m * state.omega_rad_s).clamp_sym(p.theta_sat);
        let omega_sat = self.speed_limit.at(supply_v);
        let omega = (p.p_a * (theta_demand - theta)).clamp_sym(omega_sat);
        state.theta_rad = theta;
        state.omega_rad_s = omega;
        theta
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SpeedLimitReading;

    /// Round numbers: `theta_sat = 1`, `k = 0.1` (so `omega_SAT = 1 rad/s`
    /// at 10 V, read per volt), `p_a = 100`, `t_m = 0.005` (`p_a t_m =
    /// 0.5`).
    fn simple() -> Olm<f64> {
        Olm::new(PredictorParams {
            theta_sat: 1.0,
            k_v_omega: 0.1,
            omega_a_sat: 0.8,
            speed_limit_reading: SpeedLimitReading::PerVolt,
            alpha_sat: 1.0,
            p_a: 100.0,
            p_v: 1.0,
            t_m: 0.005,
            supply_min_v: 0.0,
        })
        .unwrap()
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * (1.0 + b.abs())
    }

    #[test]
    fn linear_region_halves_the_error_each_sample() {
        // eq. (9) unsaturated, eq. (10): theta[k] = theta[k-1] + T p_a (d - theta[k-1])
        // = theta[k-1] + 0.5 (d - theta[k-1]).
        let olm = simple();
        let mut s = olm.initial_state(0.0);
        let expected = [
            (0.0, 0.4),
            (0.002, 0.2),
            (0.003, 0.1),
            (0.0035, 0.05),
            (0.00375, 0.025),
        ];
        for (theta, omega) in expected {
            let th = olm.predict(&mut s, 0.004, f64::NAN, 10.0);
            assert!(close(th, theta), "{th} vs {theta}");
            assert!(close(s.omega_rad_s, omega), "{} vs {omega}", s.omega_rad_s);
        }
    }

    #[test]
    fn speed_saturates_at_k_times_supply() {
        // eq. (11): omega_SAT = 0.1 * 10 V = 1 rad/s; then 0.5 rad/s at 5 V.
        let olm = simple();
        let mut s = olm.initial_state(0.0);
        assert_eq!(olm.predict(&mut s, 0.5, 0.0, 10.0), 0.0);
        assert_eq!(s.omega_rad_s, 1.0);
        assert!(close(olm.predict(&mut s, 0.5, 0.0, 10.0), 0.005));
        assert_eq!(s.omega_rad_s, 1.0);
        assert!(close(olm.predict(&mut s, 0.5, 0.0, 5.0), 0.010));
        assert_eq!(s.omega_rad_s, 0.5);
        // Negative demand error saturates at -omega_SAT.
        assert!(close(olm.predict(&mut s, -0.5, 0.0, 10.0), 0.0125));
        assert_eq!(s.omega_rad_s, -1.0);
        // A negative supply reading gives a zero speed limit.
        olm.predict(&mut s, -0.5, 0.0, -3.0);
        assert_eq!(s.omega_rad_s, 0.0);
    }

    #[test]
    fn read_capped_the_speed_saturates_at_omega_a_sat() {
        // omega_SAT = min(0.8, 0.1 V_s): 0.8 rad/s at 10 V, 0.5 at 5 V, 0
        // for a negative reading.
        let olm = Olm::new(PredictorParams {
            speed_limit_reading: SpeedLimitReading::Capped,
            ..*simple().params()
        })
        .unwrap();
        let mut s = olm.initial_state(0.0);
        olm.predict(&mut s, 0.5, 0.0, 10.0);
        assert_eq!(s.omega_rad_s, 0.8);
        olm.predict(&mut s, -0.5, 0.0, 10.0);
        assert_eq!(s.omega_rad_s, -0.8);
        olm.predict(&mut s, 0.5, 0.0, 5.0);
        assert_eq!(s.omega_rad_s, 0.5);
        olm.predict(&mut s, 0.5, 0.0, -3.0);
        assert_eq!(s.omega_rad_s, 0.0);
        let m = olm.moving_state(0.0, 2.0, 10.0);
        assert_eq!(m.omega_rad_s, 0.8);
    }

    /// Table 1 at 28 V: 1.047 rad/s under both readings; at a 30 % supply
    /// decrease (FM4, 19.6 V) 0.7 x 1.047 = 0.7329 rad/s read per volt,
    /// 1.047 read capped.
    #[test]
    fn table1_speed_limit_under_both_readings() {
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        {
            let olm = Olm::new(PredictorParams::table1_read(SpeedLimitReading::PerVolt)).unwrap();
            let mut s = olm.initial_state(0.0);
            olm.predict(&mut s, 0.5, 0.0, 28.0);
            assert!(close(s.omega_rad_s, 1.047), "{}", s.omega_rad_s);
            olm.predict(&mut s, 0.5, 0.0, 19.6);
            assert!(close(s.omega_rad_s, 0.7329), "{}", s.omega_rad_s);
        }
        let capped = PredictorParams::<f64>::table1_read(SpeedLimitReading::Capped);
        assert_eq!((capped.k_v_omega, capped.omega_a_sat), (0.733, 1.047));
        assert_eq!(capped, PredictorParams::table1(), "the default");
        let olm = Olm::new(capped).unwrap();
        assert_eq!(olm, Olm::<f64>::table1());
        let mut s = olm.initial_state(0.0);
        for v in [28.0, 19.6, 2.0] {
            olm.predict(&mut s, 0.5, 0.0, v);
            assert_eq!(s.omega_rad_s, 1.047, "{v} V");
        }
        // Below omega_aSAT / K_vw = 1.43 V the product binds.
        olm.predict(&mut s, 0.5, 0.0, 1.0);
        assert_eq!(s.omega_rad_s, 0.733);
        // The same in f32.
        let olm = Olm::new(PredictorParams::<f32>::table1_read(
            SpeedLimitReading::Capped,
        ))
        .unwrap();
        let mut s = olm.initial_state(0.0);
        olm.predict(&mut s, 0.5, 0.0, 19.6);
        assert_eq!(s.omega_rad_s, 1.047_f32);
        let olm =
            Olm::<f32>::new(PredictorParams::table1_read(SpeedLimitReading::PerVolt)).unwrap();
        let mut s = olm.initial_state(0.0);
        olm.predict(&mut s, 0.5, 0.0, 19.6);
        assert!((s.omega_rad_s - 0.7329).abs() < 1e-6, "{}", s.omega_rad_s);
        assert_eq!(
            PredictorParams::<f64>::table1_read(SpeedLimitReading::PerVolt).omega_sat(19.6),
            1.047 / 28.0 * 19.6
        );
        assert_eq!(PredictorParams::<f64>::table1().omega_sat(19.6), 1.047);
    }

    #[test]
    fn position_is_a_limited_integrator_not_a_latch() {
        // Note 2: clamp(theta_prev + T omega_prev, ±theta_SAT); once at the
        // limit, the prediction leaves it as soon as the speed reverses.
        let olm = Olm::new(PredictorParams {
            theta_sat: 0.01,
            ..*simple().params()
        })
        .unwrap();
        let mut s = olm.initial_state(0.008);
        assert_eq!(olm.predict(&mut s, 0.5, 0.0, 10.0), 0.008);
        assert_eq!(olm.predict(&mut s, 0.5, 0.0, 10.0), 0.01); // 0.013 clamped
        assert_eq!(olm.predict(&mut s, 0.5, 0.0, 10.0), 0.01);
        assert_eq!(s.omega_rad_s, 1.0);
        assert_eq!(olm.predict(&mut s, -0.5, 0.0, 10.0), 0.01);
        assert_eq!(s.omega_rad_s, -1.0);
        assert!(close(olm.predict(&mut s, -0.5, 0.0, 10.0), 0.005));
        // The same at the negative end stroke.
        let mut s = olm.initial_state(-0.02);
        assert_eq!(olm.predict(&mut s, -0.5, 0.0, 10.0), -0.01);
    }

    #[test]
    fn validation_names_the_field() {
        let p = PredictorParams::<f64>::table1();
        assert!(Olm::new(p).is_ok());
        let bad = |q: PredictorParams<f64>| Olm::new(q).unwrap_err();
        assert_eq!(
            bad(PredictorParams {
                theta_sat: f64::NAN,
                ..p
            }),
            ParamError::NonFinite("theta_sat")
        );
        assert_eq!(
            bad(PredictorParams {
                k_v_omega: 0.0,
                ..p
            }),
            ParamError::NonPositive("k_v_omega")
        );
        assert_eq!(
            bad(PredictorParams {
                k_v_omega: f64::INFINITY,
                ..p
            }),
            ParamError::NonFinite("k_v_omega")
        );
        // omega_a_sat is checked under both readings, before k_v_omega.
        for reading in SpeedLimitReading::ALL {
            let p = PredictorParams {
                speed_limit_reading: reading,
                ..p
            };
            assert_eq!(
                bad(PredictorParams {
                    omega_a_sat: -1.0,
                    k_v_omega: f64::NAN,
                    ..p
                }),
                ParamError::NonPositive("omega_a_sat")
            );
            assert_eq!(
                bad(PredictorParams {
                    omega_a_sat: f64::NAN,
                    ..p
                }),
                ParamError::NonFinite("omega_a_sat")
            );
        }
        assert_eq!(
            bad(PredictorParams { p_a: -1.0, ..p }),
            ParamError::NonPositive("p_a")
        );
        assert_eq!(
            bad(PredictorParams {
                t_m: f64::INFINITY,
                ..p
            }),
            ParamError::NonFinite("t_m")
        );
        assert_eq!(
            bad(PredictorParams { p_a: 500.0, ..p }),
            ParamError::Unstable("p_a")
        );
        assert_eq!(
            bad(PredictorParams {
                p_a: 1e308,
                t_m: 1e308,
                ..p
            }),
            ParamError::Unstable("p_a")
        );
        // An end stroke in degrees, a negative or non-finite supply floor.
        assert_eq!(
            bad(PredictorParams {
                theta_sat: 30.0,
                ..p
            }),
            ParamError::TooLarge("theta_sat")
        );
        assert_eq!(
            bad(PredictorParams {
                supply_min_v: -1.0,
                ..p
            }),
            ParamError::Negative("supply_min_v")
        );
        assert_eq!(
            bad(PredictorParams {
                supply_min_v: f64::NAN,
                ..p
            }),
            ParamError::NonFinite("supply_min_v")
        );
        assert!(
            Olm::new(PredictorParams {
                supply_min_v: 0.0,
                theta_sat: core::f64::consts::PI,
                ..p
            })
            .is_ok()
        );
        assert!(
            crate::Ilm::new(PredictorParams {
                theta_sat: 4.0,
                ..p
            })
            .is_err()
        );
        // Just below the limit is accepted; the OLM ignores alpha_sat and p_v.
        assert!(
            Olm::new(PredictorParams {
                p_a: 499.0,
                alpha_sat: f64::NAN,
                p_v: -1.0,
                ..p
            })
            .is_ok()
        );
        assert_eq!(Olm::<f64>::table1(), Olm::new(p).unwrap());
    }
}
