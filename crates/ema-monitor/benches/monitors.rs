//! Speed of the monitors: one PTM step (predictor and FDL update) of the
//! OLM and the ILM, in f64 and f32, on a smooth log and (f64) on an erratic
//! one, and both PTMs over a one-hour log at 250 Hz (900,000 samples), by
//! hand and through the generic MON lane.
//!
//! `cargo bench -p ema-monitor --bench monitors -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ema_monitor::{
    Float, IlmPtm, LaneParams, MonInputs, MonLane, MonitorList, OlmPtm, Predictor, Ptm, PtmState,
    StandardLane,
};

/// One hour at 250 Hz.
const ONE_HOUR_SAMPLES: usize = 900_000;

/// A deterministic log: a demand of smooth sweeps, a feedback that follows
/// it with a small lag, and a rippled 28 V supply.
fn log<F: Float>(n: usize) -> Vec<(F, F, F)> {
    let mut out = Vec::with_capacity(n);
    let mut feedback = 0.0_f64;
    for k in 0..n {
        let t = k as f64 * 0.004;
        let demand = 0.2 * (0.5 * t).sin() + 0.05 * (3.1 * t).sin();
        feedback += 0.15 * (demand - feedback);
        let supply = 28.0 + 0.3 * (50.0 * t).sin();
        out.push((
            F::from_f64(demand),
            F::from_f64(feedback),
            F::from_f64(supply),
        ));
    }
    out
}

/// An erratic log: demands jumping at random across the stroke, so the
/// speed and acceleration limits engage in either direction at random (the
/// worst case for branch prediction).
fn erratic<F: Float>(n: usize) -> Vec<(F, F, F)> {
    let mut x = 0x2545_F491_4F6C_DD1D_u64;
    let mut draw = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    };
    (0..n)
        .map(|_| {
            let (d, fb, v) = (0.6 * draw(), 0.5 * draw(), 28.0 + 2.0 * draw());
            (F::from_f64(d), F::from_f64(fb), F::from_f64(v))
        })
        .collect()
}

fn bench_step<F: Float, P: Predictor<F>>(c: &mut Criterion, name: &str, ptm: Ptm<F, P>) {
    bench_step_on(c, name, ptm, log::<F>(4096));
}

fn bench_step_on<F: Float, P: Predictor<F>>(
    c: &mut Criterion,
    name: &str,
    ptm: Ptm<F, P>,
    inputs: Vec<(F, F, F)>,
) {
    const N: usize = 4096;
    assert_eq!(inputs.len(), N);
    let mut state = PtmState::default();
    let mut k = 0_usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (d, fb, v) = inputs[k % N];
            k += 1;
            black_box(ptm.step(&mut state, black_box(d), black_box(fb), black_box(v)))
        })
    });
}

fn steps(c: &mut Criterion) {
    bench_step(c, "olm_ptm_step_f64", OlmPtm::<f64>::table1());
    bench_step(c, "ilm_ptm_step_f64", IlmPtm::<f64>::table1());
    bench_step(c, "olm_ptm_step_f32", OlmPtm::<f32>::table1());
    bench_step(c, "ilm_ptm_step_f32", IlmPtm::<f32>::table1());
    bench_step_on(
        c,
        "olm_ptm_step_f64_erratic",
        OlmPtm::<f64>::table1(),
        erratic(4096),
    );
    bench_step_on(
        c,
        "ilm_ptm_step_f64_erratic",
        IlmPtm::<f64>::table1(),
        erratic(4096),
    );
}

fn run_both<F: Float>(olm: &OlmPtm<F>, ilm: &IlmPtm<F>, inputs: &[(F, F, F)]) -> (u16, u16) {
    let mut so = PtmState::default();
    let mut si = PtmState::default();
    let mut peak = (0, 0);
    for &(d, fb, v) in inputs {
        let o = olm.step(&mut so, d, fb, v);
        let i = ilm.step(&mut si, d, fb, v);
        peak = (peak.0.max(o.count), peak.1.max(i.count));
    }
    peak
}

fn one_hour<F: Float>(c: &mut Criterion, name: &str) {
    let inputs = log::<F>(ONE_HOUR_SAMPLES);
    let (olm, ilm) = (OlmPtm::<F>::table1(), IlmPtm::<F>::table1());
    let mut group = c.benchmark_group("one_hour_log");
    group.throughput(Throughput::Elements(ONE_HOUR_SAMPLES as u64));
    group.sample_size(10);
    group.bench_function(name, |b| {
        b.iter(|| {
            black_box(run_both(
                black_box(&olm),
                black_box(&ilm),
                black_box(&inputs),
            ))
        })
    });
    group.finish();
}

/// The same hour through the generic MON lane (`MonLane` of
/// `StandardLane`), as the simulation loop and `ema monitor` run it: the
/// list costs nothing over the two monitors called by hand.
fn one_hour_lane<F: Float>(c: &mut Criterion, name: &str) {
    let inputs = log::<F>(ONE_HOUR_SAMPLES);
    let lane = StandardLane::<F>::new(&LaneParams::table1(), &StandardLane::<F>::default_params())
        .expect("Table 1 is valid");
    let mut group = c.benchmark_group("one_hour_log");
    group.throughput(Throughput::Elements(ONE_HOUR_SAMPLES as u64));
    group.sample_size(10);
    group.bench_function(name, |b| {
        b.iter(|| {
            let mut mon = MonLane::new(black_box(lane));
            let mut peak = (0, 0);
            for &(d, fb, v) in black_box(&inputs) {
                let [o, i, ..] = mon.step(&MonInputs::ptm(d, fb, v));
                peak = (peak.0.max(o.count), peak.1.max(i.count));
            }
            black_box(peak)
        })
    });
    group.finish();
}

fn logs(c: &mut Criterion) {
    one_hour::<f64>(c, "olm_and_ilm_f64");
    one_hour::<f32>(c, "olm_and_ilm_f32");
    one_hour_lane::<f64>(c, "lane_f64");
    one_hour_lane::<f32>(c, "lane_f32");
}

criterion_group!(benches, steps, logs);
criterion_main!(benches);
