//! The simulation loop: it owns time.
//!
//! Time is counted in PWM periods `k` (`t_k = k T`, `T = 1 / f_pwm`, from
//! an integer so it never drifts). At the start of every period, in order:
//!
//! 1. the faults due (those with injection time at or before `t_k`, with a
//!    tolerance of 1e-9 periods) are applied: a fault at `t` applies from the
//!    first PWM period starting at or after `t`;
//! 2. the CON-lane sensors (CS_a1/b1/c1, resolver, SVS) are sampled, and
//!    RVDT1 on the position-loop samples (the only ones that use it);
//! 3. the CON lane computes the duties from those samples; they are applied
//!    in the *next* period (one sample of computational delay), while this
//!    period applies the duties computed one period earlier (zero in the
//!    first period);
//! 4. every `t_m` (from `t = 0`), the MON lane samples RVDT2 (and reads the
//!    SVS conversion of this instant) and its other sensors (CS_a2/b2/c2,
//!    VS_a/b/c, TS: recorded, not used by the PTMs), receives the position
//!    demand over the cross-lane link, runs both PTMs, and the recorder
//!    writes one row (with the CON-lane readings of this period);
//! 5. the plant is integrated over the period (booking the energy flows;
//!    the stored-energy change and the residual are closed once, at the
//!    end of the run, from the stored energy at both ends): `Averaged`, one plant step
//!    with each bridge's duty; `Switching`, one plant step between each pair
//!    of consecutive edges of the three bridges (closed-form edge times,
//!    see [`crate::pwm`]), with a switching loss booked at each leg
//!    commutation.
//!
//! The bus voltage and coil voltages the sensors see are the period
//! averages (the plant's outputs for the averaged bridges): the SVS and VS
//! converters sit behind anti-aliasing filters, and the bus has no
//! capacitor, so an instantaneous sample would catch only the freewheel
//! state at the carrier valley.

use crate::config::{SimConfig, SimError};
use crate::pwm::{BridgeTiming, Events, bridge_state};
use crate::record::{FullSeries, Recorder, SampleRow};
use crate::sensors::{SensorBank, resolver_outputs, rvdt_position, rvdt_secondaries};
use crate::{
    CommandProfile, FaultKind, FaultSchedule, Fidelity, FirstFlag, RunStats, SensorId, SimResult,
    Timeseries,
};
use ema_control::{
    BridgeCommand, ConMeasurements, ConOutput, ControlState, LaneCommand, MonWatchdog,
};
use ema_monitor::{Isolation, Lane, Mode, MonInputs, MonitorInfo, MonitorList, Sensor};
use ema_plant::{Bridge, EnergyLedger, PlantFaults, PlantState, PreparedPlant};

/// Runs one simulation of `duration_s` seconds of the profile with the
/// fault schedule, and keeps its whole time series. `progress` is called
/// with the fraction done (0..=1) at most ~100 times per run.
pub fn simulate<L: MonitorList<f64>>(
    cfg: &SimConfig<L>,
    profile: &CommandProfile,
    faults: &FaultSchedule,
    duration_s: f64,
    progress: &mut dyn FnMut(f64),
) -> Result<SimResult<Timeseries>, SimError> {
    simulate_with(
        cfg,
        profile,
        faults,
        duration_s,
        FullSeries::default(),
        progress,
    )
}

/// [`simulate`], keeping what `recorder` keeps of each MON-lane sample
/// ([`crate::record`]).
pub fn simulate_with<L: MonitorList<f64>, R: Recorder>(
    cfg: &SimConfig<L>,
    profile: &CommandProfile,
    faults: &FaultSchedule,
    duration_s: f64,
    mut recorder: R,
    progress: &mut dyn FnMut(f64),
) -> Result<SimResult<R::Output>, SimError> {
    let wall_start = std::time::Instant::now();
    let setup = Setup::new(cfg, profile, faults, duration_s)?;
    recorder.start(&setup.monitors, setup.rows);
    let mut run = Run::new(cfg, profile, &setup);
    if let Some(stop) = run.go(cfg, profile, &setup, &mut recorder, progress) {
        return Err(stop);
    }
    let wall_s = wall_start.elapsed().as_secs_f64();
    Ok(run.finish(cfg, &setup, recorder, wall_s))
}

