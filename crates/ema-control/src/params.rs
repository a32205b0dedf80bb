//! Parameters of the CON lane: the validated [`ControlParams`], the raw
//! TOML form [`ControlConfig`], and the design rules that derive the gains
//! from the plant's nominal data ([`PlantDesign`]) and the closed-loop
//! targets of Table 1 ([`DesignTargets`]).

use crate::pi::PiGains;
use ema_num::Num;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// An invalid control parameter: names the key (`control.k_w`), what was
/// expected and what was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{key}`: expected {expected}, found {found}")]
pub struct ConfigError {
    /// The offending key, as written in a configuration file (`control.k_w`).
    pub key: String,
    /// What the key must hold (`a finite value > 0`).
    pub expected: String,
    /// What it held.
    pub found: String,
}

impl ConfigError {
    fn new(key: &str, expected: &str, found: impl core::fmt::Display) -> Self {
        Self {
            key: format!("control.{key}"),
            expected: expected.to_string(),
            found: found.to_string(),
        }
    }
}

/// The plant's nominal data the control design needs (design time only: the
/// CON lane never sees the plant state). The control library depends on no
/// plant model: whoever knows the plant (the simulation loop, a rig's
/// configuration) fills this in, so the plant stays the one source of truth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlantDesign {
    /// Motor pole pairs.
    pub pole_pairs: u32,
    /// Phase resistance, ohm.
    pub r_phase_ohm: f64,
    /// Phase self-inductance, H.
    pub l_phase_h: f64,
    /// Permanent-magnet flux linkage per phase (peak), Wb.
    pub flux_linkage_wb: f64,
    /// Motor torque constant `1.5 * pole_pairs * lambda`, N m / A (q-axis current).
    pub torque_constant_nm_per_a: f64,
    /// Gearbox ratio `tau_g` (motor turns per output turn).
    pub gear_ratio: f64,
    /// Output-side equivalent inertia `J_m tau_g^2 + J_a` (eq. 3), kg m^2,
    /// as the motor sees it when driving.
    pub j_eq_kg_m2: f64,
    /// Nominal supply voltage, V.
    pub nominal_supply_v: f64,
    /// Nominal no-load motor speed at the nominal supply, rad/s.
    pub no_load_motor_speed_rad_s: f64,
    /// PWM frequency of the drive, Hz (the current loop samples once per period).
    pub pwm_frequency_hz: f64,
}

/// Closed-loop design targets and rates (Table 1 and the CON-lane timing).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DesignTargets {
    /// Position-loop pole `p_a = K_theta / tau_g` (eq. 8), rad/s.
    pub p_a_rad_s: f64,
    /// Speed-loop pole `p_v = K_w K_t tau_g^2 / J_eq` (eq. 16), rad/s.
    pub p_v_rad_s: f64,
    /// Output acceleration at the current limit, rad/s^2.
    pub alpha_sat_rad_s2: f64,
    /// Current-loop bandwidth `omega_c` (PI zero on the coil pole, so the
    /// loop is first order at `omega_c`), rad/s.
    pub current_bandwidth_rad_s: f64,
    /// Speed-demand limit as a multiple of the nominal no-load motor speed
    /// (above 1, so the voltage, not this limit, bounds the speed).
    pub omega_cmd_margin: f64,
    /// The actuator's rated output rate, rad/s (default Table 1's
    /// `omega_aSAT`, 1.047; infinite for no cap): the CON lane caps the
    /// motor speed demand at `rate_limit_rad_s * tau_g`, so an actuator with
    /// voltage margin moves at its rated rate, not at what the bus allows.
    pub rate_limit_rad_s: f64,
    /// Speed-loop rate, Hz (an integer division of the PWM rate).
    pub speed_loop_rate_hz: f64,
    /// Position-loop rate, Hz (an integer division of the speed-loop rate).
    pub position_loop_rate_hz: f64,
    /// Modulation limit: the dq voltage magnitude is at most `m_max * V_bus`.
    pub m_max: f64,
}

