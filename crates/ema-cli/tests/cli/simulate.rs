//! `ema simulate`: short runs in averaged fidelity, both formats, and the
//! refusal of bad input (exit status 2, a message naming the flag, file,
//! line or key) before anything is simulated or written.

use crate::util::Dir;

/// Short runs keep the suite fast; averaged fidelity is the fast one.
const SHORT: [&str; 4] = ["--duration", "0.2", "--fidelity", "averaged"];

fn simulate(dir: &Dir, extra: &[&str]) -> crate::util::Run {
    let mut args = vec!["simulate"];
    args.extend_from_slice(&SHORT);
    args.extend_from_slice(extra);
    dir.ema(args)
}

/// The value of `"key": value` in a pretty-printed JSON text.
fn json_value<'a>(text: &'a str, key: &str) -> Option<&'a str> {
    let pat = format!("\"{key}\": ");
    let at = text.find(&pat)? + pat.len();
    let rest = &text[at..];
    let end = rest.find([',', '\n']).unwrap_or(rest.len());
    Some(rest[..end].trim())
}

#[test]
fn parquet_run_writes_timeseries_and_summary() {
    let dir = Dir::new();
    let run = simulate(&dir, &["--case", "fm4", "--out", "o"]).ok();
    assert!(run.stdout.contains("seed 0"), "{}", run.stdout);
    let bytes = std::fs::read(dir.join("o/timeseries.parquet")).unwrap();
    assert!(bytes.starts_with(b"PAR1") && bytes.ends_with(b"PAR1"));
    let summary = dir.read("o/summary.json");
    assert_eq!(json_value(&summary, "seed"), Some("0"));
    assert_eq!(json_value(&summary, "fidelity"), Some("\"averaged\""));
    assert_eq!(json_value(&summary, "case"), Some("\"fm4\""));
    assert_eq!(json_value(&summary, "profile"), Some("\"trainer\""));
    assert_eq!(json_value(&summary, "spec"), Some("\"supply:0.7@10.4\""));
    for key in [
        "supply_j",
        "copper_j",
        "residual_j",
        "wall_s",
        "real_time_factor",
        "olm_s",
        "ilm_s",
    ] {
        assert!(
            json_value(&summary, key).is_some(),
            "{key} missing: {summary}"
        );
    }
    assert!(
        summary.contains("\"plant\"")
            && summary.contains("\"control\"")
            && summary.contains("\"monitor\"")
    );
}

#[test]
fn csv_run_has_the_promised_columns_and_one_row_per_mon_sample() {
    let dir = Dir::new();
    simulate(
        &dir,
        &[
            "--format",
            "csv",
            "--fault",
            "jam@0.1",
            "--fault",
            "sensor_bias:rvdt2:0.01@0.05",
            "--seed",
            "7",
            "--out",
            "o",
        ],
    )
    .ok();
    let text = dir.read("o/timeseries.csv");
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with(
        "time_s,theta_demand_rad,theta_surface_rad,theta_rvdt1_rad,theta_rvdt2_rad,motor_speed_rad_s,\
i_a_a,i_b_a,i_c_a,supply_voltage_v,hinge_moment_nm,olm_theta_rad,olm_u,olm_count,olm_flag,\
ilm_theta_rad,ilm_u,ilm_count,ilm_flag"
    ));
    // 0.2 s at t_m = 4 ms, first row at t = 0.
    assert_eq!(lines.count(), 51);
    let summary = dir.read("o/summary.json");
    assert_eq!(json_value(&summary, "seed"), Some("7"));
    assert!(summary.contains("\"sensor_bias:rvdt2:0.01@0.05\"") && summary.contains("\"jam@0.1\""));
}

