//! What a monitor is worth on a run: detection, latency as the paper's
//! Table 2 measures it, and the counter and residual margins.
//!
//! Everything here is computed from a run's [`PeakRecord`] (per monitor and
//! per window between fault injections, the first flag and the peaks of
//! the residual and the counter): what the lean recorder
//! [`ema_sim::WindowPeaks`] keeps of a run, and what
//! [`PeakRecord::of_timeseries`] gives of a whole time series. One code
//! path serves the paper's campaign and a campaign of thousands of runs.

use ema_monitor::Role;
use ema_sim::record::WindowPeak;
use ema_sim::{CommandProfile, FaultSchedule, PeakRecord, Timeseries};

use crate::cases::Case;

/// Times closer than this are the same instant (a fault injected at a
/// manoeuvre's start belongs to that manoeuvre, whatever the rounding).
const SAME_INSTANT_S: f64 = ema_sim::record::SAME_INSTANT_S;

/// A monitor of the lane, by its name and its name as the paper writes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MonitorId {
    /// Its name (`olm`): the `monitor` column of `table2.csv`.
    pub name: &'static str,
    /// As the paper writes it (`OLM`).
    pub label: &'static str,
}

impl serde::Serialize for MonitorId {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name)
    }
}

impl MonitorId {
    /// The outer loop monitor (first-order predictor, eq. 9-12).
    pub const OLM: MonitorId = MonitorId {
        name: "olm",
        label: "OLM",
    };
    /// The inner loop monitor (second-order predictor, eq. 18-23).
    pub const ILM: MonitorId = MonitorId {
        name: "ilm",
        label: "ILM",
    };
    /// The paper's two monitors, in its order: the ones its Table 2 and
    /// its result pattern speak of.
    pub const PAPER: [MonitorId; 2] = [MonitorId::OLM, MonitorId::ILM];