/// A fault with the period it applies from.
#[derive(Debug, Clone, Copy)]
struct DueFault {
    period: u64,
    kind: FaultKind,
}

/// Everything validated and derived before the loop.
struct Setup {
    t_pwm_s: f64,
    n_periods: u64,
    mon_divider: u64,
    faults: Vec<DueFault>,
    /// What each monitor of the lane is, in order.
    monitors: Vec<MonitorInfo<f64>>,
    rows: usize,
}

/// The most monitor samples a run records after its first: 24 h at the
/// 4 ms of Table 1, about 6.2 GB of time series (287 bytes a row), which is
/// held in memory until it is written.
pub const MAX_RECORDED_ROWS: u64 = 21_600_000;

/// The number of PWM periods of a run of `duration_s` seconds on `cfg`'s
/// drive; an error unless it is finite, positive, at least one period,
/// records at most [`MAX_RECORDED_ROWS`] monitor samples after the first,
/// and is short enough for the solver not to grow the first mode
/// ([`ema_plant::PlantParams::check_first_mode_growth`]). [`simulate`]
/// checks it; a caller can check it first, to name the flag or file that
/// set the length.
pub fn run_periods<L: MonitorList<f64>>(
    cfg: &SimConfig<L>,
    duration_s: f64,
) -> Result<u64, SimError> {
    let f_pwm = cfg.plant.drive.pwm_frequency_hz;
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(SimError::Input(format!(
            "the run length must be a finite number of seconds > 0, found {duration_s}"
        )));
    }
    let n = (duration_s / (1.0 / f_pwm)).round();
    if !(1.0..=1e12).contains(&n) {
        return Err(SimError::Input(format!(
            "the run length {} s is not between one PWM period ({:e} s) and 1e12 periods",
            ema_num::Num(duration_s),
            1.0 / f_pwm
        )));
    }
    let per_sample = (cfg.monitor.t_m() * f_pwm).round().max(1.0);
    let rows = (n / per_sample).floor() + 1.0;
    // Both ends count: a run of exactly 24 h at 4 ms is allowed.
    if rows > MAX_RECORDED_ROWS as f64 + 1.0 {
        return Err(SimError::Input(format!(
            "the run length {} s records {rows:.0} monitor samples, more than the {MAX_RECORDED_ROWS} \
             (24 h at 4 ms, about 6.2 GB) a run holds in memory: split it into shorter runs",
            ema_num::Num(duration_s)
        )));
    }
    cfg.plant.check_first_mode_growth(n / f_pwm)?;
    Ok(n as u64)
}

impl Setup {
    fn new<L: MonitorList<f64>>(
        cfg: &SimConfig<L>,
        profile: &CommandProfile,
        faults: &FaultSchedule,
        duration_s: f64,
    ) -> Result<Self, SimError> {
        let mon_divider = cfg.validate()?;
        let t_pwm_s = 1.0 / cfg.plant.drive.pwm_frequency_hz;
        let n_periods = run_periods(cfg, duration_s)?;
        check_profile(profile)?;

        let mut due = Vec::with_capacity(faults.faults().len());
        for f in faults.faults() {
            check_fault(f)?;
            let period = (f.time_s / t_pwm_s - 1e-9).ceil().max(0.0) as u64;
            due.push(DueFault {
                period,
                kind: f.kind,
            });
        }
        let rows = usize::try_from(n_periods / mon_divider + 1).unwrap_or(usize::MAX);
        Ok(Self {
            t_pwm_s,
            n_periods,
            mon_divider,
            faults: due,
            monitors: cfg.monitor.info(),
            rows,
        })
    }
}

fn check_profile(p: &CommandProfile) -> Result<(), SimError> {
    let bad = |why: String| Err(SimError::Input(format!("command profile: {why}")));
    if p.time_s.is_empty() {
        return bad("no samples".into());
    }
    if p.time_s.len() != p.theta_demand_rad.len() {
        return bad(format!(
            "{} times but {} demands",
            p.time_s.len(),
            p.theta_demand_rad.len()
        ));
    }
    if let Some(i) = p.theta_demand_rad.iter().position(|v| !v.is_finite()) {
        return bad(format!("demand {i} is not finite"));
    }
    if !p.time_s[0].is_finite() {
        return bad("the first time is not finite".into());
    }
    if let Some(i) = p
        .time_s
        .windows(2)
        .position(|w| !(w[1] > w[0] && w[1].is_finite()))
    {
        return bad(format!("times not strictly increasing at sample {}", i + 1));
    }
    Ok(())
}

