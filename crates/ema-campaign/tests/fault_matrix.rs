//! The detection and isolation matrix on the reference actuator, averaged
//! fidelity, seed 0, as `docs/isolation.md` reports it: which faults are
//! isolated as themselves and how fast, which are taken for another, which
//! tolerated faults still end in fail-safe (pinned, so a change that mends
//! or breaks one says so), and that no
//! monitor trips in normal operation, at several seeds and in both
//! fidelities.

use ema_campaign::matrix::{MatrixRow, run_matrix};
use ema_io::profile::trainer;
use ema_monitor::Mode;
use ema_sim::{FaultSchedule, Fidelity, SimConfig};

/// The faults the design isolates as themselves within 0.5 s of the
/// injection.
const ISOLATED_FAST: &[&str] = &[
    "open_coil:a",
    "short_coil:a",
    "open_coil:b",
    "short_coil:b",
    "open_coil:c",
    "short_coil:c",
    "sensor_bias:svs",
    "sensor_stuck:svs",
    "sensor_open:svs",
    "sensor_bias:ts",
    "sensor_stuck:ts",
    "sensor_open:ts",
    "sensor_stuck:cs_a1",
    "sensor_open:cs_a1",
    "sensor_stuck:cs_b1",
    "sensor_open:cs_b1",
    "sensor_stuck:cs_c1",
    "sensor_open:cs_c1",
    "sensor_bias:vs_a",
    "sensor_stuck:vs_a",
    "sensor_open:vs_a",
    "sensor_bias:vs_b",
    "sensor_stuck:vs_b",
    "sensor_open:vs_b",
    "sensor_bias:vs_c",
    "sensor_stuck:vs_c",
    "sensor_open:vs_c",
    "sensor_open:resolver",
    "sensor_bias:rvdt1",
    "sensor_stuck:rvdt1",
    "sensor_open:rvdt1",
    "sensor_bias:rvdt2",
    "sensor_stuck:rvdt2",
    "sensor_open:rvdt2",
    "supply",
    "lane_hang:con",
    "lane_hang:mon",
    "link_loss",
    "con_output_error",
    "jam",
];

/// The faults isolated as themselves, but later than 0.5 s: a MON-lane
/// current sensor stuck or open shows only when the coil's current moves
/// away from what the sensor holds.
const ISOLATED_LATE: &[&str] = &[
    "sensor_stuck:cs_a2",
    "sensor_open:cs_a2",
    "sensor_stuck:cs_b2",
    "sensor_open:cs_b2",
    "sensor_stuck:cs_c2",
    "sensor_open:cs_c2",
];

/// The faults taken for another: none (a phase-voltage sensor's bias,
/// once taken for an SVS bias through the phases' common gain, is named
/// as itself: the supply monitor judges each phase on its own).
const MISISOLATED: &[(&str, &str)] = &[];

/// The faults isolated as themselves, tolerated by the design, that still
/// end in fail-safe: a PTM flags before the isolation (an SVS reading 0 V
/// is a bad sample of the PTMs' supply input, counted as an exceedance;
/// the CON lane's position loop runs on a frozen RVDT1 for the 25 samples
/// the stuck test needs, and the actuator leaves its demand).
const TOLERATED_YET_FAIL_SAFE: &[&str] = &["sensor_open:svs", "sensor_stuck:rvdt1"];

fn identity(r: &MatrixRow) -> String {
    r.fault.map_or_else(|| "none".into(), |f| f.identity())
}

