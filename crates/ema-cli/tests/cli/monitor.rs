//! `ema monitor`: the monitors on a recorded log.

use crate::util::{Dir, example};

const HEADER: &str = "time_s,theta_demand_rad,theta_feedback_rad,supply_voltage_v\n";
const OUT_HEADER: &str =
    "time_s,olm_theta_rad,olm_u,olm_count,olm_flag,ilm_theta_rad,ilm_u,ilm_count,ilm_flag";

/// A well-formed log of `n` samples at 4 ms.
fn log(n: usize) -> String {
    let mut s = String::from(HEADER);
    for k in 0..n {
        s.push_str(&format!("{:.3},0.01,0.01,28\n", k as f64 * 0.004));
    }
    s
}

#[test]
fn example_log_shows_the_jam() {
    let dir = Dir::new();
    let input = example("jam-log.csv");
    let run = dir.ema([
        "monitor".as_ref(),
        "--input".as_ref(),
        input.as_os_str(),
        "--output".as_ref(),
        "out.csv".as_ref(),
    ]);
    let run = run.ok();
    assert_eq!(run.stdout, "");
    assert_eq!(
        run.stderr,
        format!(
            "warning: {}: 1 of 2500 samples are bad (a value that is not finite, or a supply at \
             or below supply_min_v = 7 V); each counts as an exceedance\n\
             OLM: fault detected at time_s = 6.18 (line 1547, sample 1545)\n\
         ILM: fault detected at time_s = 6.18 (line 1547, sample 1545)\n",
            input.display()
        )
    );
    let out = dir.read("out.csv");
    let input_rows = std::fs::read_to_string(&input).unwrap().lines().count() - 1;
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some(OUT_HEADER));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), input_rows);
    for row in &rows {
        assert_eq!(row.len(), 9);
        for i in [0, 1, 2, 5, 6] {
            row[i].parse::<f64>().unwrap();
        }
        for i in [3, 7] {
            assert!(row[i].parse::<u16>().unwrap() <= 40);
        }
        for i in [4, 8] {
            assert!(row[i] == "0" || row[i] == "1");
        }
    }
    // The dropped feedback sample at 3.0 s: a NaN residual, counted.
    let dropout = rows.iter().find(|r| r[0] == "3").unwrap();
    assert_eq!(
        (dropout[2], dropout[3], dropout[6], dropout[7]),
        ("NaN", "2", "NaN", "2")
    );
    // The flag rises at 6.18 s and stays.
    let first = rows.iter().position(|r| r[4] == "1").unwrap();
    assert_eq!(rows[first][0], "6.18");
    assert!(rows[first..].iter().all(|r| r[4] == "1" && r[8] == "1"));
}

#[test]
fn the_output_never_replaces_the_input() {
    let dir = Dir::new();
    dir.write("log.csv", &log(50));
    let before = dir.read("log.csv");
    for output in ["log.csv", "./log.csv"] {
        let run = dir.ema(["monitor", "--input", "log.csv", "--output", output]);
        let e = run.error();
        assert!(e.contains("the output would replace the input log"), "{e}");
    }
    assert_eq!(dir.read("log.csv"), before);
    // Nor the --config.
    dir.write("m.toml", "[monitor]\nlat = 30\n");
    let args = [
        "monitor", "--input", "log.csv", "--config", "m.toml", "--output", "m.toml",
    ];
    let e = dir.ema(args).error();
    assert!(e.contains("--config input"), "{e}");
    assert_eq!(dir.read("m.toml"), "[monitor]\nlat = 30\n");
}

/// A jammed actuator (the feedback stays at 0 while the demand steps) is
/// flagged with a dead or sign-flipped supply channel too.
#[test]
fn a_dead_supply_channel_cannot_hide_a_jam() {
    let dir = Dir::new();
    for supply in ["28", "0", "-28", "0.01"] {
        let mut s = String::from(HEADER);
        for k in 0..100 {
            let demand = if k == 0 { 0.0 } else { 0.1 };
            s.push_str(&format!("{:.3},{demand},0,{supply}\n", k as f64 * 0.004));
        }
        dir.write("log.csv", &s);
        let run = dir.ema(["monitor", "--input", "log.csv"]).ok();
        assert!(
            run.stderr.contains("OLM: fault detected"),
            "{supply}: {}",
            run.stderr
        );
        assert!(
            run.stderr.contains("ILM: fault detected"),
            "{supply}: {}",
            run.stderr
        );
        assert_eq!(
            run.stderr.contains("100 of 100 samples are bad"),
            supply != "28"
        );
    }
}

