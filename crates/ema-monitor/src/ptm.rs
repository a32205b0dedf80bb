//! Position-tracking monitor (PTM): a predictor coupled with the FDL.

use crate::fdl::{Fdl, FdlState};
use crate::float::Float;
use crate::lane::{
    Input, LaneParams, MAX_SIGNALS, MonInputs, Monitor, MonitorOutput, ParamInfo, Signal,
};
use crate::params::ParamError;
use crate::predictor::Predictor;

/// How many end strokes a valid demand may reach: a demand beyond
/// `DEMAND_RANGE_FACTOR * theta_sat` is a bad sample ([`Ptm::step`]). Twice
/// the stroke leaves room for a command law that drives into the stops; a
/// corrupt word lies far outside it.
pub const DEMAND_RANGE_FACTOR: f64 = 2.0;

/// A position-tracking monitor: one predictor plus the fault detection
/// logic. Immutable; its state is a [`PtmState`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ptm<F, P> {
    /// The position predictor (validated when it was built).
    pub predictor: P,
    /// The fault detection logic (validated when it was built).
    pub fdl: Fdl<F>,
}

/// State of a [`Ptm`]: the predictor's state, the FDL's counter and latched
/// flag, and whether the prediction has been initialised.
///
/// `Default` is the state after construction or reset.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PtmState<F, S> {
    predictor: S,
    fdl: FdlState,
    initialised: bool,
    bad_samples: u32,
    /// The last valid demand, rad: what the prediction runs on through a
    /// sample whose demand is bad.
    held_demand: F,
    /// The last valid supply reading, V, likewise.
    held_supply: F,
}

impl<F, S> PtmState<F, S> {
    /// The predictor's state.
    #[must_use]
    pub fn predictor(&self) -> &S {
        &self.predictor
    }

    /// The fault-state counter, in `[0, lat]`.
    #[must_use]
    pub fn count(&self) -> u16 {
        self.fdl.count()
    }

    /// The latched fault flag.
    #[must_use]
    pub fn flag(&self) -> bool {
        self.fdl.flag()
    }

    /// Whether a valid sample has initialised the prediction since
    /// construction or the last reset.
    #[must_use]
    pub fn is_initialised(&self) -> bool {
        self.initialised
    }

    /// Bad samples since construction or the last reset (saturating): a
    /// raised flag with as many bad samples as its counter needed
    /// (`ceil(lat / 2)`) may have been raised by invalid inputs rather than
    /// by a tracking error, which a maintenance record wants to tell apart.
    #[must_use]
    pub fn bad_samples(&self) -> u32 {
        self.bad_samples
    }
}

/// What a PTM reports for one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PtmOutput<F> {
    /// Predicted position `theta_aPTM` (eqs. (12), (23)), rad; within
    /// `±theta_sat`. Before the first valid sample, zero.
    pub theta_rad: F,
    /// Normalised residual `u_PTM` of eq. (1): NaN when the sample was bad,
    /// and `+inf` if a finite feedback so large that the difference
    /// overflows (`f32` beyond 3.4e38) comes in; both count as exceedances.
    pub u: F,
    /// Fault-state counter, in `[0, lat]`.
    pub count: u16,
    /// Latched fault flag.
    pub flag: bool,
}

impl<F: Float, P: Predictor<F>> Ptm<F, P> {
    /// Couples a predictor with the FDL.
    #[must_use]
    pub fn new(predictor: P, fdl: Fdl<F>) -> Self {
        Self { predictor, fdl }
    }

