//! The MON lane as flight software instantiates the monitor library: both
//! PTMs in `f32` at Table 1, one concrete step per 4 ms sample.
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

use ema_monitor::{
    LaneParams, MonInputs, MonLane as Lane, MonitorList, MonitorOutput, StandardLane,
};

/// Both monitors and their states, as a MON lane holds them: the
/// library's generic lane on the project's list of monitors, in `f32`.
#[derive(Debug, Clone, Copy)]
pub struct MonLane {
    lane: Lane<f32, StandardLane<f32>>,
}

impl Default for MonLane {
    fn default() -> Self {
        Self::table1()
    }
}

impl MonLane {
    /// Both monitors at Table 1, not yet initialised (the first valid
    /// sample, taken with the actuator at rest, initialises them).
    pub fn table1() -> Self {
        let monitors = StandardLane::<f32>::new(
            &LaneParams::table1(),
            &StandardLane::<f32>::default_params(),
        );
        Self {
            // Table 1 is valid (a test of the library checks it); the
            // fallback is the same lane built without the checks.
            lane: Lane::new(
                monitors.unwrap_or((ema_monitor::OlmPtm::table1(), ema_monitor::IlmPtm::table1())),
            ),
        }
    }

    /// One MON-lane sample: demand and RVDT2 feedback in rad, supply in V;
    /// the OLM's and the ILM's outputs, in the lane's order.
    #[inline(never)]
    pub fn step(
        &mut self,
        theta_demand: f32,
        theta_feedback: f32,
        supply_v: f32,
    ) -> [MonitorOutput<f32>; 2] {
        self.lane
            .step(&MonInputs::ptm(theta_demand, theta_feedback, supply_v))
    }

    /// Whether either monitor's flag is raised (latched).
    pub fn fault(&self) -> bool {
        self.lane.fault()
    }

    /// Raises and latches both flags: a detected fault restored from
    /// non-volatile memory after a restart ([`ema_monitor::Ptm::latch`]).
    pub fn latch(&mut self) {
        self.lane.latch();
    }

    /// Clears both monitors (with the actuator at rest: see
    /// [`ema_monitor::Ptm::step`]).
    #[inline(never)]
    pub fn reset(&mut self) {
        self.lane.reset();
    }

    /// Clears both monitors and starts them on the moving actuator (a warm
    /// restart in flight): position `theta_feedback`, rad, and supply
    /// `supply_v`, V, of the last sample taken, and the speed from the last
    /// two feedback samples, rad/s; [`MonLane::step`] then takes the
    /// samples after it ([`ema_monitor::Ptm::start_moving`]). `false` if an
    /// input is bad (the next valid sample then starts them at rest).
    #[inline(never)]
    pub fn restart_moving(&mut self, theta_feedback: f32, omega_rad_s: f32, supply_v: f32) -> bool {
        self.reset();
        let (olm, ilm) = *self.lane.monitors();
        let states = self.lane.states_mut();
        let o = olm.start_moving(&mut states.0, theta_feedback, omega_rad_s, supply_v);
        let i = ilm.start_moving(&mut states.1, theta_feedback, omega_rad_s, supply_v);
        o && i
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_jam_under_a_moving_demand_raises_the_fault() {
        let mut lane = MonLane::table1();
        lane.step(0.0, 0.0, 28.0);
        assert!(!lane.fault());
        for _ in 0..40 {
            lane.step(0.1, 0.0, 28.0);
        }
        assert!(lane.fault());
        lane.reset();
        assert!(!lane.fault());
        lane.latch();
        lane.step(0.0, 0.0, 28.0);
        assert!(lane.fault());
    }
}
