//! Output directories: a run's files appear together or not at all.
//!
//! `ema simulate` (its time series and `summary.json`) and `ema reproduce`
//! (tables, figures, report and every case's data) write a set of files
//! into a directory that is the user's: other files may live there, and
//! another run may be started into it. [`OutDir`] is that directory for
//! the length of one run, a transaction:
//!
//! 1. [`OutDir::open`] takes an exclusive lock on `DIR/.ema-lock` (held
//!    until the run ends; a second run into the directory is refused at
//!    once, "is in use by another ema run"), finishes or undoes what a dead
//!    run left (below), removes the temporary files of dead writers, and
//!    checks every file the run would replace or remove against
//!    `DIR/.ema-manifest`, before anything runs.
//! 2. [`OutDir::stage`] writes each file of the run beside its place, as
//!    `.ema-stage-TOKEN-NAME` (TOKEN is the run's), synced.
//! 3. [`OutDir::commit`] writes the commit record (`DIR/.ema-journal`,
//!    atomically: a rename), then renames every staged file into its
//!    place, removes the earlier run's files that this run does not write,
//!    writes the new manifest, and removes the record.
//!
//! What holds, and why:
//!
//! - **One run's complete set, or the previous one.** Nothing of a run is
//!   in place before its commit record exists, and the record lists every
//!   rename, so a run stopped before it leaves the previous set as it was;
//!   one stopped after it is finished by the next run into the directory
//!   (roll forward: the staged files, the record and the old files are all
//!   still there, and a rename that was done is not redone). A signal that
//!   stops the program (Ctrl-C, `SIGTERM`) removes the staged files before
//!   the commit and waits for the commit to finish once it has begun (the
//!   commit holds the registry of [`crate::fsio::remove_temporary_files`]).
//!   Only an outright kill or a power cut between the first rename and the
//!   last leaves a mixed directory, until the next run into it completes
//!   the commit.
//! - **Never two runs at once.** The lock is taken before anything else and
//!   held to the end; the lock file stays (removing it would let a third
//!   run lock a new file while a second waits on the old one).
//! - **Only ema's own files are replaced or removed.** The manifest lists
//!   the files of the last committed run (relative path, size,
//!   modification time). A file in the place of an output, or one of the
//!   earlier set that this run would remove, must be in it as it is (a
//!   regular file of that size and time); anything else (a user's own
//!   `summary.json`, a file edited since) makes the run refuse, naming the
//!   file, before anything runs. A directory with no manifest and none of
//!   the outputs' names is fine. Files that are not outputs and not in the
//!   manifest are never touched.
//! - **A dead run's leftovers are cleaned.** The journal names the run's
//!   token and directories before the first file is staged, so the next
//!   run removes exactly that run's staged files (no other process stages
//!   files with that token); plain temporary files (`.ema-*.tmp`) whose
//!   writer's lock is free are removed from the directories too
//!   ([`crate::fsio::remove_dead_temporary_files`]).
//!
//! A replaced file keeps its permission bits (and owner and group where
//! the process may set them), as in [`crate::fsio::write_atomic`].

use std::collections::HashSet;
use std::io::{self, BufWriter, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use crate::fsio::{
    FileError, Registered, check_dir_path, check_file_path, check_not_inputs,
    check_protected_symlinks, create_new_file, ensure_writable_dir, random_token, registry,
    remove_dead_temporary_files, sync_dir, write_file_unregistered,
};

/// The lock file of an output directory.
pub const LOCK_FILE: &str = ".ema-lock";
/// The manifest of an output directory: the files of its last run.
pub const MANIFEST_FILE: &str = ".ema-manifest";
/// The journal of a run in progress: its staging record, then its commit
/// record.
pub const JOURNAL_FILE: &str = ".ema-journal";
/// How a staged file's name starts (then the run's token, `-`, the name of
/// the file it will become).
pub const STAGE_PREFIX: &str = ".ema-stage-";

/// A file as the manifest records it: its path relative to the directory
/// (`/`-separated), its size and its modification time.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileStamp {
    /// Path relative to the output directory, `/`-separated.
    pub path: String,
    /// Size, bytes.
    pub size: u64,
    /// Modification time: seconds since the Unix epoch.
    pub mtime_s: i64,
    /// Modification time: nanoseconds within the second.
    pub mtime_ns: u32,
}