impl Default for DesignTargets {
    /// Table 1 poles and acceleration; 500 Hz current loop, 5 kHz speed
    /// loop, 1 kHz position loop, 1.2 speed-demand margin, `m_max` 0.98.
    fn default() -> Self {
        Self {
            p_a_rad_s: 41.469,
            p_v_rad_s: 207.345,
            alpha_sat_rad_s2: 121.671,
            current_bandwidth_rad_s: TAU * 500.0,
            omega_cmd_margin: 1.2,
            rate_limit_rad_s: 1.047,
            speed_loop_rate_hz: 5_000.0,
            position_loop_rate_hz: 1_000.0,
            m_max: 0.98,
        }
    }
}

/// Validated CON-lane parameters. Every number of the control law is here;
/// `validate` is called once by whoever builds them ([`ControlParams::design`],
/// [`ControlConfig::resolve`] and the simulation loop), after which the
/// controller's step cannot fail.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ControlParams {
    /// Current-loop sample rate, Hz: one sample per PWM period.
    pub sample_rate_hz: f64,
    /// Current-loop samples per speed-loop sample (4: 5 kHz at 20 kHz).
    pub speed_loop_divider: u32,
    /// Current-loop samples per position-loop sample (20: 1 kHz at 20 kHz);
    /// a multiple of `speed_loop_divider`.
    pub position_loop_divider: u32,
    /// Motor pole pairs: electrical angle = `pole_pairs * resolver angle`.
    pub pole_pairs: u32,
    /// Gearbox ratio `tau_g`: the resolver-derived lever position is the
    /// motor angle over it.
    pub gear_ratio: f64,
    /// Gain per RVDT2 reading of the filter that anchors the
    /// resolver-derived lever position to RVDT2 (0.02: a 0.2 s time
    /// constant at the MON lane's 4 ms), in `(0, 1]`.
    pub anchor_gain: f64,
    /// RVDT1's excitation: the sum of its healthy secondaries, V (the
    /// transducer's design data, 6 V; not a configuration key).
    pub rvdt_excitation_v: f64,
    /// The largest break of RVDT1's healthy sum, V (the MON lane's
    /// transducer monitor's default, 0.15 V; not a configuration key).
    pub rvdt_sum_tol_v: f64,
    /// Electrical angle of the d axis at resolver zero, rad (alignment offset).
    pub resolver_offset_rad: f64,
    /// Position-loop gain `K_theta` (eq. 6), motor rad/s per output rad.
    pub k_theta: f64,
    /// Motor speed-demand limit, rad/s.
    pub omega_m_cmd_max_rad_s: f64,
    /// Speed-loop proportional gain `K_w` (eq. 5), A per motor rad/s.
    pub k_w: f64,
    /// Speed-loop integral gain, A per motor rad (0: the paper's proportional law).
    pub k_w_i: f64,
    /// q-axis current limit, A.
    pub i_max_a: f64,
    /// d- and q-axis current PI gains, V/A and V/(A s).
    pub current_dq: PiGains,
    /// Zero-sequence current PI gains, V/A and V/(A s).
    pub current_0: PiGains,
    /// Whether the back-EMF and cross-coupling feed-forward is applied.
    pub decoupling: bool,
    /// Phase inductance used by the cross-coupling feed-forward and the
    /// shorted-coil model ([`crate::reconfig`]), H.
    pub l_phase_h: f64,
    /// Phase resistance used by the shorted-coil model, Ohm.
    pub r_phase_ohm: f64,
    /// Nominal flux linkage used by the back-EMF feed-forward, Wb.
    pub flux_linkage_wb: f64,
    /// Modulation limit: `|v_dq| + |v_0| <= m_max * V_bus_measured`.
    pub m_max: f64,
    /// Which rotor-frame axis the voltage limit serves first: false = d
    /// (default: most speed at the limit), true = q.
    pub q_axis_priority: bool,
    /// Angle advance of the inverse Park transform, in samples of
    /// `omega_e T_s` (1.5: one sample of computational delay plus half a
    /// period to the middle of the period the voltage is applied in).
    pub delay_compensation_samples: f64,
    /// The least plausible SVS reading, V: below it (or not a number) the
    /// SVS is taken as lost and the duties are computed on the nominal
    /// supply ([`ControlParams::bus_voltage_v`]).
    pub v_bus_min_v: f64,
    /// The nominal supply, V: the bus the duties are computed on when the
    /// SVS is lost (the plant's nominal supply).
    pub v_bus_nominal_v: f64,
    /// Corner frequency of a first-order low-pass on the measured speed,
    /// Hz; 0 (the default) for none: the speed is the plain difference of
    /// the resolver angle over the speed period.
    pub speed_filter_hz: f64,
}

