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

/// `ema reproduce` replaces only what an earlier ema run wrote: a user's
/// own `table2.csv` in its place is refused before anything is simulated
/// (and nothing is created beside it), and a user's
/// `data/fm1/timeseries.csv`, which the campaign does not write, stays as
/// it is through a run. A directory that another run holds is refused at
/// once.
#[test]
fn reproduce_replaces_only_its_own_files_and_one_run_at_a_time() {
    let dir = Dir::new();
    std::fs::create_dir_all(dir.join("r/data/fm1")).unwrap();
    dir.write("r/data/fm1/timeseries.csv", "mine");
    dir.write("r/table2.csv", "mine too");
    let args = ["reproduce", "--fidelity", "averaged", "--out", "r"];
    let e = dir.ema(args).error();
    assert!(
        e.contains("--out: r/table2.csv: is not a file of an earlier ema run into r")
            && e.contains("move it away"),
        "{e}"
    );
    assert_eq!(dir.read("r/table2.csv"), "mine too");
    assert!(!dir.join("r/figures").exists() && !dir.join("r/data/fm2").exists());
    std::fs::remove_file(dir.join("r/table2.csv")).unwrap();

    let lock = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(dir.join("r/.ema-lock"))
        .unwrap();
    lock.lock().unwrap();
    let e = dir.ema(args).error();
    assert!(
        e.starts_with("ema: error: --out: r: is in use by another ema run"),
        "{e}"
    );
    drop(lock);

    dir.ema(args).ok();
    assert_eq!(dir.read("r/data/fm1/timeseries.csv"), "mine");
    assert!(dir.join("r/data/fm1/timeseries.parquet").is_file());
    assert!(dir.join("r/table2.csv").is_file() && dir.join("r/report.html").is_file());
    let manifest = dir.read("r/.ema-manifest");
    assert!(
        manifest.contains("\"data/fm1/timeseries.parquet\""),
        "{manifest}"
    );
    assert!(!manifest.contains("timeseries.csv"), "{manifest}");
}

/// `--design-map` adds the map's table, figure and report section to the
/// set (here on a one-point grid, so the test stays short), and prints
/// the map; without it they are not written.
#[test]
fn design_map_writes_its_table_and_figure_with_the_set() {
    let dir = Dir::new();
    let run = dir
        .ema([
            "reproduce",
            "--fidelity",
            "averaged",
            "--out",
            "r",
            "--design-map",
            "--design-map-grid",
            "1:0.28",
        ])
        .ok();
    assert!(
        run.stdout.contains("design map: 1 designs x 5 cases"),
        "{}",
        run.stdout
    );
    let csv = dir.read("r/design_map.csv");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 2, "{csv}");
    assert!(
        lines[0].starts_with("flux_factor,flux_linkage_wb,l_phase_h,voltage_margin,"),
        "{csv}"
    );
    assert!(lines[1].starts_with("1,0.055380,0.28,"), "{csv}");
    assert!(dir.read("r/figures/design_map.svg").starts_with("<svg"));
    let html = dir.read("r/report.html");
    assert!(html.contains("<h2>The design family</h2>"));
    assert!(dir.read("r/.ema-manifest").contains("design_map.csv"));

    // The grid without the map is a usage error.
    let usage = dir.ema(["reproduce", "--design-map-grid", "1:0.28", "--out", "s"]);
    assert_eq!(usage.status, Some(2));
    assert!(usage.stderr.contains("--design-map"), "{}", usage.stderr);
    let e = dir
        .ema([
            "reproduce",
            "--design-map",
            "--design-map-grid",
            "0.7",
            "--out",
            "s",
        ])
        .error();
    assert!(e.contains("--design-map-grid: the grid is"), "{e}");
    assert!(
        !dir.join("s").exists(),
        "nothing made before the grid is read"
    );
}

/// The second Table 2 is the same campaign under the other reading of
/// eq. 11: a run configured `per_volt` gives as its own `table2.csv` the
/// default run's `table2_per_volt.csv`, and as its `table2_capped.csv` the
/// default run's `table2.csv`. The data and `summary.json` are the
/// configured reading's.
#[test]
fn the_second_table_2_is_the_campaign_under_the_other_reading() {
    let dir = Dir::new();
    dir.write(
        "per_volt.toml",
        "[monitor]\nspeed_limit_reading = \"per_volt\"\n",
    );
    let a = dir
        .ema(["reproduce", "--fidelity", "averaged", "--out", "a"])
        .ok();
    let b = dir
        .ema([
            "reproduce",
            "--fidelity",
            "averaged",
            "--config",
            "per_volt.toml",
            "--out",
            "b",
        ])
        .ok();
    for ext in ["csv", "md"] {
        assert_eq!(
            dir.read(&format!("a/table2_per_volt.{ext}")),
            dir.read(&format!("b/table2.{ext}"))
        );
        assert_eq!(
            dir.read(&format!("a/table2.{ext}")),
            dir.read(&format!("b/table2_capped.{ext}"))
        );
        assert!(!dir.join(&format!("a/table2_capped.{ext}")).exists());
        assert!(!dir.join(&format!("b/table2_per_volt.{ext}")).exists());
    }
    for (run, first, second) in [(&a, "capped", "per_volt"), (&b, "per_volt", "capped")] {
        let one = format!("Table 2 (speed_limit_reading = {first}): detection latency");
        let two = format!("Table 2 (speed_limit_reading = {second}): detection latency");
        let (i, j) = (run.stdout.find(&one), run.stdout.find(&two));
        assert!(i.is_some() && j.is_some() && i < j, "{}", run.stdout);
        assert!(
            run.stdout
                .contains("5 cases under 2 readings of eq. 11 in "),
            "{}",
            run.stdout
        );
    }
    let html = dir.read("b/report.html");
    assert!(
        html.contains("<h2>Table 2 (speed_limit_reading = capped)</h2>"),
        "the second Table 2 in the report"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&dir.read("b/data/fm4/summary.json")).unwrap();
    let m = &summary["configuration"]["monitor"];
    assert_eq!(m["speed_limit_reading"], "per_volt");
    assert_eq!(m["k_v_omega"], 1.047 / 28.0);
    assert_eq!(m["omega_a_sat"], 1.047);
}
