//! Threshold tuning (`ema tune`): the paper's rule for `u_th`, "the
//! smallest threshold without a false alarm that detects every jam within
//! 100 ms", applied over many dispersed runs and manoeuvres instead of one.
//!
//! A tuning campaign is a Monte Carlo campaign ([`crate::montecarlo`]) of
//! `runs` normal runs and `runs` jams, each jam injected in motion (where
//! the run's own manoeuvre demands at least
//! [`crate::montecarlo::JAM_SPEED_RAD_S`]). Each run
//! keeps the tuned detector's residual series; the rule is then exact:
//!
//! - no false alarm at `u_th` iff `u_th >= u_quiet` of every normal run and
//!   `u_th >= u_quiet_pre` of every jam run;
//! - every jam within 100 ms iff `u_th < u_quiet_window` of every jam run;
//!
//! so the answer is `u_min = max(u_quiet, u_quiet_pre)`, if it is below
//! `u_max = min(u_quiet_window)`, and none otherwise. `[u_min, u_max)` is
//! the whole range that meets the rule: its width is the margin the
//! threshold has. The sweep ([`TuneRow`]) replays the detector's counter
//! at each threshold of a grid on the recorded residuals, for the false
//! alarms and the worst jam latency against `u_th`.

use ema_sim::{FaultSchedule, SimError};

use crate::montecarlo::{Campaign, NORMAL, Residuals, Thresholds};
use crate::thresholds::first_flag;

/// One run of a tuning campaign: the tuned detector's residual series.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneRun {
    /// The run's index.
    pub index: u64,
    /// Its class: normal operation or `jam`.
    pub class: String,
    /// The jam's time, s.
    pub fault_time_s: Option<f64>,
    /// The sample times, s.
    pub time_s: Vec<f64>,
    /// The detector's residual.
    pub u: Vec<f64>,
    /// Its thresholds.
    pub thresholds: Thresholds,
}

/// Runs run `index` of the tuning campaign `c` and keeps the residual of
/// the detector at position `detector` among the lane's detectors.
pub fn tune_run(c: &Campaign, index: u64, detector: usize, lat: u16) -> Result<TuneRun, SimError> {
    let s = c.setup(index);
    let schedule: FaultSchedule = s.fault.iter().copied().collect();
    let duration = s.profile.duration_s();
    let r = ema_sim::simulate_with(
        &s.cfg,
        &s.profile,
        &schedule,
        duration,
        Residuals::default(),
        &mut |_| {},
    )?;
    let mut res = r.record;
    let u = std::mem::take(&mut res.u[detector]);
    let t_f = s.fault.map(|f| f.time_s);
    let thresholds = Thresholds::of(&u, &res.time_s, t_f, lat);
    Ok(TuneRun {
        index,
        class: s.class,
        fault_time_s: t_f,
        time_s: res.time_s,
        u,
        thresholds,
    })
}

/// One threshold of the sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TuneRow {
    /// The threshold.
    pub u_th: f64,
    /// Runs with a flag before any fault (normal runs, and jam runs before
    /// the jam).
    pub false_alarms: u64,
    /// Jams detected later than 100 ms after the jam, or never.
    pub jams_late: u64,
    /// Jams never detected.
    pub jams_missed: u64,
    /// The longest jam latency among the jams detected, s.
    pub worst_jam_latency_s: Option<f64>,
}

/// What the tuning found.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneResult {
    /// The tuned detector.
    pub monitor: String,
    /// Its counter threshold.
    pub lat: u16,
    /// Its threshold as configured (Table 1's by default).
    pub configured_u_th: f64,
    /// Normal runs and jam runs.
    pub runs: (u64, u64),
    /// The smallest threshold that meets the rule, if one does.
    pub chosen: Option<f64>,
    /// The smallest threshold with no false alarm on any run.
    pub u_min: f64,
    /// The smallest threshold at which some jam is no longer detected
    /// within 100 ms (the rule holds on `[u_min, u_max)`).
    pub u_max: f64,
    /// The run that sets `u_min`: below it, this run flags before any
    /// fault (the margin against false alarms is nil there by design).
    pub u_min_run: Option<u64>,
    /// The jam run that sets `u_max`: from it on, this jam is caught
    /// later than 100 ms.
    pub u_max_run: Option<u64>,
    /// The sweep, by increasing threshold (the chosen and the configured
    /// values among its points).
    pub rows: Vec<TuneRow>,
}

/// The sweep's grid: 150 thresholds spaced evenly in log between a
/// quarter and four times `centre`, with `extra` added.
pub fn grid(centre: f64, extra: &[f64]) -> Vec<f64> {
    let n = 150;
    let mut g: Vec<f64> = (0..n)
        .map(|k| centre * 16f64.powf(k as f64 / (n - 1) as f64) / 4.0)
        .collect();
    g.extend(extra.iter().copied().filter(|x| x.is_finite() && *x > 0.0));
    g.sort_by(f64::total_cmp);
    g.dedup();
    g
}

