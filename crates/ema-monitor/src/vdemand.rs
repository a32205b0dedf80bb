//! The voltage-demand monitor VDM (item 9 of the paper's list): the
//! cross-lane check of the CON lane's outputs.
//!
//! The CON lane sends its per-coil voltage demands over the link
//! ([`MonInputs::v_demand_abc_v`]); from its own sensors the MON lane sees
//! what the bridges apply: the phase voltages (VS, averaged over the PWM
//! period), which a healthy drive makes `vd_k * V_bus / V_svs`, a common
//! positive gain near 1 on every phase. A CPU or I/O fault of the CON lane
//! (`con_output_error`: each bridge receives `1 - d` instead of its duty
//! `d`) applies the opposite of the demand. Per sample, over the phases
//! demanded at least `v_floor_v` and below `v_sat_ratio` of the SVS
//! reading (beyond it the bridge saturates), each phase's ratio
//! `r_k = vs_k / vd_k` is **off** when `r_k <= r_neg` (the opposite sign,
//! default -0.25: the bridges' drop and the VS noise move a healthy ratio
//! by less than 0.2 at the floor) or `r_k >= r_high` (default 2: twice
//! the demand):
//!
//! - **Evidence** (`con_output_error`): two phases or more off, and the
//!   phases do not agree on a common positive gain (within
//!   `agree_abs_v + agree_rel |vd|`): a common positive gain off 1 is the
//!   SVS's (the supply monitor's), not the CON lane's outputs.
//! - **Health**: two phases or more used and none off.
//! - **Hold**: otherwise. One phase alone off is a short at its terminals
//!   (they read about 0: a ratio near 0, not off; the current monitor
//!   isolates it) or a VS fault, not corrupted outputs; so are two phases
//!   reading about 0. Also held: a stale link (not fresh by the
//!   watchdog's rule: the demands are old, the terminal voltages new), an
//!   SVS reading below `v_svs_min_v` or not finite (the CON lane cannot
//!   normalise and clamps its duties: the supply monitor's), a bad sample.
//!
//! The counter goes up 2 on evidence, down 1 on health, within
//! `[0, count_th]` (default 20: 10 samples, 40 ms, half the PTMs' fastest
//! detection: corrupted outputs drive the actuator away from its demand,
//! so they must be named quickly; a fault no reconfiguration tolerates,
//! it engages the fail-safe mode).
//!
//! A bad sample (a non-finite VS or demand) reports a NaN residual, and
//! its phase tells nothing: that phase is left out, as a phase demanded
//! below the floor is, and the others are judged as above (a sample with
//! fewer than two phases left holds the counter). One bad phase never
//! names corrupted outputs (they would engage the fail-safe mode), and a
//! VS non-finite for good cannot hide them on the other two phases (the
//! VS itself is the supply monitor's to name). **A voltage demand lost to
//! non-finite values** is corrupted CON output: a bad-demand counter, up
//! 2 on a fresh frame with a demand of any phase non-finite and down 1 on
//! a fresh one without ([`crate::cross::bad_count`]), isolates
//! `con_output_error` at `count_th` (a steady stream in `ceil(count_th /
//! 2)` fresh frames, default 10, 40 ms, as for evidence from a counter at
//! 0; also a demand non-finite in more than one fresh frame in three, one
//! in two included); a fresh frame (both link counters valid, `link_seq`
//! advanced by a step, `con_alive` moved: the watchdog's rule,
//! [`crate::cross::LinkWatch`]) was written by a live CON lane, so what it
//! carries as its demand is what it commands its bridges; stale frames
//! hold the counter (a link that delivers garbage, or none, or replays old
//! frames, is the watchdog's, [`crate::WatchdogMonitor`]). An SVS that is
//! non-finite or low for good holds this monitor (the CON lane cannot
//! normalise its duties: the supply monitor names the SVS); corrupted outputs then drive the
//! actuator away from its demand and the PTMs engage the fail-safe mode,
//! the mode `con_output_error` would give.
//!
//! What it cannot tell apart: corrupted outputs on one phase alone (from a
//! VS fault or a short, so it never names them); corrupted outputs that
//! scale every phase by one positive gain (from an SVS fault: the supply
//! monitor names the SVS); corrupted outputs while the actuator demands
//! less than the floor on all but one phase (nothing to compare).
//!
//! The residual `u` is the number of phases off (threshold 1: two or more
//! are evidence).

