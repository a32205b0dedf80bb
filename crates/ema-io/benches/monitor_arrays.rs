//! The PTMs on arrays (what `ema.monitor` runs): one hour of a 250 Hz log,
//! 900,000 samples, per monitor and both with the time check.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ema_io::monitor_arrays::{check_times, run_detectors, run_ptm};
use ema_monitor::StandardLane;
use ema_sim::MonitorSetup;
use std::hint::black_box;

const N: usize = 900_000;

fn bench(c: &mut Criterion) {
    let setup = MonitorSetup::<StandardLane<f64>>::default();
    let t_m = setup.t_m();
    let time: Vec<f64> = (0..N).map(|i| i as f64 * t_m).collect();
    let demand: Vec<f64> = time.iter().map(|t| 0.1 * (2.0 * t).sin()).collect();
    let feedback: Vec<f64> = demand.iter().map(|d| 0.99 * d).collect();
    let supply = vec![270.0; N];
    let lane = setup.monitors();
    let mut g = c.benchmark_group("monitor_arrays");
    g.throughput(Throughput::Elements(N as u64));
    g.sample_size(20);
    g.bench_function("olm", |b| {
        b.iter(|| run_ptm("olm", &lane.0, black_box(&demand), &feedback, &supply))
    });
    g.bench_function("ilm", |b| {
        b.iter(|| run_ptm("ilm", &lane.1, black_box(&demand), &feedback, &supply))
    });
    g.bench_function("check_times", |b| {
        b.iter(|| check_times(black_box(&time), t_m))
    });
    g.bench_function("both_checked", |b| {
        b.iter(|| run_detectors(&setup, black_box(&time), &demand, &feedback, &supply))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
