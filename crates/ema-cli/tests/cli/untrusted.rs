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

/// A short run into `out`, that must end within 60 s.
fn simulate(dir: &Path, out: &str) -> crate::util::Run {
    ema_within(
        dir,
        60,
        [
            "simulate",
            "--duration",
            "0.2",
            "--fidelity",
            "averaged",
            "--out",
            out,
        ],
    )
}

/// Gives `path` (not following a link) to the user 1234, as if that user
/// had made it; false if this process cannot (not root).
fn give_away(path: &Path) -> bool {
    std::os::unix::fs::lchown(path, Some(1234), Some(1234)).is_ok()
}

/// A commit record as ema writes one, with the renames `(from, to)`.
fn journal(renames: &[(&str, &str)]) -> String {
    serde_json::json!({
        "ema_journal": 1,
        "state": "commit",
        "token": "0123456789abc",
        "dirs": [""],
        "renames": renames
            .iter()
            .map(|(f, t)| serde_json::json!({"from": f, "to": t}))
            .collect::<Vec<_>>(),
        "remove": [],
        "manifest": [],
    })
    .to_string()
}

/// A forged `.ema-journal` that would rename a file of the directory over
/// a file outside it (through a link to a directory) is not rolled
/// forward: another user's journal is refused as not ema's, one of this
/// user's as one ema does not write (its rename is not of a staged file).
/// Nothing is renamed; the run says which file and what to do.
#[test]
fn a_forged_journal_renames_nothing() {
    let dir = Dir::new();
    simulate(dir.path(), "o").ok();
    std::fs::create_dir(dir.join("victim")).unwrap();
    dir.write("victim/p3.txt", "the victim's");
    dir.write("o/payload", "the attacker's");
    std::os::unix::fs::symlink("../victim", dir.join("o/sub")).unwrap();
    dir.write("o/.ema-journal", &journal(&[("payload", "sub/p3.txt")]));
    let e = simulate(dir.path(), "o").error();
    assert!(
        e.contains("--out: o/.ema-journal: is not a journal this ema can read"),
        "{e}"
    );
    if give_away(&dir.join("o/.ema-journal")) {
        let e = simulate(dir.path(), "o").error();
        assert!(
            e.contains(
                "--out: o/.ema-journal: is not ema's journal: it belongs to uid 1234, not to you"
            ) && e.contains("remove it, or choose another output directory"),
            "{e}"
        );
    }
    assert_eq!(dir.read("victim/p3.txt"), "the victim's");
    assert_eq!(dir.read("o/payload"), "the attacker's");
    std::fs::remove_file(dir.join("o/.ema-journal")).unwrap();
    simulate(dir.path(), "o").ok();
    assert_eq!(dir.read("victim/p3.txt"), "the victim's");
}

/// A manifest that lists a file reached through a link to another
/// directory (with that file's size and time) does not make a run remove
/// it; one that lists the lock is not read; and another user's manifest
/// in a directory open to all (listing a file of root's there) is not
/// ema's: the run is refused, and the file stays.
#[test]
fn a_forged_manifest_removes_nothing_ema_did_not_write() {
    use std::os::unix::fs::MetadataExt;
    let dir = Dir::new();
    simulate(dir.path(), "o").ok();
    std::fs::create_dir(dir.join("victim")).unwrap();
    dir.write("victim/v.txt", "the victim's");
    std::os::unix::fs::symlink("../victim", dir.join("o/sub")).unwrap();
    let stamp = |path: &Path, as_path: &str| {
        let m = std::fs::metadata(path).unwrap();
        serde_json::json!({
            "path": as_path,
            "size": m.len(),
            "mtime_s": m.mtime(),
            "mtime_ns": m.mtime_nsec(),
        })
    };
    let mut manifest: serde_json::Value =
        serde_json::from_str(&dir.read("o/.ema-manifest")).unwrap();
    let files = manifest["files"].as_array_mut().unwrap();
    files.push(stamp(&dir.join("victim/v.txt"), "sub/v.txt"));
    dir.write("o/.ema-manifest", &manifest.to_string());
    simulate(dir.path(), "o").ok();
    assert_eq!(dir.read("victim/v.txt"), "the victim's");
    let mut manifest: serde_json::Value =
        serde_json::from_str(&dir.read("o/.ema-manifest")).unwrap();
    manifest["files"]
        .as_array_mut()
        .unwrap()
        .push(stamp(&dir.join("o/.ema-lock"), ".ema-lock"));
    dir.write("o/.ema-manifest", &manifest.to_string());
    let e = simulate(dir.path(), "o").error();
    assert!(
        e.contains("--out: o/.ema-manifest: is not a manifest this ema can read"),
        "{e}"
    );
    assert!(dir.join("o/.ema-lock").is_file());

    // A directory open to all, a file of root's in it, and a manifest of
    // another user's that lists it.
    let shared = dir.join("shared");
    make_sticky(&shared);
    dir.write("shared/roots.txt", "root's");
    let forged = serde_json::json!({
        "ema_manifest": 1,
        "files": [stamp(&shared.join("roots.txt"), "roots.txt")],
    });
    dir.write("shared/.ema-manifest", &forged.to_string());
    if !give_away(&shared.join(".ema-manifest")) {
        eprintln!("not root: no file of another user can be made; that half is skipped");
        return;
    }
    let e = simulate(dir.path(), "shared").error();
    assert!(
        e.contains(
            "--out: shared/.ema-manifest: is not ema's manifest: it belongs to uid 1234, not to you"
        ),
        "{e}"
    );
    assert_eq!(dir.read("shared/roots.txt"), "root's");
}