#[test]
fn standard_output_when_no_output_file() {
    let dir = Dir::new();
    dir.write("log.csv", &log(50));
    let to_stdout = dir.ema(["monitor", "--input", "log.csv"]).ok();
    dir.ema(["monitor", "--input", "log.csv", "--output", "out.csv"])
        .ok();
    assert_eq!(to_stdout.stdout, dir.read("out.csv"));
    assert_eq!(to_stdout.stdout.lines().count(), 51);
    assert!(
        to_stdout
            .stderr
            .contains("OLM: no fault detected (counter peak 0 of lat = 40)")
    );
    assert!(to_stdout.stderr.contains("ILM: no fault detected"));
}

#[test]
fn columns_in_any_order_and_non_finite_samples() {
    let dir = Dir::new();
    dir.write(
        "log.csv",
        "note,supply_voltage_v,theta_feedback_rad,theta_demand_rad,time_s\n\
         a,28,0,0,0\nb,28,NaN,0,0.004\nc,inf,0,0,0.008\nd,28,0,-inf,0.012\ne,28,0,0,0.016\n",
    );
    let run = dir.ema(["monitor", "--input", "log.csv"]).ok();
    let lines: Vec<&str> = run.stdout.lines().collect();
    assert_eq!(lines[0], OUT_HEADER);
    assert_eq!(lines[1], "0,0,0,0,0,0,0,0,0");
    assert_eq!(lines[2], "0.004,0,NaN,2,0,0,NaN,2,0");
    assert_eq!(lines[4], "0.012,0,NaN,6,0,0,NaN,6,0");
    assert_eq!(lines[5], "0.016,0,0,5,0,0,0,5,0");
}

#[test]
fn config_sets_the_monitors() {
    let dir = Dir::new();
    // Feedback stuck at 0 while the demand is 0.1 rad: both flag with the
    // defaults, neither with a huge threshold, and a smaller lat flags
    // earlier.
    let mut text = String::from(HEADER);
    for k in 0..100 {
        text.push_str(&format!("{:.3},0.1,0,28\n", k as f64 * 0.004));
    }
    dir.write("log.csv", &text);
    let run = dir
        .ema(["monitor", "--input", "log.csv", "--output", "a.csv"])
        .ok();
    assert!(run.stderr.contains("OLM: fault detected"), "{}", run.stderr);
    dir.write(
        "calm.toml",
        "[monitor.olm]\nu_th = 0.9\n[monitor.ilm]\nu_th = 0.9\n",
    );
    let run = dir
        .ema([
            "monitor",
            "--input",
            "log.csv",
            "--config",
            "calm.toml",
            "--output",
            "b.csv",
        ])
        .ok();
    assert!(
        run.stderr.contains("OLM: no fault detected"),
        "{}",
        run.stderr
    );
    assert!(
        run.stderr.contains("ILM: no fault detected"),
        "{}",
        run.stderr
    );
    dir.write("quick.toml", "[monitor]\nlat = 4\n");
    let quick = dir
        .ema(["monitor", "--input", "log.csv", "--config", "quick.toml"])
        .ok();
    let slow = dir.ema(["monitor", "--input", "log.csv"]).ok();
    let flag_line = |out: &str| out.lines().position(|l| l.ends_with(",1")).unwrap();
    assert!(flag_line(&quick.stdout) < flag_line(&slow.stdout));
    // A 2 ms log with t_m = 0.002 is accepted.
    let mut text = String::from(HEADER);
    for k in 0..10 {
        text.push_str(&format!("{:.3},0,0,28\n", k as f64 * 0.002));
    }
    dir.write("fast.csv", &text);
    dir.write("fast.toml", "[monitor]\nt_m = 0.002\n");
    dir.ema(["monitor", "--input", "fast.csv", "--config", "fast.toml"])
        .ok();
    assert!(
        dir.ema(["monitor", "--input", "fast.csv"])
            .error()
            .contains("sample spacing")
    );
}

/// Eq. 11's reading: an actuator at a 30 % supply decrease (19.6 V)
/// running at 0.7 x 1.047 rad/s is what the OLM predicts per volt (the
/// default, the same output as `speed_limit_reading = "per_volt"`), and
/// lags what it predicts capped (1.047 rad/s at any real bus): a fault.
#[test]
fn the_speed_limit_reading_sets_the_olm_s_speed_at_a_low_supply() {
    let dir = Dir::new();
    let mut text = String::from(HEADER);
    for k in 0..60 {
        let t = k as f64 * 0.004;
        text.push_str(&format!("{t:.3},0.5,{},19.6\n", 1.047 * 0.7 * t));
    }
    dir.write("log.csv", &text);
    dir.write(
        "per_volt.toml",
        "[monitor]\nspeed_limit_reading = \"per_volt\"\n",
    );
    dir.write(
        "capped.toml",
        "[monitor]\nspeed_limit_reading = \"capped\"\n",
    );
    let run = |config: Option<&str>| {
        let mut args = vec!["monitor", "--input", "log.csv"];
        if let Some(c) = config {
            args.extend(["--config", c]);
        }
        dir.ema(args).ok()
    };
    let default = run(None);
    assert!(
        default.stderr.contains("OLM: fault detected"),
        "{}",
        default.stderr
    );
    let capped = run(Some("capped.toml"));
    assert_eq!(capped.stdout, default.stdout, "capped is the default");
    let per_volt = run(Some("per_volt.toml"));
    assert!(
        per_volt.stderr.contains("OLM: no fault detected"),
        "{}",
        per_volt.stderr
    );
}

