//! What a monitor is worth on a run: detection, latency as the paper's
//! Table 2 measures it, and the counter margin in normal operation.

use ema_sim::{CommandProfile, FaultSchedule, Timeseries};

use crate::cases::Case;

/// Times closer than this are the same instant (a fault injected at a
/// manoeuvre's start belongs to that manoeuvre, whatever the rounding).
const SAME_INSTANT_S: f64 = 1e-9;

/// One of the two position-tracking monitors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Monitor {
    /// The outer loop monitor (first-order predictor, eq. 9-12).
    Olm,
    /// The inner loop monitor (second-order predictor, eq. 18-23).
    Ilm,
}

impl Monitor {
    /// Both monitors, in the paper's order.
    pub const ALL: [Monitor; 2] = [Monitor::Olm, Monitor::Ilm];

    /// `olm` or `ilm`.
    pub fn as_str(self) -> &'static str {
        match self {
            Monitor::Olm => "olm",
            Monitor::Ilm => "ilm",
        }
    }

    /// `OLM` or `ILM`, as the paper writes it.
    pub fn label(self) -> &'static str {
        match self {
            Monitor::Olm => "OLM",
            Monitor::Ilm => "ILM",
        }
    }

    /// The paper's bound on the counter peak in normal operation, as a
    /// fraction of `lat` (section "Results": below 40 % for the OLM and 30 %
    /// for the ILM).
    pub fn paper_normal_count_bound(self) -> f64 {
        match self {
            Monitor::Olm => 0.4,
            Monitor::Ilm => 0.3,
        }
    }

    /// The monitor's flag column.
    pub fn flags(self, ts: &Timeseries) -> &[bool] {
        match self {
            Monitor::Olm => &ts.olm_flag,
            Monitor::Ilm => &ts.ilm_flag,
        }
    }

    /// The monitor's fault-state counter column.
    pub fn counts(self, ts: &Timeseries) -> &[u32] {
        match self {
            Monitor::Olm => &ts.olm_count,
            Monitor::Ilm => &ts.ilm_count,
        }
    }

    /// The monitor's normalised residual column (eq. 1).
    pub fn residuals(self, ts: &Timeseries) -> &[f64] {
        match self {
            Monitor::Olm => &ts.olm_u,
            Monitor::Ilm => &ts.ilm_u,
        }
    }
}

/// A row of Table 2: which case (and which fault of it) the row is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Table2Case {
    /// Normal operation (false alarms).
    Normal,
    /// FM1, first open coil.
    Fm1First,
    /// FM1, second open coil.
    Fm1Second,
    /// FM2, first short coil.
    Fm2First,
    /// FM2, second short coil.
    Fm2Second,
    /// FM3, magnet degradation.
    Fm3,
    /// FM4, supply decrease.
    Fm4,
}

impl Table2Case {
    /// All rows, in the paper's order.
    pub const ALL: [Table2Case; 7] = [
        Table2Case::Normal,
        Table2Case::Fm1First,
        Table2Case::Fm1Second,
        Table2Case::Fm2First,
        Table2Case::Fm2Second,
        Table2Case::Fm3,
        Table2Case::Fm4,
    ];

