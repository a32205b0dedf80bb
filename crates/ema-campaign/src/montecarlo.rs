//! Monte Carlo campaigns (`ema montecarlo`): many dispersed runs for
//! normal operation and for each fault class, what each monitor made of
//! them, and the statistics an engineer needs of a monitor: detection
//! probability and false-alarm rate with exact confidence bounds, latency
//! percentiles, and the ROC as the threshold varies.
//!
//! - **The runs.** A campaign of `runs` per class and classes `none` (normal
//!   operation) and the fault kinds asked for has `runs * classes` runs;
//!   run `i` is of class `i % classes` and has the seed [`run_seed`]`(S, i)`.
//!   That seed fixes everything of the run: the sensor noise (the
//!   simulation's seed), the dispersed parameters ([`draw_dispersion`]),
//!   the manoeuvre ([`crate::manoeuvre`]) and the fault's size, place and
//!   time ([`draw_fault`]), each from its own ChaCha stream. A run is
//!   therefore replayed alone by `ema simulate` ([`RunRecord::command`]).
//! - **The PTMs are measured as Table 2 measures them:** a PTM's flag does
//!   not engage the fail-safe mode (the isolation and reconfiguration
//!   still act), so a run's residuals do not depend on the threshold and
//!   the ROC is exact from them ([`crate::thresholds`]).
//! - **What a run keeps** ([`RunRecord`]): per monitor its first flag,
//!   latency, peak residual and counter before the fault; per detector the
//!   thresholds that bound its detection (below); the isolation and the
//!   final mode. Not the time series.
//! - **The thresholds of a detector** are computed from the recorded
//!   residual at the run's end: `u_quiet`, the smallest `u_th` at which the
//!   detector stays quiet over the whole run, `u_quiet_pre` the same before
//!   the fault, and `u_quiet_window` up to [`DETECTION_WINDOW_S`] after it.
//!   A higher threshold never flags earlier, so at any `u_th` the run
//!   false-alarms iff `u_th < u_quiet_pre` (normal operation: `u_quiet`),
//!   flags at all iff `u_th < u_quiet`, detects (a first flag at or after
//!   the fault) iff `u_quiet_pre <= u_th < u_quiet`, and detects within the
//!   window iff `u_quiet_pre <= u_th < u_quiet_window`. The ROC and the
//!   tuning need nothing else.

use ema_io::dispersion::{Dispersion, Distribution, Manoeuvre};
use ema_monitor::{MonitorInfo, MonitorOutput, Role};
use ema_sim::record::SampleRow;
use ema_sim::{
    CommandProfile, Fault, FaultKind, FaultSchedule, Fidelity, Recorder, SimConfig, SimError,
    WindowPeaks,
};
use rand_chacha::ChaCha8Rng;
use rand_core::SeedableRng;
use rand_distr::{Distribution as _, StandardNormal};

use crate::manoeuvre::{self, MANOEUVRE_S, uniform};
use crate::stats::{clopper_pearson, clopper_pearson_upper, percentile};
use crate::thresholds::first_flag;

/// The confidence of every interval and bound, 95 %.
pub const CONFIDENCE: f64 = 0.95;

/// The window after a fault within which a detection counts as in time
/// for the tuning rule, s: the paper's 100 ms.
pub const DETECTION_WINDOW_S: f64 = 0.1;

/// The class name of normal operation.
pub const NORMAL: &str = "none";

/// The ChaCha stream of the dispersion draws.
pub const DISPERSION_STREAM: u64 = (1 << 40) + 1;
/// The ChaCha stream of the fault draws.
pub const FAULT_STREAM: u64 = (1 << 40) + 2;

/// The fault kinds a campaign draws when none are asked for: the paper's
/// (open and shorted coils, the supply, the jam).
pub const DEFAULT_FAULTS: &[&str] = &["open_coil", "short_coil", "supply", "jam"];

/// The injection times of a fault other than a jam, s: uniform over the
/// manoeuvre but its first and last 3 s.
pub const FAULT_WINDOW_S: (f64, f64) = (3.0, MANOEUVRE_S - 3.0);

/// The demanded speed at a jam's instant, at least, rad/s: 30 % of the
/// rated 1.047 rad/s. The paper's 100 ms criterion is for a jam in motion
/// (with Table 1's counter, 20 exceedances of 4 ms, the residual must pass
/// `u_th` within 20 ms of the jam, which only a moving demand does).
pub const JAM_SPEED_RAD_S: f64 = 0.3;