impl FileStamp {
    fn of(path: &str, m: &std::fs::Metadata) -> Self {
        let (mtime_s, mtime_ns) = mtime(m);
        FileStamp {
            path: path.to_string(),
            size: m.len(),
            mtime_s,
            mtime_ns,
        }
    }

    /// Whether the file at `root/self.path` is the file recorded: a regular
    /// file (not a link) of the same size and modification time.
    fn matches(&self, root: &Path) -> bool {
        std::fs::symlink_metadata(root.join(&self.path))
            .is_ok_and(|m| m.is_file() && FileStamp::of(&self.path, &m) == *self)
    }
}

fn mtime(m: &std::fs::Metadata) -> (i64, u32) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        (m.mtime(), m.mtime_nsec() as u32)
    }
    #[cfg(not(unix))]
    {
        match m
            .modified()
            .map(|t| t.duration_since(std::time::UNIX_EPOCH))
        {
            Ok(Ok(d)) => (d.as_secs() as i64, d.subsec_nanos()),
            _ => (0, 0),
        }
    }
}

/// The manifest's content.
#[derive(Debug, Serialize, Deserialize)]
struct Manifest {
    /// Its format.
    ema_manifest: u32,
    /// The files of the last committed run.
    files: Vec<FileStamp>,
}

/// A staged file's rename at the commit.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Rename {
    /// The staged file, relative to the directory.
    from: String,
    /// Its place, relative to the directory.
    to: String,
}

/// What the journal records of a run.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "state", rename_all = "snake_case")]
enum Record {
    /// Files are being staged: undone by the next run.
    Staging {
        /// The run's token (in its staged files' names).
        token: String,
        /// The directories it stages into, relative.
        dirs: Vec<String>,
    },
    /// Committed: finished by the next run.
    Commit {
        /// The run's token.
        token: String,
        /// The directories it staged into, relative.
        dirs: Vec<String>,
        /// Every staged file and its place.
        renames: Vec<Rename>,
        /// The earlier run's files that this run does not write.
        remove: Vec<FileStamp>,
        /// The new manifest.
        manifest: Vec<FileStamp>,
    },
}

/// The journal's content.
#[derive(Debug, Serialize, Deserialize)]
struct Journal {
    /// Its format.
    ema_journal: u32,
    #[serde(flatten)]
    record: Record,
}

/// A staged file.
#[derive(Debug)]
struct Staged {
    /// Its place, relative.
    to: String,
    /// The staged file, relative.
    from: String,
    /// How it was written.
    stamp: FileStamp,
    /// Its entry in the registry of files in progress.
    registered: Registered,
}

/// An output directory for the length of one run: see the module doc.
#[derive(Debug)]
pub struct OutDir {
    root: PathBuf,
    /// Held (locked) until the run ends.
    _lock: std::fs::File,
    token: String,
    /// The run's outputs, relative, in commit order.
    outputs: Vec<String>,
    /// The directories of the outputs, relative ("" is the root).
    dirs: Vec<String>,
    /// The earlier run's files (its manifest).
    old: Vec<FileStamp>,
    /// The earlier run's files that this run does not write.
    remove: Vec<FileStamp>,
    staged: Mutex<Vec<Staged>>,
    /// The journal's entry in the registry (a signal removes the staging
    /// record with the staged files).
    journal: Option<Registered>,
}

/// A relative path as the manifest writes it, or `None` if it is not a
/// plain relative path (no `..`, no root) in UTF-8.
fn manifest_path(rel: &Path) -> Option<String> {
    let mut parts = Vec::new();
    for c in rel.components() {
        match c {
            Component::Normal(p) => parts.push(p.to_str()?),
            Component::CurDir => {}
            _ => return None,
        }
    }
    (!parts.is_empty()).then(|| parts.join("/"))
}

/// The directory part of a manifest path ("" for the root).
fn dir_of(path: &str) -> &str {
    path.rsplit_once('/').map_or("", |(d, _)| d)
}

fn fail(path: PathBuf, why: impl Into<String>) -> FileError {
    FileError {
        path,
        source: io::Error::other(why.into()),
    }
}