    /// The name in `table2.csv`.
    pub fn as_str(self) -> &'static str {
        match self {
            Table2Case::Normal => "normal",
            Table2Case::Fm1First => "fm1_1st",
            Table2Case::Fm1Second => "fm1_2nd",
            Table2Case::Fm2First => "fm2_1st",
            Table2Case::Fm2Second => "fm2_2nd",
            Table2Case::Fm3 => "fm3",
            Table2Case::Fm4 => "fm4",
        }
    }

    /// The column heading in the paper's layout (`FM1 1st`, ...).
    pub fn label(self) -> &'static str {
        match self {
            Table2Case::Normal => "normal",
            Table2Case::Fm1First => "FM1 1st",
            Table2Case::Fm1Second => "FM1 2nd",
            Table2Case::Fm2First => "FM2 1st",
            Table2Case::Fm2Second => "FM2 2nd",
            Table2Case::Fm3 => "FM3",
            Table2Case::Fm4 => "FM4",
        }
    }

    /// The test case the row comes from.
    pub fn case(self) -> Case {
        match self {
            Table2Case::Normal => Case::Normal,
            Table2Case::Fm1First | Table2Case::Fm1Second => Case::Fm1,
            Table2Case::Fm2First | Table2Case::Fm2Second => Case::Fm2,
            Table2Case::Fm3 => Case::Fm3,
            Table2Case::Fm4 => Case::Fm4,
        }
    }

    /// The rows of a test case.
    pub fn of_case(case: Case) -> &'static [Table2Case] {
        match case {
            Case::Normal => &[Table2Case::Normal],
            Case::Fm1 => &[Table2Case::Fm1First, Table2Case::Fm1Second],
            Case::Fm2 => &[Table2Case::Fm2First, Table2Case::Fm2Second],
            Case::Fm3 => &[Table2Case::Fm3],
            Case::Fm4 => &[Table2Case::Fm4],
        }
    }

    /// The paper's latency (Table 2), s; `None` for "n.d." (not detected)
    /// and for normal operation (no alarm).
    pub fn paper_latency_s(self, monitor: Monitor) -> Option<f64> {
        match (self, monitor) {
            (Table2Case::Fm1Second, Monitor::Olm) => Some(1.04),
            (Table2Case::Fm1Second, Monitor::Ilm) => Some(1.0),
            (Table2Case::Fm2Second, _) => Some(0.1),
            (Table2Case::Fm3, Monitor::Ilm) => Some(0.41),
            (Table2Case::Fm4, Monitor::Olm) => Some(0.29),
            (Table2Case::Fm4, Monitor::Ilm) => Some(0.20),
            _ => None,
        }
    }
}

/// One row of Table 2.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Table2Row {
    /// Which case and fault.
    pub case: Table2Case,
    /// Which monitor.
    pub monitor: Monitor,
    /// Whether the monitor's flag rose in the row's window (for normal
    /// operation: a false alarm anywhere in the run).
    pub detected: bool,
    /// Time of the flag, s from the start of the run, when detected.
    pub flag_time_s: Option<f64>,
    /// Latency from the start of the first manoeuvre at or after the
    /// injection, as the paper measures it, s (when detected).
    pub latency_s: Option<f64>,
    /// Latency from the injection, s (when detected).
    pub latency_from_injection_s: Option<f64>,
    /// The paper's latency, s (`None` for n.d.).
    pub paper_latency_s: Option<f64>,
    /// Largest counter value divided by `lat` before the case's first
    /// fault (over the whole run in normal operation).
    pub max_count_ratio: f64,
    /// The flag had already risen before the row's window opened (a `_2nd`
    /// row after a detection of the first fault): it stays raised (latched),
    /// so it cannot rise again and the row is not detected. Not a column of
    /// `table2.csv`; the terminal and the report show "latched".
    pub latched_before: bool,
}

/// How a row compares with the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Agreement {
    /// Same detection outcome, and (when detected) a latency within a
    /// factor of two of the paper's.
    Agrees,
    /// Detected where the paper does not, or the reverse.
    PatternDiffers,
    /// Detected as in the paper, but the latency is more than twice, or
    /// less than half, the paper's.
    LatencyOutsideFactorTwo,
}

impl Table2Row {
    /// Whether the paper reports a detection for this row.
    pub fn paper_detected(&self) -> bool {
        self.paper_latency_s.is_some()
    }

    /// Our result as the terminal and the report show it: the latency
    /// (`0.16 s`), `latched` when the flag had already risen before the
    /// row's window (so it cannot rise in it), otherwise `n.d.`.
    pub fn latency_text(&self) -> String {
        match self.latency_s {
            Some(l) if self.detected => format!("{l:.2} s"),
            _ if self.latched_before => "latched".to_string(),
            _ => "n.d.".to_string(),
        }
    }

    /// How this row compares with the paper's.
    pub fn agreement(&self) -> Agreement {
        match (self.latency_s, self.paper_latency_s) {
            (None, None) if !self.detected => Agreement::Agrees,
            (Some(ours), Some(paper)) if self.detected => {
                // Boundaries included (to rounding: latencies are differences of sample times).
                if ours <= 2.0 * paper + SAME_INSTANT_S && ours >= 0.5 * paper - SAME_INSTANT_S {
                    Agreement::Agrees
                } else {
                    Agreement::LatencyOutsideFactorTwo
                }
            }
            _ => Agreement::PatternDiffers,
        }
    }
}