    /// `olm` or `ilm`.
    pub fn as_str(self) -> &'static str {
        self.name
    }

    /// `OLM` or `ILM`, as the paper writes it.
    pub fn label(self) -> &'static str {
        self.label
    }

    /// Whether the paper has this monitor (the OLM and the ILM).
    pub fn in_paper(self) -> bool {
        MonitorId::PAPER.contains(&self)
    }

    /// The paper's bound on the counter peak in normal operation, as a
    /// fraction of `lat` (section "Results": below 40 % for the OLM and 30 %
    /// for the ILM); `None` for a monitor the paper does not have.
    pub fn paper_normal_count_bound(self) -> Option<f64> {
        match self.name {
            "olm" => Some(0.4),
            "ilm" => Some(0.3),
            _ => None,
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

    /// The paper's latency (Table 2), s; `None` for "n.d." (not detected),
    /// for normal operation (no alarm) and for a monitor the paper does not
    /// have.
    pub fn paper_latency_s(self, monitor: MonitorId) -> Option<f64> {
        match (self, monitor.name) {
            (Table2Case::Fm1Second, "olm") => Some(1.04),
            (Table2Case::Fm1Second, "ilm") => Some(1.0),
            (Table2Case::Fm2Second, "olm" | "ilm") => Some(0.1),
            (Table2Case::Fm3, "ilm") => Some(0.41),
            (Table2Case::Fm4, "olm") => Some(0.29),
            (Table2Case::Fm4, "ilm") => Some(0.20),
            _ => None,
        }
    }

    /// The index of the row's window among the windows of a run cut at its
    /// injections: the whole run for normal operation; between the first
    /// and the second injection for a `_1st` row; after the second for a
    /// `_2nd` row; after the injection otherwise.
    fn window(self) -> usize {
        match self {
            Table2Case::Normal => 0,
            Table2Case::Fm1Second | Table2Case::Fm2Second => 2,
            _ => 1,
        }
    }
}

/// One row of Table 2.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Table2Row {
    /// Which case and fault.
    pub case: Table2Case,
    /// Which monitor.
    pub monitor: MonitorId,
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
    /// The flag rose only after another detector had engaged the fail-safe
    /// mode (every coil shorted, the surface floating): the actuator no
    /// longer tracked by design, so the flag is not a detection of the
    /// fault and the row is not detected. The terminal and the report show
    /// "fail-safe".
    pub after_fail_safe: bool,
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
    /// The paper has no such monitor: nothing to compare with.
    NotInPaper,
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
            _ if self.after_fail_safe => "fail-safe".to_string(),
            _ => "n.d.".to_string(),
        }
    }

    /// How this row compares with the paper's.
    pub fn agreement(&self) -> Agreement {
        if !self.monitor.in_paper() {
            return Agreement::NotInPaper;
        }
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
    let get = |c: Table2Case, m: MonitorId| rows.iter().find(|r| r.case == c && r.monitor == m);
    let det = |c: Table2Case, m: MonitorId| get(c, m).is_some_and(|r| r.detected);
    let lat = |c: Table2Case, m: MonitorId| get(c, m).and_then(|r| r.latency_s);
    let all_present = |cases: &[Table2Case]| {
        cases
            .iter()
            .all(|&c| MonitorId::PAPER.iter().all(|&m| get(c, m).is_some()))
    };
    let show = |c: Table2Case, m: MonitorId| match get(c, m) {
        None => "missing".to_string(),
        Some(r) => r.latency_text(),
    };
    let mut out = Vec::new();

    let (o, i) = (
        get(Table2Case::Normal, MonitorId::OLM),
        get(Table2Case::Normal, MonitorId::ILM),
    );
    out.push(PatternCheck {
        criterion: "normal operation: no false alarm; counter peaks below 40 % (OLM) and 30 % (ILM) of lat",
        passed: matches!((o, i), (Some(o), Some(i))
            if [o, i].iter().all(|r| !r.detected
                && r.monitor.paper_normal_count_bound().is_some_and(|b| r.max_count_ratio < b))),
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
            && MonitorId::PAPER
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
                show(first, MonitorId::OLM),
                show(first, MonitorId::ILM),
                show(second, MonitorId::OLM),
                show(second, MonitorId::ILM)
            ),
        });
    }
    let faster = MonitorId::PAPER.iter().all(|&m| {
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
            show(Table2Case::Fm2Second, MonitorId::OLM),
            show(Table2Case::Fm2Second, MonitorId::ILM),
            show(Table2Case::Fm1Second, MonitorId::OLM),
            show(Table2Case::Fm1Second, MonitorId::ILM)
        ),
    });
    out.push(PatternCheck {
        criterion: "FM3: detected by the ILM only",
        passed: all_present(&[Table2Case::Fm3])
            && !det(Table2Case::Fm3, MonitorId::OLM)
            && det(Table2Case::Fm3, MonitorId::ILM),
        detail: format!(
            "OLM {}, ILM {}",
            show(Table2Case::Fm3, MonitorId::OLM),
            show(Table2Case::Fm3, MonitorId::ILM)
        ),
    });
    out.push(PatternCheck {
        criterion: "FM4: detected by both, the ILM no later than the OLM",
        passed: matches!(
            (lat(Table2Case::Fm4, MonitorId::OLM), lat(Table2Case::Fm4, MonitorId::ILM)),
            (Some(o), Some(i)) if i <= o + SAME_INSTANT_S
        ) && det(Table2Case::Fm4, MonitorId::OLM)
            && det(Table2Case::Fm4, MonitorId::ILM),
        detail: format!(
            "OLM {}, ILM {}",
            show(Table2Case::Fm4, MonitorId::OLM),
            show(Table2Case::Fm4, MonitorId::ILM)
        ),
    });
    out
}

/// How close a monitor came to its thresholds on one row of Table 2: the
/// margins behind a "detected" or "n.d." (the report's margin table).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Margin {
    /// Which case and fault.
    pub case: Table2Case,
    /// Which monitor.
    pub monitor: MonitorId,
    /// Largest residual `u` divided by the monitor's `u_th` before the
    /// case's first fault (over the whole run in normal operation).
    pub residual_before_ratio: f64,
    /// Largest residual divided by `u_th` in the row's window (from its
    /// injection to the next one, or to the end of the run).
    pub residual_window_ratio: f64,
    /// Largest counter value divided by `lat` in the row's window.
    pub count_window_ratio: f64,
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

/// The peaks of `ts` in the windows between `faults`' injections: what the
/// metrics read.
pub fn peaks_of(ts: &Timeseries, faults: &FaultSchedule) -> PeakRecord {
    PeakRecord::of_timeseries(ts, &faults.injection_times_s())
}

/// The window `index` of a monitor's peaks (an empty one past the end).
fn window(windows: &[WindowPeak], index: usize) -> WindowPeak {
    windows.get(index).copied().unwrap_or_default()
}

/// The window's start, s: 0, or the injection that opens it.
fn window_start_s(peaks: &PeakRecord, index: usize) -> f64 {
    match index {
        0 => 0.0,
        k => peaks
            .boundaries_s
            .get(k - 1)
            .copied()
            .unwrap_or(f64::INFINITY),
    }
}