impl ControlParams {
    /// Derives every gain and limit from the plant's nominal data and the
    /// design targets, then validates them:
    ///
    /// - `K_theta = p_a tau_g` (eq. 8);
    /// - `K_w = p_v J_eq / (K_t tau_g^2)` (eq. 16);
    /// - `I_max = alpha_sat J_eq / (K_t tau_g)` (eq. 3 at the limit);
    /// - `omega_m_cmd_max = min(omega_cmd_margin * omega_m0, rate_limit * tau_g)`
    ///   (the no-load motor speed with a margin, or the rated rate);
    /// - current PI: `k_p = omega_c L`, `k_i = omega_c R` (the PI zero
    ///   cancels the coil pole `R / L`, leaving a first-order loop at
    ///   `omega_c`), the same for d, q and the zero sequence;
    /// - feed-forward with the nominal `L` and `lambda`.
    pub fn design(d: &PlantDesign, t: &DesignTargets) -> Result<Self, ConfigError> {
        check_pos("p_a_rad_s", t.p_a_rad_s)?;
        check_pos("p_v_rad_s", t.p_v_rad_s)?;
        check_pos("alpha_sat_rad_s2", t.alpha_sat_rad_s2)?;
        check_pos("current_bandwidth_rad_s", t.current_bandwidth_rad_s)?;
        check_pos("omega_cmd_margin", t.omega_cmd_margin)?;
        if t.rate_limit_rad_s.is_nan() || t.rate_limit_rad_s <= 0.0 {
            return Err(ConfigError::new(
                "rate_limit_rad_s",
                "a value > 0",
                Num(t.rate_limit_rad_s),
            ));
        }
        let (speed_div, pos_div) = dividers(
            d.pwm_frequency_hz,
            t.speed_loop_rate_hz,
            t.position_loop_rate_hz,
        )?;
        let kt_tau = d.torque_constant_nm_per_a * d.gear_ratio;
        let p = Self {
            sample_rate_hz: d.pwm_frequency_hz,
            speed_loop_divider: speed_div,
            position_loop_divider: pos_div,
            pole_pairs: d.pole_pairs,
            gear_ratio: d.gear_ratio,
            anchor_gain: 0.02,
            rvdt_excitation_v: 6.0,
            rvdt_sum_tol_v: 0.15,
            resolver_offset_rad: 0.0,
            k_theta: t.p_a_rad_s * d.gear_ratio,
            omega_m_cmd_max_rad_s: (t.omega_cmd_margin * d.no_load_motor_speed_rad_s)
                .min(t.rate_limit_rad_s * d.gear_ratio),
            k_w: t.p_v_rad_s * d.j_eq_kg_m2 / (kt_tau * d.gear_ratio),
            k_w_i: 0.0,
            i_max_a: t.alpha_sat_rad_s2 * d.j_eq_kg_m2 / kt_tau,
            current_dq: PiGains {
                k_p: t.current_bandwidth_rad_s * d.l_phase_h,
                k_i: t.current_bandwidth_rad_s * d.r_phase_ohm,
            },
            current_0: PiGains {
                k_p: t.current_bandwidth_rad_s * d.l_phase_h,
                k_i: t.current_bandwidth_rad_s * d.r_phase_ohm,
            },
            decoupling: true,
            l_phase_h: d.l_phase_h,
            r_phase_ohm: d.r_phase_ohm,
            flux_linkage_wb: d.flux_linkage_wb,
            m_max: t.m_max,
            q_axis_priority: false,
            delay_compensation_samples: 1.5,
            v_bus_min_v: 1.0,
            v_bus_nominal_v: d.nominal_supply_v,
            speed_filter_hz: 0.0,
        };
        p.validate()?;
        Ok(p)
    }

    /// Current-loop sample time `T_s`, s.
    pub fn sample_time_s(&self) -> f64 {
        1.0 / self.sample_rate_hz
    }