/// The seed of run `index` of the campaign of seed `seed`: SplitMix64 of
/// the two, so neighbouring runs and campaigns share nothing.
pub fn run_seed(seed: u64, index: u64) -> u64 {
    fn mix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    mix(mix(seed) ^ index)
}

fn rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

/// One draw of `dist` (a truncated normal by redrawing: at most 1000
/// tries, then the nearer bound).
fn draw_one(r: &mut ChaCha8Rng, dist: &Distribution) -> f64 {
    match *dist {
        Distribution::Uniform { min, max } => uniform(r, min, max),
        Distribution::Normal { mean, sd, min, max } => {
            let mut x = mean;
            for _ in 0..1000 {
                let n: f64 = StandardNormal.sample(r);
                x = mean + sd * n;
                if (min..=max).contains(&x) {
                    return x;
                }
            }
            x.clamp(min, max)
        }
    }
}

/// The dispersed deviations of the run of seed `seed`, in
/// [`Dispersion::draws`] order.
pub fn draw_dispersion(d: &Dispersion, seed: u64) -> Vec<f64> {
    let mut r = rng(seed, DISPERSION_STREAM);
    d.draws()
        .iter()
        .map(|draw| draw_one(&mut r, &d.items[draw.item].dist))
        .collect()
}

/// `cfg` with the dispersion of seed `seed` applied to its plant (the
/// CON lane keeps the gains designed for the nominal plant: the software
/// does not know its actuator's tolerances) and the run's seed as the
/// simulation's.
pub fn dispersed_config(cfg: &SimConfig, d: &Dispersion, seed: u64) -> (SimConfig, Vec<f64>) {
    let values = draw_dispersion(d, seed);
    let mut c = cfg.clone();
    c.plant = d.apply(&cfg.plant, &values);
    c.seed = seed;
    (c, values)
}

/// The command of the run of seed `seed`.
pub fn profile_of(d: &Dispersion, seed: u64) -> CommandProfile {
    match d.manoeuvre {
        Manoeuvre::Generated => manoeuvre::generate(seed),
        Manoeuvre::Trainer => ema_io::profile::trainer(),
    }
}

/// The `--profile` argument that replays [`profile_of`].
pub fn profile_arg(d: &Dispersion, seed: u64) -> String {
    match d.manoeuvre {
        Manoeuvre::Generated => format!("manoeuvre:{seed}"),
        Manoeuvre::Trainer => "trainer".into(),
    }
}

/// Rounds `x` to `1 / per_unit` (a division last, so 14.014 is the
/// double nearest 14.014 and prints so).
fn round_to(x: f64, per_unit: f64) -> f64 {
    (x * per_unit).round() / per_unit
}

/// The fault of a run of class `kind` (a [`FaultKind::KINDS`] name) and
/// seed `seed`, on `profile`: one of the matrix's faults of that kind
/// (every phase, sensor or lane equally likely), of a random size (a
/// remaining fraction uniform in 0.5-0.9, a bias 0.5 to 2 times the
/// matrix's, of either sign), at a random time: a jam at a sample where the
/// demand moves at [`JAM_SPEED_RAD_S`] or more (a jam at rest shows only at
/// the next move), any other fault uniform in [`FAULT_WINDOW_S`]. Times are rounded
/// to 1 ms and sizes to 0.001 (biases to 3 significant digits), so the
/// spec that replays the run writes them exactly.
pub fn draw_fault(kind: &str, seed: u64, profile: &CommandProfile) -> Option<Fault> {
    let mut r = rng(seed, FAULT_STREAM);
    let candidates: Vec<FaultKind> = crate::matrix::matrix_faults()
        .into_iter()
        .filter(|f| f.name() == kind)
        .collect();
    if candidates.is_empty() {
        return None;
    }
    let pick =
        ((uniform(&mut r, 0.0, 1.0) * candidates.len() as f64) as usize).min(candidates.len() - 1);
    let mut f = candidates[pick];
    let frac = round_to(uniform(&mut r, 0.5, 0.9), 1e3);
    match &mut f {
        FaultKind::Magnet { remaining }
        | FaultKind::Supply { remaining }
        | FaultKind::CoolingLoss { remaining } => *remaining = frac,
        FaultKind::SensorBias { sensor, bias } => {
            let m = crate::matrix::matrix_bias(*sensor) * uniform(&mut r, 0.5, 2.0);
            let sign = if uniform(&mut r, 0.0, 1.0) < 0.5 {
                -1.0
            } else {
                1.0
            };
            let per_unit = 10f64.powi(2 - m.log10().floor() as i32);
            *bias = sign * round_to(m, per_unit);
        }
        _ => {}
    }
    let time_s = if f == FaultKind::Jam {
        // In motion: a sample where the demand moves at JAM_SPEED_RAD_S or
        // more, all of them equally likely.
        let (t, y) = (&profile.time_s, &profile.theta_demand_rad);
        let moving: Vec<f64> = (1..t.len())
            .filter(|&k| {
                t[k] >= 1.0
                    && t[k] <= profile.duration_s() - 1.0
                    && ((y[k] - y[k - 1]) / (t[k] - t[k - 1])).abs() >= JAM_SPEED_RAD_S
            })
            .map(|k| t[k])
            .collect();
        let k = ((uniform(&mut r, 0.0, 1.0) * moving.len() as f64) as usize)
            .min(moving.len().saturating_sub(1));
        moving.get(k).copied().unwrap_or(FAULT_WINDOW_S.0)
    } else {
        uniform(&mut r, FAULT_WINDOW_S.0, FAULT_WINDOW_S.1)
    };
    Some(Fault {
        time_s: round_to(time_s, 1e3),
        kind: f,
    })
}

