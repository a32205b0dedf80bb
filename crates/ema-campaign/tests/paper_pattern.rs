//! The paper's test campaign on the default actuator: which parts of the
//! pattern of Table 2 the project reproduces, and the deviations it
//! documents (README, `docs/campaign.md`). Averaged fidelity for the five
//! cases, plus FM3 in switching fidelity, so the suite stays fast; and the
//! shipped speed-loop-integral variant, averaged.
//!
//! The deviations are pinned too: if a change to the model turns one of them
//! into agreement (or breaks an agreement), this test says so, and the
//! documentation must follow.

use ema_campaign::cases::Case;
use ema_campaign::metrics::{
    MonitorId, Table2Case, Table2Row, margins, pattern_checks, table2_rows,
};
use ema_io::profile::trainer;
use ema_sim::{Fidelity, SimConfig};

fn rows_of(case: Case, fidelity: Fidelity) -> Vec<Table2Row> {
    rows_with(&SimConfig::reference(fidelity, 0), case)
}

fn rows_with(cfg: &SimConfig, case: Case) -> Vec<Table2Row> {
    let r = run(cfg, case);
    table2_rows(case, &r.record, &case.schedule(), &trainer())
}

mod common;
use common::{example_config, run};

/// The five cases on `cfg`.
fn campaign_with(cfg: &SimConfig) -> Vec<Table2Row> {
    Case::ALL
        .into_iter()
        .flat_map(|c| rows_with(cfg, c))
        .collect()
}

/// The reference campaign in averaged fidelity.
fn campaign() -> Vec<Table2Row> {
    campaign_with(&SimConfig::reference(Fidelity::Averaged, 0))
}

/// Prints the pattern checks of `rows` and returns whether the criterion
/// whose text contains a needle passed (a needle that names no criterion
/// panics).
fn pattern_of(rows: &[Table2Row]) -> impl Fn(&str) -> bool {
    let checks = pattern_checks(rows);
    for c in &checks {
        println!(
            "{} {}: {}",
            if c.passed { "met" } else { "NOT met" },
            c.criterion,
            c.detail
        );
    }
    move |needle: &str| {
        checks
            .iter()
            .find(|c| c.criterion.contains(needle))
            .unwrap_or_else(|| panic!("no criterion about {needle}"))
            .passed
    }
}

fn row(rows: &[Table2Row], case: Table2Case, monitor: MonitorId) -> Table2Row {
    *rows
        .iter()
        .find(|r| r.case == case && r.monitor == monitor)
        .expect("every Table 2 row is there")
}

#[test]
fn the_campaign_reproduces_four_of_the_six_criteria() {
    let rows = campaign();
    let met = pattern_of(&rows);

    // Reproduced: no false alarm, counter peaks below 40 % / 30 % of lat.
    assert!(met("normal operation"));
    let olm = row(&rows, Table2Case::Normal, MonitorId::OLM);
    let ilm = row(&rows, Table2Case::Normal, MonitorId::ILM);
    assert!(!olm.detected && olm.max_count_ratio < 0.4);
    assert!(!ilm.detected && ilm.max_count_ratio < 0.3);
    // Reproduced: the first open coil and the first short (the drive
    // reconfigured on the two coils left) seen by neither, the second of
    // each by both; FM3 by the ILM only, within a factor of two of 0.41 s.
    for c in ["FM1", "FM2", "FM3"] {
        assert!(met(c), "{c}");
    }
    // Not reproduced: FM4. With its voltage margin the actuator keeps its
    // rated rate at 19.6 V, as eq. 11 read capped predicts: nothing to
    // see (`both_readings_of_eq_11_on_both_actuators`).
    assert!(!met("FM4"));
    for m in MonitorId::PAPER {
        assert!(!row(&rows, Table2Case::Fm4, m).detected, "{m:?} sees FM4");
    }
    let fm3 = row(&rows, Table2Case::Fm3, MonitorId::ILM);
    let l = fm3.latency_s.expect("the ILM detects FM3");
    assert!((0.205..=0.82).contains(&l), "FM3 ILM latency {l}");
    // The one deviation: the second open coil, with one coil left to drive,
    // is caught within 0.25 s of the manoeuvre start, as the second short
    // is (the paper: about 1 s for the opens).
    assert!(!met("much faster"));
    for m in MonitorId::PAPER {
        let l = row(&rows, Table2Case::Fm1Second, m)
            .latency_s
            .expect("2nd open coil detected");
        assert!(l < 0.25, "{m:?} FM1 2nd latency {l}");
    }
}

