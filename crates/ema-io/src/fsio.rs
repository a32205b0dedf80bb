//! Atomic file output: write to a temporary file beside the target, then
//! rename, so an interrupted run never leaves a truncated file that looks
//! whole.

use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// An I/O error, with the path it concerns. Its message is the path; the
/// I/O error is its source (printed after it by an error chain).
#[derive(Debug, thiserror::Error)]
#[error("{path}")]
pub struct FileError {
    /// The file or directory concerned.
    pub path: PathBuf,
    /// What went wrong.
    #[source]
    pub source: io::Error,
}

/// Where and how a write to a path goes.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Plan {
    /// A temporary file in `dir`, renamed over `target` (a regular file, or
    /// nothing yet). `target` is the path with its symbolic links followed,
    /// so a link stays a link and its target gets the new content.
    Atomic { target: PathBuf, dir: PathBuf },
    /// The path exists and is not a regular file (`/dev/null`, a pipe, a
    /// terminal): written in place. Renaming over it would replace the
    /// device with a file; and nothing written there can look whole when
    /// it is not.
    InPlace(PathBuf),
}

fn plan(path: &Path) -> io::Result<Plan> {
    // Follow symbolic links to the file they name (a dangling link names a
    // file to create, relative to the link's directory).
    let mut target = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&target) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = std::fs::read_link(&target)?;
                target = match target.parent() {
                    Some(parent) if link.is_relative() => parent.join(link),
                    _ => link,
                };
            }
            Ok(m) if m.is_dir() => {
                return Err(io::Error::new(
                    io::ErrorKind::IsADirectory,
                    "is a directory, not a file",
                ));
            }
            Ok(m) if !m.is_file() => return Ok(Plan::InPlace(target)),
            Ok(_) => break,
            Err(e) if e.kind() == io::ErrorKind::NotFound => break,
            Err(e) => return Err(e),
        }
    }
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok(Plan::Atomic { target, dir })
}

/// Writes `path` atomically: `write` fills a buffered temporary file in the
/// same directory, which is flushed, synced and renamed over `path` only if
/// `write` succeeds. On error the temporary file is removed and `path` is
/// untouched. A symbolic link is followed (the link stays, its target is
/// replaced). A path that exists and is not a regular file (`/dev/null`, a
/// pipe) is written in place: there is no file to replace.
pub fn write_atomic<F>(path: &Path, write: F) -> Result<(), FileError>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let err = |source| FileError {
        path: path.to_path_buf(),
        source,
    };
    let (target, dir) = match plan(path).map_err(err)? {
        Plan::InPlace(target) => {
            let file = std::fs::OpenOptions::new()
                .write(true)
                .open(&target)
                .map_err(err)?;
            let mut w = BufWriter::new(file);
            write(&mut w).map_err(err)?;
            w.flush().map_err(err)?;
            return Ok(());
        }
        Plan::Atomic { target, dir } => (target, dir),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".ema-").suffix(".tmp");
    // A temporary file is private (0600); the result is an ordinary output
    // file, readable by all (0644), as `File::create` under the usual umask.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o644));
    }
    if !dir.is_dir() {
        return Err(err(io::Error::new(
            io::ErrorKind::NotFound,
            format!("its directory {} does not exist", dir.display()),
        )));
    }
    // Known to `remove_temporary_files` until it is renamed or removed.
    let (tmp, _registered) = registered_tempfile(&builder, &dir).map_err(err)?;
    let mut w = BufWriter::new(tmp);
    write(&mut w).map_err(err)?;
    let tmp = w.into_inner().map_err(|e| err(e.into_error()))?;
    tmp.as_file().sync_all().map_err(err)?;
    tmp.persist(&target).map_err(|e| err(e.error))?;
    Ok(())
}

/// The temporary files of the writes in progress, in every thread.
static IN_PROGRESS: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// A temporary file's entry in [`IN_PROGRESS`], for as long as it lives.
struct Registered(PathBuf);

/// A temporary file made by `builder` in `dir`, and its entry in
/// [`IN_PROGRESS`]. The file is created with the registry locked, so a
/// signal's [`remove_temporary_files`] either finds it or comes before it
/// exists (the creating thread then waits on the lock until the exit).
fn registered_tempfile(
    builder: &tempfile::Builder<'_, '_>,
    dir: &Path,
) -> io::Result<(tempfile::NamedTempFile, Registered)> {
    let mut list = IN_PROGRESS.lock().unwrap_or_else(|e| e.into_inner());
    let tmp = builder.tempfile_in(dir)?;
    list.push(tmp.path().to_path_buf());
    let registered = Registered(tmp.path().to_path_buf());
    Ok((tmp, registered))
}