impl OutDir {
    /// Opens `root` for a run that writes `outputs` (paths relative to
    /// it): checks every path before it creates anything, creates the
    /// directory, takes its lock, finishes or undoes a dead run's commit,
    /// removes dead writers' temporary files, checks the files the run
    /// would replace or remove against the manifest, creates the outputs'
    /// directories and checks that each is writable. `inputs` are the run's
    /// input files (flag and path): an output that is one of them is
    /// refused. Nothing of an earlier run is removed here: the commit
    /// replaces the set.
    pub fn open(
        root: &Path,
        outputs: &[PathBuf],
        inputs: &[(&str, &Path)],
    ) -> Result<Self, FileError> {
        let mut rel = Vec::with_capacity(outputs.len());
        for o in outputs {
            let p = manifest_path(o).ok_or_else(|| {
                fail(
                    root.join(o),
                    "is not a plain path within the output directory",
                )
            })?;
            if rel.contains(&p) {
                return Err(fail(root.join(o), "is listed twice among the outputs"));
            }
            rel.push(p);
        }
        let mut dirs: Vec<String> = vec![String::new()];
        for p in &rel {
            let d = dir_of(p).to_string();
            if !dirs.contains(&d) {
                dirs.push(d);
            }
        }
        // Every path checked before the directory is created.
        for d in &dirs {
            check_dir_path(&root.join(d))?;
        }
        for p in &rel {
            check_file_path(&root.join(p))?;
        }
        let err = |source| FileError {
            path: root.to_path_buf(),
            source,
        };
        check_protected_symlinks(root).map_err(err)?;
        std::fs::create_dir_all(root).map_err(err)?;
        let lock = take_lock(root)?;
        recover(root)?;
        let old = read_manifest(root)?;
        for d in dirs
            .iter()
            .map(String::as_str)
            .chain(old.iter().map(|f| dir_of(&f.path)))
        {
            remove_dead_temporary_files(&root.join(d));
        }
        let remove: Vec<FileStamp> = old
            .iter()
            .filter(|f| !rel.contains(&f.path))
            .cloned()
            .collect();
        let touched: Vec<PathBuf> = rel
            .iter()
            .chain(remove.iter().map(|f| &f.path))
            .map(|p| root.join(p))
            .collect();
        check_not_inputs(&touched, inputs)?;
        check_against_manifest(root, &rel, &old, &remove)?;
        for d in dirs.iter().filter(|d| !d.is_empty()) {
            ensure_writable_dir(&root.join(d))?;
        }
        ensure_writable_dir(root)?;
        let token = random_token();
        let journal = Journal {
            ema_journal: 1,
            record: Record::Staging {
                token: token.clone(),
                dirs: dirs.clone(),
            },
        };
        let text = serde_json::to_vec_pretty(&journal).map_err(|e| err(e.into()))?;
        let journal_path = root.join(JOURNAL_FILE);
        let registered = {
            // Registered as it is made: a signal removes it with the
            // staged files (there is nothing to undo then).
            let mut list = registry();
            write_file_unregistered(root, &journal_path, &text).map_err(err)?;
            Registered::push(journal_path, &mut list)
        };
        Ok(OutDir {
            root: root.to_path_buf(),
            _lock: lock,
            token,
            outputs: rel,
            dirs,
            remove: remove.into_iter().filter(|f| f.matches(root)).collect(),
            old,
            staged: Mutex::new(Vec::new()),
            journal: Some(registered),
        })
    }

    /// The directory.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Stages the output `rel` (relative to the directory, one of those
    /// given to [`OutDir::open`], once): `write` fills a buffered file
    /// beside its place, which is flushed and synced. Nothing is in place
    /// before [`OutDir::commit`]. Errors name the output's path. Safe to
    /// call from several threads at once.
    pub fn stage<F>(&self, rel: &Path, write: F) -> Result<(), FileError>
    where
        F: FnOnce(&mut dyn Write) -> io::Result<()>,
    {
        let target = self.root.join(rel);
        let err = |source| FileError {
            path: target.clone(),
            source,
        };
        let to = manifest_path(rel)
            .filter(|p| self.outputs.contains(p))
            .ok_or_else(|| fail(target.clone(), "is not an output of this run"))?;
        if self.staged_list().iter().any(|s| s.to == to) {
            return Err(fail(target.clone(), "is written twice in one run"));
        }
        let name = to.rsplit('/').next().unwrap_or(&to);
        let from = match dir_of(&to) {
            "" => format!("{STAGE_PREFIX}{}-{name}", self.token),
            d => format!("{d}/{STAGE_PREFIX}{}-{name}", self.token),
        };
        let staged_path = self.root.join(&from);
        let replacing = std::fs::symlink_metadata(&target)
            .ok()
            .filter(std::fs::Metadata::is_file);
        // Created with the registry held, so a signal's handler either
        // finds it or comes before it exists.
        let (file, registered) = {
            let mut list = registry();
            let file = create_new_file(&staged_path, replacing.as_ref()).map_err(err)?;
            (file, Registered::push(staged_path.clone(), &mut list))
        };
        let written = (|| {
            let mut w = BufWriter::new(&file);
            write(&mut w)?;
            w.flush()?;
            drop(w);
            file.sync_all()?;
            file.metadata()
        })();
        let m = match written {
            Ok(m) => m,
            Err(e) => {
                let _ = std::fs::remove_file(&staged_path);
                return Err(err(e));
            }
        };
        self.staged_list().push(Staged {
            stamp: FileStamp::of(&to, &m),
            to,
            from,
            registered,
        });
        Ok(())
    }

