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

/// A file where a directory goes, or a directory where a file goes, is
/// found before the first simulation, in words that say which; nothing is
/// simulated and no case directory is created beside a refused one.
#[test]
fn a_layout_clash_fails_before_simulating() {
    let dir = Dir::new();
    std::fs::create_dir_all(dir.join("r/data")).unwrap();
    dir.write("r/data/fm3", "a file");
    let e = dir.ema(["reproduce", "--out", "r"]).error();
    assert!(
        e.contains("--out") && e.contains("exists and is not a directory"),
        "{e}"
    );
    assert!(!dir.join("r/data/fm1").exists() && !dir.join("r/figures").exists());

    std::fs::create_dir_all(dir.join("s/figures/fm1_fm2_ptm.svg")).unwrap();
    let e = dir.ema(["reproduce", "--out", "s"]).error();
    assert!(
        e.contains("--out") && e.contains("is a directory where an output file"),
        "{e}"
    );
    assert!(!dir.join("s/data").exists());
}

#[test]
fn bad_flags_exit_2() {
    let dir = Dir::new();
    let run = dir.ema(["reproduce", "--fidelity", "exact"]);
    assert_eq!(run.status, Some(2), "{}", run.stderr);
    assert!(run.stderr.contains("--fidelity"));
    assert!(dir.files().is_empty());
}