/// What a campaign is: everything its runs and its identity depend on.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// Runs per class.
    pub runs: u64,
    /// The campaign's seed.
    pub seed: u64,
    /// The classes: [`NORMAL`] first, then the fault kinds.
    pub classes: Vec<String>,
    /// The configuration every run disperses (its fidelity is the runs').
    pub cfg: SimConfig,
    /// The dispersion model.
    pub dispersion: Dispersion,
    /// The `--config` argument to replay a run with (`None`: none).
    pub config_arg: Option<String>,
}

impl Campaign {
    /// A campaign of `runs` per class of the fault kinds `faults` (each a
    /// [`FaultKind::KINDS`] name; normal operation is always a class) on
    /// `cfg`, its PTMs measured without fail-safe engagement.
    pub fn new(
        runs: u64,
        seed: u64,
        faults: &[String],
        cfg: &SimConfig,
        dispersion: Dispersion,
        config_arg: Option<String>,
    ) -> Result<Self, String> {
        let mut classes = vec![NORMAL.to_string()];
        for f in faults {
            if !FaultKind::KINDS.iter().any(|k| k.name == f) {
                return Err(format!(
                    "unknown fault kind `{f}`: expected one of {}",
                    FaultKind::KINDS
                        .iter()
                        .map(|k| k.name)
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
            if classes.contains(f) {
                return Err(format!("fault kind `{f}` is given twice"));
            }
            classes.push(f.clone());
        }
        let mut cfg = cfg.clone();
        cfg.fail_safe_on_detection = false;
        Ok(Self {
            runs,
            seed,
            classes,
            cfg,
            dispersion,
            config_arg,
        })
    }

    /// The number of runs.
    pub fn total(&self) -> u64 {
        self.runs * self.classes.len() as u64
    }

    /// Why `r` cannot be run `r.index` of this campaign (its seed or class
    /// is not the one the index gives), if it cannot: a record read back
    /// from a file is checked so.
    pub fn check_record(seed: u64, classes: &[String], r: &RunRecord) -> Result<(), String> {
        let want_seed = run_seed(seed, r.index);
        let want_class = &classes[(r.index % classes.len().max(1) as u64) as usize];
        if r.seed != want_seed {
            return Err(format!(
                "run {}: its seed is {}, the campaign's run {} has {want_seed}",
                r.index, r.seed, r.index
            ));
        }
        if &r.class != want_class {
            return Err(format!(
                "run {}: its class is `{}`, the campaign's run {} is `{want_class}`",
                r.index, r.class, r.index
            ));
        }
        Ok(())
    }

    /// The class of run `index`.
    pub fn class_of(&self, index: u64) -> &str {
        &self.classes[(index % self.classes.len() as u64) as usize]
    }

    /// The lane's monitors.
    pub fn monitors(&self) -> Vec<MonitorInfo<f64>> {
        self.cfg.monitor.info()
    }

    /// What the statistics need of each monitor.
    pub fn monitor_meta(&self) -> Vec<MonitorMeta> {
        self.monitors()
            .iter()
            .map(|m| MonitorMeta {
                name: m.name.to_string(),
                detector: m.role == Role::Detector,
                u_th: m.u_th,
                lat: m.lat,
            })
            .collect()
    }

    /// The fidelity of the runs.
    pub fn fidelity(&self) -> Fidelity {
        self.cfg.fidelity
    }

    /// The names of the dispersed values, as the records' columns.
    pub fn draw_names(&self) -> Vec<String> {
        self.dispersion.draw_names()
    }

    /// Everything run `index` needs: its seed, configuration, dispersed
    /// values, command and fault.
    pub fn setup(&self, index: u64) -> RunSetup {
        let seed = run_seed(self.seed, index);
        let (cfg, dispersed) = dispersed_config(&self.cfg, &self.dispersion, seed);
        let profile = profile_of(&self.dispersion, seed);
        let class = self.class_of(index).to_string();
        let fault = if class == NORMAL {
            None
        } else {
            draw_fault(&class, seed, &profile)
        };
        RunSetup {
            index,
            seed,
            class,
            cfg,
            dispersed,
            profile,
            fault,
        }
    }

    /// Runs run `index` and keeps its record (and, when it misses its
    /// expectation and `keep_series` says so, its whole time series).
    pub fn execute(
        &self,
        index: u64,
        keep_series: bool,
    ) -> Result<(RunRecord, Option<ema_sim::Timeseries>), SimError> {
        let s = self.setup(index);
        let schedule: FaultSchedule = s.fault.iter().copied().collect();
        let t_f = s.fault.map(|f| f.time_s);
        let boundaries: Vec<f64> = t_f
            .iter()
            .flat_map(|&t| [t, t + DETECTION_WINDOW_S])
            .collect();
        let duration = s.profile.duration_s();
        let recorder = (WindowPeaks::new(boundaries), Residuals::default());
        let r = ema_sim::simulate_with(
            &s.cfg,
            &s.profile,
            &schedule,
            duration,
            recorder,
            &mut |_| {},
        )?;
        let (peaks, residuals) = r.record;
        let infos = self.monitors();
        let mut monitors = Vec::with_capacity(infos.len());
        let mut det = 0;
        for (k, info) in infos.iter().enumerate() {
            let flag_s = r.first_flags.get(k).and_then(|f| f.time_s);
            let latency_s = match (flag_s, t_f) {
                (Some(f), Some(t)) if f >= t - 1e-9 => Some(f - t),
                _ => None,
            };
            let w0 = peaks.monitors.get(k).and_then(|m| m.windows.first());
            let (peak_u_pre, peak_count_pre) = w0.map_or((0.0, 0), |w| (w.peak_u, w.peak_count));
            let thresholds = if info.role == Role::Detector {
                let u = &residuals.u[det];
                det += 1;
                Some(Thresholds::of(u, &residuals.time_s, t_f, info.lat))
            } else {
                None
            };
            monitors.push(MonitorRecord {
                flag_s,
                latency_s,
                peak_u_pre,
                peak_count_pre,
                thresholds,
            });
        }
        let isolation_latency_s = r
            .mode_changes
            .iter()
            .find(|c| !c.isolation.is_none())
            .map(|c| c.time_s - t_f.unwrap_or(0.0));
        let (final_mode, isolated_as) = r
            .mode_changes
            .last()
            .map_or(("normal".to_string(), String::new()), |c| {
                (c.mode.name().to_string(), c.isolation_spec())
            });
        let any_before = monitors
            .iter()
            .any(|m| m.flag_s.is_some_and(|f| t_f.is_none_or(|t| f < t - 1e-9)));
        // A fault is met when seen: a monitor's flag or an isolation (a
        // hung MON lane is isolated by the CON lane's watchdog, no MON
        // monitor flagging) at or after it.
        let isolated_after = r
            .mode_changes
            .iter()
            .any(|c| !c.isolation.is_none() && t_f.is_some_and(|t| c.time_s >= t - 1e-9));
        let met = match t_f {
            None => !any_before && isolated_as.is_empty(),
            Some(_) => {
                !any_before && (monitors.iter().any(|m| m.latency_s.is_some()) || isolated_after)
            }
        };
        let record = RunRecord {
            index,
            seed: s.seed,
            class: s.class.clone(),
            fault: s.fault.map_or(String::new(), |f| f.kind.to_string()),
            fault_time_s: t_f,
            dispersed: s.dispersed.clone(),
            monitors,
            isolated_as,
            isolation_latency_s,
            final_mode,
            met,
            command: self.command(&s),
        };
        let series = if !met && keep_series {
            Some(ema_sim::simulate(&s.cfg, &s.profile, &schedule, duration, &mut |_| {})?.record)
        } else {
            None
        };
        Ok((record, series))
    }

    /// The `ema simulate` command line that replays the run.
    fn command(&self, s: &RunSetup) -> String {
        let mut c = format!(
            "ema simulate --seed {} --dispersed --no-fail-safe --fidelity {} --profile {}",
            s.seed,
            self.cfg.fidelity.as_str(),
            profile_arg(&self.dispersion, s.seed)
        );
        if let Some(f) = &s.fault {
            c.push_str(&format!(" --fault {}@{}", f.kind, f.time_s));
        }
        if let Some(cfg) = &self.config_arg {
            c.push_str(&format!(" --config {}", shell_quote(cfg)));
        }
        c.push_str(&format!(" --out run-{}", s.index));
        c
    }
}

/// What a campaign's statistics need of a monitor (kept in its
/// `campaign.json`, so shards merge without their configuration).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MonitorMeta {
    /// Its name (`olm`).
    pub name: String,
    /// Whether it is a detector (a PTM).
    pub detector: bool,
    /// Its threshold on `u`, as configured.
    pub u_th: f64,
    /// Its counter threshold.
    pub lat: u16,
}

/// `arg` as a POSIX shell reads it back as one word: as it is when it is
/// made of safe characters only, else in single quotes (a quote inside as
/// `'\''`).
pub fn shell_quote(arg: &str) -> String {
    let safe = !arg.is_empty()
        && arg
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_./:@=,+-%".contains(c));
    if safe {
        arg.to_string()
    } else {
        format!("'{}'", arg.replace('\'', "'\\''"))
    }
}

/// Everything one run of a campaign needs.
#[derive(Debug, Clone)]
pub struct RunSetup {
    /// The run's index in the campaign.
    pub index: u64,
    /// Its seed.
    pub seed: u64,
    /// Its class.
    pub class: String,
    /// Its configuration, dispersed.
    pub cfg: SimConfig,
    /// The dispersed deviations.
    pub dispersed: Vec<f64>,
    /// Its command.
    pub profile: CommandProfile,
    /// Its fault.
    pub fault: Option<Fault>,
}

/// The smallest threshold at which the fault detection logic of counter
/// threshold `lat` stays quiet on `u`: 0 when any is (no exceedance can
/// flag), infinite when none below 1 is (the non-finite samples alone
/// flag, or the residual stays at a stroke).
pub fn quiet_threshold(u: &[f64], lat: u16) -> f64 {
    match crate::thresholds::smallest_quiet_threshold(u, lat) {
        Some(t) => t,
        None => {
            if first_flag(u, f64::MIN_POSITIVE, lat).is_none() {
                0.0
            } else {
                f64::INFINITY
            }
        }
    }
}

/// Keeps the detectors' residuals and the sample times: what the
/// thresholds of a run are computed from, 16 bytes a sample a detector.
#[derive(Debug, Clone, Default)]
pub struct Residuals {
    detectors: Vec<usize>,
    /// The sample times, s.
    pub time_s: Vec<f64>,
    /// Each detector's residual series, in the lane's order.
    pub u: Vec<Vec<f64>>,
}

impl Recorder for Residuals {
    type Output = Residuals;

    fn start(&mut self, monitors: &[MonitorInfo<f64>], rows: usize) {
        self.detectors = monitors
            .iter()
            .enumerate()
            .filter(|(_, m)| m.role == Role::Detector)
            .map(|(k, _)| k)
            .collect();
        self.time_s = Vec::with_capacity(rows);
        self.u = self
            .detectors
            .iter()
            .map(|_| Vec::with_capacity(rows))
            .collect();
    }

    #[inline]
    fn record(&mut self, row: &SampleRow, monitors: &[MonitorOutput<f64>]) {
        self.time_s.push(row.time_s);
        for (series, &k) in self.u.iter_mut().zip(&self.detectors) {
            series.push(monitors[k].u);
        }
    }

    fn finish(self) -> Residuals {
        self
    }
}

/// A detector's thresholds on one run (see the module's documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    /// The smallest quiet `u_th` before the fault (normal operation: over
    /// the run).
    pub quiet_pre: f64,
    /// The smallest quiet `u_th` over the run.
    pub quiet: f64,
    /// The smallest quiet `u_th` up to [`DETECTION_WINDOW_S`] after the
    /// fault, that instant included (normal operation: over the run).
    pub quiet_window: f64,
}

impl Thresholds {
    /// The thresholds of the residual series `u` sampled at `time_s`, of
    /// counter threshold `lat`, with a fault at `fault_s` (none: normal
    /// operation, every threshold over the whole run). Before the fault is
    /// every sample earlier than it; the window holds the sample at
    /// exactly [`DETECTION_WINDOW_S`] after it ("within").
    pub fn of(u: &[f64], time_s: &[f64], fault_s: Option<f64>, lat: u16) -> Self {
        let whole = quiet_threshold(u, lat);
        let Some(t) = fault_s else {
            return Self {
                quiet_pre: whole,
                quiet: whole,
                quiet_window: whole,
            };
        };
        let before = |t: f64| time_s.partition_point(|&x| x < t - 1e-9).min(u.len());
        Self {
            quiet_pre: quiet_threshold(&u[..before(t)], lat),
            quiet: whole,
            quiet_window: quiet_threshold(&u[..before(t + DETECTION_WINDOW_S + 2e-9)], lat),
        }
    }

