//! The fault schedule: what goes wrong, and when.

use serde::{Deserialize, Serialize};

/// A motor phase (coil and its H-bridge).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// Phase a.
    A,
    /// Phase b.
    B,
    /// Phase c.
    C,
}

impl Phase {
    /// Index 0, 1, 2 of the phase in `[a, b, c]` arrays.
    pub fn index(self) -> usize {
        match self {
            Phase::A => 0,
            Phase::B => 1,
            Phase::C => 2,
        }
    }
}

/// Every sensor of the actuator system (paper, Figure 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorId {
    /// Supply voltage sensor, V.
    Svs,
    /// PSU temperature sensor, °C.
    Ts,
    /// CON-lane current sensor of phase a, A.
    CsA1,
    /// CON-lane current sensor of phase b, A.
    CsB1,
    /// CON-lane current sensor of phase c, A.
    CsC1,
    /// MON-lane current sensor of phase a, A.
    CsA2,
    /// MON-lane current sensor of phase b, A.
    CsB2,
    /// MON-lane current sensor of phase c, A.
    CsC2,
    /// Phase-voltage sensor of phase a, V.
    VsA,
    /// Phase-voltage sensor of phase b, V.
    VsB,
    /// Phase-voltage sensor of phase c, V.
    VsC,
    /// Motor-shaft resolver (CON lane), rad.
    Resolver,
    /// Output-lever RVDT used by the CON lane, rad.
    Rvdt1,
    /// Output-lever RVDT used by the MON lane, rad.
    Rvdt2,
}

impl SensorId {
    /// All sensors, in a fixed order.
    pub const ALL: [SensorId; 14] = [
        SensorId::Svs,
        SensorId::Ts,
        SensorId::CsA1,
        SensorId::CsB1,
        SensorId::CsC1,
        SensorId::CsA2,
        SensorId::CsB2,
        SensorId::CsC2,
        SensorId::VsA,
        SensorId::VsB,
        SensorId::VsC,
        SensorId::Resolver,
        SensorId::Rvdt1,
        SensorId::Rvdt2,
    ];

    /// The name used on the command line (`svs`, `cs_a1`, `rvdt2`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            SensorId::Svs => "svs",
            SensorId::Ts => "ts",
            SensorId::CsA1 => "cs_a1",
            SensorId::CsB1 => "cs_b1",
            SensorId::CsC1 => "cs_c1",
            SensorId::CsA2 => "cs_a2",
            SensorId::CsB2 => "cs_b2",
            SensorId::CsC2 => "cs_c2",
            SensorId::VsA => "vs_a",
            SensorId::VsB => "vs_b",
            SensorId::VsC => "vs_c",
            SensorId::Resolver => "resolver",
            SensorId::Rvdt1 => "rvdt1",
            SensorId::Rvdt2 => "rvdt2",
        }
    }

    /// The sensor with the command-line name `name`, if any.
    pub fn from_name(name: &str) -> Option<SensorId> {
        SensorId::ALL.into_iter().find(|s| s.as_str() == name)
    }
}

/// What goes wrong.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum FaultKind {
    /// The coil of a phase is open: it carries no current.
    OpenCoil {
        /// The faulted phase.
        phase: Phase,
    },
    /// The coil of a phase is short-circuited at its terminals.
    ShortCoil {
        /// The faulted phase.
        phase: Phase,
    },
    /// Stepwise magnet degradation: the flux linkage becomes
    /// `remaining` times its nominal value (0.6 for a 40 % loss).
    Magnet {
        /// Remaining flux fraction, in (0, 1].
        remaining: f64,
    },
    /// Stepwise supply decrease: the source voltage becomes `remaining`
    /// times its nominal value (0.7 for a 30 % decrease).
    Supply {
        /// Remaining voltage fraction, in (0, 1].
        remaining: f64,
    },
    /// Mechanical jam: the output lever is held where it is.
    Jam,
    /// A constant bias added to a sensor's reading, in the sensor's unit.
    SensorBias {
        /// The faulted sensor.
        sensor: SensorId,
        /// Bias, in the sensor's unit.
        bias: f64,
    },
    /// The sensor's reading freezes at its value at the injection time.
    SensorStuck {
        /// The faulted sensor.
        sensor: SensorId,
    },
    /// The sensor's signal is lost: it reads zero.
    SensorOpen {
        /// The faulted sensor.
        sensor: SensorId,
    },
}

/// One fault and its injection time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fault {
    /// Injection time, s from the start of the run.
    pub time_s: f64,
    /// What goes wrong.
    #[serde(flatten)]
    pub kind: FaultKind,
}

/// The faults of a run, in order of injection time.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct FaultSchedule {
    faults: Vec<Fault>,
}

impl FaultSchedule {
    /// An empty schedule (normal operation).
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a fault, keeping the schedule sorted by time (stable for equal
    /// times, so faults at the same instant apply in the order given).
    pub fn push(&mut self, fault: Fault) {
        let at = self.faults.partition_point(|f| f.time_s <= fault.time_s);
        self.faults.insert(at, fault);
    }

    /// The faults, in order of injection time.
    pub fn faults(&self) -> &[Fault] {
        &self.faults
    }

    /// Injection times, in order, without repeats.
    pub fn injection_times_s(&self) -> Vec<f64> {
        let mut times: Vec<f64> = self.faults.iter().map(|f| f.time_s).collect();
        times.dedup();
        times
    }
}

impl FromIterator<Fault> for FaultSchedule {
    fn from_iter<I: IntoIterator<Item = Fault>>(iter: I) -> Self {
        let mut s = FaultSchedule::new();
        for f in iter {
            s.push(f);
        }
        s
    }
}