    /// The bus voltage the duties are computed on, V: the SVS reading
    /// `supply_v` where it is plausible (a number at least `v_bus_min_v`),
    /// else the nominal supply. A lost SVS (open, reading 0 V) thus leaves
    /// the drive at its nominal gain instead of at a duty the floor makes
    /// 28 times too large, so the actuator keeps tracking until the MON
    /// lane isolates the sensor; a real bus that low cannot drive it
    /// anyway.
    #[inline]
    pub fn bus_voltage_v(&self, supply_v: f64) -> f64 {
        if supply_v >= self.v_bus_min_v {
            supply_v
        } else {
            self.v_bus_nominal_v
        }
    }

    /// Checks every field; the error names the key as in a configuration file.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_pos("sample_rate_hz", self.sample_rate_hz)?;
        if self.speed_loop_divider == 0 {
            return Err(ConfigError::new(
                "speed_loop_rate_hz",
                "a rate dividing the PWM rate",
                "a divider of 0",
            ));
        }
        if self.position_loop_divider == 0
            || !self
                .position_loop_divider
                .is_multiple_of(self.speed_loop_divider)
        {
            return Err(ConfigError::new(
                "position_loop_rate_hz",
                "a rate dividing the speed-loop rate",
                format!(
                    "{} PWM periods per position sample, {} per speed sample",
                    self.position_loop_divider, self.speed_loop_divider
                ),
            ));
        }
        if self.pole_pairs == 0 {
            return Err(ConfigError::new("pole_pairs", "an integer >= 1", 0));
        }
        check_finite("resolver_offset_rad", self.resolver_offset_rad)?;
        check_pos("gear_ratio", self.gear_ratio)?;
        check_pos("rvdt_excitation_v", self.rvdt_excitation_v)?;
        if !(self.rvdt_sum_tol_v > 0.0 && self.rvdt_sum_tol_v < 0.5 * self.rvdt_excitation_v) {
            return Err(ConfigError::new(
                "rvdt_sum_tol_v",
                &format!(
                    "a value > 0 and below half rvdt_excitation_v ({} V)",
                    Num(self.rvdt_excitation_v)
                ),
                Num(self.rvdt_sum_tol_v),
            ));
        }
        if !(self.anchor_gain > 0.0 && self.anchor_gain <= 1.0) {
            return Err(ConfigError::new(
                "anchor_gain",
                "a value in (0, 1]",
                Num(self.anchor_gain),
            ));
        }
        check_pos("k_theta", self.k_theta)?;
        check_pos("omega_m_cmd_max_rad_s", self.omega_m_cmd_max_rad_s)?;
        check_pos("k_w", self.k_w)?;
        check_nonneg("k_w_i", self.k_w_i)?;
        check_pos("i_max_a", self.i_max_a)?;
        check_pos("kp_dq_v_per_a", self.current_dq.k_p)?;
        check_nonneg("ki_dq_v_per_a_s", self.current_dq.k_i)?;
        check_pos("kp_0_v_per_a", self.current_0.k_p)?;
        check_nonneg("ki_0_v_per_a_s", self.current_0.k_i)?;
        check_pos("l_phase_h", self.l_phase_h)?;
        check_pos("r_phase_ohm", self.r_phase_ohm)?;
        check_nonneg("flux_linkage_wb", self.flux_linkage_wb)?;
        if !(self.m_max.is_finite() && self.m_max > 0.0 && self.m_max <= 1.0) {
            return Err(ConfigError::new(
                "m_max",
                "a value in (0, 1]",
                Num(self.m_max),
            ));
        }
        let dc = self.delay_compensation_samples;
        if !(dc.is_finite() && (0.0..=3.0).contains(&dc)) {
            return Err(ConfigError::new(
                "delay_compensation_samples",
                "a value in [0, 3]",
                Num(dc),
            ));
        }
        check_pos("v_bus_min_v", self.v_bus_min_v)?;
        check_pos("v_bus_nominal_v", self.v_bus_nominal_v)?;
        check_nonneg("speed_filter_hz", self.speed_filter_hz)?;
        // Discrete stability of the current loop with one sample of delay:
        // i[k+1] = i[k] + (T_s / L) v[k-1] closes as z^2 - z + k_p T_s / L,
        // stable for k_p T_s / L < 1 (real poles below 0.25).
        if self.l_phase_h > 0.0 {
            for (key, g) in [
                ("kp_dq_v_per_a", self.current_dq),
                ("kp_0_v_per_a", self.current_0),
            ] {
                let k = g.k_p * self.sample_time_s() / self.l_phase_h;
                if k >= 1.0 {
                    return Err(ConfigError::new(
                        key,
                        "k_p * T_s / L below 1 (current loop stable with its one-sample delay)",
                        format!(
                            "{} (k_p T_s / L = {})",
                            Num(g.k_p),
                            Num((k * 1e3).round() / 1e3)
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

fn dividers(pwm_hz: f64, speed_hz: f64, pos_hz: f64) -> Result<(u32, u32), ConfigError> {
    check_pos("pwm_frequency_hz", pwm_hz)?;
    check_pos("speed_loop_rate_hz", speed_hz)?;
    check_pos("position_loop_rate_hz", pos_hz)?;
    let div = |key: &str, num: f64, den: f64, what: &str| -> Result<u32, ConfigError> {
        let r = num / den;
        let n = r.round();
        if n < 1.0 || (r - n).abs() > 1e-9 * r.max(1.0) || n > f64::from(u32::MAX) {
            return Err(ConfigError::new(
                key,
                &format!("an integer division of the {what}"),
                format!("{} Hz ({} / {} = {})", Num(den), Num(num), Num(den), Num(r)),
            ));
        }
        Ok(n as u32)
    };
    let speed_div = div("speed_loop_rate_hz", pwm_hz, speed_hz, "PWM rate")?;
    let pos_per_speed = div("position_loop_rate_hz", speed_hz, pos_hz, "speed-loop rate")?;
    Ok((speed_div, speed_div.saturating_mul(pos_per_speed)))
}

fn check_finite(key: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::new(key, "a finite value", Num(v)))
    }
}

fn check_pos(key: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::new(key, "a finite value > 0", Num(v)))
    }
}

fn check_nonneg(key: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::new(key, "a finite value >= 0", Num(v)))
    }
}

/// Raw `[control]` table of a configuration file: every field optional
/// (missing = derived from the plant and the design targets), unknown keys
/// are errors. [`ControlConfig::resolve`] turns it into [`ControlParams`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlConfig {
    /// Design target `p_a`, rad/s (Table 1: 41.469).
    pub p_a_rad_s: Option<f64>,
    /// Design target `p_v`, rad/s (Table 1: 207.345).
    pub p_v_rad_s: Option<f64>,
    /// Design target `alpha_sat`, rad/s^2 (Table 1: 121.671).
    pub alpha_sat_rad_s2: Option<f64>,
    /// Current-loop bandwidth, rad/s (default `2 pi 500`).
    pub current_bandwidth_rad_s: Option<f64>,
    /// Speed-demand limit over the no-load motor speed (default 1.2).
    pub omega_cmd_margin: Option<f64>,
    /// Rated output rate: the speed demand's cap, rad/s (default 1.047).
    pub rate_limit_rad_s: Option<f64>,
    /// Speed-loop rate, Hz (default 5000).
    pub speed_loop_rate_hz: Option<f64>,
    /// Position-loop rate, Hz (default 1000).
    pub position_loop_rate_hz: Option<f64>,
    /// Modulation limit (default 0.98).
    pub m_max: Option<f64>,
    /// Overrides `K_theta`, motor rad/s per output rad.
    pub k_theta: Option<f64>,
    /// Overrides the motor speed-demand limit, rad/s.
    pub omega_m_cmd_max_rad_s: Option<f64>,
    /// Overrides `K_w`, A per motor rad/s.
    pub k_w: Option<f64>,
    /// Speed-loop integral gain, A per motor rad (default 0).
    pub k_w_i: Option<f64>,
    /// Overrides the current limit, A.
    pub i_max_a: Option<f64>,
    /// Overrides the d/q current PI proportional gain, V/A.
    pub kp_dq_v_per_a: Option<f64>,
    /// Overrides the d/q current PI integral gain, V/(A s).
    pub ki_dq_v_per_a_s: Option<f64>,
    /// Overrides the zero-sequence PI proportional gain, V/A.
    pub kp_0_v_per_a: Option<f64>,
    /// Overrides the zero-sequence PI integral gain, V/(A s).
    pub ki_0_v_per_a_s: Option<f64>,
    /// Back-EMF and cross-coupling feed-forward on or off (default on).
    pub decoupling: Option<bool>,
    /// Inductance of the feed-forward and the shorted-coil model, H
    /// (default: the plant's).
    pub l_phase_h: Option<f64>,
    /// Resistance of the shorted-coil model, Ohm (default: the plant's).
    pub r_phase_ohm: Option<f64>,
    /// Flux linkage of the feed-forward, Wb (default: the plant's).
    pub flux_linkage_wb: Option<f64>,
    /// Voltage limit serves the q axis first (default false: d first).
    pub q_axis_priority: Option<bool>,
    /// Inverse-Park angle advance in samples (default 1.5).
    pub delay_compensation_samples: Option<f64>,
    /// Resolver alignment offset, electrical rad (default 0).
    pub resolver_offset_rad: Option<f64>,
    /// The least plausible SVS reading, V (default 1): below it the duties
    /// are computed on the nominal supply.
    pub v_bus_min_v: Option<f64>,
    /// First-order low-pass on the measured speed, Hz (default 0: none).
    pub speed_filter_hz: Option<f64>,
    /// Gain per RVDT2 reading of the anchor of the resolver-derived lever
    /// position, the position loop's feedback once RVDT1 is lost (default
    /// 0.02).
    pub anchor_gain: Option<f64>,
}