    /// One monitor sample: `theta_demand` (deflection demand `theta_ad`,
    /// rad), `theta_feedback` (ML-RVDT position `theta_aML`, rad) and
    /// `supply_v` (supply voltage `V_s`, V).
    ///
    /// Never fails, never panics, never allocates, bounded time.
    ///
    /// - The first valid sample after construction or [`Ptm::reset`]
    ///   initialises the prediction to `theta_feedback` (note 6), then runs
    ///   the predictor's step (note 7).
    /// - Eq. (1): `u = |theta_PTM - theta_ML| / theta_SAT`, then the FDL.
    /// - Note 9: a sample with a non-finite input (NaN, ±inf) counts as an
    ///   exceedance (`+2`) and reports a NaN residual, so a NaN can never
    ///   hide a fault. So does a demand beyond [`DEMAND_RANGE_FACTOR`] end
    ///   strokes (a corrupt word, not a deflection).
    /// - Through such a sample the prediction runs on, on the last valid
    ///   demand and supply (the feedback is not an input of the
    ///   predictors): one deliberate departure from note 9, which holds the
    ///   predictor state. Held, the prediction falls `t_m omega` behind the
    ///   actuator at each bad sample and, while the speed is saturated,
    ///   never catches up: one dropped RVDT sample in a fast move left a
    ///   4.2 mrad lag that latched both monitors on a healthy actuator. Run
    ///   on, it loses nothing. Before the first valid sample there is
    ///   nothing to run on, and the sample is only counted.
    /// - A supply reading at or below the floor
    ///   [`crate::PredictorParams::supply_min_v`] (7 V by default), zero and
    ///   negative readings included. Eq. (11) read per volt would turn it
    ///   into a speed limit near zero: a predictor that stands still, which
    ///   a jammed actuator matches exactly, so a dead, stuck-low or
    ///   sign-flipped supply channel would silence the monitor. A powered bus cannot read
    ///   that; the reading is a failed sensor or a lost supply, and neither
    ///   may hide a fault.
    ///
    /// The step is the sample time `t_m` of the predictor's parameters:
    /// call it once per `t_m`. A sample the MON lane could not take (a
    /// missed cycle, a feedback flagged invalid by its converter) is passed
    /// as a bad sample, e.g. with a NaN feedback: the prediction keeps its
    /// time base, and the sample counts as an exceedance.
    ///
    /// The prediction starts at rest (note 6). Initialise or [`Ptm::reset`]
    /// a monitor with the actuator at rest, as at power-up: started while
    /// the actuator moves fast, the ILM's prediction (zero speed, then at
    /// most `alpha_sat`) trails the response and can flag a healthy
    /// actuator (on the example log's fast moves, 20 of 57 restarts do;
    /// the OLM, whose speed follows its position error at once, does not).
    /// For a restart in flight, start it on the moving actuator with
    /// [`Ptm::start_moving`] (0 of 57).
    #[inline]
    pub fn step(
        &self,
        state: &mut PtmState<F, P::State>,
        theta_demand: F,
        theta_feedback: F,
        supply_v: F,
    ) -> PtmOutput<F> {
        let demand_ok = self.demand_is_valid(theta_demand);
        let feedback_ok = theta_feedback.is_finite();
        let supply_ok = self.supply_is_valid(supply_v);
        let valid = demand_ok & feedback_ok & supply_ok;
        if valid && !state.initialised {
            state.predictor = self.predictor.initial_state(theta_feedback);
            state.initialised = true;
        }
        if demand_ok {
            state.held_demand = theta_demand;
        }
        if supply_ok {
            state.held_supply = supply_v;
        }
        let (theta, u) = if state.initialised {
            // Every input of `predict` finite: the held demand and supply
            // were valid readings, and a bad feedback (not used by the
            // predictors) is replaced by the prediction.
            let feedback = if feedback_ok {
                theta_feedback
            } else {
                self.predictor.position(&state.predictor)
            };
            let theta = self.predictor.predict(
                &mut state.predictor,
                state.held_demand,
                feedback,
                state.held_supply,
            );
            let u = if valid {
                (theta - theta_feedback).abs() / self.predictor.theta_sat()
            } else {
                F::NAN
            };
            (theta, u)
        } else {
            (F::ZERO, F::NAN)
        };
        if !valid {
            state.bad_samples = state.bad_samples.saturating_add(1);
        }
        self.fdl.update(&mut state.fdl, u);
        PtmOutput {
            theta_rad: theta,
            u,
            count: state.fdl.count(),
            flag: state.fdl.flag(),
        }
    }

    /// Whether [`Ptm::step`] takes a sample as valid: every input finite and
    /// the supply above [`crate::PredictorParams::supply_min_v`]. A sample
    /// that is not counts as an exceedance (notes to [`Ptm::step`]).
    #[inline]
    #[must_use]
    pub fn sample_is_valid(&self, theta_demand: F, theta_feedback: F, supply_v: F) -> bool {
        self.demand_is_valid(theta_demand)
            & theta_feedback.is_finite()
            & self.supply_is_valid(supply_v)
    }

