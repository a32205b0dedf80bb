//! The current monitor (item 2 of the paper's list of health monitors):
//! each coil's current against what the CON lane demands of it.
//!
//! The CON lane sends its per-coil current and voltage demands over the
//! cross-lane link ([`MonInputs::i_demand_abc_a`],
//! [`MonInputs::v_demand_abc_v`]); the MON lane measures the coil currents
//! (CS_a2, CS_b2, CS_c2) and the phase voltages (VS_a, VS_b, VS_c). Per
//! coil and sample:
//!
//! - **Evidence of a lost coil:** the demand is at least `i_floor_a`
//!   (default 0.1 A) and no current flows, `|i| < i_zero_a` (default
//!   0.02 A, about four times the sensor's noise and bias). A healthy coil
//!   reads so little only near a zero crossing of its current, a few per
//!   cent of the samples, and a coil whose current lags (a voltage-limited
//!   drive, a supply decrease) still carries it; a comparison with a
//!   fraction of the demand would take that lag for a loss. Another coil
//!   must carry at least `i_floor_a`: at no load, voltage-limited, every
//!   coil carries a few mA whatever is demanded, and nothing can be told.
//!   Nor may the CON lane's sensor of the coil, received over the link
//!   ([`MonInputs::i_con_abc_a`]), read current: then the MON lane's own
//!   sensor is lost, not the coil (the cross-lane current monitor names
//!   it). That reading is consulted in fresh frames only (the watchdog's
//!   rule, [`crate::cross::LinkWatch`]: both link counters valid, the frame
//!   counter advanced by a step, the CON lane's alive counter moved); in a
//!   stale one (a lost link, a hung CON lane, garbage or replayed frames)
//!   the CON sensor's reading and the demands are of some time ago, and
//!   only the over-current is judged: a frozen demand would make a healthy
//!   coil whose current has since fallen look lost. A coil lost after a
//!   link loss (a second fault) is thus left to the PTMs. Where no fresh
//!   frame has come since the start (a replayed log without the link's
//!   columns), there is no link: the demands are taken as given.
//!   An open coil (or its lost bridge
//!   connection) draws no current whatever the bridge applies; a coil
//!   shorted at its terminals isolates its bridge, so its line current is
//!   zero too: the two are told apart by the phase voltage. If the CON lane
//!   demands at least `v_floor_v` and the terminals read less than
//!   `v_short_ratio` of it, the coil is shorted; otherwise it is open.
//! - **Evidence of an over-current:** `|i| > i_over_a`, a short behind a
//!   bridge that still drives it: counted as a short.
//! - **Evidence of health:** the demand is at least `i_floor_a` and the
//!   current flows. Below the floor a sample tells nothing and the counters
//!   hold (a coil that carries no current cannot show it is open).
//! - **A bad sample** (a non-finite current, voltage or demand) reports a
//!   NaN residual and isolates nothing by itself, since naming a fault
//!   that is not there would switch a healthy coil off (three NaN channels
//!   would switch all three off, the fail-safe mode in 20 ms). Each rule
//!   uses only the inputs it needs, so a non-finite input it does not need
//!   cannot hide a fault: an over-current needs the current alone; health
//!   and a lost coil need the current and its demand; the phase voltage and
//!   the voltage demand only tell a short from an open, so with either
//!   non-finite a lost coil counts as open (a shorted coil behind a failed
//!   VS is a double fault: it is named open, and switched off as a lost
//!   coil all the same). A sample whose current or current demand is not
//!   finite holds that coil's counters (but for an over-current) and is not
//!   remembered. Those two cannot be judged here, and another monitor names
//!   them when they are non-finite for good: a MON-lane current sensor,
//!   the cross-lane current monitor ([`crate::XCurrentMonitor`],
//!   `sensor_open` in 5 samples); a current demand, the CON lane's current
//!   loop, which turns it into a non-finite voltage demand, named by the
//!   voltage-demand monitor ([`crate::VdemandMonitor`],
//!   `con_output_error`). A coil lost behind such a sensor is a double
//!   fault this monitor does not name: the mode is fail-operative either
//!   way, and if the coils left cannot hold the demand the PTMs (which
//!   count every bad sample of their own inputs) engage the fail-safe mode.
//!
//! Each coil has an open and a short counter, up by 2 on evidence, down by
//! 1 on health, within `[0, count_th]` (the fault detection logic of the
//! PTMs, Figure 3; saturating, so a corrupted restored counter neither
//! wraps nor panics); a counter that reaches `count_th` isolates that fault
//! on that coil, latched, unless the coil is already isolated as the other:
//! the first isolation of a coil stands (a coil is lost either way), so no
//! coil is named both open and shorted. The monitor's flag is raised by any isolation; its
//! residual `u` is the largest missing fraction `1 - |i| / |i_d|` over the
//! coils demanded at least the floor (its threshold, `1 - i_zero_a /
//! i_floor_a`, is where a coil demanded the floor shows evidence), its
//! counter the largest of the six.