/// Every bad input stops the run with exit status 2, a message that names
/// the file and the line and column, or the key, and no output file.
#[test]
fn bad_logs_are_refused_with_file_line_and_column() {
    let h = HEADER;
    let cases: &[(&str, String, &str)] = &[
        (
            "missing column",
            "time_s,theta_demand_rad,supply_voltage_v\n0,0,28\n".into(),
            "bad.csv, line 1: missing column `theta_feedback_rad`",
        ),
        (
            "empty file",
            String::new(),
            "bad.csv, line 1: missing column `time_s`",
        ),
        (
            "not a number",
            format!("{h}0,0,0,28\n0.004,0,0.1x,28\n"),
            "bad.csv, line 3, column 3 (`theta_feedback_rad`): `0.1x` is not a number",
        ),
        (
            "empty field",
            format!("{h}0,,0,28\n"),
            "bad.csv, line 2, column 2 (`theta_demand_rad`): `` is not a number",
        ),
        (
            "gap",
            format!("{h}0,0,0,28\n0.004,0,0,28\n0.012,0,0,28\n"),
            "bad.csv, line 4, column 1 (`time_s`): sample spacing 0.008 s (0.004 s to 0.012 s) \
             is not t_m = 0.004 s within 1 % (another rate: set `monitor.t_m`)",
        ),
        (
            "wrong rate",
            format!("{h}0,0,0,28\n0.005,0,0,28\n"),
            "bad.csv, line 3, column 1 (`time_s`): sample spacing",
        ),
        (
            "time repeats",
            format!("{h}0,0,0,28\n0,0,0,28\n"),
            "bad.csv, line 3, column 1 (`time_s`): time does not increase (0 s, then 0 s)",
        ),
        (
            "time goes back",
            format!("{h}0.008,0,0,28\n0.004,0,0,28\n"),
            "bad.csv, line 3, column 1 (`time_s`): time does not increase",
        ),
        (
            "NaN time",
            format!("{h}0,0,0,28\nNaN,0,0,28\n"),
            "bad.csv, line 3, column 1 (`time_s`): time must be finite",
        ),
        (
            "short row",
            format!("{h}0,0,0,28\n0.004,0,0\n"),
            "bad.csv, line 3: 3 fields where the header has 4",
        ),
        (
            "not a number after blank lines",
            format!("{h}0,0,0,28\n\n\n0.004,0,0.1x,28\n"),
            "bad.csv, line 5, column 3 (`theta_feedback_rad`): `0.1x` is not a number",
        ),
        (
            "short row after a blank line",
            format!("{h}\n0,0,0\n"),
            "bad.csv, line 3: 3 fields where the header has 4",
        ),
    ];
    // Each with LF and with CRLF line ends (a log exported on Windows): the
    // same line numbers.
    let crlf: Vec<(String, String, &str)> = cases
        .iter()
        .map(|(what, text, expected)| {
            (
                format!("{what}, CRLF"),
                text.replace('\n', "\r\n"),
                *expected,
            )
        })
        .collect();
    let lf = cases.iter().map(|(w, t, e)| (w.to_string(), t.clone(), *e));
    for (what, text, expected) in lf.chain(crlf) {
        let dir = Dir::new();
        dir.write("bad.csv", &text);
        let err = dir
            .ema(["monitor", "--input", "bad.csv", "--output", "out.csv"])
            .error();
        assert!(
            err.starts_with(&format!("ema: error: {expected}")),
            "{what}: {err}"
        );
        assert_eq!(err.lines().count(), 1, "{what}: {err}");
        assert_eq!(dir.files(), ["bad.csv"], "{what}: an output file was left");
    }
}