fn check_fault(f: &crate::Fault) -> Result<(), SimError> {
    f.validate().map_err(SimError::Input)
}

/// Linear interpolation of the profile with a forward-moving cursor (the
/// loop asks for increasing times), same values as [`CommandProfile::sample`].
struct Cursor {
    k: usize,
}

impl Cursor {
    #[inline]
    fn sample(&mut self, p: &CommandProfile, t_s: f64) -> f64 {
        let (t, y) = (&p.time_s, &p.theta_demand_rad);
        let n = t.len();
        if n == 1 || t_s <= t[0] {
            return y[0];
        }
        if t_s >= t[n - 1] {
            return y[n - 1];
        }
        while self.k + 1 < n && t[self.k + 1] <= t_s {
            self.k += 1;
        }
        let (t0, t1) = (t[self.k], t[self.k + 1]);
        let w = (t_s - t0) / (t1 - t0);
        y[self.k] + w * (y[self.k + 1] - y[self.k])
    }
}

/// A frame of the cross-lane data link from the CON lane, as the MON lane
/// last received it: the link's own frame counter, and what the CON lane's
/// software last wrote into its buffer.
#[derive(Debug, Clone, Copy, Default)]
struct Frame {
    /// The link hardware's frame counter (+1 per frame delivered).
    seq: u16,
    /// The CON lane's alive counter (+1 per buffer it writes).
    con_alive: u16,
    /// CS_a1, CS_b1, CS_c1, A.
    i_con_abc_a: [f64; 3],
    /// RVDT1's secondaries, V.
    rvdt1_v: [f64; 2],
    /// The resolver's outputs `[sin, cos]`.
    resolver_sc: [f64; 2],
    /// The CON lane's per-coil current and voltage demands.
    i_demand_abc_a: [f64; 3],
    v_demand_abc_v: [f64; 3],
}

/// The lanes' own faults and the link, as the loop applies them.
#[derive(Debug, Clone, Copy, Default)]
struct Lanes {
    /// `lane_hang:con`: the CON lane stops updating its outputs.
    con_hung: bool,
    /// `lane_hang:mon`: the MON lane stops.
    mon_hung: bool,
    /// `con_output_error`: each bridge applies `-d` (its legs swapped).
    output_error: bool,
    /// `link_loss`: no frame arrives.
    link_lost: bool,
    /// The frame the MON lane holds.
    frame: Frame,
    /// The MON lane's alive counter, sent to the CON lane in its frames.
    mon_alive: u16,
    /// The CON lane's watchdog of the MON lane.
    watchdog: MonWatchdog,
    /// RVDT2's position as the CON lane last received it over the link.
    rvdt2_for_con: f64,
    /// The MON alive counter of the frame that carried `rvdt2_for_con`.
    rvdt2_stamp: u16,
}

/// The mutable state of one run.
struct Run<L: MonitorList<f64>> {
    plant: PlantState,
    faults: PlantFaults,
    /// The plant's coefficients under `faults` (rebuilt when they change).
    prepared: PreparedPlant,
    sensors: SensorBank,
    con: ControlState,
    /// The MON lane's monitors (a copy: the loop reads them locally).
    monitors: L,
    /// Their states.
    states: L::States,
    ledger: EnergyLedger,
    stored_start_j: f64,
    cursor: Cursor,
    next_fault: usize,
    plant_steps: u64,
    /// Each monitor's first flag, s.
    first_flag_s: Vec<Option<f64>>,
    /// The MON lane's mode and isolation after its last sample.
    mode: Mode,
    isolation: Isolation,
    mode_changes: Vec<crate::ModeChange>,
    /// The MON lane's command the CON lane acts on in this period, and the
    /// one it acts on from its next sample.
    command: LaneCommand,
    command_next: LaneCommand,
    /// The CON lane's last output (its demands cross the link to the MON lane).
    con_out: ConOutput,
    /// The lanes' faults and the link.
    lanes: Lanes,
    /// The monitors' outputs of the last sample the MON lane ran (held
    /// while it hangs).
    last_outputs: L::Outputs,
}