use crate::cross::{LinkWatch, down, up};
use crate::lane::{Input, LaneParams, MAX_SIGNALS, MonInputs, Monitor, MonitorOutput};
use crate::lane::{ParamInfo, Role, Signal};
use crate::mode::Isolation;
use crate::params::positive;
use crate::{Float, ParamError};

/// The current monitor's parameters (`[monitor.coil]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoilParams<F> {
    /// The demand below which a sample tells nothing, A (> 0).
    pub i_floor_a: F,
    /// A current below this is none, A (> 0, below `i_floor_a`).
    pub i_zero_a: F,
    /// The voltage demand below which the terminal voltage tells nothing, V (> 0).
    pub v_floor_v: F,
    /// A terminal voltage below this fraction of the demand is a short, in (0, 1).
    pub v_short_ratio: F,
    /// Over-current threshold, A (> 0).
    pub i_over_a: F,
    /// The counter value that isolates a fault (an integer, 3 to 1000).
    pub count_th: F,
}

impl<F: Float> CoilParams<F> {
    /// The defaults, for the reference actuator (current limit about 1.6 A
    /// per coil, 22-29 V supply).
    #[must_use]
    pub fn default_params() -> Self {
        Self {
            i_floor_a: F::from_f64(0.1),
            i_zero_a: F::from_f64(0.02),
            v_floor_v: F::from_f64(3.0),
            v_short_ratio: F::from_f64(0.2),
            i_over_a: F::from_f64(3.0),
            count_th: F::from_f64(10.0),
        }
    }
}

/// The current monitor (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoilMonitor<F> {
    p: CoilParams<F>,
    /// `1 - i_zero_a / i_floor_a`.
    u_th: F,
    count_th: u16,
}

/// The current monitor's state: a counter per coil and class, and the
/// isolations (latched).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CoilState<F> {
    /// The link's freshness (the shared rule): the CON lane's sensors are
    /// consulted in fresh frames only.
    pub link: LinkWatch<F>,
    /// Whether the link has delivered a fresh frame since the start: until
    /// it has, there is no link (a replayed log without its columns) and
    /// the demands are taken as given.
    pub link_seen: bool,
    /// Open-coil counters per coil.
    pub open_count: [u16; 3],
    /// Short-coil counters per coil.
    pub short_count: [u16; 3],
    /// What the monitor has isolated (latched).
    pub isolated: Isolation,
}