    /// Whether the run false-alarms at `u_th` (a flag before the fault).
    pub fn false_alarm(&self, u_th: f64) -> bool {
        u_th < self.quiet_pre
    }
    /// Whether the run detects its fault at `u_th` (a first flag at or
    /// after it).
    pub fn detects(&self, u_th: f64) -> bool {
        self.quiet_pre <= u_th && u_th < self.quiet
    }
    /// Whether the run flags at all at `u_th` (before or after the fault).
    pub fn flags(&self, u_th: f64) -> bool {
        u_th < self.quiet
    }
    /// Whether it detects within [`DETECTION_WINDOW_S`].
    pub fn detects_in_window(&self, u_th: f64) -> bool {
        self.quiet_pre <= u_th && u_th < self.quiet_window
    }
}

/// What one monitor did on one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonitorRecord {
    /// Its first flag, s.
    pub flag_s: Option<f64>,
    /// Its first flag at or after the fault, s from the fault.
    pub latency_s: Option<f64>,
    /// Its largest finite residual before the fault (normal operation:
    /// over the run).
    pub peak_u_pre: f64,
    /// Its largest counter before the fault.
    pub peak_count_pre: u16,
    /// A detector's thresholds (`None` for an isolator).
    pub thresholds: Option<Thresholds>,
}