    /// A demand within [`DEMAND_RANGE_FACTOR`] end strokes. A demand
    /// beyond is no deflection demand but a corrupt word of the cross-lane
    /// link: fed to the predictors, it would wind the ILM's unsaturated
    /// speed up for as long as it lasted, and pin the prediction at the end
    /// stroke as long again after it.
    #[inline(always)]
    fn demand_is_valid(&self, theta_demand: F) -> bool {
        // One comparison: false for NaN (every comparison is) and for an
        // infinite demand (beyond any limit), so no finiteness test first.
        theta_demand.abs() <= F::from_f64(DEMAND_RANGE_FACTOR) * self.predictor.theta_sat()
    }

    /// A supply reading finite and above the floor.
    #[inline(always)]
    fn supply_is_valid(&self, supply_v: F) -> bool {
        supply_v.is_finite() & (supply_v > self.predictor.supply_min_v())
    }

    /// Raises and latches the flag (the counter at `lat`), as if the monitor
    /// had detected a fault: for a MON lane that keeps a detected fault in
    /// non-volatile memory and restores it after a restart, so the
    /// fail-safe decision survives the restart. The prediction is left as
    /// it is; only [`Ptm::reset`] lowers the flag again.
    pub fn latch(&self, state: &mut PtmState<F, P::State>) {
        state.fdl = FdlState::latched(self.fdl.lat());
    }

    /// Clears the counter and the flag and forgets the prediction: the next
    /// valid sample initialises it again (note 6), at rest. This is the only
    /// way the flag falls.
    pub fn reset(&self, state: &mut PtmState<F, P::State>) {
        // Field by field rather than `*state = Default::default()`, which
        // the compiler may turn into a call of its `memcpy` on a target.
        state.predictor = P::State::default();
        state.fdl = FdlState::default();
        state.initialised = false;
        state.bad_samples = 0;
        state.held_demand = F::ZERO;
        state.held_supply = F::ZERO;
    }

    /// Starts the prediction on a moving actuator, for a warm restart of
    /// the MON lane in flight (after [`Ptm::reset`], or instead of the
    /// first sample): at the measured position `theta_feedback`, rad, and
    /// the speed `omega_rad_s`, rad/s, an estimate from the feedback (the
    /// difference of the last two RVDT samples over `t_m`), limited to
    /// eq. (11)'s speed saturation at the supply reading `supply_v`, V (so
    /// a glitch in the estimate cannot start a prediction faster than the
    /// actuator can move). The counter and the flag are kept.
    ///
    /// Give it the feedback and supply of the last sample taken, and pass
    /// [`Ptm::step`] the samples after it: the first step predicts one
    /// `t_m` on from `theta_feedback`. Until a demand is read, the
    /// prediction's demand is `theta_feedback`.
    ///
    /// Not the paper's start (note 6 starts at rest, which the step keeps
    /// doing by default). Started at rest while the actuator moves fast,
    /// the ILM trails the response and can flag a healthy actuator; started
    /// here, it follows it. Returns `false`, and changes nothing, when an
    /// input is not finite or the supply is at or below the floor (the next
    /// valid sample then starts at rest).
    pub fn start_moving(
        &self,
        state: &mut PtmState<F, P::State>,
        theta_feedback: F,
        omega_rad_s: F,
        supply_v: F,
    ) -> bool {
        if !(theta_feedback.is_finite()
            && omega_rad_s.is_finite()
            && self.supply_is_valid(supply_v))
        {
            return false;
        }
        state.predictor = self
            .predictor
            .moving_state(theta_feedback, omega_rad_s, supply_v);
        state.initialised = true;
        state.held_demand = theta_feedback;
        state.held_supply = supply_v;
        true
    }
}

/// A PTM's own parameter: its threshold `u_th` (`[monitor.olm]`,
/// `[monitor.ilm]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PtmParams<F> {
    /// The normalised-error threshold `u_th` of eq. (1) and Figure 3.
    pub u_th: F,
}

/// A PTM on the MON lane: its signal is the predicted position
/// (`<name>_theta_rad`), its residual `u` that of eq. (1), its counter and
/// flag those of the FDL; it reads the demand, the ML-RVDT and the SVS.
impl<F: Float, P: Predictor<F>> Monitor<F> for Ptm<F, P> {
    type State = PtmState<F, P::State>;
    type Params = PtmParams<F>;

