//! The shipped example log: it is what the generator writes, and both
//! monitors, in f32 and in f64, see its jam and nothing else.

use ema_monitor::{IlmPtm, OlmPtm};

use crate::run;
use crate::synth::{self, LogSpec, Sample, T_M_S};

fn shipped_path() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/jam-log.csv")
}

/// Reads the shipped log (our own simple format: a header, then four
/// numbers a row).
fn shipped() -> Vec<Sample> {
    let text = std::fs::read_to_string(shipped_path()).expect("examples/jam-log.csv is shipped");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(synth::HEADER));
    lines
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            Sample {
                time_s: v[0],
                theta_demand_rad: v[1],
                theta_feedback_rad: v[2],
                supply_voltage_v: v[3],
            }
        })
        .collect()
}

#[test]
fn shipped_log_is_what_the_generator_writes() {
    let mut regenerated = Vec::new();
    synth::write_csv(&synth::generate(LogSpec::EXAMPLE), &mut regenerated).unwrap();
    let shipped = std::fs::read(shipped_path()).unwrap();
    assert!(
        shipped == regenerated,
        "examples/jam-log.csv is stale: regenerate it with \
         `cargo run -p ema-monitor --example jam_log > examples/jam-log.csv`"
    );
}

#[test]
fn both_monitors_detect_the_jam_in_f32_and_f64_alike() {
    let log = shipped();
    let jam = (LogSpec::EXAMPLE.jam_at_s.unwrap() / T_M_S).round() as usize;
    let dropout = (LogSpec::EXAMPLE.dropout_at_s.unwrap() / T_M_S).round() as usize;
    let olm64 = run(&OlmPtm::<f64>::table1(), &log);
    let ilm64 = run(&IlmPtm::<f64>::table1(), &log);
    let olm32 = run(&OlmPtm::<f32>::table1(), &log);
    let ilm32 = run(&IlmPtm::<f32>::table1(), &log);
    for (name, t) in [("OLM", &olm64), ("ILM", &ilm64)] {
        let flag = t.flag_at.unwrap_or_else(|| panic!("{name} missed the jam"));
        // Not before the jam, and within 100 ms (25 samples) of it: the
        // paper's tuning requirement for a mechanical jam.
        assert!(
            flag >= jam + 19 && flag <= jam + 25,
            "{name} flag at sample {flag}, jam at {jam}"
        );
        // The dropped sample counts as an exceedance.
        assert!(t.counts[dropout] >= 2, "{name} ignored the dropped sample");
    }
    // Normal operation: the counter peaks of the paper's Figure 7 (below
    // 40 % of lat for the OLM, 30 % for the ILM), dropout included.
    assert!(
        olm64.peak_before(jam) < 16,
        "OLM peak {}",
        olm64.peak_before(jam)
    );
    assert!(
        ilm64.peak_before(jam) < 12,
        "ILM peak {}",
        ilm64.peak_before(jam)
    );
    assert_eq!(olm32.flag_at, olm64.flag_at);
    assert_eq!(ilm32.flag_at, ilm64.flag_at);
    eprintln!(
        "example log: jam at sample {jam}; OLM flag {:?} (peak before {}), ILM flag {:?} (peak before {})",
        olm64.flag_at,
        olm64.peak_before(jam),
        ilm64.flag_at,
        ilm64.peak_before(jam)
    );
}