/// The same four criteria at another seed (the sensor noise moves the near
/// misses).
#[test]
fn four_of_six_at_another_seed() {
    let rows = campaign_with(&SimConfig::reference(Fidelity::Averaged, 3));
    let met = pattern_of(&rows);
    for c in ["normal operation", "FM1", "FM2", "FM3"] {
        assert!(met(c), "seed 3: {c}");
    }
    assert!(!met("FM4") && !met("much faster"));
}

/// The earlier reference actuator, shipped as
/// `examples/no-voltage-margin.toml` (no voltage margin, no rate cap, a
/// winding whose shorted coil drags with 10 % of the torque at the current
/// limit): 4 of the 6 criteria. The first short goes unseen now that the
/// reconfigured drive compensates the shorted coil's drag (the ILM caught
/// it before); FM4 is seen late by the ILM only.
#[test]
fn the_actuator_without_voltage_margin_meets_four() {
    let cfg = example_config("no-voltage-margin.toml", Fidelity::Averaged);
    let rows = campaign_with(&cfg);
    let met = pattern_of(&rows);
    assert!(met("normal operation") && met("FM1") && met("FM2") && met("FM3"));
    assert!(!met("FM4"));
    assert!(!row(&rows, Table2Case::Fm2First, MonitorId::ILM).detected);
    assert!(!row(&rows, Table2Case::Fm4, MonitorId::OLM).detected);
}

#[test]
fn fm3_in_switching_fidelity_is_seen_by_the_ilm_only() {
    let rows = rows_of(Case::Fm3, Fidelity::Switching);
    let ilm = row(&rows, Table2Case::Fm3, MonitorId::ILM);
    let olm = row(&rows, Table2Case::Fm3, MonitorId::OLM);
    println!(
        "FM3 switching: ILM {:?} s, OLM detected {}",
        ilm.latency_s, olm.detected
    );
    assert!(!olm.detected);
    let l = ilm.latency_s.expect("the ILM detects FM3");
    assert!((0.205..=0.82).contains(&l), "FM3 ILM latency {l}");
    assert!(ilm.max_count_ratio < 0.3 && olm.max_count_ratio < 0.4);
}

/// The variant shipped as `examples/speed-loop-integral.toml` (an integral
/// term in the speed loop, zero at 10 rad/s), as `docs/campaign.md`
/// reports it: the integral takes up the weaker magnet's torque loss, so
/// the ILM no longer sees FM3; the rest holds as on the default actuator.
#[test]
fn the_speed_loop_integral_variant_loses_fm3() {
    let cfg = example_config("speed-loop-integral.toml", Fidelity::Averaged);
    assert!(cfg.control.k_w_i > 0.0);
    let rows = campaign_with(&cfg);
    let met = pattern_of(&rows);
    assert!(met("normal operation") && met("FM1") && met("FM2"));
    // FM4 unseen, as on the default actuator (eq. 11 read capped).
    assert!(!met("FM3") && !met("FM4") && !met("much faster"));
    assert!(!row(&rows, Table2Case::Fm3, MonitorId::ILM).detected);
}