#[test]
fn same_seed_same_bytes() {
    let dir = Dir::new();
    simulate(&dir, &["--format", "csv", "--out", "a"]).ok();
    simulate(&dir, &["--format", "csv", "--out", "b"]).ok();
    assert_eq!(dir.read("a/timeseries.csv"), dir.read("b/timeseries.csv"));
    // The summary too, but for the wall-clock figures.
    let timeless = |text: String| -> Vec<String> {
        text.lines()
            .filter(|l| !l.contains("\"wall_s\"") && !l.contains("\"real_time_factor\""))
            .map(String::from)
            .collect()
    };
    let (a, b) = (dir.read("a/summary.json"), dir.read("b/summary.json"));
    assert!(a.contains("\"wall_s\""));
    assert_eq!(timeless(a), timeless(b));
}

#[test]
fn csv_profile_is_played() {
    let dir = Dir::new();
    dir.write(
        "p.csv",
        "time_s,theta_demand_rad,manoeuvre_start\n0,0,1\n0.1,0.01,0\n0.3,0.01,0\n",
    );
    simulate(
        &dir,
        &["--profile", "p.csv", "--format", "csv", "--out", "o"],
    )
    .ok();
    let summary = dir.read("o/summary.json");
    assert_eq!(json_value(&summary, "profile"), Some("\"p.csv\""));
    let last = dir
        .read("o/timeseries.csv")
        .lines()
        .last()
        .unwrap()
        .to_string();
    let demand: f64 = last.split(',').nth(1).unwrap().parse().unwrap();
    assert_eq!(demand, 0.01);
}

#[test]
fn a_demand_beyond_the_end_stroke_is_run_with_a_warning() {
    let dir = Dir::new();
    dir.write("p.csv", "time_s,theta_demand_rad\n0,0\n0.1,0.7\n0.2,0.7\n");
    let run = simulate(&dir, &["--profile", "p.csv", "--out", "o"]).ok();
    assert!(
        run.stderr
            .contains("ema: warning: --profile demands up to 0.700 rad, beyond the end stroke"),
        "{}",
        run.stderr
    );
    // Within the stroke, no warning.
    dir.write("q.csv", "time_s,theta_demand_rad\n0,0\n0.1,0.5\n");
    let run = simulate(&dir, &["--profile", "q.csv", "--out", "o3"]).ok();
    assert!(!run.stderr.contains("warning"), "{}", run.stderr);
}

#[test]
fn a_fault_after_the_end_of_the_run_is_listed_not_injected_and_warned_of() {
    let dir = Dir::new();
    let run = dir
        .ema([
            "simulate",
            "--fidelity",
            "averaged",
            "--case",
            "fm1",
            "--duration",
            "12",
            "--fault",
            "jam@100",
            "--out",
            "o",
        ])
        .ok();
    for spec in ["open_coil:b@20.8", "jam@100"] {
        let warning = format!(
            "ema: warning: the fault {spec} is at or after the end of the run (12 s): it is not injected"
        );
        assert!(run.stderr.contains(&warning), "{}", run.stderr);
    }
    assert!(!run.stderr.contains("open_coil:a@10.4"), "{}", run.stderr);
    assert!(run.stdout.contains("1 fault injected"), "{}", run.stdout);
    let summary = dir.read("o/summary.json");
    assert_eq!(summary.matches("\"injected\": true").count(), 1);
    assert_eq!(summary.matches("\"injected\": false").count(), 2);
}

/// The names in the directory `o` of `dir`, sorted.
fn names(dir: &Dir, o: &str) -> Vec<String> {
    let mut left: Vec<String> = std::fs::read_dir(dir.join(o))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    left
}

/// A run into a directory that holds an earlier run's files replaces them
/// all: the other format's time series does not stay behind. Beside them,
/// the directory's lock and its manifest (the files of the last run).
#[test]
fn an_earlier_runs_files_do_not_stay_behind() {
    let dir = Dir::new();
    simulate(&dir, &["--out", "o"]).ok();
    simulate(&dir, &["--out", "o", "--format", "csv"]).ok();
    assert_eq!(
        names(&dir, "o"),
        [
            ".ema-lock",
            ".ema-manifest",
            "summary.json",
            "timeseries.csv"
        ]
    );
    let manifest = dir.read("o/.ema-manifest");
    assert!(
        manifest.contains("\"timeseries.csv\"") && !manifest.contains("parquet"),
        "{manifest}"
    );
}