impl<L: MonitorList<f64>> Run<L> {
    fn new(cfg: &SimConfig<L>, profile: &CommandProfile, setup: &Setup) -> Self {
        let theta0 = profile.sample(0.0);
        let plant = PlantState::at_rest(&cfg.plant, theta0);
        let faults = PlantFaults::default();
        let stored_start_j = ema_plant::stored_energy_j(&cfg.plant, &plant, &faults);
        Self {
            plant,
            faults,
            prepared: PreparedPlant::new(&cfg.plant, &faults),
            sensors: SensorBank::new(&cfg.plant.sensors, cfg.seed),
            con: ControlState::default(),
            monitors: *cfg.monitor.monitors(),
            states: L::States::default(),
            ledger: EnergyLedger::default(),
            stored_start_j,
            cursor: Cursor { k: 0 },
            next_fault: 0,
            plant_steps: 0,
            first_flag_s: vec![None; setup.monitors.len()],
            mode: Mode::Normal,
            isolation: Isolation::NONE,
            mode_changes: Vec::new(),
            command: LaneCommand::NORMAL,
            command_next: LaneCommand::NORMAL,
            con_out: ConOutput::default(),
            lanes: Lanes::default(),
            last_outputs: L::Outputs::default(),
        }
    }

    fn apply_faults(&mut self, p: &ema_plant::PlantParams, setup: &Setup, k: u64) {
        let before = self.next_fault;
        while let Some(f) = setup.faults.get(self.next_fault) {
            if f.period > k {
                break;
            }
            let pf = &mut self.faults;
            match f.kind {
                FaultKind::OpenCoil { phase } => pf.open[phase.index()] = true,
                FaultKind::ShortCoil { phase } => pf.short[phase.index()] = true,
                FaultKind::Magnet { remaining } => pf.flux_fraction = remaining,
                FaultKind::Supply { remaining } => pf.supply_fraction = remaining,
                FaultKind::Jam => pf.jam = true,
                FaultKind::SensorBias { sensor, bias } => self.sensors.add_bias(sensor, bias),
                FaultKind::SensorStuck { sensor } => self.sensors.set_stuck(sensor),
                FaultKind::SensorOpen { sensor } => self.sensors.set_open(sensor),
                FaultKind::CoolingLoss { remaining } => pf.cooling_fraction = remaining,
                FaultKind::LaneHang { lane: Lane::Con } => self.lanes.con_hung = true,
                FaultKind::LaneHang { lane: Lane::Mon } => self.lanes.mon_hung = true,
                FaultKind::ConOutputError => self.lanes.output_error = true,
                FaultKind::LinkLoss => self.lanes.link_lost = true,
            }
            self.next_fault += 1;
        }
        if self.next_fault != before {
            self.prepared = PreparedPlant::new(p, &self.faults);
        }
    }

    /// The MON lane's mode logic after its monitors' sample at `t_s`: the
    /// mode from what the detectors flagged and the isolators named
    /// ([`Mode::next`]), the command to the CON lane (the lost coils off,
    /// every coil shorted in the fail-safe mode), and a record of a change.
    fn mode_logic<R: Recorder>(&mut self, t_s: f64, engage: bool, recorder: &mut R) {
        let isolation = L::isolation(&self.states);
        let detected = engage && L::detected(&self.states);
        let mode = self.mode.next(detected, &isolation);
        if mode == self.mode && isolation == self.isolation {
            return;
        }
        self.mode = mode;
        self.isolation = isolation;
        let lost = isolation.lost_coils();
        self.command_next = LaneCommand {
            coil_enabled: lost.map(|l| !l),
            coil_shorted: isolation.compensable_shorts(),
            fail_safe: mode == Mode::FailSafe,
            position_from_rvdt2: isolation.sensor_fault(Sensor::Rvdt1).is_some(),
            rvdt2_lost: isolation.sensor_fault(Sensor::Rvdt2).is_some(),
        };
        let change = crate::ModeChange {
            time_s: t_s,
            mode,
            isolation,
        };
        recorder.mode_change(&change);
        self.mode_changes.push(change);
    }

