//! The detectors (the PTMs) on arrays held in memory: what `ema monitor`
//! computes on a log of the PTMs' columns, sample for sample, without the
//! CSV. The Python bindings' `ema.monitor` runs it on NumPy arrays.
//!
//! The time stamps are checked as `ema monitor` checks a log's (finite,
//! increasing, spaced by `t_m` within 1 %); the other inputs may hold any
//! value, a non-finite one being a bad sample (an exceedance). Each PTM
//! runs over the whole series in turn: no allocation but the outputs, no
//! dispatch, bounded time per sample.

use ema_monitor::{Predictor, Ptm, StandardLane};
use ema_num::Num;
use ema_sim::MonitorSetup;

use crate::monitor_log::{SPACING_TOLERANCE, TimeFault, significant, time_fault};

/// One PTM's outputs, a value per sample: the columns `ema monitor`
/// writes for it (`<name>_theta_rad`, `<name>_u`, `<name>_count`,
/// `<name>_flag`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PtmSeries {
    /// The PTM's name (`olm`, `ilm`).
    pub name: &'static str,
    /// The predicted position, rad.
    pub theta_rad: Vec<f64>,
    /// The normalised residual (NaN at a bad sample).
    pub u: Vec<f64>,
    /// The fault-state counter.
    pub count: Vec<u16>,
    /// The latched flag.
    pub flag: Vec<bool>,
}

/// Arrays that cannot be monitored; the message names the array and the
/// sample.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArrayError {
    /// An input's length differs from the time's.
    #[error("`{name}` has {len} samples where `time_s` has {expected}")]
    Length {
        /// The input.
        name: &'static str,
        /// Its length.
        len: usize,
        /// The time's.
        expected: usize,
    },
    /// A time stamp is wrong.
    #[error("{}", time_message(*index, *fault, *previous_s, *time_s, *t_m_s))]
    Time {
        /// The sample, from 0.
        index: usize,
        /// What is wrong.
        fault: TimeFault,
        /// The previous time, s.
        previous_s: f64,
        /// This time, s.
        time_s: f64,
        /// The monitor sample time, s.
        t_m_s: f64,
    },
}

fn time_message(index: usize, fault: TimeFault, previous_s: f64, time_s: f64, t_m: f64) -> String {
    match fault {
        TimeFault::NonFinite => {
            format!(
                "time_s[{index}]: time must be finite, got `{}`",
                Num(time_s)
            )
        }
        TimeFault::NotIncreasing => format!(
            "time_s[{index}]: time does not increase ({} s, then {} s)",
            Num(previous_s),
            Num(time_s)
        ),
        TimeFault::Spacing(spacing_s) => format!(
            "time_s[{index}]: sample spacing {} s ({} s to {} s) is not t_m = {} s within {} % \
             (another rate: set `monitor.t_m`)",
            Num(significant(spacing_s)),
            Num(previous_s),
            Num(time_s),
            Num(t_m),
            Num(100.0 * SPACING_TOLERANCE)
        ),
    }
}

/// Checks the time stamps `time_s` against the sample time `t_m`.
pub fn check_times(time_s: &[f64], t_m: f64) -> Result<(), ArrayError> {
    let mut previous = None;
    for (index, &t) in time_s.iter().enumerate() {
        if let Some(fault) = time_fault(t, previous, t_m) {
            return Err(ArrayError::Time {
                index,
                fault,
                previous_s: previous.unwrap_or(f64::NAN),
                time_s: t,
                t_m_s: t_m,
            });
        }
        previous = Some(t);
    }
    Ok(())
}

/// Where one PTM's outputs go, a value per sample (each slice as long as
/// the inputs): the caller's memory, such as NumPy arrays.
#[derive(Debug)]
pub struct PtmOut<'a> {
    /// The predicted position, rad.
    pub theta_rad: &'a mut [f64],
    /// The normalised residual (NaN at a bad sample).
    pub u: &'a mut [f64],
    /// The fault-state counter.
    pub count: &'a mut [u16],
    /// The latched flag.
    pub flag: &'a mut [bool],
}

