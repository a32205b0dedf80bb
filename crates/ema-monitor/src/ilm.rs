//! Inner loop monitor (ILM): the second-order predictor of eqs. (18)-(23).

use crate::float::Float;
use crate::params::{ParamError, PredictorParams, SpeedLimit};
use crate::predictor::Predictor;

/// The ILM predictor, eqs. (18)-(23): the current loop is assumed ideal and
/// the load zero (eqs. (13), (14)), so the output acceleration follows the
/// speed loop, eq. (16), saturated at `alpha_SAT`; speed and position are
/// integrated from it with their own saturations (the speed at eq. (11)'s
/// `omega_SAT`: [`crate::SpeedLimitReading`]).
///
/// Holds validated parameters only; the state is an [`IlmState`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ilm<F> {
    params: PredictorParams<F>,
    /// Eq. (11) of `params`, ready for the step.
    speed_limit: SpeedLimit<F>,
}

/// State of the ILM: the prediction of the last valid sample, which the
/// next sample integrates from (note 1: `y[k] = y[k-1] + T_M u[k-1]`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct IlmState<F> {
    /// Predicted output position `theta_aILM` (eq. (22)), rad.
    pub theta_rad: F,
    /// Predicted, saturated output speed `omega_aILM` (eq. (21)), rad/s.
    pub omega_rad_s: F,
    /// Unsaturated speed feedback `omega_aILM0` (eq. (20)), rad/s.
    pub omega0_rad_s: F,
    /// Predicted output acceleration `alpha_aILM` (eq. (19)), rad/s².
    pub alpha_rad_s2: F,
}

impl<F: Float> Ilm<F> {
    /// Builds an ILM, checking all seven parameters finite and positive,
    /// `p_a * t_m < 2`, `p_v * t_m < 2`, and `p_a * t_m < 1` (the stability
    /// of its discrete position loop; see [`PredictorParams`]).
    pub fn new(params: PredictorParams<F>) -> Result<Self, ParamError> {
        params.validate_ilm()?;
        Ok(Self::of(params))
    }

    /// The predictor of `params`, validated or not.
    fn of(params: PredictorParams<F>) -> Self {
        Self {
            params,
            speed_limit: SpeedLimit::of(&params),
        }
    }

    /// The ILM with the parameters of Table 1.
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

impl<F: Float> Predictor<F> for Ilm<F> {
    type State = IlmState<F>;

