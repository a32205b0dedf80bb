//! What `ema` reads and did not write itself is untrusted input: the
//! control files of an output directory (`.ema-lock`, `.ema-manifest`,
//! `.ema-journal`), which anyone who can write into the directory can
//! forge or replace with a link, a named pipe or a device, and the links
//! of an input in a directory open to all. Each test plays the attack
//! the review found; the halves that need a file of another user (as a
//! second user would own it) run as root only.

#![cfg(unix)]

use std::path::Path;

use crate::util::{Dir, as_root, ema_within, example, make_sticky, mkfifo};

/// Gives `path` (not following a link) to the user 1234, as if that user
/// had made it; false if this process cannot (not root).
fn give_away(path: &Path) -> bool {
    std::os::unix::fs::lchown(path, Some(1234), Some(1234)).is_ok()
}

/// `--output` a named pipe (with `--config`, checked against it) is
/// written in place, for the reader at its other end: it is compared with
/// the inputs without being opened (an open for reading would wait for a
/// writer, and none would come).
#[test]
fn an_output_pipe_is_written_without_blocking_on_the_checks() {
    let dir = Dir::new();
    if !mkfifo(&dir.join("ff")) {
        eprintln!("no mkfifo here: test skipped");
        return;
    }
    dir.write("c.toml", "[monitor]\nlat = 40\n");
    let fifo = dir.join("ff");
    let reader = std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap());
    let log = example("jam-log.csv");
    let run = ema_within(
        dir.path(),
        60,
        [
            "monitor".as_ref(),
            "--input".as_ref(),
            log.as_os_str(),
            "--config".as_ref(),
            "c.toml".as_ref(),
            "--output".as_ref(),
            "ff".as_ref(),
        ],
    )
    .ok();
    assert!(run.stderr.contains("OLM: fault detected"), "{}", run.stderr);
    let text = reader.join().unwrap();
    assert!(text.starts_with("time_s,olm_theta_rad"), "{text:.80}");
    assert_eq!(text.lines().count(), 2501);
}

/// An input with no line end (`/dev/zero`), or one line of more than
/// 1 MiB, is refused, naming the line, without reading it into memory;
/// so is a configuration file of more than 16 MiB.
#[test]
fn endless_lines_and_inputs_are_refused() {
    let dir = Dir::new();
    let e = ema_within(dir.path(), 60, ["monitor", "--input", "/dev/zero"]).error();
    assert_eq!(e, "ema: error: /dev/zero: line 1 is longer than 1 MiB\n");
    let long = format!(
        "time_s,theta_demand_rad,theta_feedback_rad,supply_voltage_v\n0,0,0,28\n{}\n",
        "9".repeat(3 << 20)
    );
    dir.write("long.csv", &long);
    let e = ema_within(dir.path(), 60, ["monitor", "--input", "long.csv"]).error();
    assert_eq!(e, "ema: error: long.csv: line 3 is longer than 1 MiB\n");
    let e = ema_within(
        dir.path(),
        60,
        ["simulate", "--profile", "/dev/zero", "--out", "o"],
    )
    .error();
    assert_eq!(
        e,
        "ema: error: --profile: /dev/zero: line 1 is longer than 1 MiB\n"
    );
    let e = ema_within(
        dir.path(),
        60,
        ["monitor", "--input", "long.csv", "--config", "/dev/zero"],
    )
    .error();
    assert!(
        e.starts_with("ema: error: --config: /dev/zero: is larger than 16 MiB"),
        "{e}"
    );
    assert_eq!(dir.files(), ["long.csv"]);
}

/// An input (`--input`, `--config`, `--profile`) that is a symbolic link
/// in a sticky, world-writable directory, owned by another user, is not
/// followed, as an output is not: the rule of `fs.protected_symlinks`,
/// applied whether or not the kernel applies it. One's own link there is
/// followed.
#[test]
fn an_input_through_a_strangers_link_is_refused() {
    let dir = Dir::new();
    make_sticky(&dir.join("tmp"));
    dir.write(
        "log.csv",
        "time_s,theta_demand_rad,theta_feedback_rad,supply_voltage_v\n0,0,0,28\n",
    );
    dir.write("c.toml", "");
    dir.write("p.csv", "time_s,theta_demand_rad\n0,0\n0.1,0\n");
    for (name, target) in [("log", "log.csv"), ("cfg", "c.toml"), ("prof", "p.csv")] {
        std::os::unix::fs::symlink(dir.join(target), dir.join("tmp").join(name)).unwrap();
    }
    let runs: [&[&str]; 3] = [
        &["monitor", "--input", "tmp/log"],
        &["monitor", "--input", "log.csv", "--config", "tmp/cfg"],
        &[
            "simulate",
            "--fidelity",
            "averaged",
            "--profile",
            "tmp/prof",
            "--out",
            "o",
        ],
    ];
    for args in runs {
        ema_within(dir.path(), 60, args).ok();
    }
    if !as_root() {
        eprintln!("not root: no link of another user can be made; that half is skipped");
        return;
    }
    for name in ["log", "cfg", "prof"] {
        assert!(give_away(&dir.join("tmp").join(name)));
    }
    for (args, link) in runs.into_iter().zip(["tmp/log", "tmp/cfg", "tmp/prof"]) {
        let e = ema_within(dir.path(), 60, args).error();
        assert!(
            e.contains(&format!(
                "{link}: is a symbolic link in a sticky, world-writable directory"
            )) && e.contains("fs.protected_symlinks"),
            "{args:?}: {e}"
        );
    }
    // Through a link of one's own that leads to the stranger's: that link
    // is named, not the one given.
    std::os::unix::fs::symlink("tmp/log", dir.join("mylink")).unwrap();
    let e = ema_within(dir.path(), 60, ["monitor", "--input", "mylink"]).error();
    assert!(
        e.contains("mylink: leads through the symbolic link tmp/log in a sticky"),
        "{e}"
    );
}

/// `--output mylink`, where `mylink` (one's own) points at a stranger's
/// link in a sticky directory: refused, naming the stranger's link, which
/// is the one the rule refuses.
#[test]
fn an_output_through_a_link_to_a_strangers_link_names_it() {
    let dir = Dir::new();
    make_sticky(&dir.join("tmp"));
    dir.write("target.csv", "old");
    std::os::unix::fs::symlink(dir.join("target.csv"), dir.join("tmp/theirs")).unwrap();
    std::os::unix::fs::symlink("tmp/theirs", dir.join("mylink")).unwrap();
    let log = example("jam-log.csv");
    let args = [
        "monitor".as_ref(),
        "--input".as_ref(),
        log.as_os_str(),
        "--output".as_ref(),
        "mylink".as_ref(),
    ];
    ema_within(dir.path(), 60, args).ok();
    assert!(dir.read("target.csv").starts_with("time_s,"));
    dir.write("target.csv", "old");
    if !give_away(&dir.join("tmp/theirs")) {
        eprintln!("not root: no link of another user can be made; that half is skipped");
        return;
    }
    let e = ema_within(dir.path(), 60, args).error();
    assert!(
        e.contains("mylink: leads through the symbolic link tmp/theirs in a sticky"),
        "{e}"
    );
    assert_eq!(dir.read("target.csv"), "old");
}