/// A user's own `summary.json` or `timeseries.parquet` in `--out` (not
/// written by ema: not in the directory's manifest) is never removed or
/// replaced: the run is refused before it simulates, naming the file and
/// what to do. A file of the user's that is not an output stays as it is.
#[test]
fn a_users_own_files_in_out_are_never_replaced() {
    let dir = Dir::new();
    std::fs::create_dir(dir.join("o")).unwrap();
    dir.write("o/summary.json", "my notes");
    let e = simulate(&dir, &["--out", "o"]).error();
    assert!(
        e.contains("--out: o/summary.json: is not a file of an earlier ema run into o")
            && e.contains("move it away, or choose another output directory"),
        "{e}"
    );
    assert_eq!(e.lines().count(), 1, "{e}");
    assert_eq!(dir.read("o/summary.json"), "my notes");
    std::fs::remove_file(dir.join("o/summary.json")).unwrap();
    dir.write("o/timeseries.parquet", "my data");
    let e = simulate(&dir, &["--out", "o"]).error();
    assert!(
        e.contains("o/timeseries.parquet: is not a file of an earlier ema run"),
        "{e}"
    );
    // Not an output of a CSV run: left alone.
    simulate(&dir, &["--out", "o", "--format", "csv"]).ok();
    assert_eq!(dir.read("o/timeseries.parquet"), "my data");
    // Edited since ema wrote it: refused as well.
    dir.write("o/summary.json", "{}");
    let e = simulate(&dir, &["--out", "o", "--format", "csv"]).error();
    assert!(
        e.contains("o/summary.json: is not a file of an earlier ema run"),
        "{e}"
    );
    assert_eq!(dir.read("o/summary.json"), "{}");
}

/// A run into a directory that another run holds is refused at once,
/// naming the directory; nothing in it changes.
#[test]
fn a_second_run_into_the_same_out_is_refused() {
    let dir = Dir::new();
    simulate(&dir, &["--out", "o"]).ok();
    let before = dir.read("o/summary.json");
    // Another run's lock, as a running `ema` holds it.
    let lock = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(dir.join("o/.ema-lock"))
        .unwrap();
    lock.lock().unwrap();
    let start = std::time::Instant::now();
    let e = simulate(&dir, &["--out", "o", "--format", "csv", "--seed", "1"]).error();
    assert!(
        e.starts_with("ema: error: --out: o: is in use by another ema run"),
        "{e}"
    );
    assert!(start.elapsed().as_secs_f64() < 5.0, "not refused at once");
    assert_eq!(dir.read("o/summary.json"), before);
    assert_eq!(
        names(&dir, "o"),
        [
            ".ema-lock",
            ".ema-manifest",
            "summary.json",
            "timeseries.parquet"
        ]
    );
    drop(lock);
    simulate(&dir, &["--out", "o", "--format", "csv", "--seed", "1"]).ok();
}

