//! The plant's instantaneous true outputs ([`PlantOutputs`]): what the
//! sensors look at, the coil terminal voltages and the bus voltage for any
//! bridge state and fault.

use crate::model::coefficients::K;
use crate::model::electrical::{Mode, bus, driven, modes, phase_sines};
use crate::model::state::{Bridge, PlantFaults, PlantOutputs, PlantState, to_x};
use crate::params::PlantParams;
use ema_num::sin_cos;

/// Instantaneous true outputs (what the sensors look at).
pub fn outputs(
    p: &PlantParams,
    s: &PlantState,
    bridges: &[Bridge; 3],
    f: &PlantFaults,
) -> PlantOutputs {
    outputs_k(&K::new(p, f, s.jam_theta_m_rad.is_some()), f, s, bridges)
}

#[inline]
pub(super) fn outputs_k(
    k: &K,
    f: &PlantFaults,
    s: &PlantState,
    bridges: &[Bridge; 3],
) -> PlantOutputs {
    let (v, v_bus) = if let Some(d) = driven(bridges, f) {
        // Every coil conducts: the bridge outputs, no angle needed.
        let mut i_bus = 0.0;
        for (a, ii) in d.a.iter().zip(s.i_abc_a) {
            i_bus += a * ii;
        }
        let v_bus = k.v_src - k.r_src * i_bus;
        let mut v = [0.0; 3];
        for ((v, a), ii) in v.iter_mut().zip(d.a).zip(s.i_abc_a) {
            *v = a * v_bus - k.r2on * ii;
        }
        (v, v_bus)
    } else {
        coil_voltages(k, f, s, bridges)
    };
    PlantOutputs {
        theta_lever_rad: s.theta_m_rad * k.inv_tau,
        theta_surface_rad: s.theta_s_rad,
        theta_m_rad: s.theta_m_rad,
        omega_m_rad_s: s.omega_m_rad_s,
        i_abc_a: s.i_abc_a,
        v_coil_abc_v: v,
        v_bus_v: v_bus,
        hinge_moment_nm: k.k_a * s.theta_s_rad + k.h0,
        psu_temp_c: s.psu_temp_c,
    }
}

/// Coil terminal voltages and bus voltage for any coil modes.
fn coil_voltages(k: &K, f: &PlantFaults, s: &PlantState, bridges: &[Bridge; 3]) -> ([f64; 3], f64) {
    let x = to_x(s);
    let (sn0, cs0) = sin_cos(k.p * s.theta_m_rad);
    let sn = phase_sines(sn0, cs0);
    let m = modes(k, bridges, f, &x, &sn);
    let (_, v_bus) = bus(k, &m, s.i_abc_a);
    let we = k.p * s.omega_m_rad_s;
    let mut v = [0.0; 3];
    for ph in 0..3 {
        let i = s.i_abc_a[ph];
        v[ph] = match m[ph] {
            Mode::Drive { a, .. } => a * v_bus - k.r2on * i,
            Mode::Diode { sigma } => -sigma * (v_bus + k.vd2),
            Mode::Blocked => -we * k.lambda * sn[ph],
            Mode::Short => 0.0,
            Mode::Open => match bridges[ph] {
                Bridge::Averaged(d) if d.is_finite() => d.clamp(-1.0, 1.0) * v_bus,
                Bridge::Positive => v_bus,
                Bridge::Negative => -v_bus,
                _ => 0.0,
            },
        };
    }
    (v, v_bus)
}