/// The Table 2 rows of one case's run, one per row of the case and monitor
/// of the run (in the lane's order), from the run's peaks between its
/// injections ([`peaks_of`]).
///
/// A case with two injection times (FM1, FM2) gives a `_1st` row, detected
/// when the flag first rises between the two injections, and a `_2nd` row,
/// detected when it first rises after the second injection (none before).
/// A case with one injection gives one row, detected when the flag first
/// rises at or after it. Normal operation gives one row, detected (a false
/// alarm) when the flag rises at all, with its latency from the start of the
/// run. `max_count_ratio` is taken before the first injection (over the
/// whole run for normal operation).
pub fn table2_rows_from_peaks(
    case: Case,
    peaks: &PeakRecord,
    profile: &CommandProfile,
) -> Vec<Table2Row> {
    let mut rows = Vec::new();
    for &which in Table2Case::of_case(case) {
        let w = which.window();
        let from_s = window_start_s(peaks, w);
        let reference_s = latency_reference_s(profile, from_s);
        let fail_safe_s = peaks.fail_safe_s();
        for m in peaks.monitors.iter().filter(|m| m.role == Role::Detector) {
            let monitor = MonitorId {
                name: m.name,
                label: m.label,
            };
            // The flag latches: its first rise is in the first window that
            // saw it raised.
            let first = m.windows.iter().position(|p| p.flag_s.is_some());
            let raised_s = first.filter(|&k| k == w).and_then(|k| m.windows[k].flag_s);
            // A flag after the fail-safe engagement (by another detector)
            // is its consequence, not a detection.
            let after_fail_safe =
                matches!((raised_s, fail_safe_s), (Some(t), Some(f)) if t > f + SAME_INSTANT_S);
            let flag_time_s = raised_s.filter(|_| !after_fail_safe);
            rows.push(Table2Row {
                case: which,
                monitor,
                after_fail_safe,
                detected: flag_time_s.is_some(),
                flag_time_s,
                latency_s: flag_time_s.map(|t| t - reference_s),
                latency_from_injection_s: flag_time_s.map(|t| t - from_s),
                paper_latency_s: which.paper_latency_s(monitor),
                max_count_ratio: f64::from(window(&m.windows, 0).peak_count)
                    / f64::from(m.lat.max(1)),
                latched_before: first.is_some_and(|k| k < w),
            });
        }
    }
    rows
}

/// [`table2_rows_from_peaks`] of a whole time series.
pub fn table2_rows(
    case: Case,
    ts: &Timeseries,
    faults: &FaultSchedule,
    profile: &CommandProfile,
) -> Vec<Table2Row> {
    table2_rows_from_peaks(case, &peaks_of(ts, faults), profile)
}

/// The margins of one case's run, every monitor, row by row in the order
/// of [`table2_rows_from_peaks`]. A non-finite residual (a bad sample,
/// which the monitors count as an exceedance) is left out of the residual
/// peaks; it shows in the counter.
pub fn margins_from_peaks(case: Case, peaks: &PeakRecord) -> Vec<Margin> {
    let mut out = Vec::new();
    for &which in Table2Case::of_case(case) {
        let w = which.window();
        for m in peaks.monitors.iter().filter(|m| m.role == Role::Detector) {
            let p = window(&m.windows, w);
            out.push(Margin {
                case: which,
                monitor: MonitorId {
                    name: m.name,
                    label: m.label,
                },
                residual_before_ratio: window(&m.windows, 0).peak_u / m.u_th,
                residual_window_ratio: p.peak_u / m.u_th,
                count_window_ratio: f64::from(p.peak_count) / f64::from(m.lat.max(1)),
            });
        }
    }
    out
}

/// [`margins_from_peaks`] of a whole time series.
pub fn margins(case: Case, ts: &Timeseries, faults: &FaultSchedule) -> Vec<Margin> {
    margins_from_peaks(case, &peaks_of(ts, faults))
}

#[cfg(test)]
mod tests {
    use super::*;
    fn parse_fault(s: &str) -> Result<ema_sim::Fault, ema_sim::FaultSpecError> {
        s.parse()
    }

    const T_M: f64 = 0.004;

