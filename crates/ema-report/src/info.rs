//! What the report shows of a configuration: Table 1 as used, the
//! actuator's key data and the figures' normalisation.

use ema_campaign::campaign::CaseContext;
use ema_sim::SimConfig;

use crate::figures::{Normalisation, Thresholds};
use crate::report::{KeyDatum, ParamRow};
use crate::reproduce::CampaignInfo;

/// The figures' references: position over `theta_sat`, motor speed over
/// the no-load motor speed at the nominal supply, current over the CON
/// lane's current limit, hinge moment over the largest design hinge moment
/// (the aerodynamic hinge moment at full stroke).
pub fn normalisation(cfg: &SimConfig) -> Normalisation {
    let p = &cfg.plant;
    let theta_sat = cfg.monitor.predictor.theta_sat;
    let h_max = p.hinge_moment_nm(p.structure.theta_sat_rad).abs();
    let (hinge_moment_ref_nm, hinge_moment_ref_name, hinge_moment_ref_short) =
        if h_max > 0.0 && h_max.is_finite() {
            (
                h_max,
                "the largest design hinge moment (the aerodynamic hinge moment at full stroke)"
                    .to_string(),
                "H(theta_sat)",
            )
        } else {
            (
                p.stall_torque_nm(p.supply.nominal_voltage_v) * p.gearbox.ratio,
                "the actuator's stall torque at the output".to_string(),
                "stall torque",
            )
        };
    Normalisation {
        theta_sat_rad: theta_sat,
        motor_speed_ref_rad_s: p.no_load_motor_speed_rad_s(p.supply.nominal_voltage_v),
        current_ref_a: cfg.control.i_max_a,
        hinge_moment_ref_nm,
        hinge_moment_ref_name,
        hinge_moment_ref_short,
    }
}

/// Table 1 as used.
pub fn table1(cfg: &SimConfig) -> Vec<ParamRow> {
    let m = &cfg.monitor;
    let p = &m.predictor;
    let v_nom = cfg.plant.supply.nominal_voltage_v;
    let both = |parameter: &str, unit: &str, v: String, derivation: &str| ParamRow {
        parameter: parameter.into(),
        unit: unit.into(),
        olm: Some(v.clone()),
        ilm: Some(v),
        derivation: derivation.into(),
    };
    let ilm_only = |parameter: &str, unit: &str, v: String, derivation: &str| ParamRow {
        parameter: parameter.into(),
        unit: unit.into(),
        olm: None,
        ilm: Some(v),
        derivation: derivation.into(),
    };
    vec![
        both(
            "theta_sat",
            "rad",
            format!("{}", p.theta_sat),
            "System data (end stroke)",
        ),
        both(
            "K_vw (omega_sat_per_volt)",
            "rad/(s V)",
            format!("{:.6}", p.omega_sat_per_volt),
            "System data: omega_sat / nominal supply (eq. 11; the paper prints 0.733)",
        ),
        both(
            "omega_sat",
            "rad/s",
            format!("{:.3}", p.omega_sat_per_volt * v_nom),
            "System data: K_vw times the nominal supply",
        ),
        ilm_only(
            "alpha_sat",
            "rad/s^2",
            format!("{}", p.alpha_sat),
            "System data",
        ),
        both(
            "p_a",
            "rad/s",
            format!("{}", p.p_a),
            "Dynamic response (eq. 8)",
        ),
        ilm_only(
            "p_v",
            "rad/s",
            format!("{}", p.p_v),
            "Dynamic response (eq. 16)",
        ),
        both("T_M", "ms", format!("{}", 1e3 * p.t_m), "Requirement"),
        both("lat_PTM", "-", format!("{}", m.lat), "Requirement"),
        ParamRow {
            parameter: "u_th".into(),
            unit: "-".into(),
            olm: Some(format!("{}", m.olm_u_th)),
            ilm: Some(format!("{}", m.ilm_u_th)),
            derivation: "Tuning".into(),
        },
        both(
            "V_s,min (supply_min_v)",
            "V",
            format!("{}", p.supply_min_v),
            "Input check, not in the paper: a supply reading at or below it is a bad sample",
        ),
    ]
}