/// The sweep row of threshold `u_th` over `runs` (counter threshold `lat`).
pub fn row(runs: &[TuneRun], u_th: f64, lat: u16) -> TuneRow {
    let mut r = TuneRow {
        u_th,
        false_alarms: 0,
        jams_late: 0,
        jams_missed: 0,
        worst_jam_latency_s: None,
    };
    for run in runs {
        let flag = first_flag(&run.u, u_th, lat).map(|k| run.time_s[k]);
        match run.fault_time_s {
            None => {
                if flag.is_some() {
                    r.false_alarms += 1;
                }
            }
            Some(t) => match flag {
                Some(f) if f < t - 1e-9 => {
                    r.false_alarms += 1;
                    r.jams_late += 1;
                    r.jams_missed += 1;
                }
                Some(f) => {
                    let lat_s = f - t;
                    if lat_s > crate::montecarlo::DETECTION_WINDOW_S + 1e-9 {
                        r.jams_late += 1;
                    }
                    r.worst_jam_latency_s =
                        Some(r.worst_jam_latency_s.map_or(lat_s, |w: f64| w.max(lat_s)));
                }
                None => {
                    r.jams_late += 1;
                    r.jams_missed += 1;
                }
            },
        }
    }
    r
}

/// The rule applied to `runs` of the detector `monitor` (counter
/// threshold `lat`, configured threshold `configured`).
pub fn analyse(runs: &[TuneRun], monitor: &str, lat: u16, configured: f64) -> TuneResult {
    let normal = runs.iter().filter(|r| r.class == NORMAL).count() as u64;
    let jams = runs.len() as u64 - normal;
    // Each bound and the run that sets it (the first of equals).
    let lower = |r: &TuneRun| {
        if r.fault_time_s.is_some() {
            r.thresholds.quiet_pre
        } else {
            r.thresholds.quiet
        }
    };
    let min_run = runs
        .iter()
        .filter(|r| lower(r) > 0.0)
        .reduce(|a, b| if lower(b) > lower(a) { b } else { a });
    let u_min = min_run.map_or(0.0, lower);
    let max_run = runs
        .iter()
        .filter(|r| r.fault_time_s.is_some())
        .reduce(|a, b| {
            if b.thresholds.quiet_window < a.thresholds.quiet_window {
                b
            } else {
                a
            }
        });
    let u_max = max_run.map_or(f64::INFINITY, |r| r.thresholds.quiet_window);
    let chosen = (u_min < u_max && u_min.is_finite()).then_some(u_min);
    let g = grid(
        configured,
        &[configured, chosen.unwrap_or(0.0), u_min, u_max],
    );
    let rows = g.iter().map(|&u| row(runs, u, lat)).collect();
    TuneResult {
        monitor: monitor.to_string(),
        lat,
        configured_u_th: configured,
        runs: (normal, jams),
        chosen,
        u_min,
        u_max,
        u_min_run: min_run.map(|r| r.index),
        u_max_run: max_run.map(|r| r.index),
        rows,
    }
}

/// `tune.csv`.
pub fn tune_csv(t: &TuneResult) -> String {
    use crate::montecarlo::num;
    let mut s = String::from("u_th,false_alarms,jams_late,jams_missed,worst_jam_latency_s\n");
    for r in &t.rows {
        s.push_str(&format!(
            "{},{},{},{},{}\n",
            num(Some(r.u_th)),
            r.false_alarms,
            r.jams_late,
            r.jams_missed,
            num(r.worst_jam_latency_s)
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(class: &str, fault: Option<f64>, u: Vec<f64>, lat: u16) -> TuneRun {
        let time_s: Vec<f64> = (0..u.len()).map(|k| k as f64 * 0.004).collect();
        let thresholds = Thresholds::of(&u, &time_s, fault, lat);
        TuneRun {
            index: 0,
            class: class.into(),
            fault_time_s: fault,
            time_s,
            u,
            thresholds,
        }
    }

    #[test]
    fn the_rule_is_exact_on_its_runs() {
        let lat = 5;
        // Normal: noise up to 0.002 held for 10 samples (it would flag
        // below 0.002).
        let mut n = vec![0.001; 200];
        n[50..60].fill(0.002);
        // A jam at sample 100 (0.4 s): the residual ramps up fast.
        let jam: Vec<f64> = (0..200)
            .map(|k| {
                if k < 100 {
                    0.0005
                } else {
                    0.001 * (k - 99) as f64
                }
            })
            .collect();
        let runs = vec![run(NORMAL, None, n, lat), run("jam", Some(0.4), jam, lat)];
        let t = analyse(&runs, "olm", lat, 0.004);
        let chosen = t.chosen.unwrap();
        assert_eq!(chosen, 0.002);
        // Both runs have index 0 here: the normal run sets the floor, the
        // jam the ceiling.
        assert_eq!((t.u_min_run, t.u_max_run), (Some(0), Some(0)));
        // At the chosen value: no false alarm, the jam within 100 ms.
        let r = row(&runs, chosen, lat);
        assert_eq!((r.false_alarms, r.jams_late), (0, 0));
        assert!(r.worst_jam_latency_s.unwrap() <= 0.1 + 1e-9);
        // Just below it, a false alarm.
        assert_eq!(row(&runs, chosen * 0.999, lat).false_alarms, 1);
        // At u_max the jam is late; just below it, in time.
        assert_eq!(row(&runs, t.u_max, lat).jams_late, 1);
        assert_eq!(row(&runs, t.u_max * 0.999, lat).jams_late, 0);
        // A jam too slow for 100 ms at any quiet threshold: no answer.
        let slow: Vec<f64> = (0..200)
            .map(|k| {
                if k < 100 {
                    0.0005
                } else {
                    0.00002 * (k - 99) as f64
                }
            })
            .collect();
        let mut n = vec![0.001; 200];
        n[50..60].fill(0.002);
        let runs = vec![run(NORMAL, None, n, lat), run("jam", Some(0.4), slow, lat)];
        assert_eq!(analyse(&runs, "olm", lat, 0.004).chosen, None);
    }
}