/// Two runs started at once into the same `--out` (a CSV run with seed 0
/// and a Parquet run with seed 1): the directory then holds one run's
/// complete set, never files of both.
#[test]
fn two_runs_at_once_leave_one_runs_set() {
    let dir = Dir::new();
    for _ in 0..3 {
        let spawn = |args: &[&str]| {
            std::process::Command::new(env!("CARGO_BIN_EXE_ema"))
                .args([
                    "simulate",
                    "--duration",
                    "2",
                    "--fidelity",
                    "averaged",
                    "--out",
                    "o",
                ])
                .args(args)
                .current_dir(dir.path())
                .output()
                .unwrap()
        };
        let (a, b) = std::thread::scope(|s| {
            let a = s.spawn(|| spawn(&["--format", "csv", "--seed", "0"]));
            let b = s.spawn(|| spawn(&["--format", "parquet", "--seed", "1"]));
            (a.join().unwrap(), b.join().unwrap())
        });
        for r in [&a, &b] {
            let code = r.status.code();
            let stderr = String::from_utf8_lossy(&r.stderr);
            assert!(
                code == Some(0)
                    || (code == Some(2) && stderr.contains("is in use by another ema run")),
                "{code:?}: {stderr}"
            );
        }
        assert!(a.status.success() || b.status.success());
        let files: Vec<String> = names(&dir, "o")
            .into_iter()
            .filter(|n| !n.starts_with(".ema-"))
            .collect();
        let summary = dir.read("o/summary.json");
        let seed = json_value(&summary, "seed");
        match seed {
            Some("0") => assert_eq!(files, ["summary.json", "timeseries.csv"]),
            Some("1") => assert_eq!(files, ["summary.json", "timeseries.parquet"]),
            other => panic!("seed {other:?}"),
        }
        assert_eq!(
            names(&dir, "o")
                .iter()
                .filter(|n| n.starts_with(".ema-"))
                .collect::<Vec<_>>(),
            [".ema-lock", ".ema-manifest"]
        );
    }
}

/// Stopped by `SIGTERM` while it simulates, a run leaves the earlier
/// run's set as it was, and nothing of its own (exit status 130). Killed
/// outright (`SIGKILL`), it leaves its journal, which the next run into the
/// directory clears.
#[cfg(unix)]
#[test]
fn an_interrupted_run_leaves_the_previous_set_whole() {
    use std::process::{Command, Stdio};
    let dir = Dir::new();
    simulate(&dir, &["--out", "o", "--format", "csv"]).ok();
    let before: Vec<(String, String)> = ["summary.json", "timeseries.csv"]
        .iter()
        .map(|f| (f.to_string(), dir.read(&format!("o/{f}"))))
        .collect();
    for signal in ["-TERM", "-KILL"] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_ema"))
            .args(["simulate", "--duration", "600", "--out", "o", "--seed", "5"])
            .current_dir(dir.path())
            .stderr(Stdio::null())
            .stdout(Stdio::null())
            .spawn()
            .unwrap();
        // The run has opened its directory (its journal is written, or
        // the earlier files are gone) and simulates.
        let started = (0..500).any(|_| {
            std::thread::sleep(std::time::Duration::from_millis(10));
            dir.join("o/.ema-journal").exists() || !dir.join("o/summary.json").exists()
        });
        assert!(started, "the run never opened its directory");
        std::thread::sleep(std::time::Duration::from_millis(200));
        let killed = Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let status = child.wait().unwrap();
        if signal == "-TERM" {
            assert_eq!(status.code(), Some(130));
            assert_eq!(
                names(&dir, "o"),
                [
                    ".ema-lock",
                    ".ema-manifest",
                    "summary.json",
                    "timeseries.csv"
                ]
            );
        }
        for (f, text) in &before {
            assert_eq!(&dir.read(&format!("o/{f}")), text, "{signal}: {f}");
        }
    }
    assert!(
        dir.join("o/.ema-journal").exists(),
        "SIGKILL runs no handler"
    );
    simulate(&dir, &["--out", "o", "--format", "csv"]).ok();
    assert_eq!(
        names(&dir, "o"),
        [
            ".ema-lock",
            ".ema-manifest",
            "summary.json",
            "timeseries.csv"
        ]
    );
}

