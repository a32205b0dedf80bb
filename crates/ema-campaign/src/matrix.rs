//! The detection and isolation matrix (`ema faults`): every fault kind
//! once on the trainer profile, injected at [`INJECTION_S`], and what each
//! monitor, the isolation logic and the mode made of it.
//!
//! The list ([`matrix_faults`]) is every coil open and shorted, every
//! sensor biased, stuck and open, the magnet, the supply, the cooling,
//! each lane, the link and a jam, plus normal operation (no fault). Each run keeps only
//! its first flags and mode changes (the recorder `()`); the batch runner
//! runs them on all cores.
//!
//! A row's isolation is what the lanes had isolated at the end of the
//! run, in `--fault` syntax without time and size
//! ([`ema_sim::record::isolation_spec`]); it is `correct` when it is the
//! injected fault's identity alone ([`FaultKind::identity`]), or, for
//! normal operation, nothing.

use ema_monitor::{Mode, Role};
use ema_sim::{
    CommandProfile, Fault, FaultKind, FaultSchedule, Phase, SensorId, SimConfig, SimError,
    SimResult,
};

use crate::batch::{BatchError, run_batch_collect};

/// When every fault of the matrix is injected, s: 10.4 s, the paper's
/// first injection (the manoeuvre after it starts at once).
pub const INJECTION_S: f64 = 10.4;

/// The matrix's column of the CON lane's watchdog of the MON lane (after
/// the MON lane's monitors): when it found the MON lane hung.
pub const CON_WATCHDOG: &str = "con_watchdog";

/// The bias a `sensor_bias` row injects on `sensor`, in its unit: well
/// above its noise and error budget, well inside its range.
pub fn matrix_bias(sensor: SensorId) -> f64 {
    match sensor {
        SensorId::Svs => 5.0,
        SensorId::Ts => 20.0,
        SensorId::CsA1
        | SensorId::CsB1
        | SensorId::CsC1
        | SensorId::CsA2
        | SensorId::CsB2
        | SensorId::CsC2 => 0.3,
        SensorId::VsA | SensorId::VsB | SensorId::VsC => 5.0,
        SensorId::Resolver => 0.5,
        SensorId::Rvdt1 | SensorId::Rvdt2 => 0.01,
    }
}

/// The faults of the matrix, in its rows' order (normal operation, the
/// first row, is not among them).
pub fn matrix_faults() -> Vec<FaultKind> {
    let mut f = Vec::new();
    for phase in Phase::ALL {
        f.push(FaultKind::OpenCoil { phase });
        f.push(FaultKind::ShortCoil { phase });
    }
    for sensor in SensorId::ALL {
        f.push(FaultKind::SensorBias {
            sensor,
            bias: matrix_bias(sensor),
        });
        f.push(FaultKind::SensorStuck { sensor });
        f.push(FaultKind::SensorOpen { sensor });
    }
    f.push(FaultKind::Magnet { remaining: 0.6 });
    f.push(FaultKind::Supply { remaining: 0.7 });
    f.push(FaultKind::CoolingLoss { remaining: 0.1 });
    for lane in ema_monitor::Lane::ALL {
        f.push(FaultKind::LaneHang { lane });
    }
    f.push(FaultKind::LinkLoss);
    f.push(FaultKind::ConOutputError);
    f.push(FaultKind::Jam);
    f
}

/// One row of the matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct MatrixRow {
    /// The injected fault (`None`: normal operation).
    pub fault: Option<FaultKind>,
    /// The detectors' (PTMs') first flag at or after the injection, s from
    /// it (a flag before it is a false alarm: see [`MatrixRow::monitors`]).
    pub ptm_latency_s: Option<f64>,
    /// What was isolated at the end of the run (`open_coil:b`; several
    /// joined by `+`; empty: nothing).
    pub isolated_as: String,
    /// The first isolation, s from the injection.
    pub isolation_latency_s: Option<f64>,
    /// The mode at the end of the run.
    pub final_mode: Mode,
    /// Whether the isolation is the injected fault alone (normal
    /// operation: nothing isolated).
    pub correct: bool,
    /// Each monitor's first flag, s from the injection, in the lane's
    /// order, then the CON lane's watchdog of the MON lane
    /// ([`CON_WATCHDOG`]): `(name, latency)`.
    pub monitors: Vec<(&'static str, Option<f64>)>,
    /// Whether what was isolated at the end is a fault the design
    /// tolerates ([`ema_monitor::Isolation::intolerable`] not): such a
    /// row should end in `fail_operative`, and one that ends in
    /// `fail_safe` lost the actuator to a PTM flag all the same.
    pub tolerated: bool,
    /// Whether the injected fault cannot be told from the one isolated
    /// with these sensors: a sensor stuck at exactly the reading of an
    /// open one (0, a current or phase voltage frozen between
    /// manoeuvres) isolated as `sensor_open` of that sensor. Such a row is
    /// not `correct` (the isolated fault is not the injected one), and not
    /// a misisolation either.
    pub indistinguishable: bool,
}