    fn staged_list(&self) -> std::sync::MutexGuard<'_, Vec<Staged>> {
        self.staged.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Puts every staged file in its place, removes the earlier run's files
    /// that this run did not write, and records the new set in the
    /// manifest (see the module doc). Every output must have been staged.
    /// A signal during the commit waits for it to finish. On an error after
    /// the commit record is written, the record stays and the next run
    /// into the directory finishes the commit.
    pub fn commit(mut self) -> Result<(), FileError> {
        let root = self.root.clone();
        let mut staged = std::mem::take(&mut *self.staged_list());
        let missing = self
            .outputs
            .iter()
            .find(|o| !staged.iter().any(|s| &s.to == *o));
        if let Some(o) = missing {
            let e = fail(root.join(o), "was not written: the run is incomplete");
            *self.staged_list() = staged;
            return Err(e);
        }
        staged.sort_by_key(|s| self.outputs.iter().position(|o| *o == s.to));
        // A file put in an output's place while the run ran (or one of the
        // earlier set edited since) is not replaced: the run is undone.
        if let Err(e) = check_against_manifest(&root, &self.outputs, &self.old, &self.remove) {
            *self.staged_list() = staged;
            return Err(e);
        }
        let record = Record::Commit {
            token: self.token.clone(),
            dirs: self.dirs.clone(),
            renames: staged
                .iter()
                .map(|s| Rename {
                    from: s.from.clone(),
                    to: s.to.clone(),
                })
                .collect(),
            remove: self.remove.clone(),
            manifest: staged.iter().map(|s| s.stamp.clone()).collect(),
        };
        // From here to the end a signal waits (its handler needs the
        // registry), so it finds the whole set in place.
        let mut list = registry();
        let journal = self.journal.take();
        let outcome = match write_journal(&root, &record) {
            Ok(()) => finish(&root, &record),
            Err(e) => {
                // No commit record: undone now, as the next run would.
                for s in &staged {
                    let _ = std::fs::remove_file(root.join(&s.from));
                }
                let _ = std::fs::remove_file(root.join(JOURNAL_FILE));
                Err(e)
            }
        };
        for s in staged {
            s.registered.release(&mut list);
        }
        if let Some(j) = journal {
            j.release(&mut list);
        }
        drop(list);
        outcome
    }
}

impl Drop for OutDir {
    /// A run that ends without its commit: its staged files and its
    /// staging record go; the previous set is as it was.
    fn drop(&mut self) {
        let staged = std::mem::take(&mut *self.staged_list());
        for s in staged {
            let _ = std::fs::remove_file(self.root.join(&s.from));
        }
        if self.journal.take().is_some() {
            let _ = std::fs::remove_file(self.root.join(JOURNAL_FILE));
        }
    }
}

/// Takes the directory's lock, or says that another run holds it.
fn take_lock(root: &Path) -> Result<std::fs::File, FileError> {
    let path = root.join(LOCK_FILE);
    let err = |source| FileError {
        path: root.to_path_buf(),
        source,
    };
    let mut options = std::fs::OpenOptions::new();
    options.read(true).write(true).create(true).truncate(false);
    let file = match options.open(&path) {
        Err(e) if e.kind() == io::ErrorKind::PermissionDenied => {
            // Another user's lock file in a shared directory: a lock
            // needs no write access.
            std::fs::File::open(&path).map_err(err)?
        }
        other => other.map_err(err)?,
    };
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(fail(
            root.to_path_buf(),
            "is in use by another ema run (it holds the directory's lock): wait for that \
             run to end, or choose another output directory",
        )),
        Err(std::fs::TryLockError::Error(e)) => Err(err(e)),
    }
}