    const NAME: &'static str = "ilm";
    const LABEL: &'static str = "ILM";
    const TABLE1_U_TH: f64 = crate::table1::U_TH_ILM;
    const LANE_KEYS: &'static [&'static str] = &[
        "theta_sat",
        "k_v_omega",
        "omega_a_sat",
        "speed_limit_reading",
        "alpha_sat",
        "p_a",
        "p_v",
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
    /// one; all predicted speeds and accelerations are zero.
    #[inline(always)]
    fn initial_state(&self, theta_feedback: F) -> IlmState<F> {
        IlmState {
            theta_rad: theta_feedback,
            ..IlmState::default()
        }
    }

    /// A prediction started on a moving actuator: the saturated and the
    /// unsaturated speed at `omega_rad_s` within eq. (11)'s `±omega_SAT` at
    /// `supply_v`, no acceleration.
    #[inline(always)]
    fn moving_state(&self, theta_feedback: F, omega_rad_s: F, supply_v: F) -> IlmState<F> {
        let omega_sat = self.speed_limit.at(supply_v);
        let omega = omega_rad_s.clamp_sym(omega_sat);
        IlmState {
            theta_rad: theta_feedback,
            omega_rad_s: omega,
            omega0_rad_s: omega,
            alpha_rad_s2: F::ZERO,
        }
    }

    #[inline(always)]
    fn position(&self, state: &IlmState<F>) -> F {
        state.theta_rad
    }

    /// One ILM sample, in the order of note 7:
    ///
    /// 1. eq. (20), an *unlimited* forward-Euler integrator (note 1):
    ///    `omega0 = omega0_prev + T_M alpha_prev`;
    /// 2. eq. (22), a *limited* integrator (note 2) of the *saturated*
    ///    speed: `theta = clamp(theta_prev + T_M omega_prev, ±theta_SAT)`;
    /// 3. eqs. (21), (11): `omega = clamp(omega0, ±omega_SAT)`, `omega_SAT =
    ///    K_vw V_s` (read capped, at most `omega_aSAT`; a negative supply
    ///    reading gives a zero limit);
    /// 4. eq. (18): `omega_ad = p_a (theta_d - theta)`;
    /// 5. eq. (19), a plain clamp (note 3: its `omega_ai` is `omega_ad`)
    ///    that feeds back the *unsaturated* speed (note 4, the paper's
    ///    algorithm, no anti-windup): `alpha = clamp(p_v (omega_ad -
    ///    omega0), ±alpha_SAT)`;
    /// 6. eq. (23): the prediction is `theta`.
    ///
    /// `theta_feedback` is not used: the ILM is open loop on the feedback
    /// once initialised.
    #[inline(always)]
    fn predict(
        &self,
        state: &mut IlmState<F>,
        theta_demand: F,
        _theta_feedback: F,
        supply_v: F,
    ) -> F {
        let p = &self.params;
        let omega0 = state.omega0_rad_s + p.t_m * state.alpha_rad_s2;
        let theta = (state.theta_rad + p.t_m * state.omega_rad_s).clamp_sym(p.theta_sat);
        let omega_sat = self.speed_limit.at(supply_v);
        let omega = omega0.clamp_sym(omega_sat);
        let omega_ad = p.p_a * (theta_demand - theta);
        let alpha = (p.p_v * (omega_ad - omega0)).clamp_sym(p.alpha_sat);
        *state = IlmState {
            theta_rad: theta,
            omega_rad_s: omega,
            omega0_rad_s: omega0,
            alpha_rad_s2: alpha,
        };
        theta
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Round numbers: `theta_sat = 1`, `k = 0.1` (`omega_SAT = 1 rad/s` at
    /// 10 V), `alpha_sat = 100`, `p_a = 10`, `p_v = 100`, `t_m = 0.005`.
    fn simple() -> Ilm<f64> {
        Ilm::new(PredictorParams {
            theta_sat: 1.0,
            k_v_omega: 0.1,
            omega_a_sat: 1.0,
            speed_limit_reading: crate::SpeedLimitReading::PerVolt,
            alpha_sat: 100.0,
            p_a: 10.0,
            p_v: 100.0,
            t_m: 0.005,
            supply_min_v: 0.0,
        })
        .unwrap()
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * (1.0 + b.abs())
    }

    fn check(s: &IlmState<f64>, theta: f64, omega: f64, omega0: f64, alpha: f64) {
        assert!(
            close(s.theta_rad, theta),
            "theta {} vs {theta}",
            s.theta_rad
        );
        assert!(
            close(s.omega_rad_s, omega),
            "omega {} vs {omega}",
            s.omega_rad_s
        );
        assert!(
            close(s.omega0_rad_s, omega0),
            "omega0 {} vs {omega0}",
            s.omega0_rad_s
        );
        assert!(
            close(s.alpha_rad_s2, alpha),
            "alpha {} vs {alpha}",
            s.alpha_rad_s2
        );
    }

    #[test]
    fn hand_computed_step_response() {
        // Demand 0.1 rad from rest at 0, 10 V:
        // k0: omega0 = 0, theta = 0, omega_ad = 1, alpha = clamp(100 * 1) = 100 (at the limit)
        // k1: omega0 = 0.5, theta = 0, omega_ad = 1, alpha = 100 * 0.5 = 50
        // k2: omega0 = 0.75, theta = 0.0025, omega_ad = 0.975, alpha = 22.5
        // k3: omega0 = 0.8625, theta = 0.00625, omega_ad = 0.9375, alpha = 7.5
        let ilm = simple();
        let mut s = ilm.initial_state(0.0);
        let expected = [
            (0.0, 0.0, 0.0, 100.0),
            (0.0, 0.5, 0.5, 50.0),
            (0.0025, 0.75, 0.75, 22.5),
            (0.00625, 0.8625, 0.8625, 7.5),
        ];
        for (theta, omega, omega0, alpha) in expected {
            let th = ilm.predict(&mut s, 0.1, f64::NAN, 10.0);
            assert_eq!(th, s.theta_rad);
            check(&s, theta, omega, omega0, alpha);
        }
    }

    #[test]
    fn acceleration_saturates() {
        // Demand 1 rad: p_v (p_a * 1 - 0) = 1000 is clamped to 100; then
        // 100 (10 - 0.5) = 950 is still clamped.
        let ilm = simple();
        let mut s = ilm.initial_state(0.0);
        ilm.predict(&mut s, 1.0, 0.0, 10.0);
        check(&s, 0.0, 0.0, 0.0, 100.0);
        ilm.predict(&mut s, 1.0, 0.0, 10.0);
        check(&s, 0.0, 0.5, 0.5, 100.0);
        ilm.predict(&mut s, -1.0, 0.0, 10.0);
        // omega0 = 1.0, theta = 0.0025, omega_ad = 10 (-1.0025) = -10.025
        check(&s, 0.0025, 1.0, 1.0, -100.0);
    }

    #[test]
    fn speed_feedback_is_the_unsaturated_speed() {
        // Note 4: at 2 V, omega_SAT = 0.2 rad/s. omega0 runs past it, the
        // position integrates the saturated 0.2 rad/s, and eq. (19) feeds
        // back omega0, not omega.
        let ilm = simple();
        let mut s = ilm.initial_state(0.0);
        ilm.predict(&mut s, 0.1, 0.0, 2.0); // omega0 0, alpha 100
        ilm.predict(&mut s, 0.1, 0.0, 2.0); // omega0 0.5, omega 0.2, alpha 50
        check(&s, 0.0, 0.2, 0.5, 50.0);
        ilm.predict(&mut s, 0.1, 0.0, 2.0);
        // omega0 = 0.75, theta = 0 + 0.005 * 0.2 = 0.001, omega = 0.2,
        // omega_ad = 10 * 0.099 = 0.99, alpha = 100 (0.99 - 0.75) = 24
        check(&s, 0.001, 0.2, 0.75, 24.0);
        ilm.predict(&mut s, 0.1, 0.0, 2.0);
        // omega0 = 0.87, theta = 0.002, omega_ad = 0.98, alpha = 11
        check(&s, 0.002, 0.2, 0.87, 11.0);
    }

    /// Read capped at `omega_aSAT = 0.2` the speed saturates as at 2 V per
    /// volt, at any supply above 2 V; at 28 V and 19.6 V, Table 1 gives
    /// 1.047 rad/s capped, 1.047 and 0.7329 rad/s per volt.
    #[test]
    fn read_capped_the_speed_saturates_at_omega_a_sat() {
        let ilm = Ilm::new(PredictorParams {
            omega_a_sat: 0.2,
            speed_limit_reading: crate::SpeedLimitReading::Capped,
            ..*simple().params()
        })
        .unwrap();
        let mut s = ilm.initial_state(0.0);
        ilm.predict(&mut s, 0.1, 0.0, 28.0);
        ilm.predict(&mut s, 0.1, 0.0, 10.0);
        check(&s, 0.0, 0.2, 0.5, 50.0);
        assert_eq!(ilm.moving_state(0.0, -3.0, 28.0).omega_rad_s, -0.2);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        let limit = |reading, v: f64| {
            let ilm = Ilm::new(PredictorParams::<f64>::table1_read(reading)).unwrap();
            ilm.moving_state(0.0, 5.0, v).omega_rad_s
        };
        use crate::SpeedLimitReading::{Capped, PerVolt};
        assert!(close(limit(PerVolt, 28.0), 1.047));
        assert!(close(limit(PerVolt, 19.6), 0.7329));
        assert_eq!(limit(Capped, 28.0), 1.047);
        assert_eq!(limit(Capped, 19.6), 1.047);
    }

    #[test]
    fn position_is_a_limited_integrator() {
        let ilm = Ilm::new(PredictorParams {
            theta_sat: 0.001,
            ..*simple().params()
        })
        .unwrap();
        let mut s = ilm.initial_state(0.0);
        for _ in 0..4 {
            ilm.predict(&mut s, 0.1, 0.0, 10.0);
        }
        // Unlimited it would be 0.00625 (see the step response).
        assert_eq!(s.theta_rad, 0.001);
        // Reversal: the speed falls, and the position leaves the limit.
        let mut left = false;
        for _ in 0..200 {
            ilm.predict(&mut s, -0.1, 0.0, 10.0);
            left |= s.theta_rad < 0.001 && s.theta_rad > -0.001;
        }
        assert!(left);
        assert_eq!(s.theta_rad, -0.001);
    }

    #[test]
    fn validation_names_the_field() {
        let p = PredictorParams::<f64>::table1();
        assert!(Ilm::new(p).is_ok());
        let bad = |q: PredictorParams<f64>| Ilm::new(q).unwrap_err();
        assert_eq!(
            bad(PredictorParams {
                alpha_sat: f64::NAN,
                ..p
            }),
            ParamError::NonFinite("alpha_sat")
        );
        assert_eq!(
            bad(PredictorParams {
                alpha_sat: 0.0,
                ..p
            }),
            ParamError::NonPositive("alpha_sat")
        );
        assert_eq!(
            bad(PredictorParams { p_v: -0.0, ..p }),
            ParamError::NonPositive("p_v")
        );
        assert_eq!(
            bad(PredictorParams {
                k_v_omega: -0.1,
                ..p
            }),
            ParamError::NonPositive("k_v_omega")
        );
        assert_eq!(
            bad(PredictorParams {
                omega_a_sat: f64::INFINITY,
                speed_limit_reading: crate::SpeedLimitReading::Capped,
                ..p
            }),
            ParamError::NonFinite("omega_a_sat")
        );
        assert_eq!(
            bad(PredictorParams {
                p_v: f64::NEG_INFINITY,
                ..p
            }),
            ParamError::NonFinite("p_v")
        );
        assert_eq!(
            bad(PredictorParams { p_v: 500.0, ..p }),
            ParamError::Unstable("p_v")
        );
        assert_eq!(
            bad(PredictorParams { p_a: 500.0, ..p }),
            ParamError::Unstable("p_a")
        );
        assert_eq!(
            bad(PredictorParams { p_a: 250.0, ..p }),
            ParamError::UnstableIlmPositionLoop
        );
        assert!(
            Ilm::new(PredictorParams {
                p_a: 249.0,
                p_v: 499.0,
                ..p
            })
            .is_ok()
        );
        assert_eq!(
            Ilm::<f32>::table1(),
            Ilm::new(PredictorParams::<f32>::table1()).unwrap()
        );
    }
}