impl Drop for Registered {
    fn drop(&mut self) {
        let mut list = IN_PROGRESS.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(i) = list.iter().position(|p| *p == self.0) {
            list.swap_remove(i);
        }
    }
}

/// Removes the temporary files of the atomic writes in progress: for a
/// program stopped by a signal (Ctrl-C, `kill`), which runs no destructor,
/// so an interrupted write leaves no `.ema-*.tmp` behind. A write that has
/// just renamed its file has nothing left to remove; the result it renamed
/// is whole. Afterwards no write of this process may finish: call it only
/// on the way out.
pub fn remove_temporary_files() {
    let list = IN_PROGRESS.lock().unwrap_or_else(|e| e.into_inner());
    for path in list.iter() {
        let _ = std::fs::remove_file(path);
    }
    // The lock is held to the exit, so no write registers or renames after.
    std::mem::forget(list);
}

/// Creates `dir` (and its parents) and checks that a file can be written in
/// it, so an unwritable output directory is reported before any work starts.
pub fn ensure_writable_dir(dir: &Path) -> Result<(), FileError> {
    let err = |source| FileError {
        path: dir.to_path_buf(),
        source,
    };
    check_dir_path(dir)?;
    std::fs::create_dir_all(dir).map_err(err)?;
    let mut builder = tempfile::Builder::new();
    builder.prefix(".ema-probe-");
    let (probe, _registered) = registered_tempfile(&builder, dir).map_err(err)?;
    probe.close().map_err(err)
}

/// Opens the input file `path` for reading. A directory is refused at once
/// ("is a directory, expected `what`"): on some systems it opens, and fails
/// only at the first read with a less helpful message.
pub fn open_input(path: &Path, what: &str) -> io::Result<std::fs::File> {
    if path.is_dir() {
        return Err(io::Error::other(format!("is a directory, expected {what}")));
    }
    std::fs::File::open(path)
}

/// A reader that notes where each line with content starts, so that a CSV
/// record's line is told exactly ([`LineIndexed::line_at`]).
///
/// The csv crate's own line count is one short for every record after a
/// CRLF line end (it counts a line at the `\n` it has not consumed yet) and
/// for the first record after blank lines (it gives the blank line's):
/// open upstream issues (rust-csv #395, #208). A record's byte offset is
/// right, but it can point at the `\n` of the line before or at a blank
/// line, so the record's line is the first line with content at or after
/// it. The reader keeps only the line starts the csv reader has buffered
/// and not yet reached.
#[derive(Debug)]
pub struct LineIndexed<R> {
    inner: R,
    offset: u64,
    /// Lines begun so far (1-based number of the current line).
    line: u64,
    at_line_start: bool,
    /// The last byte was a CR: a LF next ends the same line.
    after_cr: bool,
    /// `(byte offset, line)` of each line with content read but not yet
    /// asked for.
    starts: std::cell::RefCell<std::collections::VecDeque<(u64, u64)>>,
}

impl<R> LineIndexed<R> {
    /// Wraps `inner`.
    pub fn new(inner: R) -> Self {
        Self {
            inner,
            offset: 0,
            line: 1,
            at_line_start: true,
            after_cr: false,
            starts: Default::default(),
        }
    }

    /// The line (1-based) of the record that the csv reader places at byte
    /// offset `byte`: the first line with content that starts at or after
    /// it. Offsets must be asked in increasing order (as records come).
    pub fn line_at(&self, byte: u64) -> u64 {
        let mut starts = self.starts.borrow_mut();
        while starts.front().is_some_and(|&(at, _)| at < byte) {
            starts.pop_front();
        }
        starts.front().map_or(self.line, |&(_, line)| line)
    }

    /// [`LineIndexed::line_at`] the position of a record or an error (the
    /// first line when it has none).
    pub fn line_of(&self, position: Option<&csv::Position>) -> u64 {
        self.line_at(position.map_or(0, csv::Position::byte))
    }
}

impl<R: io::Read> io::Read for LineIndexed<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        let starts = self.starts.get_mut();
        for (i, &b) in buf[..n].iter().enumerate() {
            match b {
                // LF, CR and CRLF each end a line, as for the csv reader.
                b'\n' if self.after_cr => self.after_cr = false,
                b'\n' | b'\r' => {
                    self.line += 1;
                    self.at_line_start = true;
                    self.after_cr = b == b'\r';
                }
                _ => {
                    self.after_cr = false;
                    if self.at_line_start {
                        starts.push_back((self.offset + i as u64, self.line));
                        self.at_line_start = false;
                    }
                }
            }
        }
        self.offset += n as u64;
        Ok(n)
    }
}