#[test]
fn bad_configs_are_refused_with_the_key() {
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "unknown key",
            "[monitor]\np_a = 40.0\npa = 1\n",
            &["cfg.toml", "line 3", "unknown field `pa`"],
        ),
        (
            "unknown section",
            "[monitr]\nlat = 3\n",
            &["cfg.toml", "line 1", "unknown field `monitr`"],
        ),
        (
            "unknown olm key",
            "[monitor.olm]\nlat = 3\n",
            &["cfg.toml", "line 2", "unknown field `lat`"],
        ),
        (
            "wrong type",
            "[monitor]\nt_m = \"4 ms\"\n",
            &["cfg.toml", "line 2"],
        ),
        ("not TOML", "[monitor\n", &["cfg.toml", "line 1"]),
        (
            "negative",
            "[monitor]\np_a = -41.0\n",
            &["cfg.toml: key `monitor.p_a`: parameter `p_a` must be positive"],
        ),
        (
            "zero",
            "[monitor]\ntheta_sat = 0.0\n",
            &["cfg.toml: key `monitor.theta_sat`: parameter `theta_sat` must be positive"],
        ),
        (
            "non-finite",
            "[monitor]\nalpha_sat = nan\n",
            &["cfg.toml: key `monitor.alpha_sat`: parameter `alpha_sat` must be finite"],
        ),
        (
            "unstable p_a",
            "[monitor]\np_a = 500.0\n",
            &["cfg.toml: key `monitor.p_a` and `monitor.t_m`: p_a * t_m must be below 2"],
        ),
        (
            "unstable p_v",
            "[monitor]\nt_m = 0.01\n",
            &["cfg.toml: key `monitor.p_v` and `monitor.t_m`: p_v * t_m must be below 2"],
        ),
        (
            "lat zero",
            "[monitor]\nlat = 0\n",
            &["cfg.toml: key `monitor.lat`: parameter `lat` must be an integer from 3 to 1000"],
        ),
        (
            "lat range",
            "[monitor]\nlat = 100000\n",
            &["cfg.toml: key `monitor.lat`: 100000 is out of range"],
        ),
        (
            "u_th",
            "[monitor.ilm]\nu_th = -0.002\n",
            &["cfg.toml: key `monitor.ilm.u_th`: parameter `u_th` must be positive"],
        ),
        (
            "retired key",
            "[monitor]\nomega_sat_per_volt = 0.037393\n",
            &[
                "cfg.toml, line 2, column 1: `omega_sat_per_volt` is no longer a key of \
                 [monitor]: write `k_v_omega`",
                "with `speed_limit_reading = \"per_volt\"`",
            ],
        ),
        (
            "unknown reading",
            "[monitor]\nspeed_limit_reading = \"per_amp\"\n",
            &[
                "cfg.toml, line 2, column 23: key `monitor.speed_limit_reading`: unknown \
                 reading `per_amp` of eq. (11), expected `per_volt` or `capped`",
            ],
        ),
        (
            "zero gain",
            "[monitor]\nk_v_omega = 0\nspeed_limit_reading = \"capped\"\n",
            &["cfg.toml: key `monitor.k_v_omega`: parameter `k_v_omega` must be positive"],
        ),
        (
            "infinite speed",
            "[monitor]\nomega_a_sat = inf\n",
            &["cfg.toml: key `monitor.omega_a_sat`: parameter `omega_a_sat` must be finite"],
        ),
    ];
    for (what, toml, expected) in cases {
        let dir = Dir::new();
        dir.write("log.csv", &log(5));
        dir.write("cfg.toml", toml);
        let err = dir
            .ema([
                "monitor", "--input", "log.csv", "--config", "cfg.toml", "--output", "out.csv",
            ])
            .error();
        for e in *expected {
            assert!(err.contains(e), "{what}: {err:?} lacks {e:?}");
        }
        assert_eq!(
            dir.files(),
            ["cfg.toml", "log.csv"],
            "{what}: an output file was left"
        );
    }
}

#[test]
fn missing_files_and_arguments() {
    let dir = Dir::new();
    let err = dir.ema(["monitor", "--input", "none.csv"]).error();
    assert!(err.starts_with("ema: error: none.csv: "), "{err}");
    dir.write("log.csv", &log(3));
    let err = dir
        .ema(["monitor", "--input", "log.csv", "--config", "none.toml"])
        .error();
    assert!(
        err.starts_with("ema: error: --config: none.toml: "),
        "{err}"
    );
    let err = dir
        .ema([
            "monitor",
            "--input",
            "log.csv",
            "--output",
            "no/such/dir/out.csv",
        ])
        .error();
    assert!(err.contains("cannot write the output"), "{err}");
    let run = dir.ema(["monitor"]);
    assert_eq!(run.status, Some(2));
    assert!(run.stderr.contains("--input"), "{}", run.stderr);
}

