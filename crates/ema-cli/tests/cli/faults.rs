//! `ema faults`: bad input is reported before any simulation, and a run
//! writes the matrix's table and figure as one set. (What the matrix
//! holds is tested in `ema-campaign`'s `fault_matrix`.)

use crate::util::Dir;

#[test]
fn bad_config_and_bad_flags_fail_before_anything_is_written() {
    let dir = Dir::new();
    dir.write("c.toml", "[monitor.supply]\ngain_tol = 2\n");
    let e = dir
        .ema(["faults", "--config", "c.toml", "--out", "m"])
        .error();
    assert!(
        e.contains("--config") && e.contains("c.toml") && e.contains("gain_tol"),
        "{e}"
    );
    let run = dir.ema(["faults", "--fidelity", "exact", "--out", "m"]);
    assert_eq!(run.status, Some(2), "{}", run.stderr);
    assert!(run.stderr.contains("--fidelity"), "{}", run.stderr);
    dir.write("f", "a file");
    let e = dir.ema(["faults", "--out", "f/m"]).error();
    assert!(e.contains("--out") && e.contains("f/m"), "{e}");
    assert_eq!(dir.files(), vec!["c.toml".to_string(), "f".to_string()]);
}

/// The table's columns as the interface gives them, a row per fault and
/// one for normal operation (which no monitor flags), the figure; a
/// second run replaces the set and keeps a user's file beside it; a
/// user's file in an output's place is refused.
#[test]
fn a_run_writes_the_table_and_the_figure_as_one_set() {
    let dir = Dir::new();
    let args = ["faults", "--fidelity", "averaged", "--out", "m"];
    let run = dir.ema(args).ok();
    assert!(
        run.stdout.contains("isolated as themselves")
            && run.stdout.contains("0 monitor flags in normal operation"),
        "{}",
        run.stdout
    );
    let csv = dir.read("m/fault_matrix.csv");
    let mut lines = csv.lines();
    let head = lines.next().unwrap_or_default();
    assert!(
        head.starts_with(
            "fault,ptm_detected,ptm_latency_s,isolated_as,isolation_latency_s,final_mode,correct,\
             olm_latency_s,ilm_latency_s,coil_latency_s"
        ),
        "{head}"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 57, "{csv}");
    let cols = head.split(',').count();
    assert!(rows.iter().all(|r| r.split(',').count() == cols), "{csv}");
    let none = rows
        .iter()
        .find(|r| r.starts_with("none,"))
        .expect("a row for normal operation");
    assert!(none.starts_with("none,false,,,,normal,true,"), "{none}");
    assert!(none.split(',').skip(7).all(str::is_empty), "{none}");
    assert!(
        rows.iter()
            .any(|r| r.starts_with("jam,true,") && r.contains(",jam,")),
        "{csv}"
    );
    let svg = dir.read("m/fault_matrix.svg");
    assert!(svg.starts_with("<svg") && svg.contains(">link_loss<"));

    dir.write("m/notes.txt", "mine");
    dir.ema(args).ok();
    assert_eq!(dir.read("m/notes.txt"), "mine");
    assert_eq!(
        dir.read("m/fault_matrix.csv"),
        csv,
        "the same inputs, the same table"
    );

    let other = Dir::new();
    std::fs::create_dir_all(other.join("m")).unwrap();
    other.write("m/fault_matrix.csv", "mine");
    let e = other.ema(args).error();
    assert!(e.contains("is not a file of an earlier ema run"), "{e}");
    assert_eq!(other.read("m/fault_matrix.csv"), "mine");
}
