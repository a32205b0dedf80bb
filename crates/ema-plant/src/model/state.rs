//! The plant's state and the types the loop exchanges with it: the state
//! ([`PlantState`]), the faults acting on the physics ([`PlantFaults`]),
//! what each H-bridge applies ([`Bridge`]) and the true outputs the sensors
//! look at ([`PlantOutputs`]).
//!
//! Also the flat state vector the integrator works on (the state's eight
//! numbers, and the ten power terms of the ledger), with its indices: one
//! array, so that a Runge-Kutta stage is a loop over it.

use crate::params::PlantParams;

/// Plain-data state of the plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantState {
    /// Coil currents, phases a, b, c, A.
    pub i_abc_a: [f64; 3],
    /// Motor shaft (mechanical) angle, rad; lever angle = `theta_m / tau_g`.
    pub theta_m_rad: f64,
    /// Motor shaft speed, rad/s.
    pub omega_m_rad_s: f64,
    /// Surface angle (beyond the freeplay and the first mode), rad.
    pub theta_s_rad: f64,
    /// Surface speed, rad/s.
    pub omega_s_rad_s: f64,
    /// PSU temperature, degC.
    pub psu_temp_c: f64,
    /// Motor angle at which a jam engaged, rad (`None` while free).
    pub jam_theta_m_rad: Option<f64>,
}

impl PlantState {
    /// At rest with the lever at `theta_lever_rad`: no current, no motion,
    /// the surface at its static equilibrium under the hinge moment (through
    /// the first-mode spring and the freeplay), the PSU at ambient.
    pub fn at_rest(p: &PlantParams, theta_lever_rad: f64) -> Self {
        Self {
            i_abc_a: [0.0; 3],
            theta_m_rad: theta_lever_rad * p.gearbox.ratio,
            omega_m_rad_s: 0.0,
            theta_s_rad: surface_equilibrium_rad(p, theta_lever_rad),
            omega_s_rad_s: 0.0,
            psu_temp_c: p.thermal.ambient_temp_c,
            jam_theta_m_rad: None,
        }
    }

    /// Lever (gearbox output) angle, rad.
    pub fn theta_lever_rad(&self, p: &PlantParams) -> f64 {
        self.theta_m_rad / p.gearbox.ratio
    }
}

/// Surface angle in static equilibrium with the lever at `theta_l`:
/// `k dz(theta_l - theta_s) + H(theta_s) = 0`, `dz` the freeplay dead zone.
fn surface_equilibrium_rad(p: &PlantParams, theta_l: f64) -> f64 {
    let k = p.structure.first_mode_stiffness_nm_per_rad;
    let b = p.structure.freeplay_half_width_rad;
    let g = p.hinge_moment_gradient_nm_per_rad();
    let h0 = p.aero.hinge_moment_offset_nm;
    if g == 0.0 && h0 == 0.0 {
        return theta_l;
    }
    // Inside the dead band: H(theta_s) = 0.
    if g != 0.0 {
        let ts = -h0 / g;
        if (theta_l - ts).abs() <= b {
            return ts;
        }
    }
    // In contact on side sigma: k (theta_l - theta_s - sigma b) + g theta_s + h0 = 0.
    for sigma in [1.0, -1.0] {
        let den = k - g;
        if den != 0.0 {
            let ts = (k * (theta_l - sigma * b) + h0) / den;
            let d = theta_l - ts;
            if d * sigma > b {
                return ts;
            }
        }
    }
    theta_l
}

/// Fault state applied to the physics: plain data, set by the loop from
/// its schedule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantFaults {
    /// Open coil per phase: the coil carries no current (its bridge output
    /// is open). Opening a coil that carries current dissipates the coil's
    /// field energy at once (the break arc), booked as copper loss.
    pub open: [bool; 3],
    /// Short coil per phase: the coil's terminals are shorted (coil voltage
    /// 0, so its current is driven by its own back-EMF through R and L); the
    /// drive's protection isolates that phase's bridge, which carries no
    /// current and books no switching loss. `open` wins over `short`.
    pub short: [bool; 3],
    /// Remaining magnet flux fraction (1 = healthy); scales back-EMF and torque.
    pub flux_fraction: f64,
    /// Remaining source-voltage fraction (1 = healthy).
    pub supply_fraction: f64,
    /// Remaining fraction of the PSU's thermal conductance to ambient
    /// (1 = healthy): a degraded cooling path.
    pub cooling_fraction: f64,
    /// Mechanical jam: the lever (and so the motor shaft) is held where it
    /// was when the jam engaged. The rotor's kinetic energy at that instant
    /// is lost in the impact (booked as structural damping); the surface
    /// keeps moving on the first-mode spring. Clearing it releases the lever.
    pub jam: bool,
}