use crate::cross::{LinkWatch, bad_count};
use crate::lane::{Input, LaneParams, MAX_SIGNALS, MonInputs, Monitor, MonitorOutput};
use crate::lane::{ParamInfo, Role, Signal};
use crate::mode::Isolation;
use crate::params::positive;
use crate::persist::{Evidence, count_threshold, phase_gain, update};
use crate::{Float, ParamError};

/// The voltage-demand monitor's parameters (`[monitor.vdemand]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VdemandParams<F> {
    /// A phase demanded less tells nothing, V (> 0).
    pub v_floor_v: F,
    /// A phase demanded this fraction of the SVS reading or more is
    /// saturated, in (0, 1].
    pub v_sat_ratio: F,
    /// A ratio `vs / vd` at or below this is off (< 0).
    pub r_neg: F,
    /// A ratio at or above this is off (> 1).
    pub r_high: F,
    /// The phases' agreement on a common gain, absolute part, V (> 0).
    pub agree_abs_v: F,
    /// The phases' agreement, relative part, in (0, 1).
    pub agree_rel: F,
    /// An SVS reading below this: the CON lane cannot normalise, V (> 0).
    pub v_svs_min_v: F,
    /// The counter value that isolates the fault (an integer, 3 to 1000).
    pub count_th: F,
}

impl<F: Float> VdemandParams<F> {
    /// The defaults (module doc).
    #[must_use]
    pub fn default_params() -> Self {
        Self {
            v_floor_v: F::from_f64(1.0),
            v_sat_ratio: F::from_f64(0.95),
            r_neg: F::from_f64(-0.25),
            r_high: F::from_f64(2.0),
            agree_abs_v: F::from_f64(0.5),
            agree_rel: F::from_f64(0.1),
            v_svs_min_v: F::from_f64(5.0),
            count_th: F::from_f64(20.0),
        }
    }
}

/// The voltage-demand monitor (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VdemandMonitor<F> {
    p: VdemandParams<F>,
    count_th: u16,
}

/// The voltage-demand monitor's state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct VdemandState<F> {
    /// The link's freshness (the shared rule).
    pub link: LinkWatch<F>,
    /// The counter.
    pub count: u16,
    /// The bad-demand counter: up 2 on a fresh frame with a non-finite
    /// voltage demand, down 1 on a fresh one without, up to `count_th`.
    pub bad_run: u16,
    /// What the monitor has isolated (latched).
    pub isolated: Isolation,
}

impl<F: Float> VdemandMonitor<F> {
    /// A validated monitor.
    pub fn new(p: VdemandParams<F>) -> Result<Self, ParamError> {
        let one = F::from_f64(1.0);
        positive("v_floor_v", p.v_floor_v)?;
        positive("v_sat_ratio", p.v_sat_ratio)?;
        if p.v_sat_ratio > one {
            return Err(ParamError::Range("v_sat_ratio", "at most 1"));
        }
        positive("r_neg", -p.r_neg)?;
        positive("r_high", p.r_high)?;
        if p.r_high <= one {
            return Err(ParamError::Range("r_high", "above 1"));
        }
        positive("agree_abs_v", p.agree_abs_v)?;
        positive("agree_rel", p.agree_rel)?;
        if p.agree_rel >= one {
            return Err(ParamError::Range("agree_rel", "below 1"));
        }
        positive("v_svs_min_v", p.v_svs_min_v)?;
        let count_th = count_threshold("count_th", p.count_th)?;
        Ok(Self { p, count_th })
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &VdemandParams<F> {
        &self.p
    }

    /// One sample (module doc).
    #[inline]
    pub fn step(&self, s: &mut VdemandState<F>, x: &MonInputs<F>) -> MonitorOutput<F> {
        let p = &self.p;
        // Fresh: the link delivered a new frame (its counter advanced) and
        // the CON lane wrote it (its alive counter moved): a hung CON
        // lane's resent buffer is not a demand of now.
        let fresh = s.link.fresh(x);
        let finite = x
            .v_abc_v
            .iter()
            .chain(x.v_demand_abc_v.iter())
            .all(|v| v.is_finite());
        // A voltage demand lost to non-finite values (module doc).
        let demand_ok = x.v_demand_abc_v.iter().all(|v| v.is_finite());
        if fresh && bad_count(&mut s.bad_run, demand_ok, self.count_th) {
            s.isolated.con_output_error = true;
        }
        // A phase with a non-finite voltage or demand is left out: a
        // demand of 0 is below the floor.
        let (mut vs, mut vd) = (x.v_abc_v, x.v_demand_abc_v);
        for (v, d) in vs.iter_mut().zip(vd.iter_mut()) {
            if !(v.is_finite() & d.is_finite()) {
                (*v, *d) = (F::ZERO, F::ZERO);
            }
        }
        let svs = x.supply_v;
        let mut evidence = Evidence::Hold;
        let mut u = F::ZERO;
        if fresh && svs.is_finite() && svs >= p.v_svs_min_v {
            let pg = phase_gain(
                &vs,
                &vd,
                p.v_floor_v,
                p.v_sat_ratio * svs,
                p.agree_abs_v,
                p.agree_rel,
            );
            let off = pg
                .used
                .iter()
                .zip(pg.ratio)
                .filter(|&(&used, r)| used && (r <= p.r_neg || r >= p.r_high))
                .count();
            u = F::from_u16(off as u16);
            evidence = if pg.n < 2 {
                Evidence::Hold
            } else if off == 0 {
                Evidence::Health
            } else if off >= 2 && !pg.agree {
                Evidence::Fault
            } else {
                Evidence::Hold
            };
        }
        if update(&mut s.count, evidence, self.count_th) {
            s.isolated.con_output_error = true;
        }
        MonitorOutput {
            signals: [F::ZERO; MAX_SIGNALS],
            u: if finite { u } else { F::NAN },
            count: s.count.max(s.bad_run.min(self.count_th)),
            flag: !s.isolated.is_none(),
        }
    }
}

impl<F: Float> VdemandMonitor<F> {
    fn field<'a>(p: &'a mut VdemandParams<F>, key: &str) -> Option<&'a mut F> {
        Some(match key {
            "v_floor_v" => &mut p.v_floor_v,
            "v_sat_ratio" => &mut p.v_sat_ratio,
            "r_neg" => &mut p.r_neg,
            "r_high" => &mut p.r_high,
            "agree_abs_v" => &mut p.agree_abs_v,
            "agree_rel" => &mut p.agree_rel,
            "v_svs_min_v" => &mut p.v_svs_min_v,
            "count_th" => &mut p.count_th,
            _ => return None,
        })
    }
}

