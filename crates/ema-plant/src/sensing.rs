//! Where the current sensors sit.

use crate::model::{PlantFaults, PlantState, bridge_isolated};

/// Current in each phase line, A: what the phase-current sensors (CS*1 for
/// the CON lane, CS*2 for the MON lane) carry.
///
/// The sensors sit in the actuator control unit, in series with each phase
/// line between its H-bridge and the motor connector (paper, Figure 2). A
/// short-circuit fault is a short across a coil's terminals inside the
/// motor: the coil's current then circulates through the short, inside the
/// motor, while the drive's protection isolates that phase's bridge, so the
/// line and its sensors carry no current. Otherwise the line current is the
/// coil current (an open coil carries none).
#[inline]
pub fn line_currents_a(s: &PlantState, f: &PlantFaults) -> [f64; 3] {
    if f.short == [false; 3] {
        // No bridge isolated (the usual case): one test for the three lines.
        return s.i_abc_a;
    }
    core::array::from_fn(|k| {
        if bridge_isolated(f, k) {
            0.0
        } else {
            s.i_abc_a[k]
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::PlantParams;

    #[test]
    fn a_shorted_coil_circulates_inside_the_motor() {
        let p = PlantParams::default();
        let mut s = PlantState::at_rest(&p, 0.0);
        s.i_abc_a = [0.3, -0.2, -0.1];
        let healthy = PlantFaults::default();
        assert_eq!(line_currents_a(&s, &healthy), s.i_abc_a);
        let mut f = healthy;
        f.short[1] = true;
        assert_eq!(line_currents_a(&s, &f), [0.3, 0.0, -0.1]);
    }
}
