//! Bitwise determinism: the same seed gives bit-identical columns; a
//! different seed changes the noise.

mod common;
use common::*;
use ema_sim::{Fault, FaultKind, FaultSchedule, Fidelity, Phase, SimConfig, Timeseries};

fn columns(ts: &Timeseries) -> Vec<(&'static str, Vec<u64>)> {
    let f = |v: &Vec<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
    let u = |v: &Vec<u32>| v.iter().map(|&x| u64::from(x)).collect::<Vec<u64>>();
    let b = |v: &Vec<bool>| v.iter().map(|&x| u64::from(x)).collect::<Vec<u64>>();
    vec![
        ("time_s", f(&ts.time_s)),
        ("theta_demand_rad", f(&ts.theta_demand_rad)),
        ("theta_surface_rad", f(&ts.theta_surface_rad)),
        ("theta_lever_rad", f(&ts.theta_lever_rad)),
        ("theta_rvdt1_rad", f(&ts.theta_rvdt1_rad)),
        ("theta_rvdt2_rad", f(&ts.theta_rvdt2_rad)),
        ("motor_speed_rad_s", f(&ts.motor_speed_rad_s)),
        ("i_a_a", f(&ts.i_a_a)),
        ("i_b_a", f(&ts.i_b_a)),
        ("i_c_a", f(&ts.i_c_a)),
        ("supply_voltage_v", f(&ts.supply_voltage_v)),
        ("hinge_moment_nm", f(&ts.hinge_moment_nm)),
        ("olm_theta_rad", f(&ts.olm_theta_rad)),
        ("olm_u", f(&ts.olm_u)),
        ("olm_count", u(&ts.olm_count)),
        ("olm_flag", b(&ts.olm_flag)),
        ("ilm_theta_rad", f(&ts.ilm_theta_rad)),
        ("ilm_u", f(&ts.ilm_u)),
        ("ilm_count", u(&ts.ilm_count)),
        ("ilm_flag", b(&ts.ilm_flag)),
    ]
}

fn faults() -> FaultSchedule {
    [Fault {
        time_s: 0.8,
        kind: FaultKind::OpenCoil { phase: Phase::B },
    }]
    .into_iter()
    .collect()
}

#[test]
fn same_seed_gives_bit_identical_results() {
    let prof = smooth_steps(&[0.0, 0.1, -0.05], 0.4, 2.5, 0.8);
    for fid in [Fidelity::Averaged, Fidelity::Switching] {
        let cfg = SimConfig::reference(fid, 42);
        let a = run_with(&cfg, &prof, &faults(), 1.2);
        let b = run_with(&cfg, &prof, &faults(), 1.2);
        for ((name, x), (_, y)) in columns(&a.timeseries)
            .into_iter()
            .zip(columns(&b.timeseries))
        {
            assert_eq!(
                x,
                y,
                "{} column {name} differs between identical runs",
                fid.as_str()
            );
        }
        assert_eq!(a.energy.supply_j.to_bits(), b.energy.supply_j.to_bits());
        assert_eq!(a.energy.residual_j.to_bits(), b.energy.residual_j.to_bits());
    }
}

#[test]
fn a_different_seed_changes_the_noise() {
    let prof = smooth_steps(&[0.0, 0.1, -0.05], 0.4, 2.5, 0.8);
    let a = run(&SimConfig::reference(Fidelity::Averaged, 1), &prof, 1.2);
    let b = run(&SimConfig::reference(Fidelity::Averaged, 2), &prof, 1.2);
    let differ = |x: &[f64], y: &[f64]| x.iter().zip(y).filter(|(p, q)| p != q).count();
    let n = a.timeseries.len();
    assert!(differ(&a.timeseries.theta_rvdt2_rad, &b.timeseries.theta_rvdt2_rad) > n / 2);
    assert!(
        differ(
            &a.timeseries.supply_voltage_v,
            &b.timeseries.supply_voltage_v
        ) > n / 2
    );
    // The demand is not noise.
    assert_eq!(a.timeseries.theta_demand_rad, b.timeseries.theta_demand_rad);
    // The noise is noise, not a different trajectory.
    assert!(rms_diff(&a.timeseries.theta_lever_rad, &b.timeseries.theta_lever_rad) < 1e-4);
}
