//! The MON lane as flight software instantiates the monitor library: the
//! project's lane (`StandardLane`: the OLM and ILM PTMs, which detect, and
//! the nine isolators of the paper's list and the jam isolator, which name
//! the fault) in `f32` at Table 1, one concrete step per 4 ms sample.
//!
//! `ema-monitor` is generic, so building it alone for the target compiles
//! none of its step code; the code is generated where the types become
//! concrete, as here. CI builds this crate for `thumbv7em-none-eabihf`
//! (Cortex-M4F/M7, single-precision FPU), emits its assembly and refuses
//! any call or panic path in it (`.ci/check-target-code`): the step is
//! straight-line FPU code with no library call and no panic. In `f64` the
//! same step would call the software floating-point routines on this
//! target (`__aeabi_dmul`, ...), so flight software on a single-precision
//! FPU uses `f32`.

#![no_std]
#![cfg_attr(
    not(test),
    deny(
        clippy::indexing_slicing,
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic
    )
)]

use ema_monitor::{
    Isolation, LaneError, LaneParams, Mode, MonInputs, MonLane as Lane, MonitorList, StandardLane,
};

/// The project's lane in `f32`, as flight software flies it.
type Monitors = StandardLane<f32>;

/// What one sample of the lane gives: one output per monitor.
pub type Outputs = <Monitors as MonitorList<f32>>::Outputs;

/// The monitors of the project's lane and their states, as a MON lane
/// holds them: the library's generic lane in `f32`.
#[derive(Debug, Clone, Copy)]
pub struct MonLane {
    lane: Lane<f32, Monitors>,
}

impl MonLane {
    /// The lane at Table 1 and each monitor's defaults, not yet
    /// initialised (the first valid sample, taken with the actuator at
    /// rest, initialises it). Flight software builds it once, at start-up,
    /// and stops there on an error (the defaults are valid: a test checks
    /// it).
    pub fn table1() -> Result<Self, LaneError> {
        let monitors = Monitors::new(&LaneParams::table1(), &Monitors::default_params())?;
        Ok(Self {
            lane: Lane::new(monitors),
        })
    }

    /// One MON-lane sample: every monitor's output, in the lane's order.
    #[inline(never)]
    pub fn step(&mut self, inputs: &MonInputs<f32>) -> Outputs {
        self.lane.step(inputs)
    }

    /// Whether any monitor's flag is raised (latched): a PTM's or an
    /// isolator's. Not the fail-safe trigger: [`MonLane::mode`] is.
    pub fn fault(&self) -> bool {
        self.lane.fault()
    }

    /// The mode after the last sample: `FailSafe` once a PTM has flagged
    /// or a fault no reconfiguration tolerates is isolated (every bridge to
    /// short its coil), `FailOperative` while a tolerated fault is
    /// isolated ([`MonLane::isolation`] names it: a coil's bridge to switch
    /// off, a sensor to drop).
    pub fn mode(&self) -> Mode {
        self.lane.mode()
    }

    /// What the isolators have isolated (latched).
    pub fn isolation(&self) -> Isolation {
        self.lane.isolation()
    }

    /// Raises and latches the PTMs' flags: a detected fault restored from
    /// non-volatile memory after a restart ([`ema_monitor::Ptm::latch`]).
    pub fn latch(&mut self) {
        self.lane.latch();
    }

    /// Clears every monitor (with the actuator at rest: see
    /// [`ema_monitor::Ptm::step`]).
    #[inline(never)]
    pub fn reset(&mut self) {
        self.lane.reset();
    }

