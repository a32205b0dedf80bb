//! Behaviour of the position-tracking monitors, one test binary:
//! properties over random inputs, fault detection, and the shipped example
//! log.

#[path = "../../examples/jam_log/synth.rs"]
mod synth;

mod example_log;
mod faults;
mod properties;
mod warm_start;

use ema_monitor::{Float, Predictor, Ptm, PtmState};

/// What a PTM did over a log.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// Index of the sample at which the flag rose.
    pub flag_at: Option<usize>,
    /// Counter of every sample.
    pub counts: Vec<u16>,
}

impl Trace {
    /// The counter peak over the samples before `end`.
    pub fn peak_before(&self, end: usize) -> u16 {
        self.counts[..end.min(self.counts.len())]
            .iter()
            .copied()
            .max()
            .unwrap_or(0)
    }
}

/// Runs `ptm` on `samples` converted to `F`.
pub fn run<F: Float, P: Predictor<F>>(ptm: &Ptm<F, P>, samples: &[synth::Sample]) -> Trace {
    let mut state = PtmState::default();
    let mut flag_at = None;
    let mut counts = Vec::with_capacity(samples.len());
    for (k, s) in samples.iter().enumerate() {
        let out = ptm.step(
            &mut state,
            F::from_f64(s.theta_demand_rad),
            F::from_f64(s.theta_feedback_rad),
            F::from_f64(s.supply_voltage_v),
        );
        counts.push(out.count);
        if out.flag && flag_at.is_none() {
            flag_at = Some(k);
        }
    }
    Trace { flag_at, counts }
}