/// What one run of a campaign keeps: a row of `runs.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    /// The run's index in the campaign.
    pub index: u64,
    /// Its seed.
    pub seed: u64,
    /// Its class: [`NORMAL`] or a fault kind.
    pub class: String,
    /// Its fault without its time (empty: none).
    pub fault: String,
    /// The fault's time, s.
    pub fault_time_s: Option<f64>,
    /// The dispersed deviations.
    pub dispersed: Vec<f64>,
    /// Each monitor's record, in the lane's order.
    pub monitors: Vec<MonitorRecord>,
    /// What was isolated at the end (empty: nothing).
    pub isolated_as: String,
    /// The first isolation, s from the fault (from the start without one).
    pub isolation_latency_s: Option<f64>,
    /// The final mode.
    pub final_mode: String,
    /// Whether the run met its expectation: normal operation, no flag and
    /// nothing isolated; a fault, no flag before it and one at or after it.
    pub met: bool,
    /// The command line that replays it.
    pub command: String,
}

/// One row of `summary.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    /// The class.
    pub class: String,
    /// The monitor (`any`: the first flag of any).
    pub monitor: String,
    /// Runs of the class.
    pub runs: u64,
    /// Runs it flagged: normal operation, at any time (false alarms); a
    /// fault, at or after it (detections).
    pub flagged: u64,
    /// `flagged / runs`: the false-alarm or the detection probability.
    pub probability: f64,
    /// The 95 % two-sided Clopper-Pearson interval.
    pub ci95: (f64, f64),
    /// Normal operation: the 95 % one-sided upper bound of the
    /// false-alarm probability.
    pub upper95: Option<f64>,
    /// The latency percentiles 50, 90, 99 and the largest, s.
    pub latency_s: [Option<f64>; 4],
}