impl<F: Float> CoilMonitor<F> {
    /// A validated monitor.
    pub fn new(p: CoilParams<F>) -> Result<Self, ParamError> {
        let one = F::from_f64(1.0);
        positive("i_floor_a", p.i_floor_a)?;
        positive("i_zero_a", p.i_zero_a)?;
        if p.i_zero_a >= p.i_floor_a {
            return Err(ParamError::Range("i_zero_a", "below i_floor_a"));
        }
        positive("v_floor_v", p.v_floor_v)?;
        positive("v_short_ratio", p.v_short_ratio)?;
        if p.v_short_ratio >= one {
            return Err(ParamError::Range("v_short_ratio", "below 1"));
        }
        positive("i_over_a", p.i_over_a)?;
        if p.i_over_a <= p.i_floor_a {
            return Err(ParamError::Range("i_over_a", "above i_floor_a"));
        }
        let count_th = crate::persist::count_threshold("count_th", p.count_th)?;
        Ok(Self {
            p,
            u_th: one - p.i_zero_a / p.i_floor_a,
            count_th,
        })
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &CoilParams<F> {
        &self.p
    }

    /// One sample (module doc).
    #[inline]
    pub fn step(&self, s: &mut CoilState<F>, x: &MonInputs<F>) -> MonitorOutput<F> {
        let fresh = s.link.fresh(x);
        s.link_seen |= fresh;
        // The demands are of now in a fresh frame, or where no link has
        // ever delivered one (a replayed log without the link's columns);
        // in a stale frame of a link seen live they are the last the CON
        // lane sent.
        let demand_now = fresh || !s.link_seen;
        let mut u_max = F::ZERO;
        let mut bad_any = false;
        let flowing = x.i_abc_a.map(|i| i.abs() >= self.p.i_floor_a);
        for k in 0..3 {
            // Another coil carries current: the drive is not merely
            // voltage-limited at no load, where every current is small.
            let others_flow = (0..3).any(|j| j != k && flowing.get(j).copied().unwrap_or(false));
            let (i, id, v, vd) = match (
                x.i_abc_a.get(k),
                x.i_demand_abc_a.get(k),
                x.v_abc_v.get(k),
                x.v_demand_abc_v.get(k),
            ) {
                (Some(&i), Some(&id), Some(&v), Some(&vd)) => (i, id, v, vd),
                _ => continue,
            };
            // 0: hold, 1: open evidence, 2: short evidence, 3: health. Each
            // rule reads only what it needs (module doc).
            bad_any |= !(i.is_finite() & id.is_finite() & v.is_finite() & vd.is_finite());
            let evidence = if !i.is_finite() {
                0
            } else if i.abs() > self.p.i_over_a {
                2
            } else if !id.is_finite() || !demand_now {
                0
            } else if id.abs() >= self.p.i_floor_a {
                let u = F::from_f64(1.0) - i.abs() / id.abs();
                if u > u_max {
                    u_max = u;
                }
                // The CON lane's sensor of the same coil (over the link):
                // where it carries the current, the MON lane's sensor is
                // the one that reads none (the cross-lane current
                // monitor's to isolate), not the coil. In a fresh frame
                // only: a stale one's is old (module doc).
                let con_flows = fresh
                    && x.i_con_abc_a
                        .get(k)
                        .is_some_and(|c| c.is_finite() && c.abs() >= self.p.i_zero_a);
                if i.abs() < self.p.i_zero_a && (!others_flow || con_flows) {
                    0
                } else if i.abs() < self.p.i_zero_a {
                    // A short is told by its terminals: with either voltage
                    // not finite, it cannot be, and the coil counts as open.
                    let terminals = v.is_finite() & vd.is_finite();
                    if terminals
                        && vd.abs() >= self.p.v_floor_v
                        && v.abs() < self.p.v_short_ratio * vd.abs()
                    {
                        2
                    } else {
                        1
                    }
                } else {
                    3
                }
            } else {
                0
            };
            if let (Some(o), Some(sh)) = (s.open_count.get_mut(k), s.short_count.get_mut(k)) {
                match evidence {
                    1 => up(o, self.count_th),
                    2 => up(sh, self.count_th),
                    3 => {
                        down(o);
                        down(sh);
                    }
                    _ => {}
                }
                // The first isolation of a coil stands (module doc).
                let open = s.isolated.open_coil.get(k).copied().unwrap_or(false);
                let short = s.isolated.short_coil.get(k).copied().unwrap_or(false);
                if *o >= self.count_th && !short {
                    s.isolated.set_open_coil(k);
                } else if *sh >= self.count_th && !open {
                    s.isolated.set_short_coil(k);
                }
            }
        }
        let count = s
            .open_count
            .iter()
            .chain(s.short_count.iter())
            .copied()
            .max()
            .unwrap_or(0);
        MonitorOutput {
            signals: [F::ZERO; MAX_SIGNALS],
            u: if bad_any { F::NAN } else { u_max },
            count,
            flag: !s.isolated.is_none(),
        }
    }
}

impl<F: Float> Monitor<F> for CoilMonitor<F> {
    type State = CoilState<F>;
    type Params = CoilParams<F>;