/// The variant shipped as `examples/high-reactance-winding.toml` (the
/// earlier actuator without voltage margin, 16 pole pairs at the same
/// `p lambda`), in switching fidelity, as `docs/campaign.md` reports it:
/// the reactive drop under load takes the degraded actuator's speed below
/// eq. 11's prediction, so both monitors see FM4, the ILM no later than the
/// OLM; the first open coil stays unseen (the drive reconfigured, the
/// counters stay below `lat`); the first short is still caught by the ILM.
#[test]
fn the_high_reactance_variant_adds_fm4_and_narrows_fm1() {
    let cfg = example_config("high-reactance-winding.toml", Fidelity::Switching);
    assert_eq!(cfg.plant.motor.pole_pairs, 16);

    let fm4 = rows_with(&cfg, Case::Fm4);
    let olm = row(&fm4, Table2Case::Fm4, MonitorId::OLM).latency_s;
    let ilm = row(&fm4, Table2Case::Fm4, MonitorId::ILM).latency_s;
    println!("FM4: OLM {olm:?} s, ILM {ilm:?} s");
    let (olm, ilm) = (olm.expect("OLM sees FM4"), ilm.expect("ILM sees FM4"));
    assert!(ilm <= olm);
    assert!((0.145..=0.58).contains(&olm) && (0.1..=0.4).contains(&ilm));

    // FM1, with the counter peaks of the first open coil's window.
    let faults = Case::Fm1.schedule();
    let r = run(&cfg, Case::Fm1);
    let fm1 = table2_rows(Case::Fm1, &r.record, &faults, &trainer());
    let margins = margins(Case::Fm1, &r.record, &faults);
    for m in MonitorId::PAPER {
        assert!(
            !row(&fm1, Table2Case::Fm1First, m).detected,
            "{m:?} sees the first open coil"
        );
        assert!(row(&fm1, Table2Case::Fm1Second, m).detected);
    }
    let peak = |m: MonitorId| {
        margins
            .iter()
            .find(|g| g.case == Table2Case::Fm1First && g.monitor == m)
            .expect("a margin per row")
            .count_window_ratio
    };
    println!(
        "FM1 1st counter peaks: OLM {:.2}, ILM {:.2} of lat",
        peak(MonitorId::OLM),
        peak(MonitorId::ILM)
    );
    // Unseen, with the counters below lat.
    assert!(peak(MonitorId::ILM) < 1.0 && peak(MonitorId::OLM) < 1.0);

    let fm2 = rows_with(&cfg, Case::Fm2);
    assert!(row(&fm2, Table2Case::Fm2First, MonitorId::ILM).detected);
}