/// The summary records the `--config` file's text as read, so the run can
/// be repeated exactly; without one, `null`.
#[test]
fn the_summary_records_the_configuration_text() {
    let dir = Dir::new();
    dir.write("c.toml", "# a comment\n[monitor.ilm]\nu_th = 0.0025\n");
    simulate(&dir, &["--config", "c.toml", "--out", "o"]).ok();
    let summary = dir.read("o/summary.json");
    assert!(
        summary.contains("\"config_toml\": \"# a comment\\n[monitor.ilm]\\nu_th = 0.0025\\n\""),
        "{summary}"
    );
    simulate(&dir, &["--out", "p"]).ok();
    assert!(dir.read("p/summary.json").contains("\"config_toml\": null"));
}

#[test]
fn bad_fault_spec_says_what_was_expected() {
    let dir = Dir::new();
    let e = simulate(&dir, &["--fault", "open_coil:d@10", "--out", "o"]).error();
    assert!(
        e.contains("--fault: `open_coil:d@10`: phase must be a, b or c"),
        "{e}"
    );
    let e = simulate(&dir, &["--fault", "magnet:0.6", "--out", "o"]).error();
    assert!(e.contains("missing `@TIME_S`"), "{e}");
    let e = simulate(&dir, &["--fault", "sensor_open:rvdt9@1", "--out", "o"]).error();
    assert!(e.contains("unknown sensor `rvdt9`"), "{e}");
    assert!(!dir.join("o").exists(), "nothing is written on bad input");
}

#[test]
fn bad_flags_are_refused_with_status_2() {
    let dir = Dir::new();
    let e = dir.ema(["simulate", "--duration", "-1"]).error();
    assert!(
        e.contains("--duration: `-1` must be a finite number of seconds > 0"),
        "{e}"
    );
    let e = dir.ema(["simulate", "--duration", "soon"]).error();
    assert!(e.contains("--duration"), "{e}");
    // clap's own usage errors also exit with 2 and name the flag.
    for args in [
        vec!["simulate", "--case", "fm9"],
        vec!["simulate", "--fidelity", "exact"],
        vec!["simulate", "--format", "xlsx"],
        vec!["simulate", "--seed", "-3"],
    ] {
        let run = dir.ema(&args);
        assert_eq!(run.status, Some(2), "{args:?}: {}", run.stderr);
        assert!(run.stderr.contains(args[1]), "{args:?}: {}", run.stderr);
    }
    assert!(
        dir.files().is_empty(),
        "nothing is written on bad input: {:?}",
        dir.files()
    );
}

#[test]
fn bad_profile_names_file_line_and_column() {
    let dir = Dir::new();
    dir.write("p.csv", "time_s,theta_demand_rad\n0,0\n0.1,zero\n");
    let e = simulate(&dir, &["--profile", "p.csv"]).error();
    assert!(
        e.contains(
            "--profile: p.csv: line 3, column 2 (`theta_demand_rad`): `zero` is not a number"
        ),
        "{e}"
    );
    let e = simulate(&dir, &["--profile", "missing.csv"]).error();
    assert!(e.contains("--profile: missing.csv: "), "{e}");
    // The operating system's reason, once.
    assert_eq!(e.matches("(os error").count(), 1, "{e}");
}

#[test]
fn bad_config_names_the_key() {
    let dir = Dir::new();
    dir.write("c.toml", "[monitor]\np_a = -1.0\n");
    let e = simulate(&dir, &["--config", "c.toml", "--out", "o"]).error();
    assert!(e.contains("--config") && e.contains("p_a"), "{e}");
    dir.write("d.toml", "[monitr]\np_a = 1.0\n");
    let e = simulate(&dir, &["--config", "d.toml", "--out", "o"]).error();
    assert!(e.contains("--config") && e.contains("monitr"), "{e}");
    let e = simulate(&dir, &["--config", "none.toml", "--out", "o"]).error();
    assert!(e.contains("none.toml"), "{e}");
    assert_eq!(e.matches("(os error").count(), 1, "{e}");
    assert!(!dir.join("o").exists());
}

