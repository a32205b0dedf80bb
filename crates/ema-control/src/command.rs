//! What the MON lane commands the CON lane over the cross-lane link, and
//! what the CON lane commands each bridge: the interface of the
//! fault-tolerant drive ([`crate::reconfig`]).

/// What one bridge does in the next PWM period.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BridgeCommand {
    /// Pulse-width modulated at its duty.
    #[default]
    Pwm,
    /// All four switches off: the coil is disconnected (its current, if
    /// any, decays through the body diodes).
    Off,
    /// Both low-side switches on: the coil is shorted through the bridge.
    Short,
}

/// What the MON lane commands the CON lane over the cross-lane link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LaneCommand {
    /// Which coils the CON lane may drive (false: isolated, bridge off).
    pub coil_enabled: [bool; 3],
    /// Which isolated coils are shorted: their current circulates inside
    /// the motor and brakes it, which the coils left compensate
    /// ([`crate::reconfig`]).
    pub coil_shorted: [bool; 3],
    /// The fail-safe mode: every bridge shorts its coil.
    pub fail_safe: bool,
    /// RVDT1 is isolated: the position loop reads the resolver-derived
    /// lever position anchored to RVDT2's readings over the link
    /// ([`crate::ControlParams::step_commanded`]).
    pub position_from_rvdt2: bool,
    /// RVDT2 is isolated: its readings no longer move the anchor (which
    /// holds: the gearbox is rigid).
    pub rvdt2_lost: bool,
}

impl Default for LaneCommand {
    fn default() -> Self {
        Self::NORMAL
    }
}

impl LaneCommand {
    /// Normal operation: every coil driven.
    pub const NORMAL: Self = Self {
        coil_enabled: [true; 3],
        coil_shorted: [false; 3],
        fail_safe: false,
        position_from_rvdt2: false,
        rvdt2_lost: false,
    };

    /// True when the healthy three-phase FOC runs (every coil enabled, not
    /// fail-safe).
    #[inline]
    pub fn is_normal(&self) -> bool {
        !self.fail_safe && self.coil_enabled == [true; 3]
    }
}
