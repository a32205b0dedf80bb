//! The cost of a Monte Carlo run: one run of the 31.2 s generated
//! manoeuvre in averaged fidelity as a campaign keeps it (its record,
//! no time series), against one `simulate` of the same run keeping its
//! whole time series (what `ema simulate` computes before writing), and
//! a batch of 16 runs on the batch runner (runs per second on all cores).
//!
//! `cargo bench -p ema-campaign --bench montecarlo -- --warm-up-time 1 --measurement-time 20`

use criterion::{Criterion, criterion_group, criterion_main};
use ema_campaign::batch::run_batch_collect;
use ema_campaign::montecarlo::Campaign;
use ema_io::dispersion::Dispersion;
use ema_sim::{FaultSchedule, Fidelity, SimConfig};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let cfg = SimConfig::reference(Fidelity::Averaged, 0);
    let camp =
        Campaign::new(16, 1, &[], &cfg, Dispersion::builtin(), None).expect("a valid campaign");
    let mut g = c.benchmark_group("montecarlo_31s_averaged");
    g.sample_size(10);
    g.bench_function("one_run_record", |b| {
        b.iter(|| black_box(camp.execute(black_box(3), false).map(|r| r.0.met)))
    });
    g.bench_function("one_run_full_series", |b| {
        let s = camp.setup(3);
        let none = FaultSchedule::new();
        b.iter(|| {
            let r = ema_sim::simulate(&s.cfg, &s.profile, &none, 31.2, &mut |_| {});
            black_box(r.map(|r| r.record.len()).unwrap_or(0))
        })
    });
    let items: Vec<u64> = (0..16).collect();
    g.bench_function("batch_of_16_runs", |b| {
        b.iter(|| {
            let out = run_batch_collect(
                &items,
                |_, &i, _| camp.execute(i, false).map(|r| r.0.met),
                |_, _| Ok::<_, ()>(()),
                &|_, _| {},
            );
            black_box(out.map(|v| v.len()).unwrap_or(0))
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