/// A sample time that is not a whole number of PWM periods can only be
/// told from the whole configuration; it is refused when the file is
/// read, naming it and the key, and an earlier run's results stay.
#[test]
fn a_config_refused_as_a_whole_leaves_the_last_results() {
    let dir = Dir::new();
    simulate(&dir, &["--out", "o"]).ok();
    dir.write("c.toml", "[monitor]\nt_m = 0.00402\n");
    let e = simulate(&dir, &["--config", "c.toml", "--out", "o"]).error();
    assert!(e.contains("c.toml") && e.contains("monitor.t_m"), "{e}");
    assert!(dir.join("o/summary.json").exists() && dir.join("o/timeseries.parquet").exists());
}

/// An output path that is the run's own `--profile` or `--config` is
/// refused, and the input is left as it was.
#[test]
fn an_output_that_would_replace_an_input_is_refused() {
    let dir = Dir::new();
    let profile = "time_s,theta_demand_rad\n0,0\n1,0.1\n";
    std::fs::create_dir(dir.join("o")).unwrap();
    dir.write("o/timeseries.csv", profile);
    let e = simulate(
        &dir,
        &[
            "--profile",
            "o/timeseries.csv",
            "--out",
            "o",
            "--format",
            "csv",
        ],
    )
    .error();
    assert!(e.contains("--profile input"), "{e}");
    assert_eq!(dir.read("o/timeseries.csv"), profile);
    dir.write("o/summary.json", "[monitor]\nlat = 30\n");
    let e = simulate(&dir, &["--config", "./o/summary.json", "--out", "o"]).error();
    assert!(e.contains("--config input"), "{e}");
    assert_eq!(dir.read("o/summary.json"), "[monitor]\nlat = 30\n");
}

#[test]
fn unwritable_out_is_refused() {
    let dir = Dir::new();
    dir.write("f", "a file");
    let e = simulate(&dir, &["--out", "f/sub"]).error();
    assert!(e.contains("--out") && e.contains("f/sub"), "{e}");
    // A directory where no file can be made: named, not a temporary file.
    if std::path::Path::new("/proc/self").is_dir() {
        let e = simulate(&dir, &["--out", "/proc/self"]).error();
        assert!(e.contains("--out: /proc/self: "), "{e}");
        assert!(!e.contains(".ema-"), "{e}");
    }
}

/// A profile with a quote that is never closed is refused at the line
/// where it opens (not read as a shorter profile), and a UTF-16 profile is
/// told as such.
#[test]
fn a_profile_with_an_unclosed_quote_or_in_utf16_is_refused() {
    let dir = Dir::new();
    let mut text = String::from("time_s,theta_demand_rad\n0,0\n");
    for k in 1..100 {
        let theta = if k == 40 { "\"0.01" } else { "0.01" };
        text.push_str(&format!("{},{theta}\n", f64::from(k) * 0.01));
    }
    dir.write("p.csv", &text);
    let e = simulate(&dir, &["--profile", "p.csv", "--out", "o"]).error();
    assert_eq!(
        e,
        "ema: error: --profile: p.csv: line 42: column 2: a quote opens this field and is not \
         closed on its line (a field may not run over several lines)\n"
    );
    let utf16: Vec<u8> = "\u{feff}time_s,theta_demand_rad\n0,0\n0.1,0\n"
        .encode_utf16()
        .flat_map(u16::to_le_bytes)
        .collect();
    std::fs::write(dir.join("u.csv"), utf16).unwrap();
    let e = simulate(&dir, &["--profile", "u.csv", "--out", "o"]).error();
    assert!(
        e.contains("u.csv: line 1: the file is UTF-16 or UTF-32 text")
            && e.contains("save it as UTF-8"),
        "{e}"
    );
    assert!(!dir.join("o").exists());
}

