//! Fault specifications (`KIND[:ARG[:ARG]]@TIME_S`) and the paper's test
//! cases (normal operation and failure modes FM1-FM4).

use ema_sim::{Fault, FaultKind, FaultSchedule, Phase, SensorId};

/// A fault specification that could not be parsed: the spec and what was
/// expected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{spec}`: {expected}")]
pub struct FaultSpecError {
    /// The specification as given.
    pub spec: String,
    /// What was expected instead.
    pub expected: String,
}

/// The grammar, quoted in error messages.
pub const FAULT_SPEC_GRAMMAR: &str = "KIND[:ARG[:ARG]]@TIME_S, with KIND one of open_coil:PHASE, \
short_coil:PHASE, magnet:REMAINING, supply:REMAINING, jam, sensor_bias:SENSOR:BIAS, \
sensor_stuck:SENSOR, sensor_open:SENSOR (e.g. open_coil:a@10.4)";

fn sensor_names() -> String {
    SensorId::ALL
        .iter()
        .map(|s| s.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Parses one fault specification, `KIND[:ARG[:ARG]]@TIME_S`:
/// `open_coil:a@10.4`, `short_coil:b@20.8`, `magnet:0.6@10.4` (remaining
/// flux fraction), `supply:0.7@10.4` (remaining supply fraction), `jam@5`,
/// `sensor_bias:rvdt2:0.01@3` (bias in the sensor's unit),
/// `sensor_stuck:resolver@3`, `sensor_open:cs_a1@3`. The time is in seconds
/// from the start of the run.
pub fn parse_fault(spec: &str) -> Result<Fault, FaultSpecError> {
    let fail = |expected: String| FaultSpecError {
        spec: spec.to_string(),
        expected,
    };
    let Some((what, time)) = spec.rsplit_once('@') else {
        return Err(fail(format!(
            "missing `@TIME_S`; expected {FAULT_SPEC_GRAMMAR}"
        )));
    };
    if what.contains('@') {
        return Err(fail(format!(
            "one `@TIME_S` per fault (give each time its own --fault); expected {FAULT_SPEC_GRAMMAR}"
        )));
    }
    let time_s = match time.trim().parse::<f64>() {
        Ok(t) if t.is_finite() && t >= 0.0 => t,
        _ => {
            return Err(fail(format!(
                "the injection time `{time}` must be a finite number of seconds >= 0"
            )));
        }
    };
    // Blanks around any part are ignored (`jam @ 1`, ` magnet: 0.6@10`).
    let mut parts = what.split(':').map(str::trim);
    let kind_name = parts.next().unwrap_or("");
    let args: Vec<&str> = parts.collect();
    let n_args = |n: usize, usage: &str| -> Result<(), FaultSpecError> {
        if args.len() == n {
            Ok(())
        } else {
            Err(fail(format!(
                "`{kind_name}` takes {n} argument{}: expected {usage}@TIME_S",
                if n == 1 { "" } else { "s" }
            )))
        }
    };
    let phase = |s: &str| match s {
        "a" => Ok(Phase::A),
        "b" => Ok(Phase::B),
        "c" => Ok(Phase::C),
        _ => Err(fail("phase must be a, b or c".to_string())),
    };
    let sensor = |s: &str| {
        SensorId::from_name(s).ok_or_else(|| {
            fail(format!(
                "unknown sensor `{s}`; expected one of {}",
                sensor_names()
            ))
        })
    };
    let fraction = |s: &str, what: &str| match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v <= 1.0 => Ok(v),
        _ => Err(fail(format!(
            "the remaining {what} fraction `{s}` must be a number in (0, 1]"
        ))),
    };
    let kind = match kind_name {
        "open_coil" => {
            n_args(1, "open_coil:PHASE")?;
            FaultKind::OpenCoil {
                phase: phase(args[0])?,
            }
        }
        "short_coil" => {
            n_args(1, "short_coil:PHASE")?;
            FaultKind::ShortCoil {
                phase: phase(args[0])?,
            }
        }
        "magnet" => {
            n_args(1, "magnet:REMAINING")?;
            FaultKind::Magnet {
                remaining: fraction(args[0], "flux")?,
            }
        }
        "supply" => {
            n_args(1, "supply:REMAINING")?;
            FaultKind::Supply {
                remaining: fraction(args[0], "supply")?,
            }
        }
        "jam" => {
            n_args(0, "jam")?;
            FaultKind::Jam
        }
        "sensor_bias" => {
            n_args(2, "sensor_bias:SENSOR:BIAS")?;
            let bias = match args[1].parse::<f64>() {
                Ok(b) if b.is_finite() => b,
                _ => {
                    return Err(fail(format!(
                        "the bias `{}` must be a finite number (in the sensor's unit)",
                        args[1]
                    )));
                }
            };
            FaultKind::SensorBias {
                sensor: sensor(args[0])?,
                bias,
            }
        }
        "sensor_stuck" => {
            n_args(1, "sensor_stuck:SENSOR")?;
            FaultKind::SensorStuck {
                sensor: sensor(args[0])?,
            }
        }
        "sensor_open" => {
            n_args(1, "sensor_open:SENSOR")?;
            FaultKind::SensorOpen {
                sensor: sensor(args[0])?,
            }
        }
        other => {
            return Err(fail(format!(
                "unknown fault kind `{other}`; expected {FAULT_SPEC_GRAMMAR}"
            )));
        }
    };
    Ok(Fault { time_s, kind })
}

/// The specification of a fault, in the syntax [`parse_fault`] reads
/// (`parse_fault(&format_fault(f)) == Ok(f)`).
pub fn format_fault(f: &Fault) -> String {
    let phase = |p: Phase| match p {
        Phase::A => "a",
        Phase::B => "b",
        Phase::C => "c",
    };
    let what = match f.kind {
        FaultKind::OpenCoil { phase: p } => format!("open_coil:{}", phase(p)),
        FaultKind::ShortCoil { phase: p } => format!("short_coil:{}", phase(p)),
        FaultKind::Magnet { remaining } => format!("magnet:{remaining}"),
        FaultKind::Supply { remaining } => format!("supply:{remaining}"),
        FaultKind::Jam => "jam".to_string(),
        FaultKind::SensorBias { sensor, bias } => format!("sensor_bias:{}:{bias}", sensor.as_str()),
        FaultKind::SensorStuck { sensor } => format!("sensor_stuck:{}", sensor.as_str()),
        FaultKind::SensorOpen { sensor } => format!("sensor_open:{}", sensor.as_str()),
    };
    format!("{what}@{}", f.time_s)
}

/// What a user should know of a schedule whose faults overlap, one line
/// each: a fault given twice (a second `sensor_bias` adds its bias again;
/// the others change nothing), and an open and a short on the same coil
/// (the open coil wins: it carries no current, shorted or not).
pub fn overlaps(schedule: &FaultSchedule) -> Vec<String> {
    let faults = schedule.faults();
    let mut lines = Vec::new();
    for (i, f) in faults.iter().enumerate() {
        if faults[..i].contains(f) {
            let effect = if matches!(f.kind, FaultKind::SensorBias { .. }) {
                "the biases add up"
            } else {
                "the repeat changes nothing"
            };
            lines.push(format!(
                "the fault {} is given more than once: {effect}",
                format_fault(f)
            ));
        }
    }
    for f in faults {
        if let FaultKind::ShortCoil { phase } = f.kind
            && faults
                .iter()
                .any(|g| g.kind == FaultKind::OpenCoil { phase })
        {
            lines.push(format!(
                "{} and an open coil on the same phase: from the open coil's injection the \
                 coil is open (it carries no current, shorted or not)",
                format_fault(f)
            ));
        }
    }
    lines
}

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
            .filter_map(|s| parse_fault(s).ok())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlapping_faults_are_named() {
        let schedule = |specs: &[&str]| {
            let mut s = FaultSchedule::new();
            for spec in specs {
                s.push(parse_fault(spec).unwrap());
            }
            s
        };
        assert!(overlaps(&Case::Fm2.schedule()).is_empty());
        let w = overlaps(&schedule(&["jam@0.5", "jam@0.5", "jam@0.6"]));
        assert_eq!(
            w,
            ["the fault jam@0.5 is given more than once: the repeat changes nothing"]
        );
        let w = overlaps(&schedule(&[
            "sensor_bias:rvdt2:0.01@1",
            "sensor_bias:rvdt2:0.01@1",
        ]));
        assert!(w.len() == 1 && w[0].ends_with("the biases add up"), "{w:?}");
        let w = overlaps(&schedule(&[
            "open_coil:a@0.3",
            "short_coil:a@0.3",
            "short_coil:b@1",
        ]));
        assert!(
            w.len() == 1 && w[0].starts_with("short_coil:a@0.3 and an open coil"),
            "{w:?}"
        );
    }

    #[test]
    fn good_specs() {
        let f = |s: &str| parse_fault(s).unwrap();
        assert_eq!(f(" jam @ 1 "), f("jam@1"));
        assert_eq!(f("magnet: 0.6@10.4"), f("magnet:0.6@10.4"));
        assert_eq!(
            f("open_coil:a@10.4"),
            Fault {
                time_s: 10.4,
                kind: FaultKind::OpenCoil { phase: Phase::A }
            }
        );
        assert_eq!(
            f("short_coil:c@0").kind,
            FaultKind::ShortCoil { phase: Phase::C }
        );
        assert_eq!(
            f("magnet:0.6@10.4").kind,
            FaultKind::Magnet { remaining: 0.6 }
        );
        assert_eq!(f("supply:1@1").kind, FaultKind::Supply { remaining: 1.0 });
        assert_eq!(
            f("jam@2.5"),
            Fault {
                time_s: 2.5,
                kind: FaultKind::Jam
            }
        );
        assert_eq!(
            f("sensor_bias:rvdt2:-0.01@3").kind,
            FaultKind::SensorBias {
                sensor: SensorId::Rvdt2,
                bias: -0.01
            }
        );
        assert_eq!(
            f("sensor_stuck:resolver@3").kind,
            FaultKind::SensorStuck {
                sensor: SensorId::Resolver
            }
        );
        assert_eq!(
            f("sensor_open:cs_a1@3").kind,
            FaultKind::SensorOpen {
                sensor: SensorId::CsA1
            }
        );
    }

    #[test]
    fn bad_specs_say_what_was_expected() {
        let e = |s: &str| parse_fault(s).unwrap_err().to_string();
        assert_eq!(
            e("open_coil:d@10"),
            "`open_coil:d@10`: phase must be a, b or c"
        );
        assert!(e("open_coil:a").contains("missing `@TIME_S`; expected KIND"));
        assert!(
            e("open_coil@10")
                .contains("`open_coil` takes 1 argument: expected open_coil:PHASE@TIME_S")
        );
        assert!(e("jam:1@10").contains("`jam` takes 0 arguments: expected jam@TIME_S"));
        assert!(
            e("magnet:1.5@10").contains("remaining flux fraction `1.5` must be a number in (0, 1]")
        );
        assert!(e("supply:0@10").contains("remaining supply fraction `0`"));
        assert!(e("magnet:nan@10").contains("(0, 1]"));
        assert!(e("open_coil:a@-1").contains("injection time `-1` must be a finite number"));
        assert!(e("open_coil:a@soon").contains("injection time `soon`"));
        assert!(e("jam@inf").contains("injection time `inf`"));
        assert!(e("sensor_bias:rvdt2@1").contains("sensor_bias:SENSOR:BIAS@TIME_S"));
        assert!(e("sensor_bias:rvdt2:x@1").contains("the bias `x` must be a finite number"));
        assert!(
            e("sensor_open:rvdt3@1")
                .contains("unknown sensor `rvdt3`; expected one of svs, ts, cs_a1")
        );
        assert!(e("flood@1").contains("unknown fault kind `flood`"));
        assert!(e("@1").contains("unknown fault kind ``"));
    }

    #[test]
    fn format_round_trips() {
        let specs = [
            "open_coil:a@10.4",
            "short_coil:b@20.8",
            "magnet:0.6@10.4",
            "supply:0.7@10.4",
            "jam@0.1",
            "sensor_bias:svs:-1.5@3",
            "sensor_stuck:rvdt1@0",
            "sensor_open:vs_c@31.2",
        ];
        for s in specs {
            let f = parse_fault(s).unwrap();
            assert_eq!(format_fault(&f), s);
            assert_eq!(parse_fault(&format_fault(&f)).unwrap(), f);
        }
    }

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