/// The summary of `records` (any order) for the monitors `names`.
pub fn summary(records: &[RunRecord], classes: &[String], names: &[&str]) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for class in classes {
        let of: Vec<&RunRecord> = records.iter().filter(|r| &r.class == class).collect();
        let n = of.len() as u64;
        let normal = class == NORMAL;
        for m in 0..=names.len() {
            let name = names.get(m).copied().unwrap_or("any");
            let flag = |r: &RunRecord| -> Option<Option<f64>> {
                // Some(latency) for a flag that counts; None otherwise.
                let recs: Vec<&MonitorRecord> = match names.get(m) {
                    Some(_) => vec![&r.monitors[m]],
                    None => r.monitors.iter().collect(),
                };
                if normal {
                    recs.iter().any(|x| x.flag_s.is_some()).then_some(None)
                } else {
                    recs.iter()
                        .filter_map(|x| x.latency_s)
                        .reduce(f64::min)
                        .map(Some)
                }
            };
            let hits: Vec<Option<f64>> = of.iter().filter_map(|r| flag(r)).collect();
            let x = hits.len() as u64;
            let lat: Vec<f64> = hits.iter().flatten().copied().collect();
            rows.push(SummaryRow {
                class: class.clone(),
                monitor: name.to_string(),
                runs: n,
                flagged: x,
                probability: if n == 0 { 0.0 } else { x as f64 / n as f64 },
                ci95: clopper_pearson(x, n, CONFIDENCE),
                upper95: normal.then(|| clopper_pearson_upper(x, n, CONFIDENCE)),
                latency_s: [
                    percentile(&lat, 50.0),
                    percentile(&lat, 90.0),
                    percentile(&lat, 99.0),
                    percentile(&lat, 100.0),
                ],
            });
        }
    }
    rows
}