/// A fault given twice that changes nothing the second time is warned of
/// and is not counted as injected (in the output or in `summary.json`);
/// a repeated bias adds up, so both are injected.
#[test]
fn a_repeated_fault_that_changes_nothing_is_not_injected() {
    let dir = Dir::new();
    let run = simulate(
        &dir,
        &["--fault", "jam@0.1", "--fault", "jam@0.1", "--out", "o"],
    )
    .ok();
    assert!(
        run.stderr.contains(
            "ema: warning: the fault jam@0.1 is given more than once: the repeat changes nothing"
        ),
        "{}",
        run.stderr
    );
    assert!(run.stdout.contains("1 fault injected"), "{}", run.stdout);
    let summary = dir.read("o/summary.json");
    assert_eq!(
        summary.matches("\"injected\": true").count(),
        1,
        "{summary}"
    );
    assert_eq!(
        summary.matches("\"injected\": false").count(),
        1,
        "{summary}"
    );
    let bias = "sensor_bias:rvdt2:0.01@0.05";
    let run = simulate(&dir, &["--fault", bias, "--fault", bias, "--out", "b"]).ok();
    assert!(run.stdout.contains("2 faults injected"), "{}", run.stdout);
    assert_eq!(
        dir.read("b/summary.json")
            .matches("\"injected\": true")
            .count(),
        2
    );
}

/// A user's number in a message is written short (`1e300`, not 301
/// digits), and one row is one row.
#[test]
fn messages_write_long_numbers_short_and_count_rows_in_words() {
    let dir = Dir::new();
    let far = format!("jam@1{}", "0".repeat(300));
    let run = simulate(&dir, &["--fault", &far, "--out", "o"]).ok();
    assert!(
        run.stderr.contains(
            "ema: warning: the fault jam@1e300 is at or after the end of the run (0.2 s): it is \
             not injected"
        ),
        "{}",
        run.stderr
    );
    assert!(run.stderr.len() < 200, "{}", run.stderr);
    // The summary keeps the exact form, which reads back.
    assert!(dir.read("o/summary.json").contains(&far[..20]));
    let run = dir
        .ema([
            "simulate",
            "--duration",
            "0.001",
            "--fidelity",
            "averaged",
            "--out",
            "one",
        ])
        .ok();
    assert!(run.stdout.contains("(1 row) and"), "{}", run.stdout);
    assert!(
        run.stdout.starts_with("simulated 0.001 s"),
        "{}",
        run.stdout
    );
}

/// The messages of the review, each one short line naming what is at
/// fault: an `--out` that is a file, a dangling link or a link loop (not
/// the bare "File exists" of the system); a TOML error (no snippet of the
/// file, no caret); numbers from the file written short; a supply far
/// below any actuator's named at its own key.
#[test]
fn messages_name_what_is_at_fault_in_one_short_line() {
    let dir = Dir::new();
    dir.write("afile", "mine");
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("nowhere", dir.join("dangling")).unwrap();
        std::os::unix::fs::symlink("loop", dir.join("loop")).unwrap();
    }
    let outs: &[(&str, &str)] = &[
        ("afile", "--out: afile: exists and is not a directory"),
        #[cfg(unix)]
        (
            "dangling",
            "--out: dangling: is a symbolic link to nowhere, which does not exist",
        ),
        #[cfg(unix)]
        (
            "loop",
            "--out: loop: cannot be followed to a directory: Too many levels of symbolic links",
        ),
    ];
    for (out, says) in outs {
        let e = simulate(&dir, &["--out", out]).error();
        assert!(e.starts_with(&format!("ema: error: {says}")), "{e}");
    }
    assert_eq!(dir.read("afile"), "mine");
    for (text, says) in [
        (
            "[monitor]\nlat = \"x\"\n",
            "--config: c.toml, line 2, column 7: key `monitor.lat`: invalid type: string \"x\", \
             expected an integer",
        ),
        ("[monitor\n", "--config: c.toml, line 1, column "),
        (
            "[monitor]\nt_m = 1e-300\n",
            "--config: c.toml: key `monitor.t_m`: 1e-300 s must be a whole number of PWM periods",
        ),
        (
            "[control]\nflux_linkage_wb = -1e308\n",
            "--config: c.toml: `control.flux_linkage_wb`: expected a finite value >= 0, found \
             -1e308",
        ),
        (
            "[plant.supply]\nnominal_voltage_v = 1e-300\n",
            "--config: c.toml: invalid value for `plant.supply.nominal_voltage_v`: expected a \
             value in [1 V, 10 kV], found 1e-300",
        ),
    ] {
        dir.write("c.toml", text);
        let e = simulate(&dir, &["--config", "c.toml", "--out", "o"]).error();
        assert!(e.starts_with(&format!("ema: error: {says}")), "{text}: {e}");
        assert!(e.len() < 300, "{text}: {e}");
    }
    assert!(!dir.join("o").exists());
}