impl ControlConfig {
    /// Resolves against the plant's design data: derives the defaults from
    /// it and the design targets, applies the explicit overrides, validates.
    pub fn resolve(&self, d: &PlantDesign) -> Result<ControlParams, ConfigError> {
        let def = DesignTargets::default();
        let t = DesignTargets {
            p_a_rad_s: self.p_a_rad_s.unwrap_or(def.p_a_rad_s),
            p_v_rad_s: self.p_v_rad_s.unwrap_or(def.p_v_rad_s),
            alpha_sat_rad_s2: self.alpha_sat_rad_s2.unwrap_or(def.alpha_sat_rad_s2),
            current_bandwidth_rad_s: self
                .current_bandwidth_rad_s
                .unwrap_or(def.current_bandwidth_rad_s),
            omega_cmd_margin: self.omega_cmd_margin.unwrap_or(def.omega_cmd_margin),
            rate_limit_rad_s: self.rate_limit_rad_s.unwrap_or(def.rate_limit_rad_s),
            speed_loop_rate_hz: self.speed_loop_rate_hz.unwrap_or(def.speed_loop_rate_hz),
            position_loop_rate_hz: self
                .position_loop_rate_hz
                .unwrap_or(def.position_loop_rate_hz),
            m_max: self.m_max.unwrap_or(def.m_max),
        };
        let mut p = ControlParams::design(d, &t)?;
        let set = |dst: &mut f64, v: Option<f64>| {
            if let Some(v) = v {
                *dst = v;
            }
        };
        set(&mut p.k_theta, self.k_theta);
        set(&mut p.omega_m_cmd_max_rad_s, self.omega_m_cmd_max_rad_s);
        set(&mut p.k_w, self.k_w);
        set(&mut p.k_w_i, self.k_w_i);
        set(&mut p.i_max_a, self.i_max_a);
        set(&mut p.current_dq.k_p, self.kp_dq_v_per_a);
        set(&mut p.current_dq.k_i, self.ki_dq_v_per_a_s);
        set(&mut p.current_0.k_p, self.kp_0_v_per_a);
        set(&mut p.current_0.k_i, self.ki_0_v_per_a_s);
        set(&mut p.l_phase_h, self.l_phase_h);
        set(&mut p.r_phase_ohm, self.r_phase_ohm);
        set(&mut p.flux_linkage_wb, self.flux_linkage_wb);
        set(
            &mut p.delay_compensation_samples,
            self.delay_compensation_samples,
        );
        set(&mut p.resolver_offset_rad, self.resolver_offset_rad);
        set(&mut p.v_bus_min_v, self.v_bus_min_v);
        set(&mut p.speed_filter_hz, self.speed_filter_hz);
        set(&mut p.anchor_gain, self.anchor_gain);
        if let Some(b) = self.decoupling {
            p.decoupling = b;
        }
        if let Some(b) = self.q_axis_priority {
            p.q_axis_priority = b;
        }
        p.validate()?;
        Ok(p)
    }
}

