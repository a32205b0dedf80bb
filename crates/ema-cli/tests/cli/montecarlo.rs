//! `ema montecarlo` and `ema tune`: the same seed gives the same records;
//! a campaign killed mid-run and resumed equals an uninterrupted one;
//! shards merged equal the whole; another campaign's batches or shards are
//! refused; a run replays alone with its command; a tuned threshold really
//! gives no false alarm on its runs.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::util::Dir;

const OUTS: [&str; 3] = ["runs.csv", "summary.csv", "roc.csv"];

fn same_outputs(dir: &Dir, a: &str, b: &str) {
    for f in OUTS {
        assert_eq!(
            dir.read(&format!("{a}/{f}")),
            dir.read(&format!("{b}/{f}")),
            "{a}/{f} and {b}/{f} differ"
        );
    }
}

/// 30 normal runs and 30 jams (two classes: a batch of 50 runs and one
/// of 10).
fn campaign(extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = [
        "montecarlo",
        "--runs",
        "30",
        "--faults",
        "jam",
        "--seed",
        "11",
        "--fidelity",
        "averaged",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

#[test]
fn kill_and_resume_equals_one_run_and_shards_merge_to_it() {
    let dir = Dir::new();
    let run = dir.ema(campaign(&["--out", "whole"])).ok();
    assert!(
        run.stdout.contains("60 runs (60 run now, 0 resumed)"),
        "{}",
        run.stdout
    );
    let runs = dir.read("whole/runs.csv");
    assert_eq!(runs.lines().count(), 61);
    assert!(runs.starts_with("run,seed,class,fault,fault_time_s,d_r_phase,"));
    assert!(dir.read("whole/summary.csv").starts_with(
        "class,monitor,runs,flagged,probability,ci95_low,ci95_high,upper95,latency_p50_s,"
    ));
    assert!(
        dir.read("whole/roc.csv")
            .starts_with("monitor,class,u_th,p_false_alarm,p_detect\n")
    );
    for f in [
        "runs.parquet",
        "failed_runs.parquet",
        "report.html",
        "figures/roc.svg",
    ] {
        assert!(dir.join("whole").join(f).is_file(), "{f}");
    }
    assert!(
        !dir.join("whole/.ema-montecarlo").exists(),
        "the batches are removed"
    );

    // The runs below are the same campaign run again in pieces: each
    // equal to this one is also its determinism.
    // Killed once its first batch is committed, then resumed.
    // One worker, so the runs finish in index order and the kill lands
    // between the first batch's commit and the second's (with two, both
    // can commit within a few milliseconds of each other).
    let mut child = Command::new(env!("CARGO_BIN_EXE_ema"))
        .args(campaign(&["--out", "killed"]))
        .env("RAYON_NUM_THREADS", "1")
        .current_dir(dir.path())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("run ema");
    let work = dir.join("killed/.ema-montecarlo");
    let committed = || {
        std::fs::read_dir(&work).is_ok_and(|d| {
            d.flatten()
                .any(|e| e.file_name().to_string_lossy().ends_with(".csv"))
        })
    };
    let start = Instant::now();
    while !committed() {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no batch committed"
        );
        if child.try_wait().expect("wait").is_some() {
            panic!("the campaign ended before it could be killed");
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().expect("kill ema");
    let _ = child.wait();
    assert!(
        !dir.join("killed/runs.csv").exists(),
        "nothing committed before the end"
    );
    let run = dir.ema(campaign(&["--out", "killed", "--resume"])).ok();
    let resumed: u64 = run
        .stdout
        .split(" run now, ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|n| n.parse().ok())
        .expect("the resumed count");
    assert_eq!(resumed, 50, "{}", run.stdout);
    same_outputs(&dir, "whole", "killed");

    // Three shards, merged (given in any order).
    for k in 1..=3 {
        let shard = format!("{k}/3");
        let out = format!("s{k}");
        dir.ema(campaign(&["--shard", &shard, "--out", &out])).ok();
    }
    let run = dir
        .ema(["montecarlo", "--merge", "s3", "s1", "s2", "--out", "merged"])
        .ok();
    assert!(
        run.stdout.contains("60 runs from 3 shards"),
        "{}",
        run.stdout
    );
    same_outputs(&dir, "whole", "merged");

    // A missing slice, a slice twice, another campaign's shard: refused.
    let e = dir
        .ema(["montecarlo", "--merge", "s1", "s3", "--out", "m2"])
        .error();
    assert!(e.contains("missing slices 2/3"), "{e}");
    let e = dir
        .ema([
            "montecarlo",
            "--merge",
            "s1",
            "s2",
            "s2",
            "s3",
            "--out",
            "m2",
        ])
        .error();
    assert!(e.contains("slices given twice 2/3"), "{e}");
    let mut other = campaign(&["--shard", "2/3", "--out", "o2"]);
    other[6] = "12".into(); // another seed
    dir.ema(&other).ok();
    let e = dir
        .ema(["montecarlo", "--merge", "s1", "o2", "s3", "--out", "m2"])
        .error();
    assert!(
        e.contains("different campaigns") && e.contains("seed"),
        "{e}"
    );
    assert!(!dir.join("m2").join("runs.csv").exists());
}

#[test]
fn resume_refuses_another_campaigns_batches_and_bad_flags_are_named() {
    let dir = Dir::new();
    std::fs::create_dir_all(dir.join("o/.ema-montecarlo")).unwrap();
    dir.write(
        "o/.ema-montecarlo/campaign.json",
        &std::fs::read_to_string(identity_of(&dir)).unwrap(),
    );
    let e = dir
        .ema([
            "montecarlo",
            "--runs",
            "2",
            "--faults",
            "none",
            "--seed",
            "5",
            "--out",
            "o",
            "--resume",
        ])
        .error();
    assert!(e.contains("another campaign") && e.contains("seed"), "{e}");
    for (args, want) in [
        (vec!["montecarlo", "--runs", "0"], "--runs"),
        (
            vec!["montecarlo", "--runs", "2", "--faults", "jamm"],
            "jamm",
        ),
        (
            vec!["montecarlo", "--runs", "2", "--shard", "4/3"],
            "--shard",
        ),
        (vec!["montecarlo", "--runs", "2", "--shard", "x"], "--shard"),
    ] {
        let run = dir.ema(&args);
        assert_eq!(run.status, Some(2), "{args:?}: {}", run.stderr);
        assert!(run.stderr.contains(want), "{args:?}: {}", run.stderr);
    }
    dir.write(
        "d.toml",
        "[dispersion]\nr_phase = { dist = \"normal\", min = 0, max = 1 }\n",
    );
    let e = dir
        .ema([
            "montecarlo",
            "--runs",
            "2",
            "--config",
            "d.toml",
            "--out",
            "p",
        ])
        .error();
    assert!(
        e.contains("d.toml") && e.contains("dispersion.r_phase"),
        "{e}"
    );
}

/// A finished two-run campaign's identity (seed 4).
fn identity_of(dir: &Dir) -> std::path::PathBuf {
    dir.ema([
        "montecarlo",
        "--runs",
        "1",
        "--faults",
        "none",
        "--seed",
        "4",
        "--out",
        "id",
    ])
    .ok();
    dir.join("id/campaign.json")
}

/// Each row's command replays the run alone: `ema simulate` with it flags
/// where the campaign's record says.
#[test]
fn a_run_replays_alone_with_its_command() {
    let dir = Dir::new();
    dir.ema([
        "montecarlo",
        "--runs",
        "2",
        "--faults",
        "supply",
        "--seed",
        "3",
        "--out",
        "mc",
    ])
    .ok();
    let text = dir.read("mc/runs.csv");
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = rd.headers().unwrap().iter().map(str::to_string).collect();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let mut flags = 0;
    for rec in rd.records() {
        let rec = rec.unwrap();
        let command = &rec[col("command")];
        let args: Vec<&str> = command.split(' ').skip(1).collect();
        dir.ema(&args).ok();
        let out = args[args.iter().position(|a| *a == "--out").unwrap() + 1];
        let summary: serde_json::Value =
            serde_json::from_str(&dir.read(&format!("{out}/summary.json"))).unwrap();
        for m in ["olm", "ilm"] {
            let flag = summary["first_flag"][format!("{m}_s")].as_f64();
            let want: Option<f64> = rec[col(&format!("{m}_flag_s"))].parse().ok();
            assert_eq!(flag, want, "{command}: {m}");
            flags += usize::from(flag.is_some());
        }
    }
    // Seed 3's normal run 2 has an ILM flag (the comparison is not only of
    // flags that did not rise).
    assert!(flags > 0);
}

/// A tuned threshold, set in a configuration, gives no false alarm on the
/// tuning's normal runs and detects each of its jams within 100 ms.
#[test]
fn a_tuned_threshold_really_gives_no_false_alarm_on_its_runs() {
    let dir = Dir::new();
    let run = dir
        .ema([
            "tune",
            "--monitor",
            "olm",
            "--runs",
            "6",
            "--seed",
            "2",
            "--out",
            "t",
        ])
        .ok();
    assert!(
        dir.read("t/tune.csv")
            .starts_with("u_th,false_alarms,jams_late,jams_missed,worst_jam_latency_s\n")
    );
    assert!(dir.join("t/tune.svg").is_file());
    let Some(rest) = run.stdout.split("OLM: u_th = ").nth(1) else {
        // No threshold meets the rule on these runs: it must say so.
        assert!(
            run.stdout.contains("no u_th meets the rule"),
            "{}",
            run.stdout
        );
        return;
    };
    let chosen = rest.split(' ').next().unwrap();
    chosen.parse::<f64>().expect("a threshold");
    dir.write("c.toml", &format!("[monitor.olm]\nu_th = {chosen}\n"));
    dir.ema([
        "montecarlo",
        "--runs",
        "6",
        "--faults",
        "jam",
        "--seed",
        "2",
        "--config",
        "c.toml",
        "--out",
        "check",
    ])
    .ok();
    let text = dir.read("check/runs.csv");
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = rd.headers().unwrap().iter().map(str::to_string).collect();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let mut n = 0;
    for rec in rd.records() {
        let rec = rec.unwrap();
        n += 1;
        match &rec[col("class")] {
            "none" => assert_eq!(&rec[col("olm_flag_s")], "", "a false alarm at {chosen}"),
            _ => {
                let lat: f64 = rec[col("olm_latency_s")].parse().expect("the jam detected");
                assert!(lat <= 0.1 + 1e-9, "a jam detected after {lat} s");
                let t: f64 = rec[col("fault_time_s")].parse().unwrap();
                let flag: f64 = rec[col("olm_flag_s")].parse().unwrap();
                assert!(flag >= t - 1e-9, "a flag before the jam");
            }
        }
    }
    assert_eq!(n, 12);
}

/// Planted links are replaced, never followed; a changed batch or shard
/// table, a forged identity and an absurd size are refused.
#[cfg(unix)]
#[test]
fn hostile_work_files_and_shards_are_refused() {
    let dir = Dir::new();
    let victim = dir.write("victim.txt", "keep me\n");
    std::fs::create_dir_all(dir.join("o/.ema-montecarlo")).unwrap();
    for name in ["campaign.json", "batch-000000.csv"] {
        std::os::unix::fs::symlink(&victim, dir.join("o/.ema-montecarlo").join(name)).unwrap();
    }
    let small = [
        "montecarlo",
        "--runs",
        "1",
        "--faults",
        "none",
        "--seed",
        "4",
    ];
    // A link in an identity's place: refused, named.
    let e = dir.ema(small.iter().chain(&["--out", "o"])).error();
    assert!(
        e.contains("campaign.json") && e.contains("not a link"),
        "{e}"
    );
    // A link in a batch's place: replaced by the batch, not followed.
    std::fs::remove_file(dir.join("o/.ema-montecarlo/campaign.json")).unwrap();
    dir.ema(small.iter().chain(&["--out", "o"])).ok();
    assert_eq!(dir.read("victim.txt"), "keep me\n");

    // A shard whose table was edited, or whose identity was forged.
    for k in ["1/2", "2/2"] {
        let out = format!("s{}", &k[..1]);
        dir.ema(small.iter().chain(&["--shard", k, "--out", out.as_str()]))
            .ok();
    }
    let table = dir.read("s2/runs.csv");
    dir.write("s2/runs.csv", &table.replacen(",none,", ",jam,", 1));
    let e = dir
        .ema(["montecarlo", "--merge", "s1", "s2", "--out", "m"])
        .error();
    assert!(
        e.contains("s2/runs.csv") && e.contains("changed or damaged"),
        "{e}"
    );
    dir.write("s2/runs.csv", &table);
    let id = dir.read("s2/campaign.json");
    for (from, to) in [
        ("\"total\": 1", "\"total\": 18446744073709551615"),
        (
            "\"shard\": [\n    2,\n    2\n  ]",
            "\"shard\": [\n    1,\n    18446744073709551615\n  ]",
        ),
    ] {
        assert!(id.contains(from), "{id}");
        dir.write("s2/campaign.json", &id.replace(from, to));
        let e = dir
            .ema(["montecarlo", "--merge", "s1", "s2", "--out", "m"])
            .error();
        assert!(e.contains("not a campaign's identity"), "{e}");
    }
    dir.write("s2/campaign.json", &id);
    dir.ema(["montecarlo", "--merge", "s1", "s2", "--out", "m"])
        .ok();

    let e = dir
        .ema([
            "montecarlo",
            "--runs",
            "1418980313362273202",
            "--faults",
            "all",
            "--out",
            "w",
        ])
        .error();
    assert!(e.contains("--runs"), "{e}");
}
