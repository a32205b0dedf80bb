//! Open-loop drives and helpers shared by the tests.

use std::f64::consts::PI;

use ema_plant::{
    Bridge, EnergyLedger, PlantFaults, PlantParams, PlantState, electrical_angle, step,
    switching_edge,
};

/// Averaged duties applying the voltage vector `(m_d, m_q)` (fractions of
/// the bus) in the rotor frame, through the inverse amplitude-invariant
/// Park transform `u_k = u_d cos(theta_k) - u_q sin(theta_k)`, at the angle
/// the rotor has in the middle of the coming interval `dt_s` (the phase
/// advance a real drive applies for its zero-order hold).
pub fn rotor_frame_duties(
    p: &PlantParams,
    s: &PlantState,
    m_d: f64,
    m_q: f64,
    dt_s: f64,
) -> [f64; 3] {
    let th = electrical_angle(p, s) + f64::from(p.motor.pole_pairs) * s.omega_m_rad_s * 0.5 * dt_s;
    let mut d = [0.0; 3];
    for (k, dk) in d.iter_mut().enumerate() {
        let a = th - k as f64 * 2.0 * PI / 3.0;
        *dk = m_d * a.cos() - m_q * a.sin();
    }
    d
}

/// The same as averaged bridges.
pub fn averaged(d: [f64; 3]) -> [Bridge; 3] {
    [
        Bridge::Averaged(d[0]),
        Bridge::Averaged(d[1]),
        Bridge::Averaged(d[2]),
    ]
}

/// `(i_d, i_q)` of the amplitude-invariant Park transform, A.
pub fn dq(p: &PlantParams, s: &PlantState) -> (f64, f64) {
    let th = electrical_angle(p, s);
    let (mut id, mut iq) = (0.0, 0.0);
    for k in 0..3 {
        let a = th - k as f64 * 2.0 * PI / 3.0;
        id += 2.0 / 3.0 * s.i_abc_a[k] * a.cos();
        iq -= 2.0 / 3.0 * s.i_abc_a[k] * a.sin();
    }
    (id, iq)
}

/// The reference actuator without end stops in reach, without aero load and
/// without freeplay (an unloaded surface would otherwise rattle in the dead
/// band, which has no damping, and keep the speed from settling exactly).
pub fn free_params() -> PlantParams {
    let mut p = PlantParams::default();
    p.structure.theta_sat_rad = 1.0e4;
    p.structure.freeplay_half_width_rad = 0.0;
    p.aero.dynamic_pressure_pa = 0.0;
    p
}

/// Runs `n` intervals of `dt_s`, with the bridges chosen by `drive(t, s)`
/// (`t` from the start of this call).
pub fn run(
    p: &PlantParams,
    s: &mut PlantState,
    f: &PlantFaults,
    ledger: &mut EnergyLedger,
    dt_s: f64,
    n: usize,
    mut drive: impl FnMut(f64, &PlantState) -> [Bridge; 3],
) {
    for k in 0..n {
        let b = drive(k as f64 * dt_s, s);
        step(p, s, &b, f, dt_s, ledger);
    }
}

/// One PWM period of the switching fidelity for duties `d`: each bridge
/// applies `sign(d) V_bus` for `|d| T` centred in the period and freewheels
/// otherwise, with `dead_time_s` of `Off` before each change of state.
/// Edges are booked with `switching_edge`. Returns the number of commutations.
pub fn switching_period(
    p: &PlantParams,
    s: &mut PlantState,
    f: &PlantFaults,
    ledger: &mut EnergyLedger,
    d: [f64; 3],
    dead_time_s: f64,
) -> usize {
    let t_pwm = 1.0 / p.drive.pwm_frequency_hz;
    // Times of each bridge's two changes of state within the period.
    let mut events: Vec<(f64, usize, Bridge)> = Vec::with_capacity(12);
    let mut state = [Bridge::Freewheel; 3];
    for k in 0..3 {
        let dk = d[k].clamp(-1.0, 1.0);
        let on = if dk >= 0.0 {
            Bridge::Positive
        } else {
            Bridge::Negative
        };
        let w = dk.abs() * t_pwm;
        if w >= t_pwm {
            state[k] = on;
            continue;
        }
        if w <= 0.0 {
            continue;
        }
        let t_on = 0.5 * (t_pwm - w);
        let t_off = t_on + w;
        for (t, to) in [(t_on, on), (t_off, Bridge::Freewheel)] {
            if dead_time_s > 0.0 {
                events.push((t - dead_time_s, k, Bridge::Off));
            }
            events.push((t, k, to));
        }
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut t = 0.0;
    let mut edges = 0;
    for (te, k, to) in events {
        if te > t {
            step(p, s, &state, f, te - t, ledger);
            t = te;
        }
        // One commutation per change of conducting state: the dead-time Off
        // before it is part of the same commutation.
        if to != Bridge::Off {
            let v_bus = ema_plant::outputs(p, s, &state, f).v_bus_v;
            switching_edge(p, s, k, v_bus, ledger);
            edges += 1;
        }
        state[k] = to;
    }
    if t_pwm > t {
        step(p, s, &state, f, t_pwm - t, ledger);
    }
    edges
}