/// The line of the error `e` of a CSV reader over a [`LineIndexed`] input:
/// the line of the record it concerns.
pub fn csv_error_line<R>(e: &csv::Error, input: &LineIndexed<R>) -> Option<u64> {
    e.position().map(|p| input.line_of(Some(p)))
}

/// What is wrong with a malformed CSV, in the words both of the project's
/// CSV readers use (the caller adds the file and the line): a short row
/// says how many fields it has and the header has.
pub fn csv_error_message(e: &csv::Error) -> String {
    match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("{len} fields where the header has {expected_len}"),
        csv::ErrorKind::Utf8 { .. } => "not valid UTF-8".to_string(),
        csv::ErrorKind::Io(io) => io.to_string(),
        _ => e.to_string(),
    }
}

/// Fails unless `dir` is a directory or does not exist yet (anything else
/// in its place: "exists and is not a directory", not the bare "File
/// exists" of the system). Creates nothing, so a caller can check every
/// directory of a layout before it creates the first.
pub fn check_dir_path(dir: &Path) -> Result<(), FileError> {
    let fail = |why: String| {
        Err(FileError {
            path: dir.to_path_buf(),
            source: io::Error::other(why),
        })
    };
    match std::fs::metadata(dir) {
        Ok(m) if !m.is_dir() => fail("exists and is not a directory".into()),
        Ok(_) => Ok(()),
        // A link to nothing: no directory can be created there.
        Err(e) if std::fs::symlink_metadata(dir).is_ok() => match std::fs::read_link(dir) {
            Ok(to) if e.kind() == io::ErrorKind::NotFound => fail(format!(
                "is a symbolic link to {}, which does not exist",
                to.display()
            )),
            _ => fail(format!("cannot be followed to a directory: {e}")),
        },
        Err(_) => Ok(()),
    }
}

/// Fails if a directory stands where the output file `path` is to be
/// written (see [`remove_stale`]); creates and removes nothing.
pub fn check_file_path(path: &Path) -> Result<(), FileError> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => Err(directory_in_place(path)),
        _ => Ok(()),
    }
}

fn directory_in_place(path: &Path) -> FileError {
    FileError {
        path: path.to_path_buf(),
        source: io::Error::other("is a directory where an output file is to be written"),
    }
}

/// Fails if one of the output files `outputs` is one of the run's input
/// files (`inputs`: the flag that named it, and its path), under any name
/// (a link, `./`): the run would replace what it reads. An output that
/// does not exist yet is no input. Call it before [`remove_stale`].
pub fn check_not_inputs(outputs: &[PathBuf], inputs: &[(&str, &Path)]) -> Result<(), FileError> {
    for out in outputs {
        for (flag, input) in inputs {
            if same_file::is_same_file(out, input).unwrap_or(false) {
                return Err(FileError {
                    path: out.clone(),
                    source: io::Error::other(format!(
                        "is the {flag} input file ({}): the run would replace it",
                        input.display()
                    )),
                });
            }
        }
    }
    Ok(())
}