    /// A series of the paper's two monitors at Table 1 (`u_th` 0.004 and
    /// 0.002, `lat` 40), with the given columns of each.
    fn series(
        time_s: Vec<f64>,
        olm: (Vec<f64>, Vec<u32>, Vec<bool>),
        ilm: (Vec<f64>, Vec<u32>, Vec<bool>),
    ) -> Timeseries {
        let n = time_s.len();
        let mut ts = Timeseries::zeros(n, T_M, &ema_sim::MonitorSetup::paper().info());
        ts.samples.time_s = time_s;
        for (m, (u, count, flag)) in ts.monitors.iter_mut().zip([olm, ilm]) {
            if !u.is_empty() {
                m.u = u;
            }
            if !count.is_empty() {
                m.count = count;
            }
            if !flag.is_empty() {
                m.flag = flag;
            }
        }
        ts
    }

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
        let (of, if_) = (flags(olm_flag_s), flags(ilm_flag_s));
        let (oc, ic) = (counts(olm_flag_s), counts(ilm_flag_s));
        series(time_s, (vec![], oc, of), (vec![], ic, if_))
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
        let ts = series(
            time_s,
            (olm_u, olm_count, vec![]),
            (vec![0.001; n], vec![0; n], vec![]),
        );
        let m = margins(Case::Fm2, &ts, &faults);
        assert_eq!(m.len(), 4);
        let get = |c: Table2Case, mon: MonitorId| {
            *m.iter().find(|x| x.case == c && x.monitor == mon).unwrap()
        };
        let first = get(Table2Case::Fm2First, MonitorId::OLM);
        assert!((first.residual_before_ratio - 0.75).abs() < 1e-12);
        assert!(
            (first.residual_window_ratio - 1.3).abs() < 1e-12,
            "NaN left out"
        );
        assert!((first.count_window_ratio - 0.3).abs() < 1e-12);
        let second = get(Table2Case::Fm2Second, MonitorId::OLM);
        assert!((second.residual_window_ratio - 5.0).abs() < 1e-12);
        assert_eq!(second.count_window_ratio, 0.0);
        let ilm = get(Table2Case::Fm2First, MonitorId::ILM);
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
    fn window_peaks_of_a_series() {
        let ts = run(1000, Some(1.0), None, 12);
        let p = PeakRecord::of_timeseries(&ts, &[0.9, 1.0, 1.5]);
        let olm = &p.monitor("olm").unwrap().windows;
        assert_eq!(olm.len(), 4);
        // Before 0.9 s: the bump at 2 s is later, the ramp to the flag too.
        assert_eq!((olm[0].peak_count, olm[0].flag_s), (0, None));
        // The ramp's samples before the flag: up to 38.
        assert_eq!((olm[1].peak_count, olm[1].flag_s), (38, None));
        assert!(close(olm[2].flag_s, 1.0));
        assert!(
            close(olm[3].flag_s, 1.5),
            "latched: raised at the window's start"
        );
        assert_eq!(olm[3].peak_count, 40);
        assert_eq!(olm.iter().map(|w| w.samples).sum::<u64>(), 1000);
        let ilm = &p.monitor("ilm").unwrap().windows;
        assert!(ilm.iter().all(|w| w.flag_s.is_none()));
        assert_eq!(ilm[3].peak_count, 12, "the bump at 2 s");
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
        assert_eq!(second[0].monitor, MonitorId::OLM);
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
        let rows = table2_rows(Case::Fm4, &ts, &schedule(&["supply:0.7@5"]), &profile());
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
        let rows = table2_rows(Case::Fm3, &ts, &schedule(&["magnet:0.6@10.4"]), &profile());
        assert_eq!(rows[0].agreement(), Agreement::PatternDiffers); // OLM: paper n.d.
        assert!(close(rows[1].latency_s, 1.0));
        assert_eq!(rows[1].agreement(), Agreement::LatencyOutsideFactorTwo); // 1.0 > 2 * 0.41
    }

    /// Rows with the given latencies (None: n.d.) and counter ratio.
    fn rows_with(lat: impl Fn(Table2Case, MonitorId) -> Option<f64>, ratio: f64) -> Vec<Table2Row> {
        Table2Case::ALL
            .iter()
            .flat_map(|&c| {
                MonitorId::PAPER.map(|m| Table2Row {
                    case: c,
                    monitor: m,
                    detected: lat(c, m).is_some(),
                    flag_time_s: lat(c, m),
                    latency_s: lat(c, m),
                    latency_from_injection_s: lat(c, m),
                    paper_latency_s: c.paper_latency_s(m),
                    max_count_ratio: ratio,
                    latched_before: false,
                    after_fail_safe: false,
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
                (Table2Case::Fm4, MonitorId::OLM) => Some(0.2),
                (Table2Case::Fm4, MonitorId::ILM) => Some(0.3),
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
        let rows = table2_rows(Case::Normal, &ts, &FaultSchedule::new(), &profile());
        assert_eq!(rows.len(), 2);
        for r in &rows {
            assert!(!r.detected);
            assert_eq!(r.max_count_ratio, 0.35);
            assert_eq!(r.agreement(), Agreement::Agrees);
        }
        let ts = run(7801, Some(3.0), None, 0);
        let rows = table2_rows(Case::Normal, &ts, &FaultSchedule::new(), &profile());
        assert!(rows[0].detected && close(rows[0].latency_s, 3.0));
        assert_eq!(rows[0].max_count_ratio, 1.0);
        assert_eq!(rows[0].agreement(), Agreement::PatternDiffers);
    }
}