/// One criterion of the paper's result pattern (issue "What it must show").
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PatternCheck {
    /// What the paper shows.
    pub criterion: &'static str,
    /// Whether this campaign shows it too.
    pub passed: bool,
    /// What this campaign shows.
    pub detail: String,
}

/// "Much faster": the second short coil's latency is at most this fraction
/// of the second open coil's (the paper: 0.1 s against about 1 s).
pub const MUCH_FASTER: f64 = 0.5;

/// The paper's pattern, checked on Table 2 rows:
///
/// - normal operation: no false alarm, counter peaks below 40 % of `lat`
///   (OLM) and 30 % (ILM);
/// - FM1 and FM2: the first coil fault detected by neither monitor, the
///   second by both, the short circuits much faster than the open circuits
///   ([`MUCH_FASTER`]: at most half the latency, for each monitor; the
///   paper's ratio is about ten);
/// - FM3: detected by the ILM only;
/// - FM4: detected by both, the ILM no later than the OLM.
///
/// A criterion whose rows are missing fails.
pub fn pattern_checks(rows: &[Table2Row]) -> Vec<PatternCheck> {
    let get = |c: Table2Case, m: Monitor| rows.iter().find(|r| r.case == c && r.monitor == m);
    let det = |c: Table2Case, m: Monitor| get(c, m).is_some_and(|r| r.detected);
    let lat = |c: Table2Case, m: Monitor| get(c, m).and_then(|r| r.latency_s);
    let all_present = |cases: &[Table2Case]| {
        cases
            .iter()
            .all(|&c| Monitor::ALL.iter().all(|&m| get(c, m).is_some()))
    };
    let show = |c: Table2Case, m: Monitor| match get(c, m) {
        None => "missing".to_string(),
        Some(r) => r.latency_text(),
    };
    let mut out = Vec::new();

    let (o, i) = (
        get(Table2Case::Normal, Monitor::Olm),
        get(Table2Case::Normal, Monitor::Ilm),
    );
    out.push(PatternCheck {
        criterion: "normal operation: no false alarm; counter peaks below 40 % (OLM) and 30 % (ILM) of lat",
        passed: matches!((o, i), (Some(o), Some(i))
            if [o, i].iter().all(|r| !r.detected
                && r.max_count_ratio < r.monitor.paper_normal_count_bound())),
        detail: match (o, i) {
            (Some(o), Some(i)) => format!(
                "OLM {}, peak {:.0} %; ILM {}, peak {:.0} %",
                if o.detected { "false alarm" } else { "no alarm" },
                100.0 * o.max_count_ratio,
                if i.detected { "false alarm" } else { "no alarm" },
                100.0 * i.max_count_ratio
            ),
            _ => "missing".to_string(),
        },
    });

    for (first, second, name) in [
        (Table2Case::Fm1First, Table2Case::Fm1Second, "FM1"),
        (Table2Case::Fm2First, Table2Case::Fm2Second, "FM2"),
    ] {
        let passed = all_present(&[first, second])
            && Monitor::ALL
                .iter()
                .all(|&m| !det(first, m) && det(second, m));
        out.push(PatternCheck {
            criterion: if name == "FM1" {
                "FM1: 1st open coil detected by neither monitor, 2nd by both"
            } else {
                "FM2: 1st short coil detected by neither monitor, 2nd by both"
            },
            passed,
            detail: format!(
                "1st: OLM {}, ILM {}; 2nd: OLM {}, ILM {}",
                show(first, Monitor::Olm),
                show(first, Monitor::Ilm),
                show(second, Monitor::Olm),
                show(second, Monitor::Ilm)
            ),
        });
    }
    let faster = Monitor::ALL.iter().all(|&m| {
        matches!(
            (lat(Table2Case::Fm2Second, m), lat(Table2Case::Fm1Second, m)),
            (Some(short), Some(open)) if short <= MUCH_FASTER * open
        )
    });
    out.push(PatternCheck {
        criterion: "2nd coil fault: the short circuits detected much faster than the open circuits",
        passed: faster,
        detail: format!(
            "short: OLM {}, ILM {}; open: OLM {}, ILM {}",
            show(Table2Case::Fm2Second, Monitor::Olm),
            show(Table2Case::Fm2Second, Monitor::Ilm),
            show(Table2Case::Fm1Second, Monitor::Olm),
            show(Table2Case::Fm1Second, Monitor::Ilm)
        ),
    });
    out.push(PatternCheck {
        criterion: "FM3: detected by the ILM only",
        passed: all_present(&[Table2Case::Fm3])
            && !det(Table2Case::Fm3, Monitor::Olm)
            && det(Table2Case::Fm3, Monitor::Ilm),
        detail: format!(
            "OLM {}, ILM {}",
            show(Table2Case::Fm3, Monitor::Olm),
            show(Table2Case::Fm3, Monitor::Ilm)
        ),
    });
    out.push(PatternCheck {
        criterion: "FM4: detected by both, the ILM no later than the OLM",
        passed: matches!(
            (lat(Table2Case::Fm4, Monitor::Olm), lat(Table2Case::Fm4, Monitor::Ilm)),
            (Some(o), Some(i)) if i <= o + SAME_INSTANT_S
        ) && det(Table2Case::Fm4, Monitor::Olm)
            && det(Table2Case::Fm4, Monitor::Ilm),
        detail: format!(
            "OLM {}, ILM {}",
            show(Table2Case::Fm4, Monitor::Olm),
            show(Table2Case::Fm4, Monitor::Ilm)
        ),
    });
    out
}