/// `ema monitor` on the CSV log of a simulated run, as `ema simulate`
/// wrote it (its MON-lane RVDT column `theta_rvdt2_rad` read as the
/// feedback), gives the PTM columns of that run, text for text: the
/// offline monitors are the in-loop monitors, and the CSV round trip loses
/// no bit.
#[test]
fn a_simulated_run_monitored_offline_gives_its_own_ptm_columns() {
    let dir = Dir::new();
    dir.ema([
        "simulate",
        "--case",
        "fm3",
        "--duration",
        "12",
        "--fidelity",
        "averaged",
        "--format",
        "csv",
        "--out",
        "sim",
    ])
    .ok();
    let run = dir
        .ema([
            "monitor",
            "--input",
            "sim/timeseries.csv",
            "--output",
            "mon.csv",
        ])
        .ok();
    assert!(run.stderr.contains("ILM: fault detected"), "{}", run.stderr);

    let sim = dir.read("sim/timeseries.csv");
    let (header, body) = sim.split_once('\n').expect("a header");
    let names: Vec<&str> = header.split(',').collect();
    let out = dir.read("mon.csv");
    let mut out_lines = out.lines();
    // The simulated CSV holds the isolators' inputs (the MON-lane sensors
    // and the link's frames), so they run too, and give their own columns
    // back as well (the jam isolator with the feedback it reads under
    // the simulated run's name, `theta_rvdt2_rad`).
    let header = format!(
        "{OUT_HEADER},coil_u,coil_count,coil_flag,xcurrent_di_a_a,xcurrent_di_b_a,xcurrent_di_c_a,\
         xcurrent_fresh,xcurrent_u,xcurrent_count,xcurrent_flag,transducer_rvdt1_sum_v,\
         transducer_rvdt2_sum_v,transducer_resolver_sc,transducer_u,transducer_count,\
         transducer_flag,xposition_theta1_rad,xposition_theta2_rad,xposition_theta_ref_rad,\
         xposition_anchored,xposition_u,xposition_count,xposition_flag,supply_gain,supply_u,\
         supply_count,supply_flag,psutemp_model_c,psutemp_fast_c,psutemp_u,psutemp_count,\
         psutemp_flag,watchdog_u,watchdog_count,watchdog_flag,vdemand_u,vdemand_count,vdemand_flag,\
         jam_u,jam_count,jam_flag"
    );
    assert_eq!(out_lines.next(), Some(header.as_str()));
    let pick: Vec<usize> = header
        .split(',')
        .map(|c| {
            names
                .iter()
                .position(|&n| n == c)
                .expect("a monitor column")
        })
        .collect();
    let mut rows = 0;
    for (sim_line, out_line) in body.lines().zip(out_lines) {
        let fields: Vec<&str> = sim_line.split(',').collect();
        let expected: Vec<&str> = pick.iter().map(|&i| fields[i]).collect();
        assert_eq!(out_line, expected.join(","), "row {rows}");
        rows += 1;
    }
    assert_eq!(rows, body.lines().count());
    assert!(rows > 2900, "{rows} rows");
}

/// With both columns, `theta_feedback_rad` is the feedback.
#[test]
fn an_explicit_feedback_column_wins_over_the_simulated_one() {
    let dir = Dir::new();
    let mut log = String::from(
        "time_s,theta_demand_rad,theta_rvdt2_rad,theta_feedback_rad,supply_voltage_v\n",
    );
    for k in 0..100 {
        // The RVDT2 column would raise a flag; the feedback column tracks.
        log.push_str(&format!("{:.3},0,0.3,0,28\n", k as f64 * 0.004));
    }
    dir.write("log.csv", &log);
    let run = dir.ema(["monitor", "--input", "log.csv"]).ok();
    assert!(
        run.stderr.contains("OLM: no fault detected"),
        "{}",
        run.stderr
    );
}

/// The configuration file of `ema simulate` (here the shipped
/// speed-loop-integral variant, with a `[control]` section) is a valid
/// `--config` for `ema monitor`, which uses its `[monitor]` section; a bad
/// value in another section is still refused, with its key.
#[test]
fn a_simulation_config_is_a_monitor_config() {
    let dir = Dir::new();
    dir.write("log.csv", &log(50));
    let config = example("speed-loop-integral.toml");
    let run = dir.ema([
        "monitor".as_ref(),
        "--input".as_ref(),
        "log.csv".as_ref(),
        "--config".as_ref(),
        config.as_os_str(),
    ]);
    assert_eq!(run.status, Some(0), "{}", run.stderr);
    dir.write(
        "c.toml",
        "[plant.motor]\nr_phase_ohm = -1.0\n[monitor]\nlat = 30\n",
    );
    let e = dir
        .ema(["monitor", "--input", "log.csv", "--config", "c.toml"])
        .error();
    assert!(e.contains("plant.motor.r_phase_ohm"), "{e}");
}