/// Design data of a test plant, shared by the crate's unit tests.
#[cfg(test)]
pub(crate) fn test_design() -> PlantDesign {
    PlantDesign {
        pole_pairs: 4,
        r_phase_ohm: 2.0,
        l_phase_h: 0.045,
        flux_linkage_wb: 0.0819,
        torque_constant_nm_per_a: 1.5 * 4.0 * 0.0819,
        gear_ratio: 80.0,
        j_eq_kg_m2: 0.36,
        nominal_supply_v: 28.0,
        no_load_motor_speed_rad_s: 83.8,
        pwm_frequency_hz: 20_000.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn design() -> PlantDesign {
        test_design()
    }

    #[test]
    fn design_rules() {
        let d = design();
        let p = ControlParams::design(&d, &DesignTargets::default()).unwrap();
        assert_eq!(p.speed_loop_divider, 4);
        assert_eq!(p.position_loop_divider, 20);
        assert!((p.k_theta / d.gear_ratio - 41.469).abs() < 1e-9);
        let p_v = p.k_w * d.torque_constant_nm_per_a * d.gear_ratio.powi(2) / d.j_eq_kg_m2;
        assert!((p_v - 207.345).abs() < 1e-9);
        let alpha = p.i_max_a * d.torque_constant_nm_per_a * d.gear_ratio / d.j_eq_kg_m2;
        assert!((alpha - 121.671).abs() < 1e-9);
    }

    #[test]
    fn config_errors_name_the_key() {
        let d = design();
        let c = ControlConfig {
            k_w: Some(-1.0),
            ..Default::default()
        };
        let e = c.resolve(&d).unwrap_err();
        assert_eq!(e.key, "control.k_w");
        let c = ControlConfig {
            speed_loop_rate_hz: Some(3000.0),
            ..Default::default()
        };
        assert_eq!(c.resolve(&d).unwrap_err().key, "control.speed_loop_rate_hz");
        let c = ControlConfig {
            position_loop_rate_hz: Some(2000.0 / 3.0),
            ..Default::default()
        };
        assert_eq!(
            c.resolve(&d).unwrap_err().key,
            "control.position_loop_rate_hz"
        );
        let c = ControlConfig {
            kp_dq_v_per_a: Some(1000.0),
            ..Default::default()
        };
        assert_eq!(c.resolve(&d).unwrap_err().key, "control.kp_dq_v_per_a");
        let c = ControlConfig {
            m_max: Some(1.2),
            ..Default::default()
        };
        assert_eq!(c.resolve(&d).unwrap_err().key, "control.m_max");
    }

    /// A value echoed in a message is written short (`-1e308`, not 309
    /// digits), whatever key refuses it.
    #[test]
    fn echoed_values_are_short() {
        let d = design();
        for c in [
            ControlConfig {
                flux_linkage_wb: Some(-1e308),
                ..Default::default()
            },
            ControlConfig {
                k_w: Some(1e-300),
                kp_dq_v_per_a: Some(1e300),
                ..Default::default()
            },
            ControlConfig {
                kp_dq_v_per_a: Some(1e300),
                ..Default::default()
            },
            ControlConfig {
                m_max: Some(1e300),
                ..Default::default()
            },
            ControlConfig {
                speed_loop_rate_hz: Some(1e-300),
                ..Default::default()
            },
        ] {
            let e = c.resolve(&d).unwrap_err().to_string();
            assert!(e.len() < 200 && !e.contains("00000000"), "{e}");
        }
        let c = ControlConfig {
            flux_linkage_wb: Some(-1e308),
            ..Default::default()
        };
        assert_eq!(
            c.resolve(&d).unwrap_err().to_string(),
            "`control.flux_linkage_wb`: expected a finite value >= 0, found -1e308"
        );
    }

    #[test]
    fn overrides_apply() {
        let c = ControlConfig {
            k_w_i: Some(0.5),
            decoupling: Some(false),
            ..Default::default()
        };
        let p = c.resolve(&design()).unwrap();
        assert_eq!(p.k_w_i, 0.5);
        assert!(!p.decoupling);
    }
}