/// The time of the first sample at or after `from_s` whose flag is raised.
pub fn first_flag_at_or_after(time_s: &[f64], flag: &[bool], from_s: f64) -> Option<f64> {
    time_s
        .iter()
        .zip(flag)
        .find(|&(&t, &f)| f && t >= from_s - SAME_INSTANT_S)
        .map(|(&t, _)| t)
}

/// The largest counter value over the samples before `before_s` (all
/// samples if `None`), divided by `lat`.
pub fn max_count_ratio(time_s: &[f64], count: &[u32], lat: u16, before_s: Option<f64>) -> f64 {
    let end = before_s.unwrap_or(f64::INFINITY);
    let max = time_s
        .iter()
        .zip(count)
        .take_while(|&(&t, _)| t < end - SAME_INSTANT_S)
        .map(|(_, &c)| c)
        .max()
        .unwrap_or(0);
    f64::from(max) / f64::from(lat.max(1))
}

/// How close a monitor came to its thresholds on one row of Table 2: the
/// margins behind a "detected" or "n.d." (the report's margin table).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Margin {
    /// Which case and fault.
    pub case: Table2Case,
    /// Which monitor.
    pub monitor: Monitor,
    /// Largest residual `u` divided by the monitor's `u_th` before the
    /// case's first fault (over the whole run in normal operation).
    pub residual_before_ratio: f64,
    /// Largest residual divided by `u_th` in the row's window (from its
    /// injection to the next one, or to the end of the run).
    pub residual_window_ratio: f64,
    /// Largest counter value divided by `lat` in the row's window.
    pub count_window_ratio: f64,
}

/// The row's window `[from, to)`, s: the whole run for normal operation;
/// from the first to the second injection for a `_1st` row; from the
/// second injection on for a `_2nd` row; from the injection on otherwise.
fn row_window_s(which: Table2Case, injections: &[f64]) -> (f64, f64) {
    match which {
        Table2Case::Normal => (0.0, f64::INFINITY),
        Table2Case::Fm1First | Table2Case::Fm2First => (
            injections.first().copied().unwrap_or(0.0),
            injections.get(1).copied().unwrap_or(f64::INFINITY),
        ),
        Table2Case::Fm1Second | Table2Case::Fm2Second => (
            injections.get(1).copied().unwrap_or(f64::INFINITY),
            f64::INFINITY,
        ),
        Table2Case::Fm3 | Table2Case::Fm4 => {
            (injections.first().copied().unwrap_or(0.0), f64::INFINITY)
        }
    }
}

/// The values of `column` at the samples of `time_s` in `[from, to)`.
fn in_window<'a, T: Copy>(
    time_s: &'a [f64],
    column: &'a [T],
    from_s: f64,
    to_s: f64,
) -> impl Iterator<Item = T> + 'a {
    time_s
        .iter()
        .zip(column)
        .filter(move |&(&t, _)| t >= from_s - SAME_INSTANT_S && t < to_s - SAME_INSTANT_S)
        .map(|(_, &v)| v)
}