/// The actuator's key data shown in the report.
pub fn key_data(cfg: &SimConfig) -> Vec<KeyDatum> {
    let p = &cfg.plant;
    let c = &cfg.control;
    let v_nom = p.supply.nominal_voltage_v;
    let tau = p.gearbox.ratio;
    let k_t = p.torque_constant_nm_per_a();
    let j_eq = p.j_eq_kg_m2();
    let d = |q: &str, v: String, u: &str| KeyDatum {
        quantity: q.into(),
        value: v,
        unit: u.into(),
    };
    vec![
        d(
            "end stroke theta_sat",
            format!("±{}", p.structure.theta_sat_rad),
            "rad",
        ),
        d("nominal supply", format!("{v_nom}"), "V"),
        d(
            "no-load output speed at nominal supply, closed form at the CON lane's modulation limit (target 1.047)",
            format!("{:.4}", p.no_load_speed_estimate_rad_s(c.m_max * v_nom)),
            "rad/s",
        ),
        d(
            "output acceleration at current limit (target 121.671)",
            format!("{:.3}", c.i_max_a * k_t * tau / j_eq),
            "rad/s²",
        ),
        d(
            "position-loop pole p_a = K_theta / tau_g (target 41.469)",
            format!("{:.3}", c.k_theta / tau),
            "rad/s",
        ),
        d(
            "speed-loop pole p_v = K_w K_t tau_g² / J_eq (target 207.345)",
            format!("{:.3}", c.k_w * k_t * tau * tau / j_eq),
            "rad/s",
        ),
        d("current limit", format!("{:.3}", c.i_max_a), "A"),
        d("gearbox ratio tau_g", format!("{tau}"), "-"),
        d("motor pole pairs", format!("{}", p.motor.pole_pairs), "-"),
        d("phase resistance", format!("{}", p.motor.r_phase_ohm), "Ω"),
        d(
            "phase inductance",
            format!("{}", p.motor.l_phase_h * 1e3),
            "mH",
        ),
        d("torque constant K_t", format!("{k_t:.4}"), "N m/A"),
        d("output-side inertia J_eq", format!("{j_eq:.4}"), "kg m²"),
        d(
            "stall torque at the output, nominal supply",
            format!("{:.1}", p.stall_torque_nm(v_nom) * tau),
            "N m",
        ),
        d(
            "PWM frequency",
            format!("{}", p.drive.pwm_frequency_hz),
            "Hz",
        ),
        d(
            "first mode (lever held)",
            format!("{:.1}", p.first_mode_frequency_hz()),
            "Hz",
        ),
        d(
            "hinge freeplay half-width",
            format!("{}", p.structure.freeplay_half_width_rad * 1e3),
            "mrad",
        ),
        d(
            "hinge-moment gradient",
            format!("{:.3}", p.hinge_moment_gradient_nm_per_rad()),
            "N m/rad",
        ),
        d(
            "largest design hinge moment (at full stroke)",
            format!("{:.3}", p.hinge_moment_nm(p.structure.theta_sat_rad).abs()),
            "N m",
        ),
    ]
}

/// What the campaign report shows of a configuration, for a campaign on
/// the trainer profile.
pub fn campaign_info(cfg: &SimConfig, version: String, command_line: String) -> CampaignInfo {
    CampaignInfo {
        version,
        command_line,
        cases: CaseContext {
            profile_name: "trainer".to_string(),
            fidelity: cfg.fidelity,
            seed: cfg.seed,
            configuration: ema_io::load::configuration_json(cfg),
            config_toml: None,
        },
        normalisation: normalisation(cfg),
        thresholds: Thresholds {
            olm_u_th: cfg.monitor.olm_u_th,
            ilm_u_th: cfg.monitor.ilm_u_th,
            lat: cfg.monitor.lat,
        },
        table1: table1(cfg),
        key_data: key_data(cfg),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ema_sim::Fidelity;

    fn reference(fidelity: Fidelity, seed: u64) -> SimConfig {
        SimConfig::reference(fidelity, seed)
    }

    #[test]
    fn reference_meets_the_system_data_and_table1() {
        let cfg = reference(Fidelity::Switching, 0);
        let info = campaign_info(&cfg, "v".into(), "ema reproduce".into());
        assert_eq!(info.thresholds.lat, 40);
        assert_eq!(info.table1.len(), 10);
        assert_eq!(info.table1[9].olm.as_deref(), Some("7"));
        assert_eq!(info.table1[8].olm.as_deref(), Some("0.004"));
        assert_eq!(info.table1[8].ilm.as_deref(), Some("0.002"));
        assert_eq!(info.table1[3].olm, None);
        let n = &info.normalisation;
        assert_eq!(n.theta_sat_rad, 0.524);
        assert!(
            n.motor_speed_ref_rad_s > 0.0 && n.current_ref_a > 0.0 && n.hinge_moment_ref_nm > 0.0
        );
        let j = &info.cases.configuration;
        assert!(j["plant"].is_object() && j["control"].is_object());
        assert_eq!(j["monitor"]["lat"], 40);
        assert_eq!(j["monitor"]["ilm"]["u_th"], 0.002);
    }
}
