//! The design family's map on a tiny grid: the bookkeeping of points,
//! cases and criteria, `design_map.csv`'s columns, and the reference
//! actuator and the earlier one (`examples/no-voltage-margin.toml`) as
//! points of it.

use ema_campaign::family::{
    CRITERIA, FamilyGrid, NO_MARGIN_FLUX_FACTOR, NO_MARGIN_L_PHASE_H, REFERENCE_FLUX_FACTOR,
    REFERENCE_L_PHASE_H, csv_header, design, run_family,
};
use ema_io::profile::trainer;
use ema_sim::Fidelity;

mod common;
use common::example_config;

#[test]
fn the_reference_point_is_the_reference_and_the_earlier_point_the_example() {
    let (_, cfg) = design(REFERENCE_FLUX_FACTOR, REFERENCE_L_PHASE_H, 0).unwrap();
    let reference = ema_sim::SimConfig::reference(Fidelity::Averaged, 0);
    assert_eq!(cfg.plant, reference.plant);
    assert_eq!(cfg.control, reference.control);
    // The earlier actuator: the example's plant (its sub-step aside, the
    // family's 25 us), its CON lane but for the family's rate cap.
    let (_, cfg) = design(NO_MARGIN_FLUX_FACTOR, NO_MARGIN_L_PHASE_H, 0).unwrap();
    let example = example_config("no-voltage-margin.toml", Fidelity::Averaged);
    let mut plant = cfg.plant.clone();
    assert!((plant.motor.flux_linkage_wb - example.plant.motor.flux_linkage_wb).abs() < 1e-12);
    plant.motor.flux_linkage_wb = example.plant.motor.flux_linkage_wb;
    plant.solver.max_substep_s = example.plant.solver.max_substep_s;
    assert_eq!(plant, example.plant);
    // The CON lane resolved for the same plant, to the flux's rounding.
    let (ours, theirs) = (cfg.control, example.control);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    assert_eq!(ours.omega_m_cmd_max_rad_s, 1.047 * 80.0);
    for (a, b) in [
        (ours.k_theta, theirs.k_theta),
        (ours.k_w, theirs.k_w),
        (ours.i_max_a, theirs.i_max_a),
        (ours.flux_linkage_wb, theirs.flux_linkage_wb),
        (ours.l_phase_h, theirs.l_phase_h),
    ] {
        assert!(close(a, b), "{a} against {b}");
    }
}

#[test]
fn a_two_point_map_counts_the_criteria_of_each_point() {
    // The reference and the same flux linkage at the earlier inductance.
    let grid = FamilyGrid {
        flux_factors: vec![REFERENCE_FLUX_FACTOR],
        l_phase_h: vec![REFERENCE_L_PHASE_H, 0.12],
    };
    let calls = std::sync::Mutex::new(std::collections::BTreeSet::new());
    let map = run_family(&grid, 0, &trainer(), &|i, _| {
        calls.lock().unwrap().insert(i);
    })
    .unwrap();
    assert_eq!(
        calls.into_inner().unwrap().len(),
        10,
        "two points, five cases"
    );
    assert_eq!(map.points.len(), 2);
    for p in &map.points {
        // Seven Table 2 rows, each for the two detectors (OLM, ILM).
        assert_eq!(p.rows.len(), 14);
        assert_eq!(p.checks.len(), CRITERIA.len());
    }
    let ft = map
        .point(REFERENCE_FLUX_FACTOR, REFERENCE_L_PHASE_H)
        .unwrap();
    assert!(ft.criteria_met() >= 4, "{:#?}", ft.checks);

    let csv = map.csv();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3, "{csv}");
    assert_eq!(lines[0], csv_header());
    assert_eq!(
        lines[0],
        "flux_factor,flux_linkage_wb,l_phase_h,voltage_margin,short_circuit_current_a,\
max_substep_s,criteria_met,normal_quiet,fm1_second_only,fm2_second_only,short_faster,\
fm3_ilm_only,fm4_ilm_first"
    );
    let row: Vec<&str> = lines[1].split(',').collect();
    assert_eq!(row.len(), 13);
    assert_eq!(&row[..3], ["1", "0.055380", "0.28"]);
    assert_eq!(row[4], "0.1978", "lambda / L");
    let met: usize = row[6].parse().unwrap();
    assert_eq!(met, ft.criteria_met());
    let flags: usize = row[7..].iter().map(|f| f.parse::<usize>().unwrap()).sum();
    assert_eq!(flags, met, "the 0/1 columns add up to criteria_met");
    // Deterministic: the same seed, the same map.
    let again = run_family(&grid, 0, &trainer(), &|_, _| {}).unwrap();
    assert_eq!(again.csv(), csv);
}