/// `ema simulate` over the set of `ema reproduce` removes that set whole:
/// the `data/CASE/` and `figures/` directories ema made for it go too,
/// once they are empty; one holding a file of the user's stays, with it.
#[test]
fn a_run_over_a_campaign_leaves_no_empty_directories_of_it() {
    let dir = Dir::new();
    dir.ema(["reproduce", "--fidelity", "averaged", "--out", "r"])
        .ok();
    assert!(dir.join("r/data/fm1").is_dir() && dir.join("r/figures").is_dir());
    dir.write("r/data/fm2/notes.txt", "mine");
    simulate(&dir, &["--out", "r"]).ok();
    assert_eq!(
        names(&dir, "r"),
        [
            ".ema-lock",
            ".ema-manifest",
            "data",
            "summary.json",
            "timeseries.parquet"
        ]
    );
    assert_eq!(names(&dir, "r/data"), ["fm2"]);
    assert_eq!(dir.read("r/data/fm2/notes.txt"), "mine");
    std::fs::remove_file(dir.join("r/data/fm2/notes.txt")).unwrap();
    simulate(&dir, &["--out", "r", "--format", "csv"]).ok();
    assert_eq!(
        names(&dir, "r"),
        [
            ".ema-lock",
            ".ema-manifest",
            "summary.json",
            "timeseries.csv"
        ]
    );
}

/// `SIGTERM` however early, while the arguments are still being parsed (a
/// command line of 100,000 arguments keeps the parser busy for some
/// 200 ms), exits with status 130: the handler is in place before anything
/// else. The signal is sent as soon as the process catches it, or after
/// 100 ms (a handler installed only after the parsing is not there yet).
#[cfg(target_os = "linux")]
#[test]
fn an_early_sigterm_exits_130() {
    use std::process::{Command, Stdio};
    let mut args = vec!["simulate".to_string(), "--out".into(), "o".into()];
    args.extend(std::iter::repeat_n("--fault=x".to_string(), 100_000));
    let dir = Dir::new();
    for _ in 0..3 {
        let mut child = Command::new(env!("CARGO_BIN_EXE_ema"))
            .args(&args)
            .current_dir(dir.path())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let status = format!("/proc/{}/status", child.id());
        // SIGTERM (15) is bit 14 of the caught signals.
        let caught = || {
            std::fs::read_to_string(&status).ok().and_then(|s| {
                s.lines()
                    .find_map(|l| l.strip_prefix("SigCgt:"))
                    .and_then(|m| u64::from_str_radix(m.trim(), 16).ok())
            })
        };
        let start = std::time::Instant::now();
        while caught().is_none_or(|m| m & (1 << 14) == 0)
            && start.elapsed() < std::time::Duration::from_millis(100)
        {
            std::thread::yield_now();
        }
        let killed = Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let code = child.wait().unwrap().code();
        assert_eq!(code, Some(130), "killed by the signal, not exited 130");
    }
    assert!(!dir.join("o").exists());
}