/// Interrupted (Ctrl-C) while it writes its output, `ema monitor` leaves
/// neither the output nor a temporary file, and exits with status 130. The
/// log comes through a named pipe, so the run is caught mid-write.
#[cfg(unix)]
#[test]
fn an_interrupted_run_leaves_no_temporary_file() {
    use std::io::Write;
    use std::process::{Command, Stdio};
    let dir = Dir::new();
    let fifo = dir.join("log.csv");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("no mkfifo here: test skipped");
        return;
    }
    let mut child = Command::new(env!("CARGO_BIN_EXE_ema"))
        .args(["monitor", "--input", "log.csv", "--output", "out.csv"])
        .current_dir(dir.path())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Opening the pipe waits for the reader; then half a log, and a pause.
    let mut log = std::fs::OpenOptions::new().write(true).open(&fifo).unwrap();
    log.write_all(HEADER.as_bytes()).unwrap();
    for k in 0..1000 {
        writeln!(log, "{:.3},0.1,0,28", k as f64 * 0.004).unwrap();
    }
    log.flush().unwrap();
    let tmp_seen = (0..100).any(|_| {
        std::thread::sleep(std::time::Duration::from_millis(20));
        dir.files().iter().any(|f| f.ends_with(".tmp"))
    });
    assert!(tmp_seen, "the run never started writing: {:?}", dir.files());
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    drop(log);
    assert_eq!(status.code(), Some(130));
    assert_eq!(dir.files(), ["log.csv"]);
}

/// The shipped jam log with a note column appended, and on line 1002 a
/// quote opened in that note and never closed. Read as CSV, the rest of the
/// file would be one field of an ignored column: 1,001 samples, and no jam.
/// Refused instead, at the line where the quote opens; closed on its line,
/// the same note is a field like any other and the jam is seen.
#[test]
fn an_unclosed_quote_in_an_ignored_column_cannot_hide_the_jam() {
    let jam = std::fs::read_to_string(example("jam-log.csv")).unwrap();
    let with_note = |note: &str| -> String {
        jam.lines()
            .enumerate()
            .map(|(i, l)| match i {
                0 => format!("{l},note\n"),
                1001 => format!("{l},{note}\n"),
                _ => format!("{l},x\n"),
            })
            .collect()
    };
    let dir = Dir::new();
    dir.write("bad.csv", &with_note("\"open"));
    let e = dir
        .ema(["monitor", "--input", "bad.csv", "--output", "out.csv"])
        .error();
    assert_eq!(
        e,
        "ema: error: bad.csv, line 1002, column 5: a quote opens this field and is not closed \
         on its line (a field may not run over several lines)\n"
    );
    assert_eq!(dir.files(), ["bad.csv"]);
    dir.write("good.csv", &with_note("\"open\""));
    let run = dir.ema(["monitor", "--input", "good.csv"]).ok();
    assert!(
        run.stderr
            .contains("OLM: fault detected at time_s = 6.18 (line 1547, sample 1545)"),
        "{}",
        run.stderr
    );
    assert!(run.stderr.contains("of 2500 samples"), "{}", run.stderr);
}

/// A quote opened in a column the monitors read gives the same short
/// message, not the rest of the file.
#[test]
fn an_unclosed_quote_in_a_used_column_gives_a_short_message() {
    let jam = std::fs::read_to_string(example("jam-log.csv")).unwrap();
    let text: String = jam
        .lines()
        .enumerate()
        .map(|(i, l)| match i {
            1001 => format!("{}\n", l.replacen(',', ",\"", 1)),
            _ => format!("{l}\n"),
        })
        .collect();
    let dir = Dir::new();
    dir.write("bad.csv", &text);
    let e = dir.ema(["monitor", "--input", "bad.csv"]).error();
    assert!(
        e.starts_with("ema: error: bad.csv, line 1002, column 2: a quote opens this field"),
        "{e}"
    );
    assert_eq!(e.lines().count(), 1);
    assert!(e.len() < 200, "{} bytes: {e}", e.len());
    // A field that is not a number is quoted to 40 characters.
    dir.write(
        "long.csv",
        &format!("{HEADER}0,0,{}x,28\n", "1".repeat(50_000)),
    );
    let e = dir.ema(["monitor", "--input", "long.csv"]).error();
    assert!(
        e.ends_with(&format!("`{}…` is not a number\n", "1".repeat(40))),
        "{e}"
    );
}

/// Without `theta_feedback_rad`, two `theta_rvdt2_rad` columns are as
/// ambiguous as two feedback columns.
#[test]
fn two_simulated_feedback_columns_are_refused() {
    let dir = Dir::new();
    dir.write(
        "log.csv",
        "time_s,theta_demand_rad,theta_rvdt2_rad,supply_voltage_v,theta_rvdt2_rad\n0,0,0,28,0.3\n",
    );
    let e = dir
        .ema(["monitor", "--input", "log.csv", "--output", "out.csv"])
        .error();
    assert_eq!(
        e,
        "ema: error: log.csv, line 1: column `theta_rvdt2_rad` appears twice\n"
    );
    assert_eq!(dir.files(), ["log.csv"]);
}

