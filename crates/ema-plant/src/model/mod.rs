//! The plant's equations and their integration.
//!
//! # State and conventions
//!
//! - Phase `k` (0, 1, 2 = a, b, c) sits at `theta_k = theta_e - k 2 pi / 3`,
//!   `theta_e = p theta_m`. The magnet flux linked by coil `k` is
//!   `lambda cos(theta_k)` (d axis on the magnet at `theta_e = 0`), so its
//!   back-EMF is `e_k = -omega_e lambda sin(theta_k)` and the torque is
//!   `T_em = sum e_k i_k / omega_m = -p lambda sum sin(theta_k) i_k`, which is
//!   `1.5 p lambda i_q` with the amplitude-invariant Park transform
//!   `i_q = -(2/3) sum i_k sin(theta_k)`, `i_d = (2/3) sum i_k cos(theta_k)`.
//! - The coils are isolated (each on its own full H-bridge, no star point),
//!   so the three currents are independent: `L di_k/dt = u_k - R i_k - e_k`.
//! - The lever turns with the motor through a rigid gearbox:
//!   `theta_lever = theta_m / tau_g`. The surface is behind the first mode
//!   (spring-damper) and the hinge freeplay; the end stops act on the lever.
//!
//! # Integrator
//!
//! An explicit Runge-Kutta scheme on the whole state (three currents, motor
//! angle and speed, surface angle and speed, PSU temperature) *and* on the
//! ten power terms of the energy ledger, so the ledger is integrated by the
//! same scheme as the states and the balance closes to the scheme's error on
//! the quadratic stored energy (see the energy-balance tests). The default
//! is Heun's method (second order, two evaluations per sub-step); classic
//! RK4 is the reference (`solver.scheme = "rk4"`). An interval is split into
//! equal sub-steps no longer than `solver.max_substep_s` (50 us by default:
//! one sub-step per PWM period in averaged fidelity, one per edge interval
//! in switching fidelity, so a short interval costs one sub-step).
//! `PlantParams::stiffness_bound_per_s` bounds the stiffest eigenvalue and
//! validation keeps `h |lambda|` below 90 % of the scheme's real-axis
//! stability limit (2 for Heun, 2.785 for RK4).
//!
//! The right-hand side is continuous everywhere except at one place, the
//! body diodes of an Off bridge, which are handled as an event: within a
//! sub-step the conduction direction is frozen; when the current would cross
//! zero, the sub-step is cut at the linearly interpolated crossing, the
//! current is set to exactly zero (the energy of the tiny remainder is booked
//! as diode loss) and the rest of the sub-step runs with the coil open. The
//! current therefore reaches zero and stays there, without chattering.
//!
//! # Files
//!
//! `state` (the state and the types the loop exchanges, the flat state and
//! power vectors), `coefficients` (the equations' coefficients of one call),
//! `electrical` and `mechanical` (the two parts of the right-hand side),
//! `faults` (the faults' discrete effects), `integration` (the schemes, the
//! sub-steps, the step) and `outputs` (what the sensors look at). The
//! dependencies run one way: `state`, `coefficients`, `mechanical`,
//! `electrical`, then `faults` and `outputs`, then `integration`.

mod coefficients;
mod electrical;
mod faults;
mod integration;
mod mechanical;
mod outputs;
mod state;

pub use electrical::{
    back_emf_v, bridge_isolated, bus_current_a, electrical_angle, electromagnetic_torque_nm,
    switching_edge,
};
pub use integration::{PreparedPlant, step, stored_energy_j};
pub use outputs::outputs;
pub use state::{Bridge, PlantFaults, PlantOutputs, PlantState};