/// Removes the output files of an earlier run that a new run is about to
/// write, before it starts, so an interrupted run never leaves old results
/// beside new ones. A file that is not there is fine; a directory (or
/// anything but a file) where a file is to be written is an error, found
/// before any work starts.
pub fn remove_stale(paths: &[PathBuf]) -> Result<(), FileError> {
    for path in paths {
        let err = |source| FileError {
            path: path.clone(),
            source,
        };
        match std::fs::symlink_metadata(path) {
            Err(e) if e.kind() == io::ErrorKind::NotFound => continue,
            Err(e) => return Err(err(e)),
            Ok(m) if m.is_dir() => return Err(directory_in_place(path)),
            Ok(m) if m.is_file() || m.file_type().is_symlink() => {
                std::fs::remove_file(path).map_err(err)?;
            }
            // A device or a pipe: written in place, nothing to remove.
            Ok(_) => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stale_outputs_are_removed_and_a_directory_in_their_place_refused() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
        std::fs::write(&a, "old").unwrap();
        remove_stale(&[a.clone(), b.clone()]).unwrap();
        assert!(!a.exists());
        std::fs::create_dir(&b).unwrap();
        let e = remove_stale(std::slice::from_ref(&b))
            .unwrap_err()
            .source
            .to_string();
        assert!(e.contains("is a directory where an output file"), "{e}");
        assert!(b.is_dir());
        std::fs::write(&a, "a file").unwrap();
        let e = ensure_writable_dir(&a).unwrap_err().source.to_string();
        assert!(e.contains("exists and is not a directory"), "{e}");
        check_dir_path(&dir.path().join("not/yet")).unwrap();
        #[cfg(unix)]
        {
            let link = dir.path().join("dangling");
            std::os::unix::fs::symlink(dir.path().join("nowhere"), &link).unwrap();
            let e = check_dir_path(&link).unwrap_err().source.to_string();
            assert!(e.contains("symbolic link") && e.contains("nowhere"), "{e}");
        }
        let e = write_atomic(&dir.path().join("no/such/out.csv"), |_| Ok(())).unwrap_err();
        assert!(e.source.to_string().contains("does not exist"), "{e}");
        assert!(!e.source.to_string().contains(".ema-"), "{e}");
    }

    #[test]
    fn an_output_that_is_an_input_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("profile.csv");
        std::fs::write(&input, "time_s,theta_demand_rad\n").unwrap();
        let same = dir.path().join(".").join("profile.csv");
        let other = dir.path().join("timeseries.csv");
        check_not_inputs(std::slice::from_ref(&other), &[("--profile", &input)]).unwrap();
        let e = check_not_inputs(&[other, same], &[("--profile", &input)]).unwrap_err();
        assert!(
            e.source.to_string().contains("is the --profile input file"),
            "{e}"
        );
        assert!(input.exists());
    }

    /// The line of each record, with LF and CRLF line ends, blank lines,
    /// a byte-order mark, and a buffer far smaller than the file.
    #[test]
    fn records_are_placed_on_their_own_lines() {
        let lf = "h1,h2\n1,2\n\n\n4,5\n6,7\n";
        let crlf = lf.replace('\n', "\r\n");
        let cr = lf.replace('\n', "\r");
        let bom = format!("\u{feff}{crlf}");
        for text in [lf.to_string(), crlf, cr, bom] {
            let mut rdr = csv::ReaderBuilder::new()
                .buffer_capacity(4)
                .from_reader(LineIndexed::new(text.as_bytes()));
            let mut lines = Vec::new();
            let mut record = csv::StringRecord::new();
            while rdr.read_record(&mut record).unwrap() {
                let byte = record.position().unwrap().byte();
                lines.push((record[0].to_string(), rdr.get_ref().line_at(byte)));
            }
            let expected = [("1", 2), ("4", 5), ("6", 6)].map(|(f, l)| (f.to_string(), l));
            assert_eq!(lines, expected, "{text:?}");
        }
    }

    #[test]
    fn failed_write_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        let r = write_atomic(&path, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("interrupted"))
        });
        assert!(r.is_err());
        assert!(!path.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[cfg(unix)]
    #[test]
    fn result_is_world_readable() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        write_atomic(&path, |w| w.write_all(b"x")).unwrap();
        let mode = std::fs::metadata(&path).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o644);
    }

    /// The device is only looked at, never written: a regression here must
    /// not be able to replace the machine's `/dev/null` with a file.
    #[cfg(unix)]
    #[test]
    fn a_device_is_written_in_place_not_replaced() {
        let null = Path::new("/dev/null");
        if std::fs::metadata(null).is_ok_and(|m| !m.is_file()) {
            assert_eq!(plan(null).unwrap(), Plan::InPlace(null.to_path_buf()));
        }
    }

    #[cfg(unix)]
    #[test]
    fn a_symbolic_link_keeps_pointing_at_the_new_content() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("data").join("out.csv");
        std::fs::create_dir_all(real.parent().unwrap()).unwrap();
        std::fs::write(&real, b"old").unwrap();
        let link = dir.path().join("link.csv");
        std::os::unix::fs::symlink("data/out.csv", &link).unwrap();
        write_atomic(&link, |w| w.write_all(b"new")).unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
        // No temporary file left beside either.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
        assert_eq!(
            std::fs::read_dir(real.parent().unwrap()).unwrap().count(),
            1
        );
        // A dangling link names the file to create.
        let dangling = dir.path().join("new.csv");
        std::os::unix::fs::symlink("data/created.csv", &dangling).unwrap();
        write_atomic(&dangling, |w| w.write_all(b"x")).unwrap();
        assert_eq!(
            std::fs::read(dir.path().join("data/created.csv")).unwrap(),
            b"x"
        );
    }

    #[test]
    fn a_directory_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let e = write_atomic(dir.path(), |w| w.write_all(b"x")).unwrap_err();
        assert_eq!(e.source.kind(), io::ErrorKind::IsADirectory);
    }

    #[test]
    fn successful_write_replaces() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        std::fs::write(&path, b"old").unwrap();
        write_atomic(&path, |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
    }
}