impl<F: Float> Monitor<F> for VdemandMonitor<F> {
    type State = VdemandState<F>;
    type Params = VdemandParams<F>;

    const NAME: &'static str = "vdemand";
    const LABEL: &'static str = "VDM";
    const SIGNALS: &'static [Signal] = &[];
    const INPUTS: &'static [Input] = &[
        Input::Supply,
        Input::VoltageA,
        Input::VoltageB,
        Input::VoltageC,
        Input::VoltageDemandA,
        Input::VoltageDemandB,
        Input::VoltageDemandC,
        Input::LinkSeq,
        Input::ConAlive,
    ];
    const PARAMS: &'static [ParamInfo] = &[
        ParamInfo {
            key: "v_floor_v",
            unit: "V",
            doc: "phase voltage demand below which a phase tells nothing",
        },
        ParamInfo {
            key: "v_sat_ratio",
            unit: "-",
            doc: "demand at this fraction of the SVS reading or more: a saturated bridge",
        },
        ParamInfo {
            key: "r_neg",
            unit: "-",
            doc: "phase voltage over demand at or below this: off (the opposite sign)",
        },
        ParamInfo {
            key: "r_high",
            unit: "-",
            doc: "phase voltage over demand at or above this: off",
        },
        ParamInfo {
            key: "agree_abs_v",
            unit: "V",
            doc: "phases' agreement on a common gain (the SVS's), absolute part",
        },
        ParamInfo {
            key: "agree_rel",
            unit: "-",
            doc: "phases' agreement on a common gain, relative part",
        },
        ParamInfo {
            key: "v_svs_min_v",
            unit: "V",
            doc: "SVS reading below which the CON lane cannot normalise: hold",
        },
        ParamInfo {
            key: "count_th",
            unit: "-",
            doc: "counter value that isolates the fault (an integer)",
        },
    ];
    const LANE_KEYS: &'static [&'static str] = &[];
    const ROLE: Role = Role::Isolator;

    fn default_params() -> VdemandParams<F> {
        VdemandParams::default_params()
    }

    fn param(p: &VdemandParams<F>, key: &str) -> Option<F> {
        let mut q = *p;
        Self::field(&mut q, key).map(|v| *v)
    }

    fn set_param(p: &mut VdemandParams<F>, key: &str, value: F) -> bool {
        match Self::field(p, key) {
            Some(v) => {
                *v = value;
                true
            }
            None => false,
        }
    }

    fn new(_lane: &LaneParams<F>, p: &VdemandParams<F>) -> Result<Self, ParamError> {
        VdemandMonitor::new(*p)
    }

    #[inline(always)]
    fn step(&self, state: &mut VdemandState<F>, x: &MonInputs<F>) -> MonitorOutput<F> {
        VdemandMonitor::step(self, state, x)
    }

    #[inline(always)]
    fn sample_is_valid(&self, x: &MonInputs<F>) -> bool {
        x.v_abc_v
            .iter()
            .chain(x.v_demand_abc_v.iter())
            .all(|v| v.is_finite())
    }

    #[inline(always)]
    fn u_th(&self) -> F {
        F::from_f64(1.0)
    }

    #[inline(always)]
    fn lat(&self) -> u16 {
        self.count_th
    }

    #[inline(always)]
    fn flag(state: &VdemandState<F>) -> bool {
        !state.isolated.is_none()
    }

    #[inline(always)]
    fn isolation(state: &VdemandState<F>) -> Isolation {
        state.isolated
    }

    #[inline(always)]
    fn latch(&self, state: &mut VdemandState<F>) {
        state.isolated.con_output_error = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::persist::testing::Rng;
    use crate::supply::tests::drive;

    fn monitor() -> VdemandMonitor<f64> {
        VdemandMonitor::new(VdemandParams::default_params()).unwrap()
    }

    /// `n` samples, `f` the fault from sample 100 on.
    fn run(
        n: u32,
        mut f: impl FnMut(&mut Rng, u32, bool) -> MonInputs<f64>,
    ) -> (VdemandState<f64>, Option<u32>) {
        let m = monitor();
        let mut s = VdemandState::default();
        let mut rng = Rng(0xfeed);
        let mut first = None;
        for k in 0..n {
            let o = m.step(&mut s, &f(&mut rng, k, k >= 100));
            if o.flag && first.is_none() {
                first = Some(k);
            }
        }
        (s, first)
    }

    #[test]
    fn a_healthy_drive_with_noise_never_flags() {
        for (bus, amp) in [(28.0, 20.0), (22.0, 8.0), (29.0, 2.0), (28.0, 40.0)] {
            let (s, first) = run(50_000, |r, k, _| drive(r, k, bus, None, amp, 1.0));
            assert_eq!(first, None, "bus {bus} amp {amp}: {s:?}");
        }
    }

    #[test]
    fn corrupted_con_outputs_are_isolated_in_forty_ms() {
        let (s, first) = run(300, |r, k, f| {
            drive(r, k, 28.0, None, 12.0, if f { -1.0 } else { 1.0 })
        });
        let want = Isolation {
            con_output_error: true,
            ..Isolation::NONE
        };
        assert_eq!(s.isolated, want);
        let t = first.unwrap();
        assert!((109..125).contains(&t), "at {t}");
    }

    type Case = fn(&mut Rng, u32, bool) -> MonInputs<f64>;

    #[test]
    fn one_phase_off_an_svs_fault_or_shorts_isolate_nothing() {
        // VS_b reading the opposite; coils a and b shorted (terminals at
        // 0); the SVS reading 40 % of the bus (a common gain of 2.5); the
        // SVS open (the CON lane clamps its duties).
        let cases: [Case; 4] = [
            |r, k, f| {
                let mut x = drive(r, k, 28.0, None, 12.0, 1.0);
                if f {
                    x.v_abc_v[1] = -x.v_abc_v[1];
                }
                x
            },
            |r, k, f| {
                let mut x = drive(r, k, 28.0, None, 12.0, 1.0);
                if f {
                    x.v_abc_v[0] = r.sensor(0.0, 0.05, 80.0 / 4096.0);
                    x.v_abc_v[1] = r.sensor(0.0, 0.05, 80.0 / 4096.0);
                }
                x
            },
            |r, k, f| {
                let svs = r.sensor(11.2, 0.05, 0.01);
                drive(r, k, 28.0, f.then_some(svs), 8.0, 1.0)
            },
            |r, k, f| drive(r, k, 28.0, f.then_some(0.0), 8.0, 1.0),
        ];
        for (j, c) in cases.into_iter().enumerate() {
            let (s, _) = run(5_000, c);
            assert!(s.isolated.is_none(), "case {j}: {s:?}");
        }
    }

    #[test]
    fn a_stale_link_and_bad_samples_hold() {
        // The link lost as the outputs go wrong: nothing can be told.
        let (s, _) = run(2_000, |r, k, f| {
            let mut x = drive(r, k, 28.0, None, 12.0, if f { -1.0 } else { 1.0 });
            if f {
                x.link_seq = 99.0;
            }
            x
        });
        assert!(s.isolated.is_none());
        // Every other sample bad: held, and the fault still isolated.
        let m = monitor();
        let mut s = VdemandState::default();
        let mut rng = Rng(9);
        for k in 0..200 {
            let mut x = drive(&mut rng, k, 28.0, None, 12.0, -1.0);
            if k % 2 == 0 {
                x.v_demand_abc_v[2] = f64::NAN;
            }
            let o = m.step(&mut s, &x);
            assert_eq!(o.u.is_nan(), k % 2 == 0);
        }
        assert!(s.isolated.con_output_error);
        // VS_a non-finite for good: phases b and c still show the fault.
        let mut s = VdemandState::default();
        let mut first = None;
        for k in 0..200 {
            let mut x = drive(
                &mut rng,
                k,
                28.0,
                None,
                12.0,
                if k >= 100 { -1.0 } else { 1.0 },
            );
            x.v_abc_v[0] = f64::NAN;
            if m.step(&mut s, &x).flag && first.is_none() {
                first = Some(k);
            }
        }
        let want = Isolation {
            con_output_error: true,
            ..Isolation::NONE
        };
        assert_eq!(s.isolated, want);
        assert!(first.is_some_and(|t| (109..125).contains(&t)), "{first:?}");
        // ... and healthy outputs with any one VS non-finite for good, or
        // every other sample of each, are never taken for corrupted ones.
        for case in 0..6 {
            let (s, _) = run(20_000, |r, k, _| {
                let mut x = drive(r, k, 28.0, None, 12.0, 1.0);
                if case < 3 || k % 2 == 0 {
                    x.v_abc_v[case % 3] = [f64::NAN, f64::INFINITY][k as usize % 2];
                }
                x
            });
            assert!(s.isolated.is_none(), "case {case}");
        }
    }

    #[test]
    fn a_voltage_demand_lost_to_non_finite_values_is_a_con_output_error() {
        for phase in 0..3 {
            for bad in [f64::NAN, f64::NEG_INFINITY] {
                let (s, first) = run(300, |r, k, f| {
                    let mut x = drive(r, k, 28.0, None, 12.0, 1.0);
                    if f {
                        x.v_demand_abc_v[phase] = bad;
                    }
                    x
                });
                let want = Isolation {
                    con_output_error: true,
                    ..Isolation::NONE
                };
                assert_eq!(s.isolated, want, "{phase} {bad}");
                assert_eq!(first, Some(109), "{phase} {bad}");
            }
        }
        // In stale frames (the link lost, the CON lane hung, the counters
        // garbage): not the CON lane's demand of now, nothing named.
        for case in 0..3 {
            let (s, _) = run(2_000, |r, k, f| {
                let mut x = drive(r, k, 28.0, None, 12.0, 1.0);
                if f {
                    x.v_demand_abc_v = [f64::NAN; 3];
                    match case {
                        0 => x.link_seq = 99.0,
                        1 => x.con_alive = 99.0,
                        _ => x.link_seq = f64::NAN,
                    }
                }
                x
            });
            assert!(s.isolated.is_none(), "case {case}");
        }
        // Four in five, one in two: named all the same (the counter is
        // leaky); one in three: not.
        for (every, bad_of, named) in [(5, 4, true), (2, 1, true), (3, 1, false)] {
            let (s, _) = run(20_000, |r, k, f| {
                let mut x = drive(r, k, 28.0, None, 12.0, 1.0);
                if f && k % every < bad_of {
                    x.v_demand_abc_v[1] = f64::NAN;
                }
                x
            });
            assert_eq!(s.isolated.con_output_error, named, "{bad_of} in {every}");
        }
    }

    #[test]
    fn parameters_are_validated_by_name() {
        let p = VdemandParams::<f64>::default_params();
        for (key, v) in [
            ("v_floor_v", 0.0),
            ("v_sat_ratio", 1.1),
            ("r_neg", 0.0),
            ("r_high", 1.0),
            ("agree_abs_v", f64::INFINITY),
            ("agree_rel", 1.0),
            ("v_svs_min_v", -5.0),
            ("count_th", 1.5),
        ] {
            let mut q = p;
            assert!(VdemandMonitor::<f64>::set_param(&mut q, key, v));
            let e = VdemandMonitor::new(q).unwrap_err();
            assert_eq!(e.field(), key, "{key}: {e:?}");
        }
        assert!(VdemandMonitor::<f32>::new(VdemandParams::default_params()).is_ok());
    }
}