impl Default for PlantFaults {
    fn default() -> Self {
        Self {
            open: [false; 3],
            short: [false; 3],
            flux_fraction: 1.0,
            supply_fraction: 1.0,
            cooling_fraction: 1.0,
            jam: false,
        }
    }
}

/// What one H-bridge applies to its coil over an interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bridge {
    /// Averaged fidelity: mean bridge output over the interval as a fraction
    /// of the bus voltage, in [-1, 1] (clipped; non-finite reads as 0). The
    /// bridge conducts in both directions (synchronous rectification), and
    /// books the period-average switching loss of the four leg commutations
    /// per PWM period of the unipolar modulation (none at |duty| = 1).
    Averaged(f64),
    /// Switching fidelity: +V_bus across the coil (two diagonal switches on).
    Positive,
    /// -V_bus across the coil.
    Negative,
    /// Both low-side (or high-side) switches on: coil shorted through the
    /// bridge, 0 V (freewheel).
    Freewheel,
    /// All four switches off (dead time, or a disabled bridge): the coil
    /// current, if any, flows through the body diodes against the bus
    /// (`-sign(i) (V_bus + 2 V_diode)`) until it reaches zero, then the coil
    /// is open. If the back-EMF exceeds `V_bus + 2 V_diode`, the diodes
    /// conduct the other way (rectification into the bus).
    Off,
}

/// Instantaneous true outputs (what the sensors look at).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantOutputs {
    /// Lever (gearbox output) angle, rad: what the RVDTs measure.
    pub theta_lever_rad: f64,
    /// Surface angle, rad.
    pub theta_surface_rad: f64,
    /// Motor shaft angle (not wrapped), rad: what the resolver measures.
    pub theta_m_rad: f64,
    /// Motor shaft speed, rad/s.
    pub omega_m_rad_s: f64,
    /// Coil currents, A: what the current sensors measure.
    pub i_abc_a: [f64; 3],
    /// Coil terminal voltages (bridge output), V: what the phase-voltage
    /// sensors measure. A conducting bridge gives `a V_bus - 2 R_on i`;
    /// diodes give `-sign(i) (V_bus + 2 V_d)`; an open-circuited coil (Off
    /// bridge at zero current) shows its back-EMF; a shorted coil shows 0;
    /// an open coil shows the bridge's no-load output (0 when Off).
    pub v_coil_abc_v: [f64; 3],
    /// Bus voltage at the drive input, V: what the SVS measures.
    pub v_bus_v: f64,
    /// Aerodynamic hinge moment on the surface, N m.
    pub hinge_moment_nm: f64,
    /// PSU temperature, degC: what the TS measures.
    pub psu_temp_c: f64,
}

/// Indices into the state vector.
pub(super) const TH_M: usize = 3;
pub(super) const W_M: usize = 4;
pub(super) const TH_S: usize = 5;
pub(super) const W_S: usize = 6;
pub(super) const TEMP: usize = 7;
pub(super) const NX: usize = 8;
pub(super) type Xv = [f64; NX];

/// Indices into the power vector (ledger terms, W).
pub(super) const P_SUPPLY: usize = 0;
pub(super) const P_SRC: usize = 1;
pub(super) const P_CU: usize = 2;
pub(super) const P_COND: usize = 3;
pub(super) const P_DIODE: usize = 4;
pub(super) const P_SW: usize = 5;
pub(super) const P_FRIC: usize = 6;
pub(super) const P_GB: usize = 7;
pub(super) const P_DAMP: usize = 8;
pub(super) const P_LOAD: usize = 9;
pub(super) const NP: usize = 10;
pub(super) type Pv = [f64; NP];

pub(super) fn to_x(s: &PlantState) -> Xv {
    [
        s.i_abc_a[0],
        s.i_abc_a[1],
        s.i_abc_a[2],
        s.theta_m_rad,
        s.omega_m_rad_s,
        s.theta_s_rad,
        s.omega_s_rad_s,
        s.psu_temp_c,
    ]
}