/// Flight software runs the monitors in `f32` (`ema-monitor-target`); the
/// campaign runs them in `f64`. Fed each case's recorded inputs (demand,
/// RVDT2, supply), the `f32` monitors flag in the same cases, within a
/// sample of the `f64` flags, and their counters stay within a few counts,
/// so Table 2 holds for the flight build too. (Measured: the same flag
/// samples and the same counters, sample for sample, in all five cases.)
#[test]
fn the_f32_monitors_flag_where_the_campaign_s_f64_monitors_do() {
    use ema_monitor::{LaneParams, MonInputs, MonLane, MonitorList, StandardLane};
    let lane = StandardLane::<f32>::new(
        &LaneParams::table1(),
        &StandardLane::<f32>::default_params(),
    )
    .expect("Table 1 is valid");
    let cfg = SimConfig::reference(Fidelity::Averaged, 0);
    for case in Case::ALL {
        let r = run(&cfg, case);
        let ts = &r.record;
        let s = &ts.samples;
        let mut flight = MonLane::new(lane);
        let outputs: Vec<<StandardLane<f32> as MonitorList<f32>>::Outputs> = (0..ts.len())
            .map(|k| {
                let mut x = MonInputs::ptm(
                    s.theta_demand_rad[k] as f32,
                    s.theta_rvdt2_rad[k] as f32,
                    s.supply_voltage_v[k] as f32,
                );
                x.i_abc_a = [s.cs_a2_a[k], s.cs_b2_a[k], s.cs_c2_a[k]].map(|v| v as f32);
                x.v_abc_v = [s.vs_a_v[k], s.vs_b_v[k], s.vs_c_v[k]].map(|v| v as f32);
                x.i_demand_abc_a =
                    [s.i_a_demand_a[k], s.i_b_demand_a[k], s.i_c_demand_a[k]].map(|v| v as f32);
                x.v_demand_abc_v =
                    [s.v_a_demand_v[k], s.v_b_demand_v[k], s.v_c_demand_v[k]].map(|v| v as f32);
                x.psu_temp_c = s.ts_c[k] as f32;
                x.rvdt2_v = [s.rvdt2_va_v[k], s.rvdt2_vb_v[k]].map(|v| v as f32);
                x.link_seq = s.link_seq[k] as f32;
                x.con_alive = s.link_con_alive[k] as f32;
                x.i_con_abc_a =
                    [s.link_cs_a1_a[k], s.link_cs_b1_a[k], s.link_cs_c1_a[k]].map(|v| v as f32);
                x.rvdt1_v = [s.link_rvdt1_va_v[k], s.link_rvdt1_vb_v[k]].map(|v| v as f32);
                x.resolver_sc = [s.link_resolver_sin[k], s.link_resolver_cos[k]].map(|v| v as f32);
                flight.step(&x)
            })
            .collect();
        assert_eq!(ts.monitors.len(), StandardLane::<f32>::LEN);
        for (i, m) in ts.monitors.iter().enumerate() {
            let first = outputs.iter().position(|o| o.as_ref()[i].flag);
            let worst = outputs
                .iter()
                .zip(&m.count)
                .map(|(o, &c)| u32::from(o.as_ref()[i].count).abs_diff(c))
                .max()
                .unwrap_or(0);
            let expected = m.flag.iter().position(|&f| f);
            let name = m.label;
            println!(
                "{case:?} {name}: f64 flag at sample {expected:?}, f32 at {first:?}, \
                 counters differ by up to {worst}"
            );
            match (expected, first) {
                (None, None) => {}
                (Some(a), Some(b)) => assert!(a.abs_diff(b) <= 1, "{case:?} {name}: {a} vs {b}"),
                _ => panic!("{case:?} {name}: f64 {expected:?}, f32 {first:?}"),
            }
            assert!(worst <= 4, "{case:?} {name}: counters differ by {worst}");
        }
    }
}

/// `config` (`None`: the reference actuator; else a file of `examples/`)
/// with eq. 11 read as `reading`, as `ema reproduce` runs its second
/// Table 2.
fn read_as(
    example: Option<&str>,
    reading: ema_monitor::SpeedLimitReading,
    fidelity: Fidelity,
    seed: u64,
) -> SimConfig {
    let path = example.map(|name| {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples")
            .join(name)
    });
    let text = path
        .as_ref()
        .map(|p| std::fs::read_to_string(p).expect("the shipped example reads"));
    let cfg = ema_io::load::with_speed_limit_reading_for(
        text.as_deref(),
        path.as_deref().unwrap_or(std::path::Path::new("")),
        reading,
        fidelity,
        seed,
    )
    .expect("the configuration with the other reading loads");
    assert_eq!(cfg.monitor.lane().predictor.speed_limit_reading, reading);
    cfg
}