fn read_manifest(root: &Path) -> Result<Vec<FileStamp>, FileError> {
    let path = root.join(MANIFEST_FILE);
    let text = match std::fs::read(&path) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Vec::new()),
        other => other.map_err(|source| FileError {
            path: path.clone(),
            source,
        })?,
    };
    match serde_json::from_slice::<Manifest>(&text) {
        Ok(m) if m.ema_manifest == 1 && m.files.iter().all(|f| is_plain(&f.path)) => Ok(m.files),
        _ => Err(fail(
            path,
            "is not a manifest this ema can read: remove it if the directory holds no \
             earlier ema run's files",
        )),
    }
}

/// Whether a recorded path is a plain relative one (nothing that leads out
/// of the directory).
fn is_plain(path: &str) -> bool {
    manifest_path(Path::new(path)).as_deref() == Some(path)
}

/// Refuses the run if a file in an output's place, or one of the earlier
/// set that the run would remove, is not in the manifest as it is.
fn check_against_manifest(
    root: &Path,
    outputs: &[String],
    old: &[FileStamp],
    remove: &[FileStamp],
) -> Result<(), FileError> {
    let mut refused: Vec<(String, &str)> = Vec::new();
    for o in outputs {
        let Ok(m) = std::fs::symlink_metadata(root.join(o)) else {
            continue;
        };
        let known = old.iter().find(|f| f.path == *o);
        if !known.is_some_and(|f| m.is_file() && FileStamp::of(o, &m) == *f) {
            refused.push((o.clone(), "this run would replace it"));
        }
    }
    for f in remove {
        if std::fs::symlink_metadata(root.join(&f.path)).is_ok() && !f.matches(root) {
            refused.push((
                f.path.clone(),
                "this run would remove it, as a file of the earlier run",
            ));
        }
    }
    let Some((first, what)) = refused.first() else {
        return Ok(());
    };
    let others = match refused.len() - 1 {
        0 => String::new(),
        1 => " (and 1 other file)".to_string(),
        n => format!(" (and {n} other files)"),
    };
    Err(fail(
        root.join(first),
        format!(
            "is not a file of an earlier ema run into {} (it is not in the directory's \
             manifest, or it has changed since ema wrote it), and {what}{others}: move it \
             away, or choose another output directory",
            root.display()
        ),
    ))
}

fn write_journal(root: &Path, record: &Record) -> Result<(), FileError> {
    let journal = Journal {
        ema_journal: 1,
        record: record.clone(),
    };
    let path = root.join(JOURNAL_FILE);
    let err = |source| FileError {
        path: path.clone(),
        source,
    };
    let text = serde_json::to_vec_pretty(&journal).map_err(|e| err(e.into()))?;
    write_file_unregistered(root, &path, &text).map_err(err)
}

/// Reads the journal a run left, if any.
fn read_journal(root: &Path) -> Result<Option<Record>, FileError> {
    let path = root.join(JOURNAL_FILE);
    let text = match std::fs::read(&path) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
        other => other.map_err(|source| FileError {
            path: path.clone(),
            source,
        })?,
    };
    let plain = |r: &Record| match r {
        Record::Staging { dirs, .. } => dirs.iter().all(|d| d.is_empty() || is_plain(d)),
        Record::Commit {
            dirs,
            renames,
            remove,
            manifest,
            ..
        } => {
            dirs.iter().all(|d| d.is_empty() || is_plain(d))
                && renames.iter().all(|r| is_plain(&r.from) && is_plain(&r.to))
                && remove.iter().chain(manifest).all(|f| is_plain(&f.path))
        }
    };
    match serde_json::from_slice::<Journal>(&text) {
        Ok(j) if j.ema_journal == 1 && plain(&j.record) => Ok(Some(j.record)),
        _ => Err(fail(
            path,
            "is not a journal this ema can read: an earlier run may have been stopped in \
             its commit; check the directory's files, then remove it",
        )),
    }
}