    const NAME: &'static str = P::NAME;
    const LABEL: &'static str = P::LABEL;
    const SIGNALS: &'static [Signal] = &[Signal {
        suffix: "theta_rad",
        doc: "predicted position theta_aPTM (eqs. 12, 23), rad",
    }];
    const INPUTS: &'static [Input] = &[Input::Demand, Input::Feedback, Input::Supply];
    const PARAMS: &'static [ParamInfo] = &[ParamInfo {
        key: "u_th",
        unit: "-",
        doc: "normalised-error threshold (eq. 1, Figure 3)",
    }];
    const LANE_KEYS: &'static [&'static str] = P::LANE_KEYS;

    fn default_params() -> PtmParams<F> {
        PtmParams {
            u_th: F::from_f64(P::TABLE1_U_TH),
        }
    }

    fn param(params: &PtmParams<F>, key: &str) -> Option<F> {
        (key == "u_th").then_some(params.u_th)
    }

    fn set_param(params: &mut PtmParams<F>, key: &str, value: F) -> bool {
        if key == "u_th" {
            params.u_th = value;
        }
        key == "u_th"
    }

    fn new(lane: &LaneParams<F>, params: &PtmParams<F>) -> Result<Self, ParamError> {
        Ok(Ptm::new(
            P::build(lane.predictor)?,
            Fdl::new(params.u_th, lane.lat)?,
        ))
    }

    #[inline(always)]
    fn step(&self, state: &mut Self::State, x: &MonInputs<F>) -> MonitorOutput<F> {
        let o = Ptm::step(
            self,
            state,
            x.theta_demand_rad,
            x.theta_feedback_rad,
            x.supply_v,
        );
        let mut signals = [F::ZERO; MAX_SIGNALS];
        signals[0] = o.theta_rad;
        MonitorOutput {
            signals,
            u: o.u,
            count: o.count,
            flag: o.flag,
        }
    }

    #[inline(always)]
    fn sample_is_valid(&self, x: &MonInputs<F>) -> bool {
        Ptm::sample_is_valid(self, x.theta_demand_rad, x.theta_feedback_rad, x.supply_v)
    }

    fn u_th(&self) -> F {
        self.fdl.u_th()
    }

    fn lat(&self) -> u16 {
        self.fdl.lat()
    }

    fn flag(state: &Self::State) -> bool {
        state.flag()
    }

    fn latch(&self, state: &mut Self::State) {
        Ptm::latch(self, state);
    }

    fn reset(&self, state: &mut Self::State) {
        Ptm::reset(self, state);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Ilm, IlmPtm, Olm, OlmPtm};
    use crate::{PredictorParams, table1};

    #[test]
    fn table1_monitors_are_valid() {
        let p = PredictorParams::<f64>::table1();
        assert_eq!(
            OlmPtm::<f64>::table1(),
            Ptm::new(Olm::new(p).unwrap(), Fdl::new(0.004, 40).unwrap())
        );
        assert_eq!(
            IlmPtm::<f64>::table1(),
            Ptm::new(Ilm::new(p).unwrap(), Fdl::new(0.002, 40).unwrap())
        );
        let p = PredictorParams::<f32>::table1();
        assert_eq!(
            IlmPtm::<f32>::table1(),
            Ptm::new(Ilm::new(p).unwrap(), Fdl::new(0.002, 40).unwrap())
        );
        assert!((table1::K_V_OMEGA_PER_VOLT - 0.037393).abs() < 1e-6);
    }

    #[test]
    fn first_sample_starts_at_the_feedback() {
        let ptm = OlmPtm::<f64>::table1();
        let mut s = PtmState::default();
        assert!(!s.is_initialised());
        let out = ptm.step(&mut s, 0.3, 0.1, 28.0);
        assert_eq!(out.theta_rad, 0.1);
        assert_eq!(out.u, 0.0);
        assert!(s.is_initialised());
        // Speed: clamp(41.469 * 0.2, ±1.047) = 1.047.
        assert!((s.predictor().omega_rad_s - 1.047).abs() < 1e-12);
        // Second sample: 0.1 + 0.004 * 1.047, residual to a feedback of 0.1.
        let out = ptm.step(&mut s, 0.3, 0.1, 28.0);
        assert!((out.theta_rad - 0.104188).abs() < 1e-12);
        assert!((out.u - 0.004188 / 0.524).abs() < 1e-12);
        assert_eq!(out.count, 2); // 0.00799 > 0.004
    }

    #[test]
    fn a_bad_sample_is_counted_and_the_prediction_runs_on_held_inputs() {
        let ptm = IlmPtm::<f64>::table1();
        let mut s = PtmState::default();
        // A bad first sample: counted, not initialised, nothing to run on.
        let out = ptm.step(&mut s, 0.0, f64::NAN, 28.0);
        assert!(out.u.is_nan());
        assert_eq!((out.theta_rad, out.count), (0.0, 2));
        assert!(!s.is_initialised());
        ptm.step(&mut s, 0.1, 0.05, 28.0);
        ptm.step(&mut s, 0.1, 0.05, 28.0);
        // Each kind of bad sample advances the prediction exactly as the
        // last valid demand and supply would.
        for (demand, feedback, supply) in [
            (f64::INFINITY, 0.05, 28.0),
            (0.1, f64::NAN, 28.0),
            (0.1, 0.05, f64::NEG_INFINITY),
            (0.1, 0.05, 3.0),
            (f64::NAN, f64::NAN, 0.0),
        ] {
            let mut reference = s;
            let expected = ptm.step(&mut reference, 0.1, 0.05, 28.0);
            let count = s.count();
            let out = ptm.step(&mut s, demand, feedback, supply);
            assert_eq!(s.predictor(), reference.predictor());
            assert_eq!(out.theta_rad, expected.theta_rad);
            assert!(out.u.is_nan());
            assert_eq!(out.count, count + 2);
        }
        assert_eq!(s.bad_samples(), 6);
    }

    /// A perfect actuator (its feedback is the monitor's own prediction) in
    /// a move at the speed saturation, with one bad sample of each kind:
    /// the counter takes the bad sample's 2 and decays, never near `lat`.
    /// (Holding the predictor state through the sample, as note 9 reads,
    /// left it `t_m omega_sat` = 4.2 mrad behind for the rest of the move,
    /// `u` = 0.008, and latched both monitors.)
    #[test]
    fn one_bad_sample_in_a_saturated_move_raises_no_false_alarm() {
        fn peak<P: Predictor<f64>>(ptm: &Ptm<f64, P>, bad: (f64, f64, f64)) -> u16 {
            // The perfect actuator: a copy of the monitor, always fed valid
            // inputs; its position at a sample depends only on the samples
            // before (forward Euler), so it is this sample's feedback.
            let mut actuator = PtmState::default();
            let mut s = PtmState::default();
            let mut feedback = 0.0;
            let mut peak = 0;
            for k in 0..250 {
                let demand = if k == 0 { 0.0 } else { 0.45 };
                feedback = ptm.step(&mut actuator, demand, feedback, 28.0).theta_rad;
                let out = if k == 60 {
                    ptm.step(&mut s, bad.0, bad.1, bad.2)
                } else {
                    ptm.step(&mut s, demand, feedback, 28.0)
                };
                peak = peak.max(out.count);
            }
            assert!(
                (feedback - 0.45).abs() < 1e-3,
                "the move ends at {feedback}"
            );
            peak
        }
        let olm = OlmPtm::<f64>::table1();
        let ilm = IlmPtm::<f64>::table1();
        for bad in [
            (0.45, f64::NAN, 28.0),
            (f64::NAN, 0.1, 28.0),
            (0.45, 0.1, 0.0),
        ] {
            assert!(peak(&olm, bad) <= 2, "OLM, {bad:?}");
            assert!(peak(&ilm, bad) <= 2, "ILM, {bad:?}");
        }
    }

    /// A jammed actuator under a moving demand: flagged with a good supply
    /// reading, and also with a dead, stuck-low or sign-flipped one (which
    /// eq. 11 would turn into a predictor standing still, matching the jam).
    #[test]
    fn a_non_positive_supply_cannot_hide_a_jam() {
        let flag_after = |supply_v: f64| {
            let olm = OlmPtm::<f64>::table1();
            let ilm = IlmPtm::<f64>::table1();
            let (mut so, mut si) = (PtmState::default(), PtmState::default());
            let (mut fo, mut fi) = (None, None);
            for k in 0..100 {
                let demand = if k == 0 { 0.0 } else { 0.1 };
                if olm.step(&mut so, demand, 0.0, supply_v).flag && fo.is_none() {
                    fo = Some(k);
                }
                if ilm.step(&mut si, demand, 0.0, supply_v).flag && fi.is_none() {
                    fi = Some(k);
                }
            }
            (fo, fi)
        };
        let (o, i) = flag_after(28.0);
        assert!(o.is_some() && i.is_some());
        // Zero, negative, stuck-low (a few mV, a subnormal) and the floor.
        for v in [0.0, -0.0, -28.0, 0.01, 1e-310, 7.0] {
            // Every sample is bad: the shortest latency, lat / 2 samples.
            assert_eq!(flag_after(v), (Some(19), Some(19)), "supply {v}");
        }
        let ptm = OlmPtm::<f64>::table1();
        let mut s = PtmState::default();
        let out = ptm.step(&mut s, 0.1, 0.0, 0.0);
        assert!(out.u.is_nan() && out.count == 2 && !s.is_initialised());
        assert_eq!(s.bad_samples(), 1);
        let _ = ptm.step(&mut s, 0.1, 0.0, 28.0);
        let _ = ptm.step(&mut s, 0.1, f64::NAN, 28.0);
        assert_eq!(s.bad_samples(), 2);
        ptm.reset(&mut s);
        assert_eq!(s.bad_samples(), 0);
    }

    /// A demand far outside the stroke (a corrupt link word) is a bad
    /// sample: counted, and the prediction runs on the last valid demand, so
    /// the ILM's unsaturated speed does not wind up (fed to it, 250 samples
    /// of 1e6 rad left the prediction pinned at the end stroke for 258
    /// more).
    #[test]
    fn a_demand_far_outside_the_stroke_is_a_bad_sample() {
        let ilm = IlmPtm::<f32>::table1();
        let mut s = PtmState::default();
        ilm.step(&mut s, 0.0, 0.0, 28.0);
        for _ in 0..250 {
            let out = ilm.step(&mut s, 1e6, 0.0, 28.0);
            assert!(out.u.is_nan());
        }
        assert_eq!(s.bad_samples(), 250);
        assert!(
            s.predictor().omega0_rad_s.abs() < 1e-3,
            "{:?}",
            s.predictor()
        );
        let mut s = PtmState::default();
        assert!(
            ilm.sample_is_valid(1.0, 0.0, 28.0),
            "twice the stroke is a demand"
        );
        assert!(!ilm.sample_is_valid(1.05, 0.0, 28.0));
        assert!(!ilm.sample_is_valid(-1e38, 0.0, 28.0));
        let out = ilm.step(&mut s, 0.3, 0.0, 28.0);
        assert!(out.u.is_finite());
    }

    #[test]
    fn a_restored_flag_stays_latched_until_a_reset() {
        let ptm = OlmPtm::<f64>::table1();
        let mut s = PtmState::default();
        ptm.latch(&mut s);
        assert!(s.flag() && s.count() == 40);
        // Healthy samples decay the counter, never the flag.
        for _ in 0..100 {
            let out = ptm.step(&mut s, 0.0, 0.0, 28.0);
            assert!(out.flag);
        }
        assert_eq!(s.count(), 0);
        ptm.reset(&mut s);
        assert!(!s.flag());
    }

    #[test]
    fn reset_clears_the_flag_and_reinitialises() {
        let ptm = Ptm::new(Olm::<f64>::table1(), Fdl::new(0.004, 3).unwrap());
        let mut s = PtmState::default();
        ptm.step(&mut s, 0.0, f64::NAN, 28.0);
        let out = ptm.step(&mut s, 0.0, f64::NAN, 28.0);
        assert!(out.flag);
        let out = ptm.step(&mut s, 0.0, 0.0, 28.0);
        assert!(out.flag && out.count == 2);
        ptm.reset(&mut s);
        assert_eq!(s, PtmState::default());
        let out = ptm.step(&mut s, 0.0, 0.2, 28.0);
        assert_eq!(out.theta_rad, 0.2);
        assert!(!out.flag && out.count == 0);
    }
}
