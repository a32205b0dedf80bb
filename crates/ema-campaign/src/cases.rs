//! The paper's test cases: normal operation and the failure modes FM1-FM4.

use ema_sim::{Fault, FaultSchedule};

/// The paper's five test cases.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Case {
    /// Normal operation: no fault.
    Normal,
    /// FM1: an open coil on phase a at 10.4 s, a second on phase b at 20.8 s.
    Fm1,
    /// FM2: a short coil on phase a at 10.4 s, a second on phase b at 20.8 s.
    Fm2,
    /// FM3: a stepwise 40 % magnet degradation at 10.4 s.
    Fm3,
    /// FM4: a stepwise 30 % supply decrease at 10.4 s.
    Fm4,
}

impl Case {
    /// All cases, in the paper's order.
    pub const ALL: [Case; 5] = [Case::Normal, Case::Fm1, Case::Fm2, Case::Fm3, Case::Fm4];

    /// The name used on the command line and in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Case::Normal => "normal",
            Case::Fm1 => "fm1",
            Case::Fm2 => "fm2",
            Case::Fm3 => "fm3",
            Case::Fm4 => "fm4",
        }
    }

    /// The case with the name `name`, if any.
    pub fn from_name(name: &str) -> Option<Case> {
        Case::ALL.into_iter().find(|c| c.as_str() == name)
    }

    /// A one-line description, as the paper words the case.
    pub fn description(self) -> &'static str {
        match self {
            Case::Normal => "normal operation (no fault)",
            Case::Fm1 => "FM1: open coil on phase a at 10.4 s, on phase b at 20.8 s",
            Case::Fm2 => "FM2: short coil on phase a at 10.4 s, on phase b at 20.8 s",
            Case::Fm3 => "FM3: 40 % magnet degradation at 10.4 s",
            Case::Fm4 => "FM4: 30 % supply decrease at 10.4 s",
        }
    }

    /// The case's fault specifications.
    pub fn fault_specs(self) -> &'static [&'static str] {
        match self {
            Case::Normal => &[],
            Case::Fm1 => &["open_coil:a@10.4", "open_coil:b@20.8"],
            Case::Fm2 => &["short_coil:a@10.4", "short_coil:b@20.8"],
            Case::Fm3 => &["magnet:0.6@10.4"],
            Case::Fm4 => &["supply:0.7@10.4"],
        }
    }

    /// The case's fault schedule.
    pub fn schedule(self) -> FaultSchedule {
        self.fault_specs()
            .iter()
            // The presets are fixed strings covered by a test; none can fail.
            .filter_map(|s| s.parse::<Fault>().ok())
            .collect()
    }
}

/// Sets `cfg` up for the paper's Table 2: each detector (PTM) measured as
/// if it alone watched the actuator, so a detector's flag does not engage
/// the fail-safe mode (which would make the other detectors flag as a
/// consequence). The isolation and the reconfiguration after a coil fault
/// still act. A detector's own first flag is the same either way: the
/// fail-safe mode acts only after it.
pub fn for_table2<L: ema_monitor::MonitorList<f64>>(cfg: &mut ema_sim::SimConfig<L>) {
    cfg.fail_safe_on_detection = false;
}

#[cfg(test)]
mod tests {
    use super::*;
    use ema_sim::{FaultKind, Phase};

    #[test]
    fn case_presets() {
        for c in Case::ALL {
            assert_eq!(Case::from_name(c.as_str()), Some(c));
            // Every preset spec parses (schedule() relies on it).
            assert_eq!(c.schedule().faults().len(), c.fault_specs().len());
        }
        assert!(Case::Normal.schedule().faults().is_empty());
        assert_eq!(Case::Fm1.schedule().injection_times_s(), vec![10.4, 20.8]);
        assert_eq!(
            Case::Fm2.schedule().faults()[1].kind,
            FaultKind::ShortCoil { phase: Phase::B }
        );
        assert_eq!(
            Case::Fm3.schedule().faults(),
            &[Fault {
                time_s: 10.4,
                kind: FaultKind::Magnet { remaining: 0.6 }
            }]
        );
        assert_eq!(
            Case::Fm4.schedule().faults()[0].kind,
            FaultKind::Supply { remaining: 0.7 }
        );
        assert_eq!(Case::from_name("fm5"), None);
    }
}
