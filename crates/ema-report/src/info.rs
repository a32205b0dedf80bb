//! What the report shows of a configuration: Table 1 as used, the
//! actuator's key data and the figures' normalisation.

use ema_campaign::campaign::CaseContext;
use ema_campaign::metrics::MonitorId;
use ema_monitor::{MonitorList, SpeedLimitReading};
use ema_sim::SimConfig;

use crate::figures::Normalisation;
use crate::report::{KeyDatum, ParamRow, Table1};
use crate::reproduce::{CampaignInfo, Table2Variant};

/// The figures' references: position over `theta_sat`, motor speed over
/// the no-load motor speed at the nominal supply, current over the CON
/// lane's current limit, hinge moment over the largest design hinge moment
/// (the aerodynamic hinge moment at full stroke).
pub fn normalisation<L: MonitorList<f64>>(cfg: &SimConfig<L>) -> Normalisation {
    let p = &cfg.plant;
    let theta_sat = cfg.monitor.lane().predictor.theta_sat;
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

/// How Table 1 shows one key of `[monitor]`: its name as the paper
/// writes it, its unit, where it comes from, and its value as shown.
struct LaneRow {
    key: &'static str,
    parameter: &'static str,
    unit: &'static str,
    derivation: &'static str,
}

/// The rows of Table 1 for the lane's keys, in the paper's order
/// (`omega_SAT` at the nominal supply, derived from eq. (11), after its
/// parameters and their reading; the supply floor, which is not in the
/// paper, last). The derivation of `K_vw` depends on the reading
/// ([`k_v_omega_derivation`]).
const LANE_ROWS: [LaneRow; 11] = [
    LaneRow {
        key: "theta_sat",
        parameter: "theta_sat",
        unit: "rad",
        derivation: "System data (end stroke)",
    },
    LaneRow {
        key: "k_v_omega",
        parameter: "K_vw (k_v_omega)",
        unit: "rad/(s V)",
        derivation: "",
    },
    LaneRow {
        key: "omega_a_sat",
        parameter: "omega_aSAT (omega_a_sat)",
        unit: "rad/s",
        derivation: "System data (the rated output rate, which the CON lane caps the speed demand at)",
    },
    LaneRow {
        key: "speed_limit_reading",
        parameter: "speed_limit_reading",
        unit: "-",
        derivation: "Reading of eq. 11, not in the paper: per_volt, omega_SAT = K_vw V_s; \
                     capped, omega_SAT = min(omega_aSAT, K_vw V_s)",
    },
    LaneRow {
        key: "k_v_omega",
        parameter: "omega_SAT at the nominal supply",
        unit: "rad/s",
        derivation: "Eq. 11 under the reading, at the actuator's nominal supply",
    },
    LaneRow {
        key: "alpha_sat",
        parameter: "alpha_sat",
        unit: "rad/s^2",
        derivation: "System data",
    },
    LaneRow {
        key: "p_a",
        parameter: "p_a",
        unit: "rad/s",
        derivation: "Dynamic response (eq. 8)",
    },
    LaneRow {
        key: "p_v",
        parameter: "p_v",
        unit: "rad/s",
        derivation: "Dynamic response (eq. 16)",
    },
    LaneRow {
        key: "t_m",
        parameter: "T_M",
        unit: "ms",
        derivation: "Requirement",
    },
    LaneRow {
        key: "lat",
        parameter: "lat_PTM",
        unit: "-",
        derivation: "Requirement",
    },
    LaneRow {
        key: "supply_min_v",
        parameter: "V_s,min (supply_min_v)",
        unit: "V",
        derivation: "Input check, not in the paper: a supply reading at or below it is a bad sample",
    },
];

/// `x` to six decimals, without trailing zeros (`0.037393`, `0.733`).
fn six_decimals(x: f64) -> String {
    let s = format!("{x:.6}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Where Table 1's `K_vw` comes from, under the reading `reading`.
fn k_v_omega_derivation(reading: SpeedLimitReading) -> &'static str {
    match reading {
        SpeedLimitReading::PerVolt => {
            "System data: omega_aSAT / 28 V nominal supply by default (eq. 11 read per volt; \
             the paper prints 0.733)"
        }
        SpeedLimitReading::Capped => {
            "Table 1 as printed by default (eq. 11 read capped: it binds below \
             omega_aSAT / K_vw, 1.43 V at the defaults)"
        }
    }
}

/// Table 1 as used: one column per monitor of the lane, a row per key of
/// `[monitor]` (with its value where the monitor uses it) and per own key
/// of the monitors (`u_th`), generated from the lane.
pub fn table1<L: MonitorList<f64>>(cfg: &SimConfig<L>) -> Table1 {
    let setup = &cfg.monitor;
    let lane = setup.lane();
    let p = &lane.predictor;
    let v_nom = cfg.plant.supply.nominal_voltage_v;
    // Table 1 is the PTMs' (the detectors'): the current monitor's own
    // parameters are in the configuration and `summary.json`.
    let infos: Vec<_> = setup
        .info()
        .into_iter()
        .filter(|m| m.role == ema_monitor::Role::Detector)
        .collect();
    let value = |parameter: &str, key: &str| -> String {
        match (parameter, key) {
            ("omega_SAT at the nominal supply", _) => format!("{:.3}", p.omega_sat(v_nom)),
            (_, "theta_sat") => format!("{}", p.theta_sat),
            (_, "k_v_omega") => six_decimals(p.k_v_omega),
            (_, "omega_a_sat") => format!("{}", p.omega_a_sat),
            (_, "speed_limit_reading") => p.speed_limit_reading.as_str().to_string(),
            (_, "alpha_sat") => format!("{}", p.alpha_sat),
            (_, "p_a") => format!("{}", p.p_a),
            (_, "p_v") => format!("{}", p.p_v),
            (_, "t_m") => format!("{}", 1e3 * p.t_m),
            (_, "lat") => format!("{}", lane.lat),
            (_, "supply_min_v") => format!("{}", p.supply_min_v),
            _ => String::new(),
        }
    };
    let mut rows: Vec<ParamRow> = Vec::new();
    let mut push = |row: ParamRow| {
        if row.values.iter().any(Option::is_some) {
            rows.push(row);
        }
    };
    // The lane's keys, in the paper's order; the own keys before the
    // supply floor (the paper's `u_th` closes its table).
    let (paper, floor) = LANE_ROWS.split_at(LANE_ROWS.len() - 1);
    let lane_row = |r: &LaneRow| ParamRow {
        parameter: r.parameter.into(),
        unit: r.unit.into(),
        values: infos
            .iter()
            .map(|m| {
                m.lane_keys
                    .contains(&r.key)
                    .then(|| value(r.parameter, r.key))
            })
            .collect(),
        derivation: if r.parameter.ends_with("(k_v_omega)") {
            k_v_omega_derivation(p.speed_limit_reading).into()
        } else {
            r.derivation.into()
        },
    };
    for r in paper {
        push(lane_row(r));
    }
    let mut own: Vec<&ema_monitor::ParamInfo> = Vec::new();
    for m in &infos {
        for k in m.params {
            if !own.iter().any(|o| o.key == k.key) {
                own.push(k);
            }
        }
    }
    for k in own {
        push(ParamRow {
            parameter: k.key.into(),
            unit: k.unit.into(),
            values: infos
                .iter()
                .map(|m| setup.param(m.name, k.key).map(|v| format!("{v}")))
                .collect(),
            derivation: if k.key == "u_th" {
                "Tuning".into()
            } else {
                k.doc.into()
            },
        });
    }
    for r in floor {
        push(lane_row(r));
    }
    Table1 {
        monitors: infos
            .iter()
            .map(|m| MonitorId {
                name: m.name,
                label: m.label,
            })
            .collect(),
        rows,
    }
}

/// The actuator's key data shown in the report.
pub fn key_data<L: MonitorList<f64>>(cfg: &SimConfig<L>) -> Vec<KeyDatum> {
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
pub fn campaign_info<L: MonitorList<f64>>(
    cfg: &SimConfig<L>,
    version: String,
    command_line: String,
) -> CampaignInfo {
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
        table1: table1(cfg),
        key_data: key_data(cfg),
        table2_under: reading_under(cfg.monitor.lane().predictor.speed_limit_reading),
        variants: Vec::new(),
    }
}

/// The campaign's second Table 2: the configuration `cfg` read the other
/// way, `other` (the same configuration with the other
/// `speed_limit_reading`: [`ema_io::load::with_speed_limit_reading_for`]).
pub fn other_reading<L: MonitorList<f64>>(
    cfg: &SimConfig<L>,
    other: &SimConfig<L>,
) -> Table2Variant {
    let reading = other.monitor.lane().predictor.speed_limit_reading;
    Table2Variant {
        name: reading.as_str(),
        under: reading_under(reading),
        note: other_reading_note(cfg, other),
    }
}

/// What a Table 2 under the reading `r` is run under, as its heading says.
fn reading_under(r: SpeedLimitReading) -> String {
    format!("speed_limit_reading = {}", r.as_str())
}

/// What the report says of the Table 2 of `other`, `cfg` read the other
/// way: how it is run, and eq. 11's limit at the nominal and the FM4
/// supply under both readings.
fn other_reading_note<L: MonitorList<f64>>(cfg: &SimConfig<L>, other: &SimConfig<L>) -> String {
    let v_nom = cfg.plant.supply.nominal_voltage_v;
    let v_fm4 = 0.7 * v_nom;
    let limits = |c: &SimConfig<L>| {
        let p = &c.monitor.lane().predictor;
        format!(
            "{}, K_vw = {} rad/(s V): omega_SAT = {:.4} rad/s at {} V, {:.4} rad/s at {:.1} V (FM4)",
            p.speed_limit_reading.as_str(),
            six_decimals(p.k_v_omega),
            p.omega_sat(v_nom),
            ema_num::Num(v_nom),
            p.omega_sat(v_fm4),
            v_fm4,
        )
    };
    format!(
        "The same five cases, seed and fidelity, the monitors reading eq. 11 the other way: the \
         configuration with speed_limit_reading = \"{}\" (k_v_omega, unless the configuration sets \
         it, at that reading's default). The data, figures, margins and Table 1 are those of the \
         configured reading. Configured: {}. Here: {}.",
        other.monitor.lane().predictor.speed_limit_reading.as_str(),
        limits(cfg),
        limits(other)
    )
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
        let t = &info.table1;
        assert_eq!(t.monitors, MonitorId::PAPER);
        assert_eq!(t.rows.len(), 12);
        assert_eq!(t.rows[11].values[0].as_deref(), Some("7"));
        assert_eq!(t.rows[10].parameter, "u_th");
        assert_eq!(t.rows[10].values[0].as_deref(), Some("0.004"));
        assert_eq!(t.rows[10].values[1].as_deref(), Some("0.002"));
        assert_eq!(t.rows[5].parameter, "alpha_sat");
        assert_eq!(t.rows[5].values[0], None);
        let row = |name: &str| {
            let r = t.rows.iter().find(|r| r.parameter == name).expect(name);
            (
                r.values[0].clone().unwrap_or_default(),
                r.derivation.clone(),
            )
        };
        assert_eq!(row("K_vw (k_v_omega)").0, "0.733");
        assert!(row("K_vw (k_v_omega)").1.contains("read capped"));
        assert_eq!(row("omega_aSAT (omega_a_sat)").0, "1.047");
        assert_eq!(row("speed_limit_reading").0, "capped");
        assert_eq!(row("omega_SAT at the nominal supply").0, "1.047");
        let j = &info.cases.configuration;
        assert_eq!(j["monitor"]["speed_limit_reading"], "capped");
        // Read per volt: the gain 1.047 / 28, the same limit at 28 V.
        let per_volt: SimConfig = SimConfig::reference_with(
            ema_sim::MonitorSetup::new(
                ema_monitor::LaneParams {
                    predictor: ema_monitor::PredictorParams::table1_read(
                        SpeedLimitReading::PerVolt,
                    ),
                    ..ema_monitor::LaneParams::table1()
                },
                ema_monitor::StandardLane::<f64>::default_params(),
            )
            .unwrap(),
            Fidelity::Switching,
            0,
        );
        let t = table1(&per_volt);
        let row = |name: &str| {
            let r = t.rows.iter().find(|r| r.parameter == name).expect(name);
            (
                r.values[1].clone().unwrap_or_default(),
                r.derivation.clone(),
            )
        };
        assert_eq!(row("K_vw (k_v_omega)").0, "0.037393");
        assert!(row("K_vw (k_v_omega)").1.contains("read per volt"));
        assert_eq!(row("speed_limit_reading").0, "per_volt");
        assert_eq!(row("omega_SAT at the nominal supply").0, "1.047");
        assert_eq!(info.table2_under, "speed_limit_reading = capped");
        let v = other_reading(&cfg, &per_volt);
        assert_eq!(
            (v.name, v.under.as_str()),
            ("per_volt", "speed_limit_reading = per_volt")
        );
        assert!(
            v.note.contains(
                "Configured: capped, K_vw = 0.733 rad/(s V): omega_SAT = 1.0470 rad/s at 28 V, \
                 1.0470 rad/s at 19.6 V (FM4). Here: per_volt, K_vw = 0.037393 rad/(s V): \
                 omega_SAT = 1.0470 rad/s at 28 V, 0.7329 rad/s at 19.6 V (FM4)."
            ),
            "{}",
            v.note
        );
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
