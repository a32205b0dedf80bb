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

use ema_monitor::{IlmPtm, IlmState, OlmPtm, OlmState, PtmOutput, PtmState};

/// Both monitors and their states, as a MON lane holds them.
#[derive(Debug, Clone, Copy)]
pub struct MonLane {
    olm: OlmPtm<f32>,
    ilm: IlmPtm<f32>,
    olm_state: PtmState<f32, OlmState<f32>>,
    ilm_state: PtmState<f32, IlmState<f32>>,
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
        Self {
            olm: OlmPtm::table1(),
            ilm: IlmPtm::table1(),
            olm_state: PtmState::default(),
            ilm_state: PtmState::default(),
        }
    }

    /// One MON-lane sample: demand and RVDT2 feedback in rad, supply in V;
    /// the OLM's and the ILM's outputs.
    #[inline(never)]
    pub fn step(
        &mut self,
        theta_demand: f32,
        theta_feedback: f32,
        supply_v: f32,
    ) -> (PtmOutput<f32>, PtmOutput<f32>) {
        let o = self
            .olm
            .step(&mut self.olm_state, theta_demand, theta_feedback, supply_v);
        let i = self
            .ilm
            .step(&mut self.ilm_state, theta_demand, theta_feedback, supply_v);
        (o, i)
    }

    /// Whether either monitor's flag is raised (latched).
    pub fn fault(&self) -> bool {
        self.olm_state.flag() || self.ilm_state.flag()
    }

    /// Raises and latches both flags: a detected fault restored from
    /// non-volatile memory after a restart ([`ema_monitor::Ptm::latch`]).
    pub fn latch(&mut self) {
        self.olm.latch(&mut self.olm_state);
        self.ilm.latch(&mut self.ilm_state);
    }

    /// Clears both monitors (with the actuator at rest: see
    /// [`ema_monitor::Ptm::step`]).
    #[inline(never)]
    pub fn reset(&mut self) {
        self.olm.reset(&mut self.olm_state);
        self.ilm.reset(&mut self.ilm_state);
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
        let o = self
            .olm
            .start_moving(&mut self.olm_state, theta_feedback, omega_rad_s, supply_v);
        let i = self
            .ilm
            .start_moving(&mut self.ilm_state, theta_feedback, omega_rad_s, supply_v);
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
