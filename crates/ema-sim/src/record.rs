//! What a run keeps: the recorder the caller hands to the loop.
//!
//! Once per MON-lane sample the loop gives its [`Recorder`] one
//! [`SampleRow`] (the plant's true state and every sensor reading, the
//! columns of the `sample_columns!` list, defined once below) and the lane's
//! [`MonitorOutput`]s. The recorder decides what to keep:
//!
//! - [`FullSeries`]: every row, as a [`Timeseries`] (what `ema simulate`
//!   and `ema reproduce` write);
//! - [`WindowPeaks`]: per monitor and per time window, the first flag and
//!   the peaks of the residual and the counter (what a campaign of
//!   thousands of runs needs, in a few bytes per run);
//! - `()`: nothing (the first flags are in every [`crate::SimResult`]);
//! - a pair of recorders: both.
//!
//! The recorder is a type parameter of the loop, so its calls are static
//! and inlined: no dynamic dispatch in the loop.

use ema_monitor::{MAX_SIGNALS, MonitorInfo, MonitorOutput};
use serde::Serialize;

/// Generates [`SampleRow`] and [`SampleSeries`] from one list of columns:
/// `head` comes before the monitors' columns in a file, `tail` after them.
macro_rules! sample_columns {
    (
        head { $( $(#[$hm:meta])* $h:ident, )* }
        tail { $( $(#[$tm:meta])* $t:ident, )* }
    ) => {
        /// One MON-lane sample's plant state and sensor readings: every
        /// recorded column but the monitors'. The column names are the
        /// field names, which are also the file column names.
        #[derive(Debug, Clone, Copy, Default, PartialEq)]
        pub struct SampleRow {
            $( $(#[$hm])* pub $h: f64, )*
            $( $(#[$tm])* pub $t: f64, )*
        }

        impl SampleRow {
            /// The column named `name`.
            pub fn get(&self, name: &str) -> Option<f64> {
                match name {
                    $( stringify!($h) => Some(self.$h), )*
                    $( stringify!($t) => Some(self.$t), )*
                    _ => None,
                }
            }
        }

        /// The [`SampleRow`]s of a run, one vector per column.
        #[derive(Debug, Clone, Default, PartialEq)]
        pub struct SampleSeries {
            $( $(#[$hm])* pub $h: Vec<f64>, )*
            $( $(#[$tm])* pub $t: Vec<f64>, )*
        }

        impl SampleSeries {
            /// The columns before the monitors' in a file, in order.
            pub const HEAD: &'static [&'static str] = &[$( stringify!($h), )*];
            /// The columns after the monitors' in a file, in order.
            pub const TAIL: &'static [&'static str] = &[$( stringify!($t), )*];

            /// Empty, with room for `n` rows.
            pub fn with_capacity(n: usize) -> Self {
                Self {
                    $( $h: Vec::with_capacity(n), )*
                    $( $t: Vec::with_capacity(n), )*
                }
            }

            /// `n` rows of zeros (for tests and synthetic series).
            pub fn zeros(n: usize) -> Self {
                Self {
                    $( $h: vec![0.0; n], )*
                    $( $t: vec![0.0; n], )*
                }
            }

            /// Appends one row.
            #[inline]
            pub fn push(&mut self, r: &SampleRow) {
                $( self.$h.push(r.$h); )*
                $( self.$t.push(r.$t); )*
            }

            /// The columns before the monitors', by name, in file order.
            pub fn head(&self) -> Vec<(&'static str, &[f64])> {
                vec![$( (stringify!($h), self.$h.as_slice()), )*]
            }

            /// The columns after the monitors', by name, in file order.
            pub fn tail(&self) -> Vec<(&'static str, &[f64])> {
                vec![$( (stringify!($t), self.$t.as_slice()), )*]
            }

            /// The column named `name`, to change it (synthetic series).
            pub fn column_mut(&mut self, name: &str) -> Option<&mut Vec<f64>> {
                match name {
                    $( stringify!($h) => Some(&mut self.$h), )*
                    $( stringify!($t) => Some(&mut self.$t), )*
                    _ => None,
                }
            }

            /// The column named `name`.
            pub fn column(&self, name: &str) -> Option<&[f64]> {
                match name {
                    $( stringify!($h) => Some(&self.$h), )*
                    $( stringify!($t) => Some(&self.$t), )*
                    _ => None,
                }
            }
        }
    };
}

sample_columns! {
    head {
        /// Time of the sample, s (the double nearest `k t_m`).
        time_s,
        /// Position demand, rad.
        theta_demand_rad,
        /// True surface deflection (after freeplay and the first mode), rad.
        theta_surface_rad,
        /// RVDT1 (CON lane), rad.
        theta_rvdt1_rad,
        /// RVDT2 (MON lane, the PTMs' feedback), rad.
        theta_rvdt2_rad,
        /// True motor shaft speed, rad/s.
        motor_speed_rad_s,
        /// True coil current, phase a, A.
        i_a_a,
        /// True coil current, phase b, A.
        i_b_a,
        /// True coil current, phase c, A.
        i_c_a,
        /// Supply voltage as the MON lane measures it (SVS), V.
        supply_voltage_v,
        /// Aerodynamic hinge moment on the surface, N m.
        hinge_moment_nm,
    }
    tail {
        /// True output-lever (gearbox output) rotation, rad.
        theta_lever_rad,
        /// CON-lane current sensor CS_a1 (phase-line current), A.
        cs_a1_a,
        /// CON-lane current sensor CS_b1, A.
        cs_b1_a,
        /// CON-lane current sensor CS_c1, A.
        cs_c1_a,
        /// Resolver reading (motor shaft angle, wrapped to [-pi, pi)), rad.
        resolver_rad,
        /// The CON lane's current demand for coil a, received by the MON
        /// lane over the cross-lane link, A.
        i_a_demand_a,
        /// The CON lane's current demand for coil b, A.
        i_b_demand_a,
        /// The CON lane's current demand for coil c, A.
        i_c_demand_a,
        /// The CON lane's voltage demand for coil a, over the link, V.
        v_a_demand_v,
        /// The CON lane's voltage demand for coil b, V.
        v_b_demand_v,
        /// The CON lane's voltage demand for coil c, V.
        v_c_demand_v,
        /// MON-lane current sensor CS_a2 (phase-line current), A.
        cs_a2_a,
        /// MON-lane current sensor CS_b2, A.
        cs_b2_a,
        /// MON-lane current sensor CS_c2, A.
        cs_c2_a,
        /// Phase-voltage sensor VS_a (coil terminal voltage, period average), V.
        vs_a_v,
        /// Phase-voltage sensor VS_b, V.
        vs_b_v,
        /// Phase-voltage sensor VS_c, V.
        vs_c_v,
        /// PSU temperature sensor TS, degC.
        ts_c,
        /// RVDT2's demodulated secondary voltage a, V.
        rvdt2_va_v,
        /// RVDT2's demodulated secondary voltage b, V.
        rvdt2_vb_v,
        /// The cross-lane link's frame counter of the last frame the MON
        /// lane received.
        link_seq,
        /// The CON lane's alive counter in that frame.
        link_con_alive,
        /// CS_a1 as the MON lane received it over the link, A.
        link_cs_a1_a,
        /// CS_b1 over the link, A.
        link_cs_b1_a,
        /// CS_c1 over the link, A.
        link_cs_c1_a,
        /// RVDT1's secondary voltage a over the link, V.
        link_rvdt1_va_v,
        /// RVDT1's secondary voltage b over the link, V.
        link_rvdt1_vb_v,
        /// The resolver's sine output over the link.
        link_resolver_sin,
        /// The resolver's cosine output over the link.
        link_resolver_cos,
    }
}

impl SampleSeries {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// True when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }
}

/// One monitor's columns over a run, and what it was (name, thresholds).
#[derive(Debug, Clone, PartialEq)]
pub struct MonitorSeries {
    /// Its name, the prefix of its columns (`olm`).
    pub name: &'static str,
    /// Its name as the paper writes it (`OLM`).
    pub label: &'static str,
    /// Its threshold on `u`.
    pub u_th: f64,
    /// Its counter threshold.
    pub lat: u16,
    /// What its flag means to the mode logic (a PTM is a detector).
    pub role: ema_monitor::Role,
    /// Its signals: column suffix and values (`theta_rad`).
    pub signals: Vec<(&'static str, Vec<f64>)>,
    /// Its normalised residual (NaN at a bad sample).
    pub u: Vec<f64>,
    /// Its counter.
    pub count: Vec<u32>,
    /// Its latched flag.
    pub flag: Vec<bool>,
}

impl MonitorSeries {
    /// Empty columns for the monitor `info`, with room for `n` rows.
    pub fn with_capacity(info: &MonitorInfo<f64>, n: usize) -> Self {
        Self {
            name: info.name,
            label: info.label,
            u_th: info.u_th,
            lat: info.lat,
            role: info.role,
            signals: info
                .signals
                .iter()
                .map(|s| (s.suffix, Vec::with_capacity(n)))
                .collect(),
            u: Vec::with_capacity(n),
            count: Vec::with_capacity(n),
            flag: Vec::with_capacity(n),
        }
    }

    /// `n` samples of zeros (no flag) for the monitor `info`: for tests
    /// and synthetic series.
    pub fn zeros(info: &MonitorInfo<f64>, n: usize) -> Self {
        let mut m = Self::with_capacity(info, n);
        for (_, v) in &mut m.signals {
            v.resize(n, 0.0);
        }
        m.u.resize(n, 0.0);
        m.count.resize(n, 0);
        m.flag.resize(n, false);
        m
    }

    /// Appends one sample.
    #[inline]
    pub fn push(&mut self, o: &MonitorOutput<f64>) {
        for (k, (_, v)) in self.signals.iter_mut().enumerate().take(MAX_SIGNALS) {
            v.push(o.signals[k]);
        }
        self.u.push(o.u);
        self.count.push(u32::from(o.count));
        self.flag.push(o.flag);
    }

    /// The values of its signal `suffix`.
    pub fn signal(&self, suffix: &str) -> Option<&[f64]> {
        self.signals
            .iter()
            .find(|(s, _)| *s == suffix)
            .map(|(_, v)| v.as_slice())
    }
}

/// One row per MON-lane sample (`t_m`): the plant and sensor columns, and
/// each monitor's columns.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Timeseries {
    /// The plant's true state and every sensor reading.
    pub samples: SampleSeries,
    /// Each monitor's columns, in the lane's order.
    pub monitors: Vec<MonitorSeries>,
    /// The MON lane's mode changes, in time order (the mode is `normal`
    /// with nothing isolated before the first): the `mode` and `isolation`
    /// columns of a file ([`Timeseries::modes`]).
    pub mode_changes: Vec<crate::ModeChange>,
}

impl Timeseries {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// True when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The mode and isolation of each row, from [`Timeseries::mode_changes`]:
    /// a change at a row's time holds from that row on.
    pub fn modes(&self) -> Vec<(ema_monitor::Mode, ema_monitor::Isolation)> {
        let mut out = Vec::with_capacity(self.len());
        let mut cur = (ema_monitor::Mode::Normal, ema_monitor::Isolation::NONE);
        let mut next = self.mode_changes.iter().peekable();
        for &t in &self.samples.time_s {
            while let Some(c) = next.next_if(|c| c.time_s <= t) {
                cur = (c.mode, c.isolation);
            }
            out.push(cur);
        }
        out
    }

    /// `n` rows of zeros (no flag) for the plant, the sensors and the
    /// monitors `monitors`, the sample times `k t_m` (`t_m` in s): for
    /// tests and synthetic series.
    pub fn zeros(n: usize, t_m: f64, monitors: &[MonitorInfo<f64>]) -> Self {
        let mut samples = SampleSeries::zeros(n);
        samples.time_s = (0..n).map(|k| k as f64 * t_m).collect();
        Self {
            samples,
            monitors: monitors
                .iter()
                .map(|m| MonitorSeries::zeros(m, n))
                .collect(),
            mode_changes: Vec::new(),
        }
    }

    /// The sample times, s.
    pub fn time_s(&self) -> &[f64] {
        &self.samples.time_s
    }

    /// The columns of the monitor named `name`.
    pub fn monitor(&self, name: &str) -> Option<&MonitorSeries> {
        self.monitors.iter().find(|m| m.name == name)
    }
}

/// What a run keeps of its samples. [`crate::simulate_with`] calls
/// [`Recorder::start`] once, [`Recorder::record`] once per MON-lane sample
/// and [`Recorder::finish`] at the end.
pub trait Recorder {
    /// What the run returns of it.
    type Output;

    /// Before the first sample: the lane's monitors, in order, and the
    /// number of samples to come.
    fn start(&mut self, monitors: &[MonitorInfo<f64>], rows: usize);

    /// One sample: the plant and sensor values, and each monitor's output
    /// (in the order of `start`'s monitors).
    fn record(&mut self, row: &SampleRow, monitors: &[MonitorOutput<f64>]);

    /// A change of the MON lane's mode or isolation (rare: at most a few
    /// per run). Default: ignored.
    fn mode_change(&mut self, _change: &crate::ModeChange) {}

    /// After the last sample.
    fn finish(self) -> Self::Output;
}

/// Keeps nothing.
impl Recorder for () {
    type Output = ();
    fn start(&mut self, _: &[MonitorInfo<f64>], _: usize) {}
    #[inline(always)]
    fn record(&mut self, _: &SampleRow, _: &[MonitorOutput<f64>]) {}
    fn finish(self) {}
}

/// Two recorders, both fed every sample.
impl<A: Recorder, B: Recorder> Recorder for (A, B) {
    type Output = (A::Output, B::Output);
    fn start(&mut self, monitors: &[MonitorInfo<f64>], rows: usize) {
        self.0.start(monitors, rows);
        self.1.start(monitors, rows);
    }
    #[inline(always)]
    fn record(&mut self, row: &SampleRow, monitors: &[MonitorOutput<f64>]) {
        self.0.record(row, monitors);
        self.1.record(row, monitors);
    }
    fn mode_change(&mut self, change: &crate::ModeChange) {
        self.0.mode_change(change);
        self.1.mode_change(change);
    }
    fn finish(self) -> Self::Output {
        (self.0.finish(), self.1.finish())
    }
}

/// Keeps every sample: the whole [`Timeseries`].
#[derive(Debug, Clone, Default)]
pub struct FullSeries {
    ts: Timeseries,
}

impl Recorder for FullSeries {
    type Output = Timeseries;

    fn start(&mut self, monitors: &[MonitorInfo<f64>], rows: usize) {
        self.ts = Timeseries {
            samples: SampleSeries::with_capacity(rows),
            monitors: monitors
                .iter()
                .map(|m| MonitorSeries::with_capacity(m, rows))
                .collect(),
            mode_changes: Vec::new(),
        };
    }

    fn mode_change(&mut self, change: &crate::ModeChange) {
        self.ts.mode_changes.push(*change);
    }

    #[inline]
    fn record(&mut self, row: &SampleRow, monitors: &[MonitorOutput<f64>]) {
        self.ts.samples.push(row);
        for (series, o) in self.ts.monitors.iter_mut().zip(monitors) {
            series.push(o);
        }
    }

    fn finish(self) -> Timeseries {
        self.ts
    }
}

/// Times closer than this are the same instant (a sample at a window's
/// boundary belongs to the window it opens, whatever the rounding).
pub const SAME_INSTANT_S: f64 = 1e-9;

/// What one monitor did in one time window of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowPeak {
    /// The largest finite residual `u` in the window (0 without one): a
    /// bad sample's NaN is left out; it shows in the counter.
    pub peak_u: f64,
    /// The largest counter value in the window.
    pub peak_count: u16,
    /// The time of the first sample in the window whose flag is raised, s.
    pub flag_s: Option<f64>,
    /// Samples in the window.
    pub samples: u64,
}

impl Default for WindowPeak {
    fn default() -> Self {
        Self {
            peak_u: 0.0,
            peak_count: 0,
            flag_s: None,
            samples: 0,
        }
    }
}

/// Per monitor, the peaks of each time window of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct MonitorPeaks {
    /// Its name (`olm`).
    pub name: &'static str,
    /// Its name as the paper writes it (`OLM`).
    pub label: &'static str,
    /// Its threshold on `u`.
    pub u_th: f64,
    /// Its counter threshold.
    pub lat: u16,
    /// What its flag means to the mode logic (a PTM is a detector).
    pub role: ema_monitor::Role,
    /// One entry per window, in time order.
    pub windows: Vec<WindowPeak>,
}

/// The peaks of a run, per monitor and per window: the windows are cut at
/// the given times (`[0, b_0)`, `[b_0, b_1)`, ..., `[b_last, end]`).
#[derive(Debug, Clone, PartialEq)]
pub struct PeakRecord {
    /// The window boundaries, s, increasing.
    pub boundaries_s: Vec<f64>,
    /// One entry per monitor, in the lane's order.
    pub monitors: Vec<MonitorPeaks>,
    /// The MON lane's mode changes, in time order (a few per run).
    pub mode_changes: Vec<crate::ModeChange>,
}

impl PeakRecord {
    /// When the fail-safe mode engaged, s, if it did.
    pub fn fail_safe_s(&self) -> Option<f64> {
        self.mode_changes
            .iter()
            .find(|c| c.mode == ema_monitor::Mode::FailSafe)
            .map(|c| c.time_s)
    }

    /// The peaks of the monitor named `name`.
    pub fn monitor(&self, name: &str) -> Option<&MonitorPeaks> {
        self.monitors.iter().find(|m| m.name == name)
    }

    /// The same record from a whole time series: what [`WindowPeaks`]
    /// would have kept of the run.
    pub fn of_timeseries(ts: &Timeseries, boundaries_s: &[f64]) -> PeakRecord {
        let mut w = WindowPeaks::new(boundaries_s.to_vec());
        let infos: Vec<MonitorInfo<f64>> = ts
            .monitors
            .iter()
            .map(|m| MonitorInfo {
                name: m.name,
                label: m.label,
                signals: &[],
                inputs: &[],
                params: &[],
                lane_keys: &[],
                u_th: m.u_th,
                lat: m.lat,
                role: m.role,
            })
            .collect();
        w.start(&infos, ts.len());
        let mut outs = vec![MonitorOutput::<f64>::default(); ts.monitors.len()];
        for (k, &t) in ts.samples.time_s.iter().enumerate() {
            for (o, m) in outs.iter_mut().zip(&ts.monitors) {
                o.u = m.u[k];
                o.count = u16::try_from(m.count[k]).unwrap_or(u16::MAX);
                o.flag = m.flag[k];
            }
            w.record_at(t, &outs);
        }
        for c in &ts.mode_changes {
            w.mode_change(c);
        }
        w.finish()
    }
}

/// Keeps, per monitor and per time window, the first flag and the peaks of
/// the residual and the counter: a [`PeakRecord`].
#[derive(Debug, Clone)]
pub struct WindowPeaks {
    record: PeakRecord,
    window: usize,
}

impl WindowPeaks {
    /// Windows cut at `boundaries_s` (sorted here; repeats removed).
    pub fn new(mut boundaries_s: Vec<f64>) -> Self {
        boundaries_s.sort_by(f64::total_cmp);
        boundaries_s.dedup();
        Self {
            record: PeakRecord {
                boundaries_s,
                monitors: Vec::new(),
                mode_changes: Vec::new(),
            },
            window: 0,
        }
    }

    #[inline]
    fn record_at(&mut self, t_s: f64, monitors: &[MonitorOutput<f64>]) {
        let b = &self.record.boundaries_s;
        while self.window < b.len() && t_s >= b[self.window] - SAME_INSTANT_S {
            self.window += 1;
        }
        let w = self.window;
        for (m, o) in self.record.monitors.iter_mut().zip(monitors) {
            let p = &mut m.windows[w];
            if o.u.is_finite() && o.u > p.peak_u {
                p.peak_u = o.u;
            }
            p.peak_count = p.peak_count.max(o.count);
            if o.flag && p.flag_s.is_none() {
                p.flag_s = Some(t_s);
            }
            p.samples += 1;
        }
    }
}

impl Recorder for WindowPeaks {
    type Output = PeakRecord;

    fn start(&mut self, monitors: &[MonitorInfo<f64>], _rows: usize) {
        let n = self.record.boundaries_s.len() + 1;
        self.record.monitors = monitors
            .iter()
            .map(|m| MonitorPeaks {
                name: m.name,
                label: m.label,
                u_th: m.u_th,
                lat: m.lat,
                role: m.role,
                windows: vec![WindowPeak::default(); n],
            })
            .collect();
        self.window = 0;
    }

    #[inline]
    fn record(&mut self, row: &SampleRow, monitors: &[MonitorOutput<f64>]) {
        self.record_at(row.time_s, monitors);
    }

    fn mode_change(&mut self, change: &crate::ModeChange) {
        self.record.mode_changes.push(*change);
    }

    fn finish(self) -> PeakRecord {
        self.record
    }
}

/// A change of the MON lane's mode or of what it has isolated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeChange {
    /// The MON-lane sample at which it happened, s.
    pub time_s: f64,
    /// The mode from then on.
    pub mode: ema_monitor::Mode,
    /// What is isolated from then on.
    pub isolation: ema_monitor::Isolation,
}

impl ModeChange {
    /// The isolation in `--fault` syntax without times (`open_coil:b`,
    /// several joined by `+`, empty while none).
    pub fn isolation_spec(&self) -> String {
        isolation_spec(&self.isolation)
    }
}

/// An isolation in `--fault` syntax without times and sizes: each isolated
/// fault as [`crate::FaultKind::identity`] writes it (`open_coil:b`,
/// `sensor_bias:rvdt2`, `lane_hang:con`), coils phase by phase, then the
/// sensors in [`crate::SensorId::ALL`]'s order, then the rest, joined by
/// `+`; empty for none.
pub fn isolation_spec(i: &ema_monitor::Isolation) -> String {
    use crate::{FaultKind, Phase};
    let mut parts = Vec::new();
    for (k, phase) in Phase::ALL.into_iter().enumerate() {
        if i.open_coil[k] {
            parts.push(FaultKind::OpenCoil { phase }.identity());
        }
        if i.short_coil[k] {
            parts.push(FaultKind::ShortCoil { phase }.identity());
        }
    }
    for sensor in ema_monitor::Sensor::ALL {
        if let Some(f) = i.sensor_fault(sensor) {
            parts.push(format!("{}:{}", f.name(), sensor.name()));
        }
    }
    let flags = [
        (i.supply, "supply"),
        (i.cooling_loss, "cooling_loss"),
        (i.lane_hang[0], "lane_hang:con"),
        (i.lane_hang[1], "lane_hang:mon"),
        (i.con_output_error, "con_output_error"),
        (i.link_loss, "link_loss"),
        (i.jam, "jam"),
    ];
    parts.extend(
        flags
            .iter()
            .filter(|(on, _)| *on)
            .map(|(_, n)| n.to_string()),
    );
    parts.join("+")
}

impl Serialize for ModeChange {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("ModeChange", 3)?;
        st.serialize_field("time_s", &self.time_s)?;
        st.serialize_field("mode", self.mode.name())?;
        st.serialize_field("isolation", &self.isolation_spec())?;
        st.end()
    }
}