/// Finishes what a dead run left: its commit (roll forward) or its staged
/// files (roll back). Called with the directory's lock held, so that run
/// is dead.
fn recover(root: &Path) -> Result<(), FileError> {
    match read_journal(root)? {
        None => Ok(()),
        Some(Record::Staging { token, dirs }) => {
            remove_staged(root, &token, &dirs);
            let path = root.join(JOURNAL_FILE);
            std::fs::remove_file(&path).map_err(|source| FileError { path, source })?;
            sync_dir(root);
            Ok(())
        }
        Some(record) => finish(root, &record),
    }
}

/// The commit after its record: the renames (those not done yet), the
/// removals, the manifest, and the record's removal.
fn finish(root: &Path, record: &Record) -> Result<(), FileError> {
    let Record::Commit {
        token,
        dirs,
        renames,
        remove,
        manifest,
    } = record
    else {
        return Ok(());
    };
    let mut synced = HashSet::new();
    for r in renames {
        let (from, to) = (root.join(&r.from), root.join(&r.to));
        if std::fs::symlink_metadata(&from).is_ok() {
            std::fs::rename(&from, &to).map_err(|source| FileError { path: to, source })?;
        }
        synced.insert(dir_of(&r.to).to_string());
    }
    for f in remove {
        // A file changed since it was checked is no longer the earlier
        // run's: it stays.
        if f.matches(root) {
            let path = root.join(&f.path);
            std::fs::remove_file(&path).map_err(|source| FileError { path, source })?;
            synced.insert(dir_of(&f.path).to_string());
        }
    }
    for d in &synced {
        sync_dir(&root.join(d));
    }
    // Only what is in place as the run wrote it is recorded.
    let files: Vec<FileStamp> = manifest
        .iter()
        .filter(|f| f.matches(root))
        .cloned()
        .collect();
    let text = serde_json::to_vec_pretty(&Manifest {
        ema_manifest: 1,
        files,
    })
    .map_err(|e| fail(root.join(MANIFEST_FILE), e.to_string()))?;
    write_file_unregistered(root, &root.join(MANIFEST_FILE), &text).map_err(|source| {
        FileError {
            path: root.join(MANIFEST_FILE),
            source,
        }
    })?;
    remove_staged(root, token, dirs);
    let path = root.join(JOURNAL_FILE);
    std::fs::remove_file(&path).map_err(|source| FileError { path, source })?;
    sync_dir(root);
    Ok(())
}

