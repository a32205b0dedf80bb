//! Cost of one plant call: an averaged PWM period (50 us) and one switching
//! interval (an edge-to-edge interval of 3.85 us, the mean at 20 kHz with
//! 13 intervals per period), from a state in motion under load.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ema_plant::{
    Bridge, EnergyLedger, PlantFaults, PlantParams, PlantState, electrical_angle, step,
};

/// A state in motion: lever at 0.2 rad, 60 % of the no-load speed, currents flowing.
fn moving_state(p: &PlantParams) -> PlantState {
    let mut s = PlantState::at_rest(p, 0.2);
    s.omega_m_rad_s = 0.6 * p.no_load_motor_speed_rad_s(p.supply.nominal_voltage_v);
    s.omega_s_rad_s = s.omega_m_rad_s / p.gearbox.ratio;
    let th = electrical_angle(p, &s);
    for k in 0..3 {
        s.i_abc_a[k] = -0.8 * (th - k as f64 * 2.0 * std::f64::consts::PI / 3.0).sin();
    }
    s
}

fn bench_step(c: &mut Criterion) {
    let p = PlantParams::default();
    let f = PlantFaults::default();
    let s0 = moving_state(&p);
    let averaged = [
        Bridge::Averaged(0.42),
        Bridge::Averaged(-0.31),
        Bridge::Averaged(-0.11),
    ];
    c.bench_function("step_averaged_50us", |b| {
        let mut s = s0;
        let mut ledger = EnergyLedger::default();
        b.iter(|| {
            step(
                &p,
                &mut s,
                black_box(&averaged),
                &f,
                black_box(50e-6),
                &mut ledger,
            );
            // Keep the state bounded over millions of iterations.
            if s.theta_m_rad.abs() > 30.0 {
                s = s0;
            }
        })
    });
    let switching = [Bridge::Positive, Bridge::Freewheel, Bridge::Negative];
    c.bench_function("step_switching_interval_3_85us", |b| {
        let mut s = s0;
        let mut ledger = EnergyLedger::default();
        b.iter(|| {
            step(
                &p,
                &mut s,
                black_box(&switching),
                &f,
                black_box(3.85e-6),
                &mut ledger,
            );
            if s.theta_m_rad.abs() > 30.0 || s.i_abc_a[0].abs() > 5.0 {
                s = s0;
            }
        })
    });
    let dead = [Bridge::Off, Bridge::Freewheel, Bridge::Negative];
    c.bench_function("step_switching_dead_time_0_5us", |b| {
        let mut s = s0;
        let mut ledger = EnergyLedger::default();
        b.iter(|| {
            step(
                &p,
                &mut s,
                black_box(&dead),
                &f,
                black_box(0.5e-6),
                &mut ledger,
            );
            if s.i_abc_a[0] == 0.0 {
                s = s0;
            }
        })
    });
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