/// The margins of one case's run, both monitors, row by row in the order
/// of [`table2_rows`]. `u_th` is `[OLM, ILM]`. A non-finite residual (a bad
/// sample, which the monitors count as an exceedance) is left out of the
/// residual peaks; it shows in the counter.
pub fn margins(
    case: Case,
    ts: &Timeseries,
    faults: &FaultSchedule,
    u_th: [f64; 2],
    lat: u16,
) -> Vec<Margin> {
    let injections = faults.injection_times_s();
    let before_to = match case {
        Case::Normal => f64::INFINITY,
        _ => injections.first().copied().unwrap_or(f64::INFINITY),
    };
    let peak_u = |m: Monitor, from: f64, to: f64| {
        in_window(&ts.time_s, m.residuals(ts), from, to)
            .filter(|x| x.is_finite())
            .fold(0.0, f64::max)
    };
    let mut out = Vec::new();
    for &which in Table2Case::of_case(case) {
        let (from_s, to_s) = row_window_s(which, &injections);
        for (monitor, th) in Monitor::ALL.into_iter().zip(u_th) {
            let peak_count = in_window(&ts.time_s, monitor.counts(ts), from_s, to_s)
                .max()
                .unwrap_or(0);
            out.push(Margin {
                case: which,
                monitor,
                residual_before_ratio: peak_u(monitor, 0.0, before_to) / th,
                residual_window_ratio: peak_u(monitor, from_s, to_s) / th,
                count_window_ratio: f64::from(peak_count) / f64::from(lat.max(1)),
            });
        }
    }
    out
}

/// The reference of the paper's latency: the start of the first manoeuvre
/// at or after `injection_s` (the injection itself if no manoeuvre starts
/// after it).
pub fn latency_reference_s(profile: &CommandProfile, injection_s: f64) -> f64 {
    profile
        .manoeuvre_starts_s
        .iter()
        .copied()
        .find(|&s| s >= injection_s - SAME_INSTANT_S)
        .unwrap_or(injection_s)
}