    /// A warm restart in flight: starts the two PTMs (the lane's first two
    /// monitors) on the moving actuator at position `theta_feedback`, rad,
    /// and supply `supply_v`, V, of the last sample taken, and the speed
    /// from the last two consecutive, valid feedback samples, rad/s;
    /// [`MonLane::step`] then takes the samples after it
    /// ([`ema_monitor::Ptm::start_moving`]). Counters and flags are kept:
    /// a flag latched before (restored with [`MonLane::latch`]) stays
    /// raised. `false` if an input is bad: nothing changes, and the next
    /// valid sample starts the PTMs at rest.
    #[inline(never)]
    pub fn restart_moving(&mut self, theta_feedback: f32, omega_rad_s: f32, supply_v: f32) -> bool {
        let monitors = *self.lane.monitors();
        let mut states = *self.lane.states();
        let ok = monitors
            .0
            .start_moving(&mut states.0, theta_feedback, omega_rad_s, supply_v)
            && monitors
                .1
                .start_moving(&mut states.1, theta_feedback, omega_rad_s, supply_v);
        if ok {
            *self.lane.states_mut() = states;
        }
        ok
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sample `k` of an actuator at rest, the demand at `demand`: every
    /// input the lane reads finite, the link's frames arriving, the TS and
    /// the SVS noisy (a sensor that never changes is stuck).
    fn at_rest(k: u16, demand: f32) -> MonInputs<f32> {
        let wobble = f32::from(k % 3);
        let mut x = MonInputs::ptm(demand, 0.0, 28.0 + 0.01 * wobble);
        x.i_abc_a = [0.0; 3];
        x.i_con_abc_a = [0.0; 3];
        x.v_abc_v = [0.0; 3];
        x.i_demand_abc_a = [0.0; 3];
        x.v_demand_abc_v = [0.0; 3];
        x.rvdt1_v = [3.0; 2];
        x.rvdt2_v = [3.0; 2];
        x.resolver_sc = [0.0, 1.0];
        x.psu_temp_c = 25.0 + 0.1 * wobble;
        x.link_seq = f32::from(k);
        x.con_alive = f32::from(k);
        x
    }

    #[test]
    fn at_rest_nothing_is_raised() {
        let mut lane = MonLane::table1().expect("Table 1 is valid");
        for k in 0..1000 {
            lane.step(&at_rest(k, 0.0));
        }
        assert!(!lane.fault());
        assert_eq!(lane.mode(), Mode::Normal);
        assert!(lane.isolation().is_none());
    }

    #[test]
    fn inputs_not_given_are_named_lost_not_hidden() {
        // The PTMs' inputs only, every other input NaN: a monitor never
        // lets a non-finite sample hide a fault, so the lane names the
        // sensors it reads NaN from and the link it receives none from;
        // the PTMs, whose inputs are valid, raise nothing, but RVDT2 and
        // the link lost leave the lane without the output's position:
        // fail-safe.
        let mut lane = MonLane::table1().expect("Table 1 is valid");
        for _ in 0..100 {
            lane.step(&MonInputs::ptm(0.0, 0.0, 28.0));
        }
        assert!(lane.fault());
        let i = lane.isolation();
        assert!(i.link_loss);
        assert!(i.sensor_fault(ema_monitor::Sensor::Rvdt2).is_some());
        assert!(i.position_lost());
        assert_eq!(lane.mode(), Mode::FailSafe);
    }

    #[test]
    fn a_jam_under_a_moving_demand_raises_the_fault() {
        let mut lane = MonLane::table1().expect("Table 1 is valid");
        lane.step(&at_rest(0, 0.0));
        assert!(!lane.fault());
        for k in 1..41 {
            lane.step(&at_rest(k, 0.1));
        }
        assert!(lane.fault());
        assert_eq!(lane.mode(), Mode::FailSafe);
        assert!(lane.isolation().is_none(), "a jam isolates no coil");
        lane.reset();
        assert!(!lane.fault());
        lane.latch();
        assert_eq!(lane.mode(), Mode::FailSafe, "latched: fail-safe at once");
        lane.step(&at_rest(41, 0.0));
        assert!(lane.fault());
        // A warm restart keeps a restored latch.
        assert!(lane.restart_moving(0.1, 0.5, 28.0));
        assert!(lane.fault());
        // A bad input changes nothing.
        lane.reset();
        assert!(!lane.restart_moving(f32::NAN, 0.5, 28.0));
        assert!(!lane.fault());
    }
}