/// Both readings of eq. 11 on the two actuators, as `docs/campaign.md`
/// reports them. Read capped (the default), the predicted limit stays at
/// 1.047 rad/s through the supply decrease: the default actuator, with its
/// voltage margin, keeps up with it, so neither monitor sees FM4; the
/// actuator without margin slows with its supply, so both see FM4, the ILM
/// no later than the OLM. Read per volt, the prediction follows the
/// supply: the default actuator is faster than predicted, and both
/// monitors flag it (a mismatch of the model, not of the actuator:
/// `per_volt_flags_the_default_actuator_at_the_low_end_of_its_supply_range`);
/// the actuator without margin is seen late, by the ILM only. At the
/// nominal supply the two readings agree: the rest of Table 2 is the same
/// cell for cell.
#[test]
fn both_readings_of_eq_11_on_both_actuators() {
    use ema_monitor::SpeedLimitReading::{Capped, PerVolt};
    let fm4 = |example, reading| {
        let rows = rows_with(&read_as(example, reading, Fidelity::Averaged, 0), Case::Fm4);
        MonitorId::PAPER.map(|m| row(&rows, Table2Case::Fm4, m).latency_s)
    };
    // The default actuator: capped unseen, per volt seen by both.
    let [olm, ilm] = fm4(None, Capped);
    println!("default, capped: FM4 OLM {olm:?}, ILM {ilm:?}");
    assert!(olm.is_none() && ilm.is_none());
    let [olm, ilm] = fm4(None, PerVolt);
    println!("default, per volt: FM4 OLM {olm:?}, ILM {ilm:?}");
    let (olm, ilm) = (olm.expect("OLM, per volt"), ilm.expect("ILM, per volt"));
    assert!(ilm <= olm + 1e-9);
    // Another case, the same cell for cell under both readings.
    assert_eq!(
        rows_with(&read_as(None, PerVolt, Fidelity::Averaged, 0), Case::Fm2),
        rows_with(&SimConfig::reference(Fidelity::Averaged, 0), Case::Fm2)
    );

    // The actuator without margin, capped: FM4 seen by both.
    let [olm, ilm] = fm4(Some("no-voltage-margin.toml"), Capped);
    println!("no margin, capped: FM4 OLM {olm:?} s, ILM {ilm:?} s");
    let (olm, ilm) = (olm.expect("OLM, capped"), ilm.expect("ILM, capped"));
    assert!(ilm <= olm + 1e-9);
    assert!((0.145..=0.58).contains(&olm) && (0.1..=0.4).contains(&ilm));
}

/// Eq. 11 read per volt predicts `1.047 V_s / 28` rad/s; the default
/// actuator, designed to meet its rate at 22 V, still moves at its cap
/// there. Read per volt, the monitors take that for a fault and engage
/// the fail-safe mode in normal operation at 22 V; read capped (the
/// default) they stay quiet down to 19.6 V, where the actuator still
/// tracks (FM4's supply).
#[test]
fn per_volt_flags_the_default_actuator_at_the_low_end_of_its_supply_range() {
    use ema_monitor::SpeedLimitReading::{Capped, PerVolt};
    use ema_sim::{Fault, FaultKind, FaultSchedule};
    let flags = |reading, remaining: f64| {
        let cfg = read_as(None, reading, Fidelity::Averaged, 0);
        let profile = trainer();
        let mut faults = FaultSchedule::new();
        faults.push(Fault {
            time_s: 0.0,
            kind: FaultKind::Supply { remaining },
        });
        let r = ema_sim::simulate(&cfg, &profile, &faults, profile.duration_s(), &mut |_| {})
            .expect("the run");
        // The PTMs' flags (the supply monitor rightly isolates the
        // breakdown below 21 V).
        r.first_flags
            .iter()
            .filter(|f| f.time_s.is_some() && ["olm", "ilm"].contains(&f.monitor))
            .map(|f| f.monitor)
            .collect::<Vec<_>>()
    };
    let low = 22.0 / 28.0;
    assert!(flags(Capped, low).is_empty(), "capped at 22 V");
    assert!(flags(Capped, 0.7).is_empty(), "capped at 19.6 V");
    let per_volt = flags(PerVolt, low);
    println!("per volt at 22 V: {per_volt:?} flag");
    assert!(per_volt.contains(&"ilm"), "per volt at 22 V: {per_volt:?}");
}