    /// The CON lane's watchdog has found the MON lane hung: the CON lane
    /// engages the fail-safe mode itself, from its next sample.
    fn con_fail_safe<R: Recorder>(&mut self, t_s: f64, recorder: &mut R) {
        if self.mode == Mode::FailSafe && self.isolation.lane_hang[Lane::Mon as usize] {
            return;
        }
        let mut isolation = self.isolation;
        isolation.set_lane_hang(Lane::Mon);
        self.mode = Mode::FailSafe;
        self.isolation = isolation;
        self.command_next = LaneCommand {
            fail_safe: true,
            ..self.command_next
        };
        let change = crate::ModeChange {
            time_s: t_s,
            mode: Mode::FailSafe,
            isolation,
        };
        recorder.mode_change(&change);
        self.mode_changes.push(change);
    }

    fn go<R: Recorder>(
        &mut self,
        cfg: &SimConfig<L>,
        profile: &CommandProfile,
        setup: &Setup,
        recorder: &mut R,
        progress: &mut dyn FnMut(f64),
    ) -> Option<SimError> {
        let epoch = crate::interrupt::epoch();
        let p = &cfg.plant;
        let t_pwm = setup.t_pwm_s;
        let f_pwm = p.drive.pwm_frequency_hz;
        let t_dead = p.drive.dead_time_s.max(0.0);
        let pos_div = u64::from(cfg.control.position_loop_divider);
        let n = setup.n_periods;
        let progress_every = (n / 100).max(1);
        // Duties applied in the current period (computed one period earlier).
        let mut duty_applied = [0.0f64; 3];
        let mut bridges_applied = [BridgeCommand::Pwm; 3];
        let mut theta_demand = profile.sample(0.0);
        let mut rvdt1 = 0.0;
        let rvdt_fs1 = p.sensors.rvdt1.range;
        let rvdt_fs2 = p.sensors.rvdt2.range;
        let mut rvdt1_v = rvdt_secondaries(0.0, rvdt_fs1, false);

        // Countdowns to the next MON, position-loop and progress samples
        // (k % divider without a division per period).
        let (mut to_mon, mut to_pos, mut to_progress) = (0u64, 0u64, 0u64);
        for k in 0..=n {
            let t = k as f64 * t_pwm;
            self.apply_faults(p, setup, k);
            // The period's averaged bridges: for the sensors' outputs and,
            // in averaged fidelity, the plant step (the duties and the
            // commands change only after it).
            let avg: [Bridge; 3] = core::array::from_fn(|k| match bridges_applied[k] {
                BridgeCommand::Pwm => Bridge::Averaged(duty_applied[k]),
                BridgeCommand::Off => Bridge::Off,
                BridgeCommand::Short => Bridge::Freewheel,
            });
            let y = self.prepared.outputs(&self.plant, &avg);

            let mon_sample = to_mon == 0;
            let pos_sample = to_pos == 0;
            to_mon = if mon_sample {
                setup.mon_divider - 1
            } else {
                to_mon - 1
            };
            to_pos = if pos_sample { pos_div - 1 } else { to_pos - 1 };
            if pos_sample || mon_sample {
                theta_demand = self.cursor.sample(profile, t);
                // RVDT1 is converted at the position-loop rate, the only
                // rate that reads it (and for the recorder's row): from its
                // secondaries where a winding is open.
                let (r, open) = self
                    .sensors
                    .get(SensorId::Rvdt1)
                    .read_windings(y.theta_lever_rad, t);
                rvdt1_v = rvdt_secondaries(r, rvdt_fs1, open);
                rvdt1 = if open {
                    rvdt_position(rvdt1_v, rvdt_fs1)
                } else {
                    r
                };
            }

            // CON-lane sensors, sampled at the period start. The current
            // sensors carry the phase-line currents (a shorted coil's current
            // circulates inside the motor, see `ema_plant::line_currents_a`).
            let i_line = ema_plant::line_currents_a(&self.plant, &self.faults);
            let s = &mut self.sensors;
            // The resolver: its angle, or, with the sine winding open, the
            // angle the converter makes of a zero sine.
            let (resolver, resolver_open) =
                s.get(SensorId::Resolver).read_windings(y.theta_m_rad, t);
            let m = ConMeasurements {
                i_abc_a: [
                    s.get(SensorId::CsA1).read(i_line[0], t),
                    s.get(SensorId::CsB1).read(i_line[1], t),
                    s.get(SensorId::CsC1).read(i_line[2], t),
                ],
                theta_resolver_rad: if resolver_open {
                    0.0f64.atan2(resolver.cos())
                } else {
                    resolver
                },
                theta_rvdt1_rad: rvdt1,
                rvdt1_v,
                supply_v: s.get(SensorId::Svs).read(y.v_bus_v, t),
                theta_rvdt2_link_rad: self.lanes.rvdt2_for_con,
                rvdt2_link_stamp: self.lanes.rvdt2_stamp,
            };

            if mon_sample {
                // The plant's state, checked where it is recorded: a
                // configuration that makes the model unstable stops the run
                // at the first non-finite sample rather than recording it.
                let finite = y.theta_lever_rad.is_finite()
                    & y.theta_surface_rad.is_finite()
                    & y.omega_m_rad_s.is_finite()
                    & y.i_abc_a.iter().all(|i| i.is_finite())
                    & y.psu_temp_c.is_finite();
                if !finite {
                    return Some(SimError::Diverged {
                        time_s: k as f64 / f_pwm,
                    });
                }
                let (r2, open2) = self
                    .sensors
                    .get(SensorId::Rvdt2)
                    .read_windings(y.theta_lever_rad, t);
                let rvdt2_v = rvdt_secondaries(r2, rvdt_fs2, open2);
                let rvdt2 = if open2 {
                    rvdt_position(rvdt2_v, rvdt_fs2)
                } else {
                    r2
                };
                // The MON lane's other sensors (for the record: the PTMs use
                // RVDT2 and the SVS only). Each has its own noise stream, so
                // these readings shift no other sensor's draws.
                let s = &mut self.sensors;
                let cs2 = [
                    s.get(SensorId::CsA2).read(i_line[0], t),
                    s.get(SensorId::CsB2).read(i_line[1], t),
                    s.get(SensorId::CsC2).read(i_line[2], t),
                ];
                let vs = [
                    s.get(SensorId::VsA).read(y.v_coil_abc_v[0], t),
                    s.get(SensorId::VsB).read(y.v_coil_abc_v[1], t),
                    s.get(SensorId::VsC).read(y.v_coil_abc_v[2], t),
                ];
                let ts_reading = s.get(SensorId::Ts).read(y.psu_temp_c, t);
                // The cross-lane link: a frame per MON sample while the
                // link lives; its buffer as the CON lane last wrote it.
                let lanes = &mut self.lanes;
                if !lanes.link_lost {
                    let f = &mut lanes.frame;
                    f.seq = f.seq.wrapping_add(1);
                    if !lanes.con_hung {
                        f.con_alive = f.con_alive.wrapping_add(1);
                        f.i_con_abc_a = m.i_abc_a;
                        f.rvdt1_v = rvdt1_v;
                        f.resolver_sc = resolver_outputs(resolver, resolver_open);
                        f.i_demand_abc_a = self.con_out.i_abc_ref_a;
                        f.v_demand_abc_v = self.con_out.v_abc_v;
                    }
                    if !lanes.mon_hung {
                        lanes.mon_alive = lanes.mon_alive.wrapping_add(1);
                        lanes.rvdt2_for_con = rvdt2;
                        lanes.rvdt2_stamp = lanes.mon_alive;
                    }
                }
                let frame = lanes.frame;
                // The MON lane's feedback: RVDT2, or RVDT1 over the link
                // once RVDT2 is isolated.
                let feedback = if self.isolation.sensor_fault(Sensor::Rvdt2).is_some() {
                    rvdt_position(frame.rvdt1_v, rvdt_fs1)
                } else {
                    rvdt2
                };
                let inputs = MonInputs {
                    theta_demand_rad: theta_demand,
                    theta_feedback_rad: feedback,
                    supply_v: m.supply_v,
                    i_abc_a: cs2,
                    v_abc_v: vs,
                    psu_temp_c: ts_reading,
                    i_demand_abc_a: frame.i_demand_abc_a,
                    v_demand_abc_v: frame.v_demand_abc_v,
                    rvdt2_v,
                    link_seq: f64::from(frame.seq),
                    con_alive: f64::from(frame.con_alive),
                    i_con_abc_a: frame.i_con_abc_a,
                    rvdt1_v: frame.rvdt1_v,
                    resolver_sc: frame.resolver_sc,
                };
                let mon_runs = !self.lanes.mon_hung;
                if mon_runs {
                    self.last_outputs = self.monitors.step(&mut self.states, &inputs);
                }
                let outputs = self.last_outputs;
                // The recorded time is `k / f_pwm`, the double nearest the
                // exact instant (`k * T_pwm` is off by an ulp: 0.172 would
                // print as 0.17200000000000001); the loop's own `t` is
                // unchanged, so the simulation is too.
                let t_rec = k as f64 / f_pwm;
                for (first, o) in self.first_flag_s.iter_mut().zip(outputs.as_ref()) {
                    if o.flag && first.is_none() {
                        *first = Some(t_rec);
                    }
                }
                let row = SampleRow {
                    time_s: t_rec,
                    theta_demand_rad: theta_demand,
                    theta_surface_rad: y.theta_surface_rad,
                    theta_rvdt1_rad: m.theta_rvdt1_rad,
                    theta_rvdt2_rad: rvdt2,
                    motor_speed_rad_s: y.omega_m_rad_s,
                    i_a_a: y.i_abc_a[0],
                    i_b_a: y.i_abc_a[1],
                    i_c_a: y.i_abc_a[2],
                    supply_voltage_v: m.supply_v,
                    hinge_moment_nm: y.hinge_moment_nm,
                    theta_lever_rad: y.theta_lever_rad,
                    cs_a1_a: m.i_abc_a[0],
                    cs_b1_a: m.i_abc_a[1],
                    cs_c1_a: m.i_abc_a[2],
                    resolver_rad: m.theta_resolver_rad,
                    i_a_demand_a: inputs.i_demand_abc_a[0],
                    i_b_demand_a: inputs.i_demand_abc_a[1],
                    i_c_demand_a: inputs.i_demand_abc_a[2],
                    v_a_demand_v: inputs.v_demand_abc_v[0],
                    v_b_demand_v: inputs.v_demand_abc_v[1],
                    v_c_demand_v: inputs.v_demand_abc_v[2],
                    cs_a2_a: cs2[0],
                    cs_b2_a: cs2[1],
                    cs_c2_a: cs2[2],
                    vs_a_v: vs[0],
                    vs_b_v: vs[1],
                    vs_c_v: vs[2],
                    ts_c: ts_reading,
                    rvdt2_va_v: rvdt2_v[0],
                    rvdt2_vb_v: rvdt2_v[1],
                    link_seq: inputs.link_seq,
                    link_con_alive: inputs.con_alive,
                    link_cs_a1_a: frame.i_con_abc_a[0],
                    link_cs_b1_a: frame.i_con_abc_a[1],
                    link_cs_c1_a: frame.i_con_abc_a[2],
                    link_rvdt1_va_v: frame.rvdt1_v[0],
                    link_rvdt1_vb_v: frame.rvdt1_v[1],
                    link_resolver_sin: frame.resolver_sc[0],
                    link_resolver_cos: frame.resolver_sc[1],
                };
                recorder.record(&row, outputs.as_ref());
                if mon_runs {
                    self.mode_logic(t_rec, cfg.fail_safe_on_detection, recorder);
                }
                // The CON lane's watchdog reads the MON lane's alive
                // counter in the frames it receives.
                if !self.lanes.con_hung {
                    let (seq, alive) = (self.lanes.frame.seq, self.lanes.mon_alive);
                    if self.lanes.watchdog.frame(seq, alive) {
                        self.con_fail_safe(t_rec, recorder);
                    }
                }
            }

            if k == n {
                break;
            }
            // A hung CON lane computes nothing: its last outputs stay on
            // the bridges.
            let mut out = if self.lanes.con_hung {
                self.con_out
            } else {
                cfg.control
                    .step_commanded(&mut self.con, &m, theta_demand, &self.command)
            };
            // The fail-safe mode reaches the bridge drivers by the MON
            // lane's own inhibit path too, whatever the CON lane does.
            if self.command.fail_safe {
                out.bridges = [BridgeCommand::Short; 3];
                out.duty_abc = [0.0; 3];
            }
            // The MON lane's command of this sample acts from the CON
            // lane's next sample.
            self.command = self.command_next;

            match cfg.fidelity {
                Fidelity::Averaged if bridges_applied == [BridgeCommand::Pwm; 3] => {
                    self.prepared.step_averaged_flows(
                        &mut self.plant,
                        &duty_applied,
                        t_pwm,
                        &mut self.ledger,
                    );
                    self.plant_steps += 1;
                }
                Fidelity::Averaged => {
                    self.prepared
                        .step_flows(&mut self.plant, &avg, t_pwm, &mut self.ledger);
                    self.plant_steps += 1;
                }
                Fidelity::Switching => {
                    self.switching_period(
                        p,
                        &duty_applied,
                        &bridges_applied,
                        t_pwm,
                        t_dead,
                        y.v_bus_v,
                    );
                }
            }
            duty_applied = out.duty_abc;
            if self.lanes.output_error {
                // The corruption sits between the CON lane's processor and
                // the bridges: the demands it sends over the link are its
                // own.
                // The bridge's two legs swapped: the opposite voltage.
                for (d, b) in duty_applied.iter_mut().zip(&out.bridges) {
                    if *b == BridgeCommand::Pwm {
                        *d = -*d;
                    }
                }
            }
            bridges_applied = out.bridges;
            if !self.lanes.con_hung {
                self.con_out = out;
            }

            if to_progress == 0 {
                progress(k as f64 / n as f64);
                to_progress = progress_every;
            }
            // About every 0.1 s of simulated time.
            if k % 2048 == 0 && crate::interrupt::since(epoch) {
                return Some(SimError::Interrupted);
            }
            to_progress -= 1;
        }
        progress(1.0);
        None
    }