/// `summary.csv`.
pub fn summary_csv(rows: &[SummaryRow]) -> String {
    let mut s = String::from(
        "class,monitor,runs,flagged,probability,ci95_low,ci95_high,upper95,\
         latency_p50_s,latency_p90_s,latency_p99_s,latency_max_s\n",
    );
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{}",
            r.class,
            r.monitor,
            r.runs,
            r.flagged,
            num(Some(r.probability)),
            num(Some(r.ci95.0)),
            num(Some(r.ci95.1)),
            num(r.upper95)
        ));
        for l in r.latency_s {
            s.push(',');
            s.push_str(&num(l));
        }
        s.push('\n');
    }
    s
}

/// A number as the campaign's files write it: the shortest text that reads
/// back as the same `f64` (`inf` for infinity), empty for none.
pub fn num(x: Option<f64>) -> String {
    match x {
        None => String::new(),
        Some(x) if x == f64::INFINITY => "inf".into(),
        Some(x) => format!("{x}"),
    }
}

/// One point of a ROC curve: a fault run counts as detected when the
/// detector flags at all (at a threshold low enough to flag before the
/// fault, that flag is a false alarm too, which the normal runs measure),
/// so both probabilities fall as the threshold rises. `summary.csv`'s
/// detection is stricter: a first flag at or after the fault.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RocPoint {
    /// The threshold.
    pub u_th: f64,
    /// The false-alarm probability of a normal run at it.
    pub p_false_alarm: f64,
    /// The probability that a fault run flags at it.
    pub p_detect: f64,
}

/// One ROC curve: a detector on a class of faults (`all`: every fault run).
#[derive(Debug, Clone, PartialEq)]
pub struct RocCurve {
    /// The detector.
    pub monitor: String,
    /// The fault class.
    pub class: String,
    /// Its threshold as configured.
    pub u_th: f64,
    /// Its points, by increasing threshold.
    pub points: Vec<RocPoint>,
}

/// The most points of a ROC curve.
pub const ROC_POINTS: usize = 200;

/// The ROC curves of every detector of `infos` on every fault class (and
/// on all of them), from the records' thresholds.
pub fn roc(records: &[RunRecord], classes: &[String], infos: &[MonitorMeta]) -> Vec<RocCurve> {
    let mut curves = Vec::new();
    let normal: Vec<&RunRecord> = records.iter().filter(|r| r.class == NORMAL).collect();
    let mut groups: Vec<(String, Vec<&RunRecord>)> = classes
        .iter()
        .filter(|c| *c != NORMAL)
        .map(|c| {
            (
                c.clone(),
                records.iter().filter(|r| &r.class == c).collect(),
            )
        })
        .collect();
    if groups.len() > 1 {
        groups.push((
            "all".into(),
            records.iter().filter(|r| r.class != NORMAL).collect(),
        ));
    }
    for (m, info) in infos.iter().enumerate() {
        if !info.detector {
            continue;
        }
        let th = |r: &RunRecord| r.monitors[m].thresholds;
        for (class, faulty) in &groups {
            let mut grid: Vec<f64> = normal
                .iter()
                .chain(faulty.iter())
                .filter_map(|r| th(r))
                .flat_map(|t| [t.quiet_pre, t.quiet])
                .filter(|x| x.is_finite() && *x > 0.0)
                .collect();
            grid.sort_by(f64::total_cmp);
            grid.dedup();
            if grid.len() > ROC_POINTS {
                let n = grid.len();
                grid = (0..ROC_POINTS)
                    .map(|k| grid[k * (n - 1) / (ROC_POINTS - 1)])
                    .collect();
            }
            grid.push(info.u_th);
            grid.sort_by(f64::total_cmp);
            grid.dedup();
            let rate = |set: &[&RunRecord], f: &dyn Fn(Thresholds) -> bool| -> f64 {
                if set.is_empty() {
                    return 0.0;
                }
                set.iter().filter(|r| th(r).is_some_and(f)).count() as f64 / set.len() as f64
            };
            let points = grid
                .iter()
                .map(|&u| RocPoint {
                    u_th: u,
                    p_false_alarm: rate(&normal, &|t| t.false_alarm(u)),
                    p_detect: rate(faulty, &|t| t.flags(u)),
                })
                .collect();
            curves.push(RocCurve {
                monitor: info.name.clone(),
                class: class.clone(),
                u_th: info.u_th,
                points,
            });
        }
    }
    curves
}