impl PtmSeries {
    /// Series of `n` samples for the PTM `name`, to be filled.
    #[must_use]
    pub fn zeros(name: &'static str, n: usize) -> Self {
        Self {
            name,
            theta_rad: vec![0.0; n],
            u: vec![0.0; n],
            count: vec![0; n],
            flag: vec![false; n],
        }
    }

    /// The series as the outputs of a run.
    pub fn out(&mut self) -> PtmOut<'_> {
        PtmOut {
            theta_rad: &mut self.theta_rad,
            u: &mut self.u,
            count: &mut self.count,
            flag: &mut self.flag,
        }
    }
}

/// Runs `ptm` from its reset state over the samples into `out` (as many
/// samples as the shortest input and output).
pub fn run_ptm_into<P: Predictor<f64>>(
    ptm: &Ptm<f64, P>,
    demand: &[f64],
    feedback: &[f64],
    supply: &[f64],
    out: PtmOut<'_>,
) {
    let mut state = Default::default();
    let inputs = demand.iter().zip(feedback).zip(supply);
    let outputs = out
        .theta_rad
        .iter_mut()
        .zip(out.u.iter_mut())
        .zip(out.count.iter_mut())
        .zip(out.flag.iter_mut());
    for (((&d, &f), &s), (((theta, u), count), flag)) in inputs.zip(outputs) {
        let o = ptm.step(&mut state, d, f, s);
        *theta = o.theta_rad;
        *u = o.u;
        *count = o.count;
        *flag = o.flag;
    }
}

/// Runs `ptm` from its reset state over the samples (as many as the
/// shortest of the three inputs).
pub fn run_ptm<P: Predictor<f64>>(
    name: &'static str,
    ptm: &Ptm<f64, P>,
    demand: &[f64],
    feedback: &[f64],
    supply: &[f64],
) -> PtmSeries {
    let n = demand.len().min(feedback.len()).min(supply.len());
    let mut series = PtmSeries::zeros(name, n);
    run_ptm_into(ptm, demand, feedback, supply, series.out());
    series
}

/// Samples from which [`run_detectors`] runs its PTMs on two threads.
pub const PARALLEL_FROM: usize = 100_000;

/// The names of the detectors of the project's lane, in order: the OLM,
/// then the ILM.
#[must_use]
pub fn detector_names(setup: &MonitorSetup<StandardLane<f64>>) -> [&'static str; 2] {
    let infos = setup.info();
    [infos[0].name, infos[1].name]
}

/// Checks the arrays: each input as long as the time, the time stamps as
/// `ema monitor` checks a log's.
pub fn check_arrays(
    setup: &MonitorSetup<StandardLane<f64>>,
    time_s: &[f64],
    demand_rad: &[f64],
    feedback_rad: &[f64],
    supply_v: &[f64],
) -> Result<(), ArrayError> {
    for (name, x) in [
        ("theta_demand_rad", demand_rad),
        ("theta_feedback_rad", feedback_rad),
        ("supply_voltage_v", supply_v),
    ] {
        if x.len() != time_s.len() {
            return Err(ArrayError::Length {
                name,
                len: x.len(),
                expected: time_s.len(),
            });
        }
    }
    check_times(time_s, setup.t_m())
}

/// The detectors of the project's lane (the OLM into `olm`, the ILM into
/// `ilm`) on the arrays, checked first ([`check_arrays`]), as `ema
/// monitor` runs them on a log with these columns; from [`PARALLEL_FROM`]
/// samples, each on a thread of its own (they are independent).
pub fn run_detectors_into(
    setup: &MonitorSetup<StandardLane<f64>>,
    time_s: &[f64],
    demand_rad: &[f64],
    feedback_rad: &[f64],
    supply_v: &[f64],
    olm: PtmOut<'_>,
    ilm: PtmOut<'_>,
) -> Result<(), ArrayError> {
    check_arrays(setup, time_s, demand_rad, feedback_rad, supply_v)?;
    let lane = setup.monitors();
    let run_olm = || run_ptm_into(&lane.0, demand_rad, feedback_rad, supply_v, olm);
    let run_ilm = || run_ptm_into(&lane.1, demand_rad, feedback_rad, supply_v, ilm);
    // A thread costs tens of microseconds: not worth it for a short series.
    if time_s.len() < PARALLEL_FROM {
        run_olm();
        run_ilm();
        return Ok(());
    }
    std::thread::scope(|s| {
        let other = s.spawn(run_ilm);
        run_olm();
        if let Err(panic) = other.join() {
            std::panic::resume_unwind(panic);
        }
    });
    Ok(())
}