#[test]
fn the_matrix_isolates_what_the_design_can_and_nothing_as_something_else() {
    let cfg = SimConfig::reference(Fidelity::Averaged, 0);
    let rows = run_matrix(&cfg, &trainer(), &|_, _| {}).expect("the matrix runs");
    for r in &rows {
        println!(
            "{:<24} {:<14} {:<28} {:?}",
            identity(r),
            r.final_mode.name(),
            r.isolated_as,
            r.isolation_latency_s
        );
    }
    // Normal operation: nothing flagged, nothing isolated.
    let normal = &rows[0];
    assert!(normal.fault.is_none() && normal.correct);
    assert!(normal.monitors.iter().all(|(_, l)| l.is_none()));
    assert_eq!(normal.final_mode, Mode::Normal);

    let row = |id: &str| {
        rows.iter()
            .find(|r| identity(r) == id)
            .unwrap_or_else(|| panic!("no row {id}"))
    };
    for id in ISOLATED_FAST {
        let r = row(id);
        assert!(
            r.correct || r.indistinguishable,
            "{id} isolated as `{}`",
            r.isolated_as
        );
        let l = r.isolation_latency_s.expect("an isolation");
        assert!((0.0..0.5).contains(&l), "{id} isolated after {l} s");
    }
    for id in ISOLATED_LATE {
        let r = row(id);
        assert!(
            r.correct || r.indistinguishable,
            "{id} isolated as `{}`",
            r.isolated_as
        );
    }
    // A stuck sensor taken for an open one only where it froze at the
    // open reading.
    for r in rows.iter().filter(|r| r.indistinguishable) {
        assert!(
            identity(r).starts_with("sensor_stuck:")
                && r.isolated_as == identity(r).replace("stuck", "open"),
            "{}",
            identity(r)
        );
    }
    // Exactly the documented faults are taken for another.
    let wrong: Vec<(String, String)> = rows
        .iter()
        .filter(|r| {
            r.fault.is_some() && !r.correct && !r.indistinguishable && !r.isolated_as.is_empty()
        })
        .map(|r| (identity(r), r.isolated_as.clone()))
        .collect();
    let expected: Vec<(String, String)> = MISISOLATED
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
    assert_eq!(wrong, expected);
    // Every tolerated fault isolated as itself ends fail-operative, but
    // the documented ones.
    let lost: Vec<String> = rows
        .iter()
        .filter(|r| r.correct && r.tolerated && r.final_mode == Mode::FailSafe)
        .map(identity)
        .collect();
    assert_eq!(lost, TOLERATED_YET_FAIL_SAFE);
    for r in rows.iter().filter(|r| r.correct && r.fault.is_some()) {
        let want = if !r.tolerated || TOLERATED_YET_FAIL_SAFE.contains(&identity(r).as_str()) {
            Mode::FailSafe
        } else {
            Mode::FailOperative
        };
        assert_eq!(r.final_mode, want, "{}", identity(r));
    }
    // A lost link is told apart from a sensor fault, and tolerated.
    let link = row("link_loss");
    assert_eq!(link.isolated_as, "link_loss");
    assert_eq!(link.final_mode, Mode::FailOperative);
    // The faults no reconfiguration tolerates end in fail-safe.
    for id in ["lane_hang:con", "lane_hang:mon", "con_output_error", "jam"] {
        assert_eq!(row(id).final_mode, Mode::FailSafe, "{id}");
    }
}

/// No monitor of the lane trips in normal operation: seeds 0 to 3 in
/// averaged fidelity, seed 0 in switching.
#[test]
fn no_monitor_trips_in_normal_operation() {
    let profile = trainer();
    let runs = [
        (Fidelity::Averaged, 0),
        (Fidelity::Averaged, 1),
        (Fidelity::Averaged, 2),
        (Fidelity::Averaged, 3),
        (Fidelity::Switching, 0),
    ];
    for (fidelity, seed) in runs {
        let cfg = SimConfig::reference(fidelity, seed);
        let r = ema_sim::simulate_with(
            &cfg,
            &profile,
            &FaultSchedule::new(),
            profile.duration_s(),
            (),
            &mut |_| {},
        )
        .expect("the run");
        for f in &r.first_flags {
            assert!(
                f.time_s.is_none(),
                "{} flags at {:?} s ({fidelity:?}, seed {seed})",
                f.monitor,
                f.time_s
            );
        }
        assert!(r.mode_changes.is_empty(), "{:?}", r.mode_changes);
    }
}