/// The recorded column of a sensor whose open signal reads 0 (a current
/// or phase-voltage sensor), where a stuck one can read the same.
pub fn zero_when_open_column(sensor: SensorId) -> Option<String> {
    let name = sensor.as_str();
    if name.starts_with("cs_") {
        Some(format!("{name}_a"))
    } else if name.starts_with("vs_") {
        Some(format!("{name}_v"))
    } else {
        None
    }
}

/// Keeps one column's reading at the first MON sample at or after a
/// time (a stuck sensor's frozen value).
#[derive(Debug, Clone)]
pub struct ReadingAt {
    column: String,
    time_s: f64,
    value: Option<f64>,
}

impl ReadingAt {
    /// The reading of `column` at `time_s`.
    pub fn new(column: String, time_s: f64) -> Self {
        Self {
            column,
            time_s,
            value: None,
        }
    }
}

impl ema_sim::Recorder for ReadingAt {
    type Output = Option<f64>;
    fn start(&mut self, _: &[ema_monitor::MonitorInfo<f64>], _: usize) {}
    #[inline]
    fn record(&mut self, row: &ema_sim::SampleRow, _: &[ema_monitor::MonitorOutput<f64>]) {
        if self.value.is_none() && row.time_s >= self.time_s + 1e-9 {
            self.value = row.get(&self.column);
        }
    }
    fn finish(self) -> Option<f64> {
        self.value
    }
}

impl MatrixRow {
    /// The row's fault as the CSV writes it: `none`, or the fault's spec
    /// without its time (`sensor_bias:rvdt2:0.01`).
    pub fn fault_name(&self) -> String {
        self.fault
            .map_or_else(|| "none".to_string(), |f| f.to_string())
    }

