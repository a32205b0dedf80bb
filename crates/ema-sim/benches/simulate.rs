//! One second of simulated time in each fidelity (the real-time factor is
//! one second over the measured time per iteration).
//!
//! `cargo bench -p ema-sim --bench simulate -- --warm-up-time 1 --measurement-time 5`

use criterion::{Criterion, criterion_group, criterion_main};
use ema_sim::{CommandProfile, FaultSchedule, Fidelity, SimConfig, simulate};
use std::hint::black_box;

/// A smooth one-second manoeuvre: two shaped steps of about 11 % of the
/// full stroke (second-order shaping at 2.5 Hz, damping 0.8).
fn manoeuvre() -> CommandProfile {
    let dt = 1e-3;
    let wn = 2.0 * std::f64::consts::PI * 2.5;
    let (mut x, mut v) = (0.0f64, 0.0f64);
    let mut time_s = Vec::new();
    let mut theta = Vec::new();
    for k in 0..=1000 {
        let t = k as f64 * dt;
        time_s.push(t);
        theta.push(x);
        let r = if t < 0.1 {
            0.0
        } else if t < 0.55 {
            0.12
        } else {
            0.0
        };
        for _ in 0..10 {
            v += 1e-4 * (wn * wn * (r - x) - 2.0 * 0.8 * wn * v);
            x += 1e-4 * v;
        }
    }
    CommandProfile {
        time_s,
        theta_demand_rad: theta,
        manoeuvre_starts_s: vec![0.0, 0.1, 0.55],
    }
}

fn bench(c: &mut Criterion) {
    let prof = manoeuvre();
    let faults = FaultSchedule::new();
    let mut g = c.benchmark_group("simulate_1s");
    for fid in [Fidelity::Averaged, Fidelity::Switching] {
        let cfg = SimConfig::reference(fid, 1);
        g.bench_function(fid.as_str(), |b| {
            b.iter(|| {
                let r = simulate(black_box(&cfg), &prof, &faults, 1.0, &mut |_| {});
                black_box(r.map(|r| r.stats.plant_steps).unwrap_or(0))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