/// The Table 2 rows of one case's run, both monitors.
///
/// A case with two injection times (FM1, FM2) gives a `_1st` row, detected
/// when the flag first rises between the two injections, and a `_2nd` row,
/// detected when it first rises after the second injection (none before).
/// A case with one injection gives one row, detected when the flag first
/// rises at or after it. Normal operation gives one row, detected (a false
/// alarm) when the flag rises at all, with its latency from the start of the
/// run. `max_count_ratio` is taken before the first injection (over the
/// whole run for normal operation).
pub fn table2_rows(
    case: Case,
    ts: &Timeseries,
    faults: &FaultSchedule,
    profile: &CommandProfile,
    lat: u16,
) -> Vec<Table2Row> {
    let injections = faults.injection_times_s();
    let first_injection = injections.first().copied();
    let mut rows = Vec::new();
    for &which in Table2Case::of_case(case) {
        // The row's window [from, to) of the flag's first rise.
        let (from_s, to_s) = row_window_s(which, &injections);
        let reference_s = latency_reference_s(profile, from_s);
        for monitor in Monitor::ALL {
            let first_flag = first_flag_at_or_after(&ts.time_s, monitor.flags(ts), 0.0);
            let flag_time_s =
                first_flag.filter(|&t| t >= from_s - SAME_INSTANT_S && t < to_s - SAME_INSTANT_S);
            let before = if which == Table2Case::Normal {
                None
            } else {
                first_injection
            };
            rows.push(Table2Row {
                case: which,
                monitor,
                detected: flag_time_s.is_some(),
                flag_time_s,
                latency_s: flag_time_s.map(|t| t - reference_s),
                latency_from_injection_s: flag_time_s.map(|t| t - from_s),
                paper_latency_s: which.paper_latency_s(monitor),
                max_count_ratio: max_count_ratio(&ts.time_s, monitor.counts(ts), lat, before),
                latched_before: first_flag.is_some_and(|t| t < from_s - SAME_INSTANT_S),
            });
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    fn parse_fault(s: &str) -> Result<ema_sim::Fault, ema_sim::FaultSpecError> {
        s.parse()
    }

    const T_M: f64 = 0.004;

    /// A synthetic run of `n` MON samples: both flags rise at the given
    /// times (latched), counters ramp to `lat` over the 20 samples before,
    /// plus a bump of `bump` counts at 2 s.
    fn run(n: usize, olm_flag_s: Option<f64>, ilm_flag_s: Option<f64>, bump: u32) -> Timeseries {
        let time_s: Vec<f64> = (0..n).map(|k| k as f64 * T_M).collect();
        let flags = |at: Option<f64>| -> Vec<bool> {
            time_s
                .iter()
                .map(|&t| at.is_some_and(|a| t >= a - 1e-12))
                .collect()
        };
        let counts = |at: Option<f64>| -> Vec<u32> {
            time_s
                .iter()
                .map(|&t| {
                    let mut c = if (t - 2.0).abs() < 0.05 { bump } else { 0 };
                    if let Some(a) = at {
                        let k = ((a - t) / T_M).round();
                        if t >= a - 1e-12 {
                            c = 40;
                        } else if k < 20.0 {
                            c = c.max(40 - 2 * k as u32);
                        }
                    }
                    c
                })
                .collect()
        };
        Timeseries {
            olm_flag: flags(olm_flag_s),
            ilm_flag: flags(ilm_flag_s),
            olm_count: counts(olm_flag_s),
            ilm_count: counts(ilm_flag_s),
            time_s,
            ..Timeseries::default()
        }
    }

    #[test]
    fn margins_are_the_peaks_of_each_window() {
        // FM2: injections at 10.4 and 20.8 s. OLM residual 0.003 before,
        // 0.0052 (and a NaN) between, 0.02 after; its counter peaks at 12
        // between; the ILM residual is 0.001 throughout.
        let faults: FaultSchedule = ["short_coil:a@10.4", "short_coil:b@20.8"]
            .iter()
            .map(|s| parse_fault(s).unwrap())
            .collect();
        let n = 7801;
        let time_s: Vec<f64> = (0..n).map(|k| k as f64 * T_M).collect();
        let olm_u: Vec<f64> = time_s
            .iter()
            .map(|&t| {
                if t < 10.4 {
                    0.003
                } else if (t - 15.0).abs() < 1e-9 {
                    f64::NAN
                } else if t < 20.8 - 1e-9 {
                    0.0052
                } else {
                    0.02
                }
            })
            .collect();
        let olm_count: Vec<u32> = time_s
            .iter()
            .map(|&t| if (12.0..12.1).contains(&t) { 12 } else { 0 })
            .collect();
        let ts = Timeseries {
            ilm_u: vec![0.001; n],
            ilm_count: vec![0; n],
            olm_u,
            olm_count,
            time_s,
            ..Timeseries::default()
        };
        let m = margins(Case::Fm2, &ts, &faults, [0.004, 0.002], 40);
        assert_eq!(m.len(), 4);
        let get = |c: Table2Case, mon: Monitor| {
            *m.iter().find(|x| x.case == c && x.monitor == mon).unwrap()
        };
        let first = get(Table2Case::Fm2First, Monitor::Olm);
        assert!((first.residual_before_ratio - 0.75).abs() < 1e-12);
        assert!(
            (first.residual_window_ratio - 1.3).abs() < 1e-12,
            "NaN left out"
        );
        assert!((first.count_window_ratio - 0.3).abs() < 1e-12);
        let second = get(Table2Case::Fm2Second, Monitor::Olm);
        assert!((second.residual_window_ratio - 5.0).abs() < 1e-12);
        assert_eq!(second.count_window_ratio, 0.0);
        let ilm = get(Table2Case::Fm2First, Monitor::Ilm);
        assert!((ilm.residual_before_ratio - 0.5).abs() < 1e-12);
        assert!((ilm.residual_window_ratio - 0.5).abs() < 1e-12);
    }

    fn profile() -> CommandProfile {
        CommandProfile {
            time_s: vec![0.0, 31.2],
            theta_demand_rad: vec![0.0, 0.0],
            manoeuvre_starts_s: vec![0.0, 10.4, 20.8],
        }
    }

    fn schedule(specs: &[&str]) -> FaultSchedule {
        specs.iter().map(|s| parse_fault(s).unwrap()).collect()
    }

    fn close(a: Option<f64>, b: f64) -> bool {
        a.is_some_and(|a| (a - b).abs() < 1e-9)
    }

    #[test]
    fn first_flag_and_count_ratio() {
        let ts = run(1000, Some(1.0), None, 12);
        assert!(close(
            first_flag_at_or_after(&ts.time_s, &ts.olm_flag, 0.0),
            1.0
        ));
        assert!(close(
            first_flag_at_or_after(&ts.time_s, &ts.olm_flag, 1.5),
            1.5
        ));
        assert_eq!(first_flag_at_or_after(&ts.time_s, &ts.ilm_flag, 0.0), None);
        assert_eq!(max_count_ratio(&ts.time_s, &ts.olm_count, 40, None), 1.0);
        // Before the ramp to the flag: 0; the ramp's first samples count.
        assert_eq!(
            max_count_ratio(&ts.time_s, &ts.olm_count, 40, Some(0.9)),
            0.0
        );
        assert_eq!(
            max_count_ratio(&ts.time_s, &ts.olm_count, 40, Some(1.0)),
            38.0 / 40.0
        );
        assert_eq!(max_count_ratio(&ts.time_s, &[], 40, None), 0.0);
    }

    #[test]
    fn fm1_rows_first_not_detected_second_detected() {
        // OLM flags 1.04 s after the manoeuvre at 20.8 s; ILM 1.0 s after.
        let ts = run(7801, Some(21.84), Some(21.8), 10);
        let rows = table2_rows(
            Case::Fm1,
            &ts,
            &schedule(&["open_coil:a@10.4", "open_coil:b@20.8"]),
            &profile(),
            40,
        );
        assert_eq!(rows.len(), 4);
        let (first, second) = rows.split_at(2);
        for r in first {
            assert_eq!(r.case, Table2Case::Fm1First);
            assert!(!r.detected && r.latency_s.is_none() && r.latency_from_injection_s.is_none());
            assert_eq!(r.paper_latency_s, None);
            assert_eq!(r.agreement(), Agreement::Agrees);
            // The bump at 2 s, before the first fault.
            assert_eq!(r.max_count_ratio, 0.25);
        }
        assert_eq!(second[0].monitor, Monitor::Olm);
        assert!(second[0].detected);
        assert!(close(second[0].latency_s, 1.04));
        assert!(close(second[0].latency_from_injection_s, 1.04));
        assert_eq!(second[0].paper_latency_s, Some(1.04));
        assert!(close(second[1].latency_s, 1.0));
        assert_eq!(second[1].agreement(), Agreement::Agrees);
    }

    #[test]
    fn flag_before_second_fault_is_a_first_fault_detection_only() {
        let ts = run(7801, Some(12.0), None, 0);
        let rows = table2_rows(
            Case::Fm2,
            &ts,
            &schedule(&["short_coil:a@10.4", "short_coil:b@20.8"]),
            &profile(),
            40,
        );
        let olm_1st = rows[0];
        let olm_2nd = rows[2];
        assert!(olm_1st.detected && close(olm_1st.latency_s, 1.6));
        assert_eq!(olm_1st.agreement(), Agreement::PatternDiffers);
        assert!(!olm_2nd.detected && olm_2nd.latency_s.is_none());
        // The paper detects the 2nd short coil: our n.d. differs.
        assert_eq!(olm_2nd.agreement(), Agreement::PatternDiffers);
    }

    #[test]
    fn latency_from_the_next_manoeuvre_start() {
        // Injection at 5 s, inside the first manoeuvre: latency runs from 10.4 s.
        let ts = run(7801, Some(10.6), Some(10.5), 0);
        let rows = table2_rows(Case::Fm4, &ts, &schedule(&["supply:0.7@5"]), &profile(), 40);
        assert!(close(rows[0].latency_s, 0.2));
        assert!(close(rows[0].latency_from_injection_s, 5.6));
        // 0.2 s against the paper's 0.29 s: within a factor of two.
        assert_eq!(rows[0].agreement(), Agreement::Agrees);
        assert!(close(rows[1].latency_s, 0.1));
        // 0.1 s against the paper's 0.20 s: exactly half, still within.
        assert_eq!(rows[1].agreement(), Agreement::Agrees);
        // After the last manoeuvre start: from the injection.
        assert_eq!(latency_reference_s(&profile(), 25.0), 25.0);
        assert_eq!(latency_reference_s(&profile(), 10.4), 10.4);
    }

    #[test]
    fn fm3_latency_outside_factor_two_and_olm_pattern() {
        let ts = run(7801, Some(12.0), Some(11.4), 0);
        let rows = table2_rows(
            Case::Fm3,
            &ts,
            &schedule(&["magnet:0.6@10.4"]),
            &profile(),
            40,
        );
        assert_eq!(rows[0].agreement(), Agreement::PatternDiffers); // OLM: paper n.d.
        assert!(close(rows[1].latency_s, 1.0));
        assert_eq!(rows[1].agreement(), Agreement::LatencyOutsideFactorTwo); // 1.0 > 2 * 0.41
    }

    /// Rows with the given latencies (None: n.d.) and counter ratio.
    fn rows_with(lat: impl Fn(Table2Case, Monitor) -> Option<f64>, ratio: f64) -> Vec<Table2Row> {
        Table2Case::ALL
            .iter()
            .flat_map(|&c| {
                Monitor::ALL.map(|m| Table2Row {
                    case: c,
                    monitor: m,
                    detected: lat(c, m).is_some(),
                    flag_time_s: lat(c, m),
                    latency_s: lat(c, m),
                    latency_from_injection_s: lat(c, m),
                    paper_latency_s: c.paper_latency_s(m),
                    max_count_ratio: ratio,
                    latched_before: false,
                })
            })
            .collect()
    }

    #[test]
    fn the_papers_own_table_passes_the_pattern() {
        let rows = rows_with(|c, m| c.paper_latency_s(m), 0.2);
        let checks = pattern_checks(&rows);
        assert_eq!(checks.len(), 6);
        assert!(checks.iter().all(|c| c.passed), "{checks:#?}");
        assert!(rows.iter().all(|r| r.agreement() == Agreement::Agrees));
    }

    #[test]
    fn much_faster_means_half_the_latency_or_less() {
        let contrast = |short: f64| {
            let rows = rows_with(
                |c, m| match c {
                    Table2Case::Fm2Second => Some(short),
                    Table2Case::Fm1Second => Some(0.25),
                    _ => c.paper_latency_s(m),
                },
                0.0,
            );
            pattern_checks(&rows)
                .into_iter()
                .find(|c| c.criterion.contains("much faster"))
                .expect("the contrast criterion")
                .passed
        };
        assert!(contrast(0.125));
        assert!(!contrast(0.16));
    }

    #[test]
    fn pattern_failures_are_named() {
        // FM2's 1st short coil detected, FM3 by the OLM too, FM4's ILM late, OLM margin too small.
        let rows = rows_with(
            |c, m| match (c, m) {
                (Table2Case::Fm2First, _) => Some(0.2),
                (Table2Case::Fm3, _) => Some(0.5),
                (Table2Case::Fm4, Monitor::Olm) => Some(0.2),
                (Table2Case::Fm4, Monitor::Ilm) => Some(0.3),
                _ => c.paper_latency_s(m),
            },
            0.35,
        );
        let failed: Vec<&str> = pattern_checks(&rows)
            .iter()
            .filter(|c| !c.passed)
            .map(|c| c.criterion)
            .collect();
        assert_eq!(failed.len(), 4, "{failed:?}");
        assert!(failed[0].starts_with("normal operation"));
        assert!(failed[1].starts_with("FM2"));
        assert!(failed[2].starts_with("FM3"));
        assert!(failed[3].starts_with("FM4"));
        // Missing rows fail.
        assert!(pattern_checks(&[]).iter().all(|c| !c.passed));
    }

    #[test]
    fn normal_false_alarm_and_margin() {
        let ts = run(7801, None, None, 14);
        let rows = table2_rows(Case::Normal, &ts, &FaultSchedule::new(), &profile(), 40);
        assert_eq!(rows.len(), 2);
        for r in &rows {
            assert!(!r.detected);
            assert_eq!(r.max_count_ratio, 0.35);
            assert_eq!(r.agreement(), Agreement::Agrees);
        }
        let ts = run(7801, Some(3.0), None, 0);
        let rows = table2_rows(Case::Normal, &ts, &FaultSchedule::new(), &profile(), 40);
        assert!(rows[0].detected && close(rows[0].latency_s, 3.0));
        assert_eq!(rows[0].max_count_ratio, 1.0);
        assert_eq!(rows[0].agreement(), Agreement::PatternDiffers);
    }
}