/// A log saved as UTF-16 (with its byte-order mark, or without: NUL bytes)
/// is told as such, not as a missing column.
#[test]
fn a_utf16_log_says_it_is_utf16() {
    let dir = Dir::new();
    let text = log(5);
    for (name, bytes) in [
        (
            "le.csv",
            "\u{feff}"
                .encode_utf16()
                .chain(text.encode_utf16())
                .flat_map(u16::to_le_bytes)
                .collect::<Vec<u8>>(),
        ),
        (
            "be.csv",
            text.encode_utf16().flat_map(u16::to_be_bytes).collect(),
        ),
    ] {
        std::fs::write(dir.join(name), bytes).unwrap();
        let e = dir.ema(["monitor", "--input", name]).error();
        assert!(
            e.contains(&format!(
                "{name}, line 1: the file is UTF-16 or UTF-32 text"
            )) && e.contains("save it as UTF-8"),
            "{e}"
        );
    }
    // UTF-32, with its byte-order mark, little- and big-endian.
    for (name, le) in [("le32.csv", true), ("be32.csv", false)] {
        let bytes: Vec<u8> = "\u{feff}"
            .chars()
            .chain(text.chars())
            .flat_map(|c| {
                let c = u32::from(c);
                if le { c.to_le_bytes() } else { c.to_be_bytes() }
            })
            .collect();
        std::fs::write(dir.join(name), bytes).unwrap();
        let e = dir.ema(["monitor", "--input", name]).error();
        assert!(
            e.contains(&format!(
                "{name}, line 1: the file is UTF-16 or UTF-32 text"
            )),
            "{e}"
        );
    }
}

/// `ema monitor --config` checks the file whole, as `ema simulate` does:
/// a monitor sample time that is no whole number of PWM periods is refused
/// by both (a file valid for one command is valid for all).
#[test]
fn monitor_checks_the_config_as_simulate_does() {
    let dir = Dir::new();
    dir.write("log.csv", &log(5));
    dir.write("c.toml", "[monitor]\nt_m = 0.00402\n");
    let says = "c.toml: key `monitor.t_m`: 0.00402 s must be a whole number of PWM periods";
    let e = dir
        .ema(["monitor", "--input", "log.csv", "--config", "c.toml"])
        .error();
    assert!(
        e.starts_with(&format!("ema: error: --config: {says}")),
        "{e}"
    );
    let e = dir
        .ema([
            "simulate",
            "--duration",
            "0.1",
            "--config",
            "c.toml",
            "--out",
            "o",
        ])
        .error();
    assert!(
        e.starts_with(&format!("ema: error: --config: {says}")),
        "{e}"
    );
}