/// `roc.csv`.
pub fn roc_csv(curves: &[RocCurve]) -> String {
    let mut s = String::from("monitor,class,u_th,p_false_alarm,p_detect\n");
    for c in curves {
        for p in &c.points {
            s.push_str(&format!(
                "{},{},{},{},{}\n",
                c.monitor,
                c.class,
                num(Some(p.u_th)),
                num(Some(p.p_false_alarm)),
                num(Some(p.p_detect))
            ));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_are_distinct_and_fixed() {
        let a: Vec<u64> = (0..1000).map(|i| run_seed(7, i)).collect();
        let mut b = a.clone();
        b.sort_unstable();
        b.dedup();
        assert_eq!(b.len(), 1000);
        assert_eq!(run_seed(7, 3), a[3]);
        assert_ne!(run_seed(8, 3), a[3]);
    }

    #[test]
    fn dispersion_draws_stay_in_bounds_and_repeat() {
        let d = Dispersion::builtin();
        for seed in 0..200 {
            let v = draw_dispersion(&d, seed);
            assert_eq!(v, draw_dispersion(&d, seed));
            for (draw, x) in d.draws().iter().zip(&v) {
                let (lo, hi) = d.items[draw.item].dist.bounds();
                assert!((lo..=hi).contains(x), "{x} outside [{lo}, {hi}]");
            }
        }
        // A normal of sd 1 over +-3: the draws' spread is about 1.
        let n = Distribution::Normal {
            mean: 0.0,
            sd: 1.0,
            min: -3.0,
            max: 3.0,
        };
        let mut r = rng(1, 0);
        let xs: Vec<f64> = (0..20_000).map(|_| draw_one(&mut r, &n)).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!(
            mean.abs() < 0.03 && (var.sqrt() - 0.986).abs() < 0.03,
            "{mean} {var}"
        );
    }

    #[test]
    fn faults_are_drawn_within_their_ranges_and_replay_exactly() {
        let p = manoeuvre::generate(3);
        for seed in 0..100 {
            for kind in ["open_coil", "supply", "sensor_bias", "jam", "lane_hang"] {
                let f = draw_fault(kind, seed, &p).unwrap();
                assert_eq!(f.kind.name(), kind);
                let spec = format!("{}@{}", f.kind, f.time_s);
                let back: Fault = spec.parse().unwrap();
                assert_eq!(back, f, "{spec}");
                if kind == "jam" {
                    let k = p.time_s.partition_point(|&t| t < f.time_s - 1e-9);
                    let v = (p.theta_demand_rad[k] - p.theta_demand_rad[k - 1])
                        / (p.time_s[k] - p.time_s[k - 1]);
                    assert!(
                        v.abs() >= JAM_SPEED_RAD_S,
                        "jam at {} at {v} rad/s",
                        f.time_s
                    );
                } else {
                    assert!((FAULT_WINDOW_S.0..=FAULT_WINDOW_S.1).contains(&f.time_s));
                }
            }
        }
        assert!(draw_fault("no_such", 0, &p).is_none());
    }

    #[test]
    fn shell_words_read_back() {
        assert_eq!(shell_quote("examples/a.toml"), "examples/a.toml");
        assert_eq!(shell_quote("my cfg.toml"), "'my cfg.toml'");
        assert_eq!(shell_quote("a'b;$(x)"), "'a'\\''b;$(x)'");
        assert_eq!(shell_quote(""), "''");
    }

    #[test]
    fn thresholds_decide_alarms_and_detections() {
        let t = Thresholds {
            quiet_pre: 0.002,
            quiet: 0.01,
            quiet_window: 0.005,
        };
        assert!(t.false_alarm(0.001) && !t.detects(0.001));
        assert!(!t.false_alarm(0.002) && t.detects(0.002) && t.detects_in_window(0.002));
        assert!(t.detects(0.007) && !t.detects_in_window(0.007));
        assert!(!t.detects(0.01));
        assert_eq!(quiet_threshold(&[0.0; 50], 10), 0.0);
        assert_eq!(quiet_threshold(&[f64::NAN; 50], 10), f64::INFINITY);
        assert_eq!(quiet_threshold(&[0.003; 50], 10), 0.003);
    }
}
