//! Shared helpers: a temporary directory to work in, and a way to run the
//! built `ema` binary in it.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A temporary working directory, removed when dropped.
pub struct Dir {
    tmp: tempfile::TempDir,
}

/// The outcome of one run of `ema`.
#[derive(Debug)]
pub struct Run {
    /// Exit status (`None` if killed by a signal).
    pub status: Option<i32>,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

impl Run {
    /// Asserts success and returns the run.
    #[track_caller]
    pub fn ok(self) -> Self {
        assert_eq!(self.status, Some(0), "ema failed: {}", self.stderr);
        self
    }

    /// Asserts exit status 2 with a one-line `ema: error: ...` message and
    /// returns that message.
    #[track_caller]
    pub fn error(self) -> String {
        assert_eq!(
            self.status,
            Some(2),
            "expected exit status 2; stderr: {}",
            self.stderr
        );
        assert!(
            self.stderr.starts_with("ema: error: "),
            "stderr: {}",
            self.stderr
        );
        assert_eq!(
            self.stderr.trim_end().lines().count(),
            1,
            "not one line: {}",
            self.stderr
        );
        self.stderr
    }
}

impl Dir {
    /// A fresh empty directory.
    pub fn new() -> Self {
        Self {
            tmp: tempfile::tempdir().expect("a temporary directory"),
        }
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        self.tmp.path()
    }

    /// The path of `name` in it.
    pub fn join(&self, name: &str) -> PathBuf {
        self.path().join(name)
    }

    /// Writes the file `name` and returns its path.
    pub fn write(&self, name: &str, contents: &str) -> PathBuf {
        let path = self.join(name);
        std::fs::write(&path, contents).expect("write a test file");
        path
    }

    /// Reads the file `name`.
    pub fn read(&self, name: &str) -> String {
        std::fs::read_to_string(self.join(name)).expect("read a test file")
    }

    /// The names of the files in it, sorted.
    pub fn files(&self) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(self.path())
            .expect("list the test directory")
            .map(|e| {
                e.expect("a directory entry")
                    .file_name()
                    .to_string_lossy()
                    .into_owned()
            })
            .collect();
        names.sort();
        names
    }

    /// Runs `ema` with `args` in this directory.
    pub fn ema<I, S>(&self, args: I) -> Run
    where
        I: IntoIterator<Item = S>,
        S: AsRef<OsStr>,
    {
        ema_in(self.path(), args)
    }
}

/// Runs `ema` with `args` in the directory `dir`.
pub fn ema_in<I, S>(dir: &Path, args: I) -> Run
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    let out = Command::new(env!("CARGO_BIN_EXE_ema"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run the ema binary");
    Run {
        status: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Runs `ema` with `args` in the directory `dir`, and fails the test
/// (killing the run) if it has not ended within `secs` seconds: a run that
/// blocks or spins is a defect, not a hung test.
pub fn ema_within<I, S>(dir: &Path, secs: u64, args: I) -> Run
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    use std::io::Read;
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_ema"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run the ema binary");
    let (mut out, mut err) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let readers = (
        std::thread::spawn(move || {
            let mut s = Vec::new();
            let _ = out.read_to_end(&mut s);
            s
        }),
        std::thread::spawn(move || {
            let mut s = Vec::new();
            let _ = err.read_to_end(&mut s);
            s
        }),
    );
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for ema") {
            break status;
        }
        if start.elapsed().as_secs() >= secs {
            let _ = child.kill();
            let _ = child.wait();
            panic!("ema did not end within {secs} s (blocked, or unbounded)");
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    };
    Run {
        status: status.code(),
        stdout: String::from_utf8_lossy(&readers.0.join().unwrap()).into_owned(),
        stderr: String::from_utf8_lossy(&readers.1.join().unwrap()).into_owned(),
    }
}

/// Whether the tests run as root (who can make files and links of another
/// user, as an attacker of another uid would have them).
#[cfg(unix)]
pub fn as_root() -> bool {
    use std::os::unix::fs::MetadataExt;
    let dir = Dir::new();
    let probe = dir.write("probe", "");
    std::fs::metadata(probe).is_ok_and(|m| m.uid() == 0)
}

/// Makes the named pipe `path`; false where there is no `mkfifo`.
#[cfg(unix)]
pub fn mkfifo(path: &Path) -> bool {
    Command::new("mkfifo")
        .arg(path)
        .status()
        .is_ok_and(|s| s.success())
}

/// Makes `dir` sticky and writable by all, as `/tmp`.
#[cfg(unix)]
pub fn make_sticky(dir: &Path) {
    use std::os::unix::fs::PermissionsExt;
    std::fs::create_dir_all(dir).unwrap();
    std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o1777)).unwrap();
}

/// A file of the project, by its path from the workspace root.
pub fn project_file(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

/// A file of the project's `examples/` directory.
pub fn example(name: &str) -> PathBuf {
    project_file("examples").join(name)
}