/// A `.ema-lock` that is a symbolic link is not followed (nothing is
/// created at its target), and one that is a directory is not ema's lock
/// either: each refused, naming the lock, with what to do.
#[test]
fn a_planted_lock_is_not_followed() {
    let dir = Dir::new();
    std::fs::create_dir(dir.join("o")).unwrap();
    std::os::unix::fs::symlink("../created", dir.join("o/.ema-lock")).unwrap();
    let e = simulate(dir.path(), "o").error();
    assert!(
        e.contains("--out: o/.ema-lock: is not ema's lock file: it is a symbolic link")
            && e.contains("remove it, or choose another output directory"),
        "{e}"
    );
    assert!(!dir.join("created").exists(), "created through the link");
    std::fs::remove_file(dir.join("o/.ema-lock")).unwrap();
    std::fs::create_dir(dir.join("o/.ema-lock")).unwrap();
    let e = simulate(dir.path(), "o").error();
    assert!(
        e.contains("--out: o/.ema-lock: is not ema's lock file: it is a directory"),
        "{e}"
    );
    std::fs::remove_dir(dir.join("o/.ema-lock")).unwrap();
    simulate(dir.path(), "o").ok();
    assert!(dir.join("o/.ema-lock").is_file());
}

/// A named pipe, or a link to `/dev/zero`, in the place of a manifest or
/// a journal is refused at once: nothing blocks on it, or reads from it.
#[test]
fn control_files_that_block_or_never_end_are_refused_at_once() {
    let dir = Dir::new();
    simulate(dir.path(), "o").ok();
    for name in [".ema-manifest", ".ema-journal"] {
        let path = dir.join("o").join(name);
        let kept = dir.join("kept");
        if name == ".ema-manifest" {
            std::fs::rename(&path, &kept).unwrap();
        }
        if mkfifo(&path) {
            let e = simulate(dir.path(), "o").error();
            assert!(
                e.contains(&format!("o/{name}: is not ema's ")) && e.contains("a named pipe"),
                "{e}"
            );
            std::fs::remove_file(&path).unwrap();
        }
        std::os::unix::fs::symlink("/dev/zero", &path).unwrap();
        let e = simulate(dir.path(), "o").error();
        assert!(
            e.contains(&format!("o/{name}: is not ema's ")) && e.contains("a symbolic link"),
            "{e}"
        );
        std::fs::remove_file(&path).unwrap();
        if name == ".ema-manifest" {
            std::fs::rename(&kept, &path).unwrap();
        }
    }
    simulate(dir.path(), "o").ok();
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

/// A log with no line end (`/dev/zero`), or one line of more than 1 MiB,
/// is refused, naming the line, without reading it into memory; so is a
/// configuration file of more than 16 MiB. A profile or a configuration
/// must be a regular file (a device or a pipe is refused unread).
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
        "ema: error: --profile: /dev/zero: is not a regular file (a pipe, a socket or a \
         device), expected a CSV file\n"
    );
    let e = ema_within(
        dir.path(),
        60,
        ["monitor", "--input", "long.csv", "--config", "/dev/zero"],
    )
    .error();
    assert!(
        e.starts_with("ema: error: --config: /dev/zero: is not a regular file"),
        "{e}"
    );
    dir.write("big.toml", &format!("# {}\n", "x".repeat(17 << 20)));
    let e = ema_within(
        dir.path(),
        60,
        ["monitor", "--input", "long.csv", "--config", "big.toml"],
    )
    .error();
    assert!(
        e.starts_with("ema: error: --config: big.toml: is larger than 16 MiB"),
        "{e}"
    );
    assert_eq!(dir.files(), ["big.toml", "long.csv"]);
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