    /// One PWM period in switching fidelity: integrate between consecutive
    /// edges of the three bridges, each interval with its bridge states.
    fn switching_period(
        &mut self,
        p: &ema_plant::PlantParams,
        duty: &[f64; 3],
        commands: &[BridgeCommand; 3],
        t_pwm: f64,
        t_dead: f64,
        v_bus_v: f64,
    ) {
        // A bridge that is off or shorting its coil does not switch: both
        // legs low all period (no edge), and off overrides the state.
        let timings: [BridgeTiming; 3] = core::array::from_fn(|k| match commands[k] {
            BridgeCommand::Pwm => BridgeTiming::new(duty[k], t_pwm),
            BridgeCommand::Off | BridgeCommand::Short => BridgeTiming::STILL,
        });
        let events = Events::new(&timings, t_pwm, t_dead);
        let mut t0 = 0.0;
        for e in events.as_slice() {
            let dt = e.t - t0;
            if dt > 0.0 {
                let mid = t0 + 0.5 * dt;
                let i = self.plant.i_abc_a;
                let bridges = [0, 1, 2].map(|k| match commands[k] {
                    BridgeCommand::Off => Bridge::Off,
                    _ => bridge_state(&timings[k], mid, t_pwm, t_dead, i[k]),
                });
                self.prepared
                    .step_flows(&mut self.plant, &bridges, dt, &mut self.ledger);
                self.plant_steps += 1;
                t0 = e.t;
            }
            // An isolated bridge (its coil shorted) has no edges: the current
            // circulating in the shorted coil does not pass its switches.
            if let Some(phase) = e.edge_phase
                && !ema_plant::bridge_isolated(&self.faults, phase)
            {
                ema_plant::switching_edge(p, &mut self.plant, phase, v_bus_v, &mut self.ledger);
            }
        }
    }

    fn finish<R: Recorder>(
        mut self,
        cfg: &SimConfig<L>,
        setup: &Setup,
        recorder: R,
        wall_s: f64,
    ) -> SimResult<R::Output> {
        let stored_end = ema_plant::stored_energy_j(&cfg.plant, &self.plant, &self.faults);
        let l = &mut self.ledger;
        l.stored_change_j = stored_end - self.stored_start_j;
        l.close();
        let simulated_s = setup.n_periods as f64 / cfg.plant.drive.pwm_frequency_hz;
        SimResult {
            mode_changes: std::mem::take(&mut self.mode_changes),
            record: recorder.finish(),
            energy: self.ledger,
            first_flags: setup
                .monitors
                .iter()
                .zip(&self.first_flag_s)
                .map(|(m, &time_s)| FirstFlag {
                    monitor: m.name,
                    label: m.label,
                    time_s,
                })
                .collect(),
            stats: RunStats {
                simulated_s,
                wall_s,
                real_time_factor: if wall_s > 0.0 {
                    simulated_s / wall_s
                } else {
                    f64::INFINITY
                },
                plant_steps: self.plant_steps,
            },
        }
    }
}