    const NAME: &'static str = "coil";
    const LABEL: &'static str = "Current monitor";
    const SIGNALS: &'static [Signal] = &[];
    const INPUTS: &'static [Input] = &[
        Input::CurrentA,
        Input::CurrentB,
        Input::CurrentC,
        Input::VoltageA,
        Input::VoltageB,
        Input::VoltageC,
        Input::CurrentDemandA,
        Input::CurrentDemandB,
        Input::CurrentDemandC,
        Input::VoltageDemandA,
        Input::VoltageDemandB,
        Input::VoltageDemandC,
    ];
    const PARAMS: &'static [ParamInfo] = &[
        ParamInfo {
            key: "i_floor_a",
            unit: "A",
            doc: "current demand below which a sample tells nothing",
        },
        ParamInfo {
            key: "i_zero_a",
            unit: "A",
            doc: "a coil current below this is none",
        },
        ParamInfo {
            key: "v_floor_v",
            unit: "V",
            doc: "voltage demand below which the terminal voltage tells nothing",
        },
        ParamInfo {
            key: "v_short_ratio",
            unit: "-",
            doc: "terminal voltage below this fraction of the demand: a short",
        },
        ParamInfo {
            key: "i_over_a",
            unit: "A",
            doc: "over-current threshold",
        },
        ParamInfo {
            key: "count_th",
            unit: "-",
            doc: "counter value that isolates a fault (an integer)",
        },
    ];
    const LANE_KEYS: &'static [&'static str] = &[];
    const ROLE: Role = Role::Isolator;

    fn default_params() -> CoilParams<F> {
        CoilParams::default_params()
    }

    fn param(p: &CoilParams<F>, key: &str) -> Option<F> {
        Some(match key {
            "i_floor_a" => p.i_floor_a,
            "i_zero_a" => p.i_zero_a,
            "v_floor_v" => p.v_floor_v,
            "v_short_ratio" => p.v_short_ratio,
            "i_over_a" => p.i_over_a,
            "count_th" => p.count_th,
            _ => return None,
        })
    }

    fn set_param(p: &mut CoilParams<F>, key: &str, value: F) -> bool {
        let field = match key {
            "i_floor_a" => &mut p.i_floor_a,
            "i_zero_a" => &mut p.i_zero_a,
            "v_floor_v" => &mut p.v_floor_v,
            "v_short_ratio" => &mut p.v_short_ratio,
            "i_over_a" => &mut p.i_over_a,
            "count_th" => &mut p.count_th,
            _ => return false,
        };
        *field = value;
        true
    }

    fn new(_lane: &LaneParams<F>, p: &CoilParams<F>) -> Result<Self, ParamError> {
        CoilMonitor::new(*p)
    }

    #[inline(always)]
    fn step(&self, state: &mut CoilState<F>, x: &MonInputs<F>) -> MonitorOutput<F> {
        CoilMonitor::step(self, state, x)
    }

    #[inline(always)]
    fn sample_is_valid(&self, x: &MonInputs<F>) -> bool {
        x.i_abc_a
            .iter()
            .chain(x.i_demand_abc_a.iter())
            .chain(x.v_abc_v.iter())
            .chain(x.v_demand_abc_v.iter())
            .all(|v| v.is_finite())
    }

    #[inline(always)]
    fn u_th(&self) -> F {
        self.u_th
    }

    #[inline(always)]
    fn lat(&self) -> u16 {
        self.count_th
    }

    #[inline(always)]
    fn flag(state: &CoilState<F>) -> bool {
        !state.isolated.is_none()
    }

    #[inline(always)]
    fn isolation(state: &CoilState<F>) -> Isolation {
        state.isolated
    }

    #[inline(always)]
    fn latch(&self, state: &mut CoilState<F>) {
        // A latched flag with nothing named would be an isolation of
        // nothing: latch as lost every coil whose counters have started.
        for k in 0..3 {
            if state.short_count.get(k).copied().unwrap_or(0) > 0 {
                state.isolated.set_short_coil(k);
            } else if state.open_count.get(k).copied().unwrap_or(0) > 0 {
                state.isolated.set_open_coil(k);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn monitor() -> CoilMonitor<f64> {
        CoilMonitor::new(CoilParams::default_params()).unwrap()
    }

    /// A sample at electrical angle `th` with demand amplitude 1 A and
    /// 20 V; coil `lost` (if any) carries no current and shows
    /// `v_lost` of its voltage demand.
    fn sample(th: f64, lost: Option<usize>, v_lost: f64) -> MonInputs<f64> {
        let s = [0.0, 1.0, 2.0].map(|k: f64| (th - k * core::f64::consts::TAU / 3.0).sin());
        let id = s.map(|x| -x);
        let vd = s.map(|x| -20.0 * x);
        let mut i = id;
        let mut v = vd;
        if let Some(k) = lost {
            i[k] = 0.0;
            v[k] = v_lost * vd[k];
        }
        MonInputs {
            i_abc_a: i,
            v_abc_v: v,
            i_demand_abc_a: id,
            v_demand_abc_v: vd,
            ..MonInputs::ptm(0.0, 0.0, 28.0)
        }
    }

    fn run(lost: Option<usize>, v_lost: f64, n: usize) -> (CoilState<f64>, usize) {
        let m = monitor();
        let mut s = CoilState::default();
        let mut first = usize::MAX;
        for j in 0..n {
            let o = m.step(&mut s, &sample(0.37 * j as f64, lost, v_lost));
            if o.flag && first == usize::MAX {
                first = j;
            }
        }
        (s, first)
    }

    #[test]
    fn a_healthy_drive_never_flags() {
        let (s, first) = run(None, 1.0, 10_000);
        assert_eq!(first, usize::MAX);
        assert!(s.isolated.is_none());
    }

    #[test]
    fn an_open_and_a_short_on_each_phase_are_isolated_as_such() {
        for k in 0..3 {
            let (s, first) = run(Some(k), 1.0, 100);
            let mut want = Isolation::NONE;
            want.set_open_coil(k);
            assert_eq!(s.isolated, want, "open {k}");
            assert!(first < 20, "open {k} at sample {first}");
            let (s, first) = run(Some(k), 0.0, 100);
            let mut want = Isolation::NONE;
            want.set_short_coil(k);
            assert_eq!(s.isolated, want, "short {k}");
            assert!(first < 20, "short {k} at sample {first}");
        }
    }

    #[test]
    fn an_over_current_is_a_short_and_a_nan_isolates_nothing() {
        let m = monitor();
        let mut s = CoilState::default();
        let mut x = sample(0.3, None, 1.0);
        x.i_abc_a[2] = 5.0;
        for _ in 0..5 {
            m.step(&mut s, &x);
        }
        assert_eq!(s.isolated.short_coil, [false, false, true]);
        // A NaN on a channel, or on the link, holds the counters.
        for bad in [0, 1] {
            let mut s = CoilState::default();
            let mut x = sample(0.3, None, 1.0);
            if bad == 0 {
                x.i_abc_a[0] = f64::NAN;
            } else {
                x.i_demand_abc_a = [f64::NAN; 3];
            }
            for _ in 0..100 {
                let o = m.step(&mut s, &x);
                assert!(o.u.is_nan());
            }
            assert!(s.isolated.is_none());
            assert_eq!(s.open_count, [0; 3]);
        }
        // ... but not the evidence of a lost coil around it.
        let (lost, _) = run(Some(1), 1.0, 100);
        let mut s = CoilState::default();
        for j in 0..100 {
            let mut x = sample(0.37 * j as f64, Some(1), 1.0);
            if j % 2 == 0 {
                x.i_abc_a[1] = f64::NAN;
            }
            m.step(&mut s, &x);
        }
        assert_eq!(s.isolated, lost.isolated);
    }

    #[test]
    fn a_terminal_voltage_non_finite_for_good_hides_no_lost_coil() {
        let m = monitor();
        // A VS or a voltage demand non-finite for good on the lost coil's
        // phase, on another's, or every other sample: the open coil is
        // still named open, and as soon as with every input finite.
        let (_, clean) = run(Some(2), 1.0, 100);
        for k in 0..3 {
            for (input, every_other) in [(0, false), (1, false), (0, true), (1, true)] {
                let mut s = CoilState::default();
                let mut first = None;
                for j in 0..100 {
                    let mut x = sample(0.37 * j as f64, Some(2), 1.0);
                    if !every_other || j % 2 == 0 {
                        let bad = [f64::NAN, f64::INFINITY][j % 2];
                        if input == 0 {
                            x.v_abc_v[k] = bad;
                        } else {
                            x.v_demand_abc_v[k] = bad;
                        }
                    }
                    if m.step(&mut s, &x).flag && first.is_none() {
                        first = Some(j);
                    }
                }
                let mut want = Isolation::NONE;
                want.set_open_coil(2);
                assert_eq!(s.isolated, want, "{k} {input} {every_other}");
                assert_eq!(first, Some(clean), "{k} {input} {every_other}");
            }
        }
        // A shorted coil behind a failed VS cannot be told from an open
        // one: named open (a lost coil all the same).
        let mut s = CoilState::default();
        for j in 0..100 {
            let mut x = sample(0.37 * j as f64, Some(0), 0.0);
            x.v_abc_v[0] = f64::NAN;
            m.step(&mut s, &x);
        }
        assert_eq!(s.isolated.open_coil, [true, false, false]);
        // A healthy drive with any terminal voltage non-finite for good:
        // nothing.
        for k in 0..6 {
            let mut s = CoilState::default();
            for j in 0..10_000 {
                let mut x = sample(0.37 * j as f64, None, 1.0);
                if k < 3 {
                    x.v_abc_v[k] = f64::NAN;
                } else {
                    x.v_demand_abc_v[k - 3] = f64::NEG_INFINITY;
                }
                assert!(!m.step(&mut s, &x).flag, "{k} {j}");
            }
        }
        // An over-current needs no demand.
        let mut s = CoilState::default();
        let mut x = sample(0.3, None, 1.0);
        x.i_abc_a[1] = -5.0;
        x.i_demand_abc_a = [f64::NAN; 3];
        x.v_abc_v = [f64::NAN; 3];
        for _ in 0..5 {
            m.step(&mut s, &x);
        }
        assert_eq!(s.isolated.short_coil, [false, true, false]);
    }

    #[test]
    fn a_stale_link_names_no_coil_from_its_frozen_demands() {
        let m = monitor();
        for lost_link in [false, true] {
            let mut s = CoilState::default();
            for j in 0..400_u32 {
                let mut x = sample(0.0, None, 1.0);
                x.i_demand_abc_a = [0.5, 1.0, -0.5];
                x.v_demand_abc_v = [5.0, 10.0, -5.0];
                x.v_abc_v = x.v_demand_abc_v;
                x.i_con_abc_a = [0.5, 1.0, -0.5];
                // Coil b's current falls to nothing from sample 150: a
                // lost coil with the link alive, the demand moved on with
                // it lost (its frames frozen from the start or from sample
                // 100, the demand the last one sent).
                x.i_abc_a = [0.5, if j < 150 { 1.0 } else { 0.0 }, -0.5];
                let k = if lost_link { j.min(100) } else { j };
                (x.link_seq, x.con_alive) = (f64::from(k), f64::from(k));
                if !lost_link && j >= 150 {
                    x.i_con_abc_a = x.i_abc_a;
                }
                m.step(&mut s, &x);
            }
            let mut want = Isolation::NONE;
            if !lost_link {
                want.set_open_coil(1);
            }
            assert_eq!(s.isolated, want, "{lost_link}");
        }
        // An over-current needs no demand: named on stale frames too.
        let mut s = CoilState::default();
        for _ in 0..20 {
            let mut x = sample(0.0, None, 1.0);
            x.i_demand_abc_a = [0.5, 1.0, -0.5];
            x.i_abc_a = [0.5, 5.0, -0.5];
            (x.link_seq, x.con_alive) = (3.0, 3.0);
            m.step(&mut s, &x);
        }
        assert!(s.isolated.short_coil[1], "{:?}", s.isolated);
        // With fresh frames, the CON sensor that reads the current defers
        // to the cross-lane current monitor: nothing here.
        let mut s = CoilState::default();
        for j in 0..400_u32 {
            let mut x = sample(0.0, None, 1.0);
            x.i_demand_abc_a = [0.5, 1.0, -0.5];
            x.i_con_abc_a = [0.5, 1.0, -0.5];
            x.i_abc_a = [0.5, 0.0, -0.5];
            (x.link_seq, x.con_alive) = (f64::from(j), f64::from(j));
            m.step(&mut s, &x);
        }
        assert!(s.isolated.is_none());
    }

    #[test]
    fn a_coil_is_never_named_both_open_and_shorted() {
        let m = monitor();
        let mut s = CoilState::default();
        for j in 0..200 {
            let mut x = sample(0.0, None, 1.0);
            x.i_demand_abc_a = [0.5, 1.0, -0.5];
            x.i_abc_a = [0.5, if j % 2 == 0 { 5.0 } else { 0.0 }, -0.5];
            m.step(&mut s, &x);
        }
        assert_eq!(
            s.isolated.short_coil,
            [false, true, false],
            "the first stands"
        );
        assert_eq!(s.isolated.open_coil, [false; 3]);
        // A corrupted restored counter neither wraps nor panics.
        let mut s = CoilState {
            open_count: [u16::MAX; 3],
            short_count: [u16::MAX - 1; 3],
            ..CoilState::default()
        };
        let mut x = sample(0.0, None, 1.0);
        x.i_demand_abc_a = [0.5, 1.0, -0.5];
        x.i_abc_a = [0.5, 0.0, 5.0];
        m.step(&mut s, &x);
        assert_eq!(s.open_count[1], 10);
        assert_eq!(s.short_count[2], 10);
        for k in 0..3 {
            assert!(
                !(s.isolated.open_coil[k] && s.isolated.short_coil[k]),
                "{k}"
            );
        }
    }

    #[test]
    fn parameters_are_validated_by_name() {
        let p = CoilParams::<f64>::default_params();
        for (key, v) in [
            ("i_zero_a", 0.5),
            ("i_floor_a", 0.0),
            ("count_th", 2.5),
            ("count_th", 0.0),
            ("v_short_ratio", f64::NAN),
            ("i_over_a", 0.1),
        ] {
            let mut q = p;
            assert!(CoilMonitor::<f64>::set_param(&mut q, key, v));
            let e = CoilMonitor::new(q).unwrap_err();
            assert_eq!(e.field(), key, "{key}: {e:?}");
        }
    }
}
