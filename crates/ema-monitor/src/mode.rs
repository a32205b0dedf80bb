//! The MON lane's mode logic: the architecture of the paper's conclusion,
//! in which the PTMs detect and the other monitors isolate.
//!
//! - `Normal`: nothing detected, nothing isolated.
//! - `FailOperative`: a coil isolated (one, or two: the drive runs on the
//!   coils left, [`crate::Isolation::lost_coils`] tells the CON lane which
//!   to switch off), no PTM flag.
//! - `FailSafe`: a PTM's flag (the actuator no longer tracks its demand,
//!   whatever the cause), or a fault no reconfiguration tolerates (all
//!   three coils lost). Every bridge shorts its coil, so the motor damps
//!   the surface, which floats under the aerodynamic load. Latched: only a
//!   reset of the lane leaves it.
//!
//! The PTMs decide the fail-safe engagement; the isolation names the fault.
//! A coil fault that leaves the actuator tracking is tolerated (the drive
//! reconfigures, the mode is fail-operative); one that does not is caught
//! by the PTMs, as the paper's Table 2 measures.

/// The faults the MON lane has isolated (latched), as the isolating
/// monitors name them: per coil, open or shorted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct Isolation {
    /// Coils isolated as open, `[a, b, c]`.
    pub open_coil: [bool; 3],
    /// Coils isolated as shorted.
    pub short_coil: [bool; 3],
}

impl Isolation {
    /// Nothing isolated.
    pub const NONE: Self = Self {
        open_coil: [false; 3],
        short_coil: [false; 3],
    };

    /// True when nothing is isolated.
    #[must_use]
    #[inline]
    pub fn is_none(&self) -> bool {
        *self == Self::NONE
    }

    /// Marks coil `k` (0..3) open; any other `k` is ignored.
    pub fn set_open_coil(&mut self, k: usize) {
        if let Some(c) = self.open_coil.get_mut(k) {
            *c = true;
        }
    }

    /// Marks coil `k` (0..3) shorted; any other `k` is ignored.
    pub fn set_short_coil(&mut self, k: usize) {
        if let Some(c) = self.short_coil.get_mut(k) {
            *c = true;
        }
    }

    /// What both name.
    #[must_use]
    #[inline]
    pub fn union(&self, other: &Self) -> Self {
        let or = |a: [bool; 3], b: [bool; 3]| [a[0] | b[0], a[1] | b[1], a[2] | b[2]];
        Self {
            open_coil: or(self.open_coil, other.open_coil),
            short_coil: or(self.short_coil, other.short_coil),
        }
    }

    /// The coils lost (open or shorted), `[a, b, c]`.
    #[must_use]
    #[inline]
    pub fn lost_coils(&self) -> [bool; 3] {
        let (o, s) = (self.open_coil, self.short_coil);
        [o[0] | s[0], o[1] | s[1], o[2] | s[2]]
    }

    /// How many coils are lost.
    #[must_use]
    #[inline]
    pub fn lost_coil_count(&self) -> usize {
        let [a, b, c] = self.lost_coils();
        usize::from(a) + usize::from(b) + usize::from(c)
    }
}

/// The actuator's operating mode.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Mode {
    /// Nothing detected, nothing isolated.
    #[default]
    Normal,
    /// A coil lost and the drive reconfigured on those left.
    FailOperative,
    /// Every bridge off and every coil shorted: the surface floats, damped.
    FailSafe,
}

impl Mode {
    /// Its name in files: `normal`, `fail_operative`, `fail_safe`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Mode::Normal => "normal",
            Mode::FailOperative => "fail_operative",
            Mode::FailSafe => "fail_safe",
        }
    }

    /// Every mode, in order of severity.
    pub const ALL: [Mode; 3] = [Mode::Normal, Mode::FailOperative, Mode::FailSafe];

    /// The mode after `self` given whether a detector (PTM) has flagged
    /// and what is isolated (module doc). Fail-safe is latched.
    #[must_use]
    #[inline]
    pub fn next(self, detected: bool, isolation: &Isolation) -> Mode {
        let lost = isolation.lost_coil_count();
        if self == Mode::FailSafe || detected || lost >= 3 {
            Mode::FailSafe
        } else if lost > 0 {
            Mode::FailOperative
        } else {
            Mode::Normal
        }
    }
}

impl core::fmt::Display for Mode {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn iso(open: &[usize], short: &[usize]) -> Isolation {
        let mut i = Isolation::NONE;
        for &k in open {
            i.set_open_coil(k);
        }
        for &k in short {
            i.set_short_coil(k);
        }
        i
    }

    #[test]
    fn every_transition() {
        let none = Isolation::NONE;
        // normal -> normal, -> fail_operative, -> fail_safe (PTM, or all coils).
        assert_eq!(Mode::Normal.next(false, &none), Mode::Normal);
        assert_eq!(
            Mode::Normal.next(false, &iso(&[1], &[])),
            Mode::FailOperative
        );
        assert_eq!(
            Mode::Normal.next(false, &iso(&[], &[2])),
            Mode::FailOperative
        );
        assert_eq!(Mode::Normal.next(true, &none), Mode::FailSafe);
        assert_eq!(
            Mode::Normal.next(false, &iso(&[0, 1], &[2])),
            Mode::FailSafe
        );
        // fail_operative -> fail_operative (a second coil), -> fail_safe.
        let one = iso(&[0], &[]);
        assert_eq!(Mode::FailOperative.next(false, &one), Mode::FailOperative);
        assert_eq!(
            Mode::FailOperative.next(false, &iso(&[0], &[1])),
            Mode::FailOperative
        );
        assert_eq!(Mode::FailOperative.next(true, &one), Mode::FailSafe);
        // fail_safe is latched.
        assert_eq!(Mode::FailSafe.next(false, &none), Mode::FailSafe);
        assert_eq!(
            Mode::ALL.map(Mode::name),
            ["normal", "fail_operative", "fail_safe"]
        );
    }
}
