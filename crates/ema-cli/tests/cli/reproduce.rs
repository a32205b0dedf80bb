//! `ema reproduce`: bad input is reported before any simulation starts.
//! (A full run, its files and the README's copy of its result are tested
//! in `readme`; the pattern of Table 2 in `ema-campaign`'s tests.)

use crate::util::Dir;

#[test]
fn bad_config_fails_before_anything_is_written() {
    let dir = Dir::new();
    dir.write("c.toml", "[monitor]\nlat = 0\n");
    let e = dir
        .ema(["reproduce", "--config", "c.toml", "--out", "r"])
        .error();
    assert!(e.contains("--config") && e.contains("lat"), "{e}");
    assert!(
        !dir.join("r").exists(),
        "no output directory before a valid configuration"
    );
}

#[test]
fn unwritable_out_fails_before_simulating() {
    let dir = Dir::new();
    dir.write("f", "a file");
    let e = dir.ema(["reproduce", "--out", "f/report"]).error();
    assert!(e.contains("--out") && e.contains("f/report"), "{e}");
    assert_eq!(dir.files(), vec!["f".to_string()]);
}

#[test]
fn bad_flags_exit_2() {
    let dir = Dir::new();
    let run = dir.ema(["reproduce", "--fidelity", "exact"]);
    assert_eq!(run.status, Some(2), "{}", run.stderr);
    assert!(run.stderr.contains("--fidelity"));
    assert!(dir.files().is_empty());
}
