//! Every sensor of the system is in the record and reads its measurand,
//! and a fault on any of them shows there: the CON lane's current sensors
//! and resolver as its current loop read them, and the MON lane's current,
//! phase-voltage and PSU temperature sensors sampled at `t_m`.

mod common;
use common::*;
use ema_sim::{Fault, FaultKind, FaultSchedule, Fidelity, Phase, SensorId, SimResult, Timeseries};

fn worst(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn manoeuvre(faults: &FaultSchedule) -> SimResult {
    run_with(
        &config(Fidelity::Averaged),
        &normal_manoeuvre(),
        faults,
        2.0,
    )
}

#[test]
fn every_sensor_reads_its_measurand() {
    let r = manoeuvre(&FaultSchedule::new());
    let ts = &r.record;
    let cfg = config(Fidelity::Averaged);
    // Current sensors: 3 mA noise, 2 mA bias, 2.4 mA counts: within 25 mA
    // of the coil currents (the line currents of a healthy drive).
    for (name, reading, truth) in [
        ("cs_a1", &ts.samples.cs_a1_a, &ts.samples.i_a_a),
        ("cs_b1", &ts.samples.cs_b1_a, &ts.samples.i_b_a),
        ("cs_c1", &ts.samples.cs_c1_a, &ts.samples.i_c_a),
        ("cs_a2", &ts.samples.cs_a2_a, &ts.samples.i_a_a),
        ("cs_b2", &ts.samples.cs_b2_a, &ts.samples.i_b_a),
        ("cs_c2", &ts.samples.cs_c2_a, &ts.samples.i_c_a),
    ] {
        let e = worst(reading, truth);
        assert!(e < 0.025, "{name}: {e} A off");
    }
    let moving = ts.samples.i_a_a.iter().fold(0.0f64, |m, i| m.max(i.abs()));
    assert!(moving > 0.1, "the manoeuvre drives current: {moving} A");

    // The resolver reads the motor angle (lever angle times the gear
    // ratio), wrapped into [-pi, pi).
    let ratio = cfg.plant.gearbox.ratio;
    for (k, &res) in ts.samples.resolver_rad.iter().enumerate() {
        let theta_m = ts.samples.theta_lever_rad[k] * ratio;
        let d = (res - theta_m).rem_euclid(std::f64::consts::TAU);
        let d = d.min(std::f64::consts::TAU - d);
        assert!(d < 1e-3, "resolver {res} vs motor angle {theta_m}");
        assert!((-std::f64::consts::PI..std::f64::consts::PI).contains(&res));
    }

    // Phase voltages: within the bus, and driving when the coils carry
    // current.
    let bus = cfg.plant.supply.nominal_voltage_v + 0.5;
    for v in [&ts.samples.vs_a_v, &ts.samples.vs_b_v, &ts.samples.vs_c_v] {
        assert!(v.iter().all(|x| x.abs() <= bus));
        assert!(v.iter().any(|x| x.abs() > 1.0));
    }

    // PSU temperature: at ambient (plus the sensor's 0.5 degC bias) within
    // noise over a two-second run.
    let ambient = cfg.plant.thermal.ambient_temp_c;
    for &t in &ts.samples.ts_c {
        assert!((t - ambient).abs() < 2.0, "TS {t} degC, ambient {ambient}");
    }
}

/// The run of [`manoeuvre`] with the PTMs alone in the MON lane.
fn manoeuvre_ptms_only(faults: &FaultSchedule) -> SimResult<Timeseries> {
    let base = config(Fidelity::Averaged);
    let mut cfg = ema_sim::SimConfig::reference_with(
        ema_sim::MonitorSetup::<ema_monitor::PaperLane<f64>>::default(),
        Fidelity::Averaged,
        base.seed,
    );
    cfg.fail_safe_on_detection = base.fail_safe_on_detection;
    ema_sim::simulate(&cfg, &normal_manoeuvre(), faults, 2.0, &mut |_| {}).expect("valid run")
}

/// A lost MON-lane current sensor is named as the sensor, not taken for
/// an open coil: the coil monitor defers to the CON lane's sensor of the
/// same coil, which reads current, and the cross-lane current monitor
/// names the MON lane's.
#[test]
fn a_lost_mon_lane_current_sensor_is_named_not_taken_for_an_open_coil() {
    let mut f = FaultSchedule::new();
    f.push(Fault {
        time_s: 0.5,
        kind: FaultKind::SensorOpen {
            sensor: SensorId::CsB2,
        },
    });
    let r = manoeuvre(&f);
    let first = r.mode_changes.first().expect("isolated");
    assert_eq!(first.isolation_spec(), "sensor_open:cs_b2");
}

/// With the PTMs alone in the MON lane, its other sensors feed nothing.
#[test]
fn a_fault_on_a_mon_lane_sensor_shows_in_the_record_and_nowhere_else() {
    let manoeuvre = manoeuvre_ptms_only;
    let t_f = 0.5;
    let healthy = manoeuvre(&FaultSchedule::new());
    let faults: FaultSchedule = [
        FaultKind::SensorBias {
            sensor: SensorId::VsA,
            bias: 1.0,
        },
        FaultKind::SensorOpen {
            sensor: SensorId::CsB2,
        },
        FaultKind::SensorStuck {
            sensor: SensorId::Ts,
        },
    ]
    .into_iter()
    .map(|kind| Fault { time_s: t_f, kind })
    .collect();
    let faulty = manoeuvre(&faults);
    let (h, f) = (&healthy.record, &faulty.record);
    let after: Vec<usize> = (0..f.len())
        .filter(|&k| f.samples.time_s[k] >= t_f)
        .collect();
    assert!(after.len() > 100);

    // The bias goes in before the converter, so the reading moves by it to
    // within one count (80 V / 4096).
    let count = 80.0 / 4096.0;
    for &k in &after {
        let shift = f.samples.vs_a_v[k] - h.samples.vs_a_v[k];
        assert!((shift - 1.0).abs() <= count + 1e-12, "VS_a bias: {shift}");
        assert_eq!(f.samples.cs_b2_a[k], 0.0, "CS_b2 open");
        assert_eq!(f.samples.ts_c[k], f.samples.ts_c[after[0]], "TS stuck");
    }
    let moving = after.iter().any(|&k| h.samples.cs_b2_a[k].abs() > 0.05);
    assert!(moving, "CS_b2 would have read a current");

    // The MON lane's own sensors feed no controller and no PTM: everything
    // else is the same run, bit for bit (each sensor draws its own noise).
    let same = |a: &Timeseries, b: &Timeseries| {
        let cols = |t: &Timeseries| {
            [
                t.samples.theta_surface_rad.clone(),
                t.samples.theta_rvdt2_rad.clone(),
                t.samples.i_a_a.clone(),
                t.samples.cs_a2_a.clone(),
                t.samples.vs_b_v.clone(),
                t.monitor("olm").unwrap().u.clone(),
                t.monitor("ilm").unwrap().u.clone(),
            ]
        };
        cols(a)
            .iter()
            .zip(cols(b).iter())
            .all(|(x, y)| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()))
    };
    assert!(same(h, f));
    let before: Vec<usize> = (0..f.len())
        .filter(|&k| f.samples.time_s[k] < t_f)
        .collect();
    for &k in &before {
        assert_eq!(f.samples.vs_a_v[k].to_bits(), h.samples.vs_a_v[k].to_bits());
        assert_eq!(f.samples.ts_c[k].to_bits(), h.samples.ts_c[k].to_bits());
    }
}

#[test]
fn a_shorted_coil_reads_zero_on_its_line_current_sensors() {
    let t_f = 0.5;
    let r = manoeuvre(
        &[Fault {
            time_s: t_f,
            kind: FaultKind::ShortCoil { phase: Phase::A },
        }]
        .into_iter()
        .collect(),
    );
    let ts = &r.record;
    // From the first MON sample a full PWM period after the injection.
    let after: Vec<usize> = (0..ts.len())
        .filter(|&k| ts.samples.time_s[k] > t_f)
        .collect();
    let coil = after
        .iter()
        .map(|&k| ts.samples.i_a_a[k].abs())
        .fold(0.0, f64::max);
    assert!(coil > 0.05, "the shorted coil carries {coil} A");
    for &k in &after {
        // Noise (3 mA) and bias (2 mA) only.
        assert!(
            ts.samples.cs_a1_a[k].abs() < 0.02,
            "CS_a1 {}",
            ts.samples.cs_a1_a[k]
        );
        assert!(
            ts.samples.cs_a2_a[k].abs() < 0.02,
            "CS_a2 {}",
            ts.samples.cs_a2_a[k]
        );
    }
}