/// [`run_detectors_into`] into series of its own: the OLM's, then the
/// ILM's.
pub fn run_detectors(
    setup: &MonitorSetup<StandardLane<f64>>,
    time_s: &[f64],
    demand_rad: &[f64],
    feedback_rad: &[f64],
    supply_v: &[f64],
) -> Result<[PtmSeries; 2], ArrayError> {
    let [a, b] = detector_names(setup);
    let (mut olm, mut ilm) = (
        PtmSeries::zeros(a, time_s.len()),
        PtmSeries::zeros(b, time_s.len()),
    );
    run_detectors_into(
        setup,
        time_s,
        demand_rad,
        feedback_rad,
        supply_v,
        olm.out(),
        ilm.out(),
    )?;
    Ok([olm, ilm])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::monitor_log;

    #[test]
    fn the_arrays_give_what_the_log_gives() {
        let setup = MonitorSetup::<StandardLane<f64>>::default();
        let t_m = setup.t_m();
        let n = 600;
        let time: Vec<f64> = (0..n).map(|i| i as f64 * t_m).collect();
        let demand: Vec<f64> = time.iter().map(|t| 0.1 * (3.0 * t).sin()).collect();
        // A feedback that stops following at sample 300 (a jam), and one
        // NaN sample.
        let mut feedback: Vec<f64> = demand
            .iter()
            .enumerate()
            .map(|(i, d)| if i < 300 { 0.9 * d } else { 0.9 * demand[300] })
            .collect();
        feedback[100] = f64::NAN;
        let supply = vec![270.0; n];
        let mut csv = String::from("time_s,theta_demand_rad,theta_feedback_rad,supply_voltage_v\n");
        for i in 0..n {
            csv.push_str(&format!(
                "{},{},{},{}\n",
                time[i], demand[i], feedback[i], supply[i]
            ));
        }
        let mut out = Vec::new();
        monitor_log::process(
            csv.as_bytes(),
            std::path::Path::new("log.csv"),
            &setup,
            &mut out,
        )
        .unwrap();
        let series = run_detectors(&setup, &time, &demand, &feedback, &supply).unwrap();
        let text = String::from_utf8(out).unwrap();
        let mut flagged = false;
        for (i, line) in text.lines().skip(1).enumerate() {
            let mut row = vec![format!("{}", time[i])];
            for s in &series {
                row.push(format!("{}", s.theta_rad[i]));
                row.push(format!("{}", s.u[i]));
                row.push(format!("{}", s.count[i]));
                row.push(if s.flag[i] { "1" } else { "0" }.to_string());
                flagged |= s.flag[i];
            }
            assert_eq!(line, row.join(","), "sample {i}");
        }
        assert!(flagged, "the jam is flagged");
    }

    #[test]
    fn bad_times_and_lengths_name_the_sample() {
        let setup = MonitorSetup::<StandardLane<f64>>::default();
        let t = [0.0, 0.004, 0.004];
        let x = [0.0; 3];
        let e = run_detectors(&setup, &t, &x, &x, &x).unwrap_err();
        assert_eq!(
            e.to_string(),
            "time_s[2]: time does not increase (0.004 s, then 0.004 s)"
        );
        let e = run_detectors(&setup, &[0.0, 0.01], &[0.0; 2], &[0.0; 2], &[0.0; 2]).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("time_s[1]: sample spacing 0.01 s"),
            "{e}"
        );
        let e =
            run_detectors(&setup, &[0.0, f64::NAN], &[0.0; 2], &[0.0; 2], &[0.0; 2]).unwrap_err();
        assert_eq!(e.to_string(), "time_s[1]: time must be finite, got `NaN`");
        let e = run_detectors(&setup, &[0.0; 2], &[0.0; 1], &[0.0; 2], &[0.0; 2]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`theta_demand_rad` has 1 samples where `time_s` has 2"
        );
    }
}