/// Removes the staged files of the run `token` from its directories.
fn remove_staged(root: &Path, token: &str, dirs: &[String]) {
    let prefix = format!("{STAGE_PREFIX}{token}-");
    for d in dirs {
        let Ok(entries) = std::fs::read_dir(root.join(d)) else {
            continue;
        };
        for e in entries.flatten() {
            if e.file_name()
                .to_str()
                .is_some_and(|n| n.starts_with(&prefix))
            {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outputs() -> Vec<PathBuf> {
        ["a.csv", "sub/b.json"].map(PathBuf::from).to_vec()
    }

    /// The names in `dir`, sorted.
    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    fn run(root: &Path, tag: &str) -> OutDir {
        let out = OutDir::open(root, &outputs(), &[]).unwrap();
        out.stage(Path::new("a.csv"), |w| write!(w, "a {tag}"))
            .unwrap();
        out.stage(Path::new("sub/b.json"), |w| write!(w, "b {tag}"))
            .unwrap();
        out
    }

    fn read(root: &Path, rel: &str) -> String {
        std::fs::read_to_string(root.join(rel)).unwrap()
    }

    #[test]
    fn a_committed_run_is_in_place_with_its_manifest() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("out");
        let out = run(&root, "1");
        // Nothing in place before the commit.
        assert!(!root.join("a.csv").exists());
        out.commit().unwrap();
        assert_eq!(
            (read(&root, "a.csv"), read(&root, "sub/b.json")),
            ("a 1".into(), "b 1".into())
        );
        assert_eq!(names(&root), [LOCK_FILE, MANIFEST_FILE, "a.csv", "sub"]);
        assert_eq!(names(&root.join("sub")), ["b.json"]);
        let m = read_manifest(&root).unwrap();
        assert_eq!(
            m.iter().map(|f| f.path.as_str()).collect::<Vec<_>>(),
            ["a.csv", "sub/b.json"]
        );
        assert!(m.iter().all(|f| f.matches(&root)));
        // A second run replaces the set.
        run(&root, "2").commit().unwrap();
        assert_eq!(read(&root, "a.csv"), "a 2");
    }

    #[test]
    fn a_run_that_ends_without_commit_leaves_the_previous_set() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        run(root, "1").commit().unwrap();
        let before = read_manifest(root).unwrap();
        drop(run(root, "2"));
        assert_eq!(read(root, "a.csv"), "a 1");
        assert_eq!(read(root, "sub/b.json"), "b 1");
        assert_eq!(names(root), [LOCK_FILE, MANIFEST_FILE, "a.csv", "sub"]);
        assert_eq!(names(&root.join("sub")), ["b.json"]);
        assert_eq!(read_manifest(root).unwrap(), before);
        // A run missing an output does not commit.
        let out = OutDir::open(root, &outputs(), &[]).unwrap();
        out.stage(Path::new("a.csv"), |w| w.write_all(b"a 3"))
            .unwrap();
        let e = out.commit().unwrap_err();
        assert!(
            e.path.ends_with("sub/b.json") && e.source.to_string().contains("incomplete"),
            "{e:#}"
        );
        assert_eq!(read(root, "a.csv"), "a 1");
    }

    /// What a killed process leaves: its files as they are (no destructor
    /// runs), and its lock free.
    fn kill(mut out: OutDir) {
        drop(std::mem::take(&mut *out.staged_list()));
        drop(out.journal.take());
        drop(out);
    }

    /// A run killed after staging, before its commit record: the next run
    /// removes its staged files and its record; the set is the previous.
    #[test]
    fn a_dead_runs_staged_files_are_rolled_back() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        run(root, "1").commit().unwrap();
        kill(run(root, "2"));
        assert!(names(root).iter().any(|n| n.starts_with(STAGE_PREFIX)));
        assert!(
            names(&root.join("sub"))
                .iter()
                .any(|n| n.starts_with(STAGE_PREFIX))
        );
        assert!(root.join(JOURNAL_FILE).exists());
        let out = OutDir::open(root, &outputs(), &[]).unwrap();
        assert_eq!(read(root, "a.csv"), "a 1");
        assert!(
            !names(root).iter().any(|n| n.starts_with(STAGE_PREFIX)),
            "{:?}",
            names(root)
        );
        assert!(
            !names(&root.join("sub"))
                .iter()
                .any(|n| n.starts_with(STAGE_PREFIX))
        );
        drop(out);
        assert_eq!(names(root), [LOCK_FILE, MANIFEST_FILE, "a.csv", "sub"]);
        assert_eq!(read(root, "sub/b.json"), "b 1");
    }

    /// A run killed after its commit record, part way through the renames:
    /// the next run finishes the commit (roll forward), and the directory
    /// then holds the new set whole, with its manifest.
    #[test]
    fn a_dead_runs_commit_is_rolled_forward() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        let first = [PathBuf::from("old.csv"), PathBuf::from("a.csv")];
        let out = OutDir::open(root, &first, &[]).unwrap();
        out.stage(Path::new("old.csv"), |w| w.write_all(b"old"))
            .unwrap();
        out.stage(Path::new("a.csv"), |w| w.write_all(b"a 1"))
            .unwrap();
        out.commit().unwrap();
        let dead = run(root, "2");
        let staged = std::mem::take(&mut *dead.staged_list());
        let record = Record::Commit {
            token: dead.token.clone(),
            dirs: dead.dirs.clone(),
            renames: staged
                .iter()
                .map(|s| Rename {
                    from: s.from.clone(),
                    to: s.to.clone(),
                })
                .collect(),
            remove: dead.remove.clone(),
            manifest: staged.iter().map(|s| s.stamp.clone()).collect(),
        };
        assert_eq!(dead.remove.len(), 1, "old.csv");
        write_journal(root, &record).unwrap();
        // The first rename done, then killed.
        std::fs::rename(root.join(&staged[0].from), root.join(&staged[0].to)).unwrap();
        drop(staged);
        kill(dead);
        assert_eq!(read(root, "a.csv"), "a 2");
        assert!(!root.join("sub/b.json").exists(), "not yet in place");
        assert!(root.join("old.csv").exists());
        let out = OutDir::open(root, &outputs(), &[]).unwrap();
        assert_eq!(read(root, "sub/b.json"), "b 2");
        assert!(
            !root.join("old.csv").exists(),
            "the earlier run's other file goes"
        );
        let m = read_manifest(root).unwrap();
        assert_eq!(m.len(), 2);
        assert!(m.iter().all(|f| f.matches(root)));
        drop(out);
        assert_eq!(names(root), [LOCK_FILE, MANIFEST_FILE, "a.csv", "sub"]);
    }

    #[test]
    fn a_second_run_is_refused_while_the_first_holds_the_directory() {
        let dir = tempfile::tempdir().unwrap();
        let first = OutDir::open(dir.path(), &outputs(), &[]).unwrap();
        let e = OutDir::open(dir.path(), &outputs(), &[]).unwrap_err();
        assert_eq!(e.path, dir.path());
        assert!(
            e.source
                .to_string()
                .starts_with("is in use by another ema run"),
            "{e:#}"
        );
        drop(first);
        OutDir::open(dir.path(), &outputs(), &[]).unwrap();
    }

    /// A file in an output's place that ema did not write, or that changed
    /// since, is refused before anything is done; untouched otherwise.
    #[test]
    fn files_ema_did_not_write_are_never_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        std::fs::write(root.join("a.csv"), "the user's").unwrap();
        std::fs::write(root.join("notes.txt"), "the user's").unwrap();
        let e = OutDir::open(root, &outputs(), &[]).unwrap_err();
        assert_eq!(e.path, root.join("a.csv"));
        let m = e.source.to_string();
        assert!(
            m.contains("not a file of an earlier ema run") && m.contains("move it away"),
            "{m}"
        );
        assert_eq!(read(root, "a.csv"), "the user's");
        std::fs::remove_file(root.join("a.csv")).unwrap();
        run(root, "1").commit().unwrap();
        // Edited since ema wrote it.
        std::fs::write(root.join("sub/b.json"), "edited, longer").unwrap();
        let e = OutDir::open(root, &outputs(), &[]).unwrap_err();
        assert_eq!(e.path, root.join("sub/b.json"));
        // An earlier run's file that this run would remove, edited.
        std::fs::write(root.join("sub/b.json"), "b 1").unwrap();
        let e = OutDir::open(root, &outputs(), &[]).unwrap_err();
        assert_eq!(e.path, root.join("sub/b.json"), "same size, another time");
        std::fs::remove_file(root.join("sub/b.json")).unwrap();
        let only_a = [PathBuf::from("a.csv")];
        let out = OutDir::open(root, &only_a, &[]).unwrap();
        out.stage(Path::new("a.csv"), |w| w.write_all(b"a 2"))
            .unwrap();
        out.commit().unwrap();
        assert_eq!(read(root, "notes.txt"), "the user's");
        run(root, "3").commit().unwrap();
        std::fs::write(root.join("a.csv"), "edited").unwrap();
        let e = OutDir::open(root, &only_a[..0], &[]).unwrap_err();
        assert!(e.source.to_string().contains("would remove it"), "{e:#}");
    }

    /// A file put in an output's place while the run ran is not replaced:
    /// the commit is refused and the run undone.
    #[test]
    fn a_file_changed_during_the_run_is_not_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        run(root, "1").commit().unwrap();
        let out = run(root, "2");
        std::fs::write(root.join("a.csv"), "edited meanwhile").unwrap();
        let e = out.commit().unwrap_err();
        assert_eq!(e.path, root.join("a.csv"));
        assert_eq!(read(root, "a.csv"), "edited meanwhile");
        assert_eq!(read(root, "sub/b.json"), "b 1");
        assert!(
            !names(root)
                .iter()
                .any(|n| n.starts_with(".ema-stage") || n == JOURNAL_FILE)
        );
    }

    #[cfg(unix)]
    #[test]
    fn a_replaced_file_keeps_its_mode() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        run(root, "1").commit().unwrap();
        let a = root.join("a.csv");
        // chmod changes the ctime only: the manifest's record holds.
        std::fs::set_permissions(&a, std::fs::Permissions::from_mode(0o600)).unwrap();
        run(root, "2").commit().unwrap();
        let mode = std::fs::metadata(&a).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o600);
        let b = std::fs::metadata(root.join("sub/b.json"))
            .unwrap()
            .permissions()
            .mode();
        assert_eq!(b & 0o777, 0o644);
    }
}