/// An `--output` in a sticky, world-writable directory (as `/tmp`): one's
/// own symbolic link there is followed, as anywhere; a link owned by
/// neither this user nor the directory's owner is refused (the kernel's
/// `fs.protected_symlinks` rule), and what it points at is left alone.
/// Only root can make a link owned by another user, so that half runs as
/// root only.
#[cfg(unix)]
#[test]
fn a_link_in_a_sticky_directory_is_followed_only_if_its_owner_may_be_trusted() {
    use std::os::unix::fs::PermissionsExt;
    let dir = Dir::new();
    dir.write("log.csv", &log(5));
    std::fs::create_dir(dir.join("tmp")).unwrap();
    std::fs::set_permissions(dir.join("tmp"), std::fs::Permissions::from_mode(0o1777)).unwrap();
    dir.write("target.csv", "old");
    std::os::unix::fs::symlink(dir.join("target.csv"), dir.join("tmp/out.csv")).unwrap();
    dir.ema(["monitor", "--input", "log.csv", "--output", "tmp/out.csv"])
        .ok();
    assert!(dir.read("target.csv").starts_with(OUT_HEADER));
    assert!(
        std::fs::symlink_metadata(dir.join("tmp/out.csv"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
    dir.write("target.csv", "old");
    if std::os::unix::fs::lchown(dir.join("tmp/out.csv"), Some(4321), Some(4321)).is_err() {
        eprintln!("not root: no link of another user can be made; that half is skipped");
        return;
    }
    let e = dir
        .ema(["monitor", "--input", "log.csv", "--output", "tmp/out.csv"])
        .error();
    assert!(
        e.contains("tmp/out.csv: is a symbolic link in a sticky, world-writable directory")
            && e.contains("fs.protected_symlinks"),
        "{e}"
    );
    assert_eq!(e.lines().count(), 1, "{e}");
    assert_eq!(dir.read("target.csv"), "old");
}

/// An `--output` that is a symbolic link loop is refused as an `--input`
/// loop is, and stays a link.
#[cfg(unix)]
#[test]
fn an_output_link_loop_is_refused() {
    let dir = Dir::new();
    dir.write("log.csv", &log(5));
    std::os::unix::fs::symlink("loop.csv", dir.join("loop.csv")).unwrap();
    let input = dir.ema(["monitor", "--input", "loop.csv"]).error();
    let reason = input.trim_end().rsplit(": ").next().unwrap().to_string();
    let e = dir
        .ema(["monitor", "--input", "log.csv", "--output", "loop.csv"])
        .error();
    assert!(
        e.contains("loop.csv") && e.trim_end().ends_with(&reason),
        "{e} (the input: {input})"
    );
    assert!(
        std::fs::symlink_metadata(dir.join("loop.csv"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(dir.files(), ["log.csv", "loop.csv"]);
}

/// A replaced `--output` keeps its mode (and its owner, where the process
/// may set it: as root); a new one is 0644.
#[cfg(unix)]
#[test]
fn a_replaced_output_keeps_its_mode_and_owner() {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    let dir = Dir::new();
    dir.write("log.csv", &log(5));
    dir.ema(["monitor", "--input", "log.csv", "--output", "new.csv"])
        .ok();
    let mode = |name: &str| std::fs::metadata(dir.join(name)).unwrap().mode() & 0o7777;
    assert_eq!(mode("new.csv"), 0o644);
    dir.write("private.csv", "old");
    std::fs::set_permissions(
        dir.join("private.csv"),
        std::fs::Permissions::from_mode(0o600),
    )
    .unwrap();
    let as_root = std::os::unix::fs::chown(dir.join("private.csv"), Some(4321), Some(4322)).is_ok();
    dir.ema(["monitor", "--input", "log.csv", "--output", "private.csv"])
        .ok();
    assert!(dir.read("private.csv").starts_with(OUT_HEADER));
    assert_eq!(mode("private.csv"), 0o600);
    if as_root {
        let m = std::fs::metadata(dir.join("private.csv")).unwrap();
        assert_eq!((m.uid(), m.gid()), (4321, 4322));
    }
}

/// Killed outright (`SIGKILL`, no handler runs) while it writes its
/// output, `ema monitor` leaves its temporary file; the next run into the
/// directory removes it (its writer's lock is free), and leaves a live
/// writer's temporary file and the user's own files alone.
#[cfg(unix)]
#[test]
fn a_killed_runs_temporary_file_is_removed_by_the_next_run() {
    use std::io::Write;
    use std::process::{Command, Stdio};
    let dir = Dir::new();
    let fifo = dir.join("log.csv");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("no mkfifo here: test skipped");
        return;
    }
    let mut child = Command::new(env!("CARGO_BIN_EXE_ema"))
        .args(["monitor", "--input", "log.csv", "--output", "out.csv"])
        .current_dir(dir.path())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut log = std::fs::OpenOptions::new().write(true).open(&fifo).unwrap();
    log.write_all(HEADER.as_bytes()).unwrap();
    for k in 0..3000 {
        writeln!(log, "{:.3},0.1,0,28", k as f64 * 0.004).unwrap();
    }
    log.flush().unwrap();
    let tmp = || {
        dir.files()
            .into_iter()
            .find(|f| f.starts_with(".ema-") && f.ends_with(".tmp"))
    };
    // Some output written (the writer flushes every 64 KiB).
    let written = (0..200).any(|_| {
        std::thread::sleep(std::time::Duration::from_millis(20));
        tmp().is_some_and(|t| std::fs::metadata(dir.join(&t)).is_ok_and(|m| m.len() > 0))
    });
    assert!(written, "the run never wrote: {:?}", dir.files());
    let killed = Command::new("kill")
        .args(["-KILL", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    child.wait().unwrap();
    drop(log);
    let dead = tmp().expect("a killed run leaves its temporary file");
    // A live writer's temporary file (this test holds its lock), and
    // files of the user.
    let live = std::fs::File::create(dir.join(".ema-live000000.tmp")).unwrap();
    live.lock().unwrap();
    dir.write("notes.tmp", "mine");
    dir.write("good.csv", &self::log(5));
    dir.ema(["monitor", "--input", "good.csv", "--output", "out.csv"])
        .ok();
    let files = dir.files();
    assert!(!files.contains(&dead), "{files:?}");
    assert_eq!(
        files,
        [
            ".ema-live000000.tmp",
            "good.csv",
            "log.csv",
            "notes.tmp",
            "out.csv"
        ]
    );
    drop(live);
}
