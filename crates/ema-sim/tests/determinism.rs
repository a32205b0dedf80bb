//! Bitwise determinism: the same seed gives bit-identical columns; a
//! different seed changes the noise.

mod common;
use common::*;
use ema_sim::{Fault, FaultKind, FaultSchedule, Fidelity, Phase, SimConfig, Timeseries};

/// Every recorded column, as bits: the plant and sensor columns, then each
/// monitor's signals, residual, counter and flag.
fn columns(ts: &Timeseries) -> Vec<(String, Vec<u64>)> {
    let f = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
    let mut out: Vec<(String, Vec<u64>)> = ts
        .samples
        .head()
        .into_iter()
        .chain(ts.samples.tail())
        .map(|(name, v)| (name.to_string(), f(v)))
        .collect();
    for m in &ts.monitors {
        for (suffix, v) in &m.signals {
            out.push((format!("{}_{suffix}", m.name), f(v)));
        }
        out.push((format!("{}_u", m.name), f(&m.u)));
        out.push((
            format!("{}_count", m.name),
            m.count.iter().map(|&x| u64::from(x)).collect(),
        ));
        out.push((
            format!("{}_flag", m.name),
            m.flag.iter().map(|&x| u64::from(x)).collect(),
        ));
    }
    // The plant and sensor columns, the link's demands, and per monitor u,
    // count, flag (and the PTMs' prediction).
    assert_eq!(out.len(), 89, "every column");
    out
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
        for ((name, x), (_, y)) in columns(&a.record).into_iter().zip(columns(&b.record)) {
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
    let n = a.record.len();
    assert!(
        differ(
            &a.record.samples.theta_rvdt2_rad,
            &b.record.samples.theta_rvdt2_rad
        ) > n / 2
    );
    assert!(
        differ(
            &a.record.samples.supply_voltage_v,
            &b.record.samples.supply_voltage_v
        ) > n / 2
    );
    // The demand is not noise.
    assert_eq!(
        a.record.samples.theta_demand_rad,
        b.record.samples.theta_demand_rad
    );
    // The noise is noise, not a different trajectory.
    assert!(
        rms_diff(
            &a.record.samples.theta_lever_rad,
            &b.record.samples.theta_lever_rad
        ) < 1e-4
    );
}
