//! The discrete effects of the faults at the start of an interval: an
//! opened coil loses its current (its field energy booked as copper loss),
//! a jam engages (the rotor's kinetic energy lost in the impact) or holds or
//! releases the lever.
//!
//! The continuous effects are in the equations: a weak magnet and a sagging
//! supply scale the coefficients (`coefficients`), an open or shorted coil
//! sets its mode (`electrical`).

use crate::energy::EnergyLedger;
use crate::model::coefficients::K;
use crate::model::state::{PlantFaults, PlantState};

/// Applies the discrete effects of the faults at the start of an interval:
/// opens coils, engages or releases the jam. Books the energy they destroy.
pub(super) fn apply_faults(k: &K, f: &PlantFaults, s: &mut PlantState, ledger: &mut EnergyLedger) {
    for ph in 0..3 {
        if f.open[ph] && s.i_abc_a[ph] != 0.0 {
            ledger.copper_j += 0.5 * k.l * s.i_abc_a[ph] * s.i_abc_a[ph];
            s.i_abc_a[ph] = 0.0;
        }
    }
    if f.jam {
        match s.jam_theta_m_rad {
            None => {
                ledger.structural_damping_j += 0.5 * k.j_m * s.omega_m_rad_s * s.omega_m_rad_s;
                s.jam_theta_m_rad = Some(s.theta_m_rad);
                s.omega_m_rad_s = 0.0;
            }
            Some(th) => {
                s.theta_m_rad = th;
                s.omega_m_rad_s = 0.0;
            }
        }
    } else {
        s.jam_theta_m_rad = None;
    }
}
