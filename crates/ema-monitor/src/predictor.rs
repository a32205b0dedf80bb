//! The predictor a PTM runs: the OLM or the ILM.

use core::fmt::Debug;

use crate::float::Float;
use crate::params::{ParamError, PredictorParams};

/// A position predictor the [`crate::Ptm`] can run: the OLM or the ILM.
///
/// The PTM is generic over it (static dispatch, no trait objects), so both
/// monitors share one implementation of initialisation, bad-sample handling
/// and fault detection, and each predictor holds only its equations.
pub trait Predictor<F: Float>: Copy + Debug {
    /// The predictor's state: plain data, one per monitored channel.
    type State: Copy + Default + Debug;

    /// The PTM's name ([`crate::Monitor::NAME`], `olm`).
    const NAME: &'static str;
    /// The PTM's name as the paper writes it (`OLM`).
    const LABEL: &'static str;
    /// The PTM's threshold `u_th` in Table 1.
    const TABLE1_U_TH: f64;
    /// The keys of [`crate::LaneParams`] it uses.
    const LANE_KEYS: &'static [&'static str];

    /// The predictor, checking the parameters it uses.
    fn build(params: PredictorParams<F>) -> Result<Self, ParamError>;

    /// The end stroke `theta_aSAT`, rad, which normalises the residual of
    /// eq. (1).
    fn theta_sat(&self) -> F;

    /// Supply readings at or below this are bad samples, V
    /// ([`crate::PredictorParams::supply_min_v`]).
    fn supply_min_v(&self) -> F;

    /// The state before the first sample (note 6): the prediction starts at
    /// the measured position, with zero predicted speeds and accelerations.
    fn initial_state(&self, theta_feedback: F) -> Self::State;

    /// The state of a prediction started on a moving actuator: at the
    /// measured position, with the predicted speeds at `omega_rad_s` (an
    /// estimate from the feedback) limited to eq. (11)'s speed saturation
    /// at `supply_v`, and zero acceleration. Not the paper's start (note 6
    /// starts at rest): for a warm restart in flight, [`crate::Ptm::start_moving`].
    fn moving_state(&self, theta_feedback: F, omega_rad_s: F, supply_v: F) -> Self::State;

    /// The predicted position held in `state`, rad.
    fn position(&self, state: &Self::State) -> F;

    /// One sample in the step order of note 7; returns the predicted
    /// position, rad. The inputs must be finite: [`crate::Ptm::step`] screens them.
    ///
    /// `theta_demand` and `theta_feedback` in rad, `supply_v` in V.
    fn predict(
        &self,
        state: &mut Self::State,
        theta_demand: F,
        theta_feedback: F,
        supply_v: F,
    ) -> F;
}