    /// The row of a finished run; `frozen` is a stuck sensor's reading
    /// after the injection, where it was recorded.
    pub fn of<R>(
        fault: Option<FaultKind>,
        roles: &[Role],
        r: &SimResult<R>,
        frozen: Option<f64>,
    ) -> Self {
        let from = |t: Option<f64>| t.map(|t| t - INJECTION_S);
        let mut monitors: Vec<(&'static str, Option<f64>)> = r
            .first_flags
            .iter()
            .map(|f| (f.monitor, from(f.time_s)))
            .collect();
        // The CON lane's own watchdog of the MON lane: the only source of a
        // `lane_hang:mon` isolation, which no MON-lane monitor can flag.
        let con_watchdog = r
            .mode_changes
            .iter()
            .find(|c| c.isolation.lane_hang[ema_monitor::Lane::Mon as usize])
            .and_then(|c| from(Some(c.time_s)));
        monitors.push((CON_WATCHDOG, con_watchdog));
        // A detection is a flag at or after the injection; one before it
        // is a false alarm (its monitor's column shows it, negative).
        let ptm_latency_s = r
            .first_flags
            .iter()
            .zip(roles)
            .filter(|(_, role)| **role == Role::Detector)
            .filter_map(|(f, _)| from(f.time_s))
            .filter(|l| *l >= -1e-9)
            .reduce(f64::min);
        let isolation_latency_s = r
            .mode_changes
            .iter()
            .find(|c| !c.isolation.is_none())
            .and_then(|c| from(Some(c.time_s)));
        let (final_mode, isolated_as) = r
            .mode_changes
            .last()
            .map_or((Mode::Normal, String::new()), |c| {
                (c.mode, c.isolation_spec())
            });
        // Normal operation is right only with no flag at all and the
        // mode normal to the end.
        let correct = match fault {
            None => {
                isolated_as.is_empty()
                    && final_mode == Mode::Normal
                    && monitors.iter().all(|(_, l)| l.is_none())
            }
            Some(f) => isolated_as == f.identity(),
        };
        let tolerated = r
            .mode_changes
            .last()
            .is_some_and(|c| !c.isolation.is_none() && !c.isolation.intolerable());
        let indistinguishable = match fault {
            Some(FaultKind::SensorStuck { sensor }) => {
                frozen == Some(0.0) && isolated_as == FaultKind::SensorOpen { sensor }.identity()
            }
            _ => false,
        };
        Self {
            fault,
            ptm_latency_s,
            isolated_as,
            isolation_latency_s,
            final_mode,
            correct,
            monitors,
            tolerated,
            indistinguishable,
        }
    }
}

/// Runs the matrix on `cfg` over the whole `profile`, every row on the
/// batch runner; `progress` is told each row's progress (its index in
/// [`matrix_faults`] plus one: row 0 is normal operation).
pub fn run_matrix(
    cfg: &SimConfig,
    profile: &CommandProfile,
    progress: &(dyn Fn(usize, f64) + Sync),
) -> Result<Vec<MatrixRow>, (Option<FaultKind>, SimError)> {
    let faults: Vec<Option<FaultKind>> = std::iter::once(None)
        .chain(matrix_faults().into_iter().map(Some))
        .collect();
    let roles: Vec<Role> = cfg.monitor.info().iter().map(|m| m.role).collect();
    let duration = profile.duration_s();
    let rows = run_batch_collect(
        &faults,
        |_, fault, tick| {
            let mut schedule = FaultSchedule::new();
            if let Some(kind) = fault {
                schedule.push(Fault {
                    time_s: INJECTION_S,
                    kind: *kind,
                });
            }
            let column = match fault {
                Some(FaultKind::SensorStuck { sensor }) => zero_when_open_column(*sensor),
                _ => None,
            };
            let recorder = ReadingAt::new(column.unwrap_or_default(), INJECTION_S);
            let r = ema_sim::simulate_with(cfg, profile, &schedule, duration, recorder, tick)?;
            Ok(MatrixRow::of(*fault, &roles, &r, r.record))
        },
        |_, _| Ok::<_, ()>(()),
        progress,
    );
    rows.map_err(|e| match e {
        BatchError::Run(i, e) => (faults.get(i).copied().flatten(), e),
        BatchError::Reduce(..) => unreachable!("the reducer keeps every row"),
    })
}

/// The matrix as `fault_matrix.csv`: `fault,ptm_detected,ptm_latency_s,
/// isolated_as,isolation_latency_s,final_mode,correct`, then one
/// `<monitor>_latency_s` column per monitor (empty: no flag).
pub fn matrix_csv(rows: &[MatrixRow]) -> String {
    let mut s = String::from(
        "fault,ptm_detected,ptm_latency_s,isolated_as,isolation_latency_s,final_mode,correct",
    );
    if let Some(first) = rows.first() {
        for (name, _) in &first.monitors {
            s.push_str(&format!(",{name}_latency_s"));
        }
    }
    s.push('\n');
    let num = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.3}"));
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{}",
            r.fault_name(),
            r.ptm_latency_s.is_some(),
            num(r.ptm_latency_s),
            r.isolated_as,
            num(r.isolation_latency_s),
            r.final_mode.name(),
            r.correct
        ));
        for (_, l) in &r.monitors {
            s.push(',');
            s.push_str(&num(*l));
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_fault_kind_is_in_the_matrix() {
        let faults = matrix_faults();
        for kind in FaultKind::KINDS {
            assert!(
                faults.iter().any(|f| f.name() == kind.name),
                "{} is not in the matrix",
                kind.name
            );
        }
        // Every coil twice, every sensor three times, and the rest.
        assert_eq!(faults.len(), 6 + 3 * SensorId::ALL.len() + 8);
        for f in &faults {
            f.validate().unwrap();
        }
    }
}
