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
//!    place, removes the earlier run's files that this run does not write
//!    (and the directories ema made that are left empty), writes the new
//!    manifest, and removes the record.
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
//! - **The control files are untrusted input.** Anyone who can write into
//!   the directory can put a lock, a manifest or a journal there, or a
//!   link, a named pipe or a device in their place. So each is used only
//!   if it is a regular file of this user, opened without following a
//!   link and without blocking, of at most [`MAX_CONTROL_BYTES`]; anything
//!   else refuses the run, naming the file. What they record is checked
//!   too: a recorded path is a plain relative one that names no control
//!   file (nor a staged or temporary one); a file is replaced or removed
//!   only where every directory of its path below the directory is a real
//!   one (no symbolic link: the renames and removals go through directory
//!   handles opened without following links, so none can lead out of the
//!   directory); a roll-forward renames only the staged files of its own
//!   token, each into the place its name gives, and never over a file that
//!   is not the earlier run's as the manifest records it (it is then
//!   abandoned, and the run refused, naming the file).
//! - **A dead run's leftovers are cleaned.** The journal names the run's
//!   token and directories before the first file is staged, so the next
//!   run removes exactly that run's staged files (no other process stages
//!   files with that token); plain temporary files (`.ema-*.tmp`) whose
//!   writer's lock is free are removed from the directories too
//!   ([`crate::fsio::remove_dead_temporary_files`]), in one pass over each.
//! - **Directories ema made go when they are empty.** The manifest records
//!   the directories below the output directory that ema created; one that
//!   no file of the new set is in, and that is empty after the commit, is
//!   removed (a directory holding anything else stays).
//!
//! A replaced file keeps its permission bits (and owner and group where
//! the process may set them), as in [`crate::fsio::write_atomic`].

use std::collections::{BTreeSet, HashMap};
use std::io::{self, BufWriter, Read, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use crate::fsio::{
    FileError, Registered, check_dir_path, check_file_path, check_not_inputs,
    check_protected_symlinks, create_new_file, ensure_writable_dir, is_link_refused,
    is_temporary_name, no_follow_nonblocking, random_token, registry, remove_dead_temporary_files,
    sync_dir, write_file_unregistered,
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
/// The most bytes a manifest or a journal may have (some 100,000 files,
/// where a run writes dozens): a larger one is not ema's, and is not read.
pub const MAX_CONTROL_BYTES: u64 = 16 << 20;

/// Whether `name` (one component of a path) is that of a control file of
/// an output directory: its lock, manifest or journal, a staged file, or a
/// temporary file. None of them is ever an output, or recorded as one.
pub fn is_control_name(name: &str) -> bool {
    name == LOCK_FILE
        || name == MANIFEST_FILE
        || name == JOURNAL_FILE
        || name.starts_with(STAGE_PREFIX)
        || is_temporary_name(std::ffi::OsStr::new(name))
}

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
    /// file (not a link), reached through real directories only, of the
    /// same size and modification time.
    fn matches(&self, root: &Path) -> bool {
        dirs_are_real(root, &self.path)
            && std::fs::symlink_metadata(root.join(&self.path))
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
#[derive(Debug, Default, Clone, PartialEq, Eq, Serialize, Deserialize)]
struct Manifest {
    /// Its format.
    ema_manifest: u32,
    /// The files of the last committed run.
    files: Vec<FileStamp>,
    /// The directories below the output directory that ema created (and
    /// removes when a later run leaves them empty), relative.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    dirs: Vec<String>,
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
        /// The directories it created, relative (removed if empty).
        #[serde(default)]
        made: Vec<String>,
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
        /// The directories ema created (the earlier manifest's and this
        /// run's), relative: removed if empty after the commit, recorded
        /// in the new manifest otherwise.
        #[serde(default)]
        made: Vec<String>,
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
    /// The earlier run's manifest.
    old: Manifest,
    /// The directories this run created, relative, outermost first.
    made: Vec<String>,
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

/// The last component of a manifest path.
fn name_of(path: &str) -> &str {
    path.rsplit_once('/').map_or(path, |(_, n)| n)
}

/// `root/rel`, or `root` itself for "" (not `root/`, whose trailing slash
/// makes a file in its place look like nothing at all).
fn at(root: &Path, rel: &str) -> PathBuf {
    if rel.is_empty() {
        root.to_path_buf()
    } else {
        root.join(rel)
    }
}

/// The staged name of the output `to` in the run `token`, beside it.
fn staged_name(token: &str, to: &str) -> String {
    match dir_of(to) {
        "" => format!("{STAGE_PREFIX}{token}-{to}"),
        d => format!("{d}/{STAGE_PREFIX}{token}-{}", name_of(to)),
    }
}

/// Whether `token` is one [`random_token`] makes: 13 of `[0-9a-z]`.
fn is_token(token: &str) -> bool {
    token.len() == 13
        && token
            .bytes()
            .all(|b| b.is_ascii_digit() || b.is_ascii_lowercase())
}

fn fail(path: PathBuf, why: impl Into<String>) -> FileError {
    FileError {
        path,
        source: io::Error::other(why.into()),
    }
}

/// Whether every directory of the recorded path `rel` (all its components
/// but the last) is, below `root`, a real directory: there, and not a
/// symbolic link.
fn dirs_are_real(root: &Path, rel: &str) -> bool {
    let mut p = root.to_path_buf();
    let dir = dir_of(rel);
    if dir.is_empty() {
        return true;
    }
    dir.split('/').all(|c| {
        p.push(c);
        std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_dir())
    })
}

/// A directory below the output directory, opened component by component
/// without following a symbolic link (on Unix), and the renames and
/// removals of names in it: none can lead out of it, whatever is swapped
/// into the path meanwhile.
struct DirAt {
    #[cfg(unix)]
    fd: std::os::fd::OwnedFd,
    #[cfg(not(unix))]
    path: PathBuf,
}

impl DirAt {
    /// The directory `rel` ("" for the root) of `root`.
    fn open(root: &Path, rel: &str) -> io::Result<DirAt> {
        #[cfg(unix)]
        {
            use rustix::fs::{Mode, OFlags};
            let flags = OFlags::RDONLY | OFlags::DIRECTORY | OFlags::CLOEXEC;
            let mut fd = rustix::fs::open(root, flags, Mode::empty())?;
            for c in rel.split('/').filter(|c| !c.is_empty()) {
                fd = rustix::fs::openat(&fd, c, flags | OFlags::NOFOLLOW, Mode::empty())?;
            }
            Ok(DirAt { fd })
        }
        #[cfg(not(unix))]
        {
            if !dirs_are_real(root, &format!("{rel}/x")) {
                return Err(io::Error::other("leads through a symbolic link"));
            }
            Ok(DirAt {
                path: at(root, rel),
            })
        }
    }

    fn rename(&self, from: &str, to: &str) -> io::Result<()> {
        #[cfg(unix)]
        {
            Ok(rustix::fs::renameat(&self.fd, from, &self.fd, to)?)
        }
        #[cfg(not(unix))]
        {
            std::fs::rename(self.path.join(from), self.path.join(to))
        }
    }

    fn remove_file(&self, name: &str) -> io::Result<()> {
        #[cfg(unix)]
        {
            Ok(rustix::fs::unlinkat(
                &self.fd,
                name,
                rustix::fs::AtFlags::empty(),
            )?)
        }
        #[cfg(not(unix))]
        {
            std::fs::remove_file(self.path.join(name))
        }
    }

    fn remove_dir(&self, name: &str) -> io::Result<()> {
        #[cfg(unix)]
        {
            Ok(rustix::fs::unlinkat(
                &self.fd,
                name,
                rustix::fs::AtFlags::REMOVEDIR,
            )?)
        }
        #[cfg(not(unix))]
        {
            std::fs::remove_dir(self.path.join(name))
        }
    }
}

/// Removes the file `rel` of `root` (through [`DirAt`]).
fn remove_below(root: &Path, rel: &str) -> Result<(), FileError> {
    DirAt::open(root, dir_of(rel))
        .and_then(|d| d.remove_file(name_of(rel)))
        .map_err(|source| FileError {
            path: root.join(rel),
            source,
        })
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
        if root.as_os_str().is_empty() {
            return Err(FileError {
                path: PathBuf::from("\"\""),
                source: io::Error::new(
                    io::ErrorKind::InvalidInput,
                    "an empty path is no directory (`.` is the current one)",
                ),
            });
        }
        let mut rel = Vec::with_capacity(outputs.len());
        for o in outputs {
            let p = manifest_path(o)
                .filter(|p| is_recordable(p))
                .ok_or_else(|| {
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
            check_dir_path(&at(root, d))?;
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
        // The outputs' directories below the root: real directories, or
        // to be made (by this run, which records them).
        let mut made: Vec<String> = Vec::new();
        for d in dirs.iter().filter(|d| !d.is_empty()) {
            let mut prefix = String::new();
            for c in d.split('/') {
                if !prefix.is_empty() {
                    prefix.push('/');
                }
                prefix.push_str(c);
                if made.contains(&prefix) {
                    continue;
                }
                let path = root.join(&prefix);
                match std::fs::symlink_metadata(&path) {
                    Ok(m) if m.is_dir() => {}
                    Ok(m) if m.file_type().is_symlink() => {
                        return Err(fail(
                            path,
                            "is a symbolic link: ema follows no link below its output \
                             directory; put a directory in its place, or choose another \
                             output directory",
                        ));
                    }
                    Ok(_) => return Err(fail(path, "exists and is not a directory")),
                    Err(e) if e.kind() == io::ErrorKind::NotFound => made.push(prefix.clone()),
                    Err(source) => return Err(FileError { path, source }),
                }
            }
        }
        // One pass over each directory of the outputs and of the earlier
        // set (a manifest lists many files in few directories).
        let scan: BTreeSet<&str> = dirs
            .iter()
            .map(String::as_str)
            .chain(old.files.iter().map(|f| dir_of(&f.path)))
            .collect();
        for d in scan {
            if dirs_are_real(root, &format!("{d}/x")) {
                remove_dead_temporary_files(&at(root, d));
            }
        }
        let outside: Vec<FileStamp> = old
            .files
            .iter()
            .filter(|f| !rel.contains(&f.path))
            .cloned()
            .collect();
        let touched: Vec<PathBuf> = rel
            .iter()
            .chain(outside.iter().map(|f| &f.path))
            .map(|p| root.join(p))
            .collect();
        check_not_inputs(&touched, inputs)?;
        let remove = check_against_manifest(root, &rel, &old.files, &outside)?;
        for d in &made {
            let path = root.join(d);
            match std::fs::create_dir(&path) {
                Err(e) if e.kind() != io::ErrorKind::AlreadyExists => {
                    return Err(FileError { path, source: e });
                }
                _ => {}
            }
        }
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
                made: made.clone(),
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
            remove,
            old,
            made,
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
        let from = staged_name(&self.token, &to);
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
    /// that this run did not write (and the directories ema made that are
    /// left empty), and records the new set in the manifest (see the
    /// module doc). Every output must have been staged. A signal during
    /// the commit waits for it to finish. On an error after the commit
    /// record is written, the record stays and the next run into the
    /// directory finishes the commit.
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
        if let Err(e) =
            check_against_manifest(&root, &self.outputs, &self.old.files, &self.remove).map(drop)
        {
            *self.staged_list() = staged;
            return Err(e);
        }
        let mut made = self.old.dirs.clone();
        for d in &self.made {
            if !made.contains(d) {
                made.push(d.clone());
            }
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
            made,
        };
        // From here to the end a signal waits (its handler needs the
        // registry), so it finds the whole set in place.
        let mut list = registry();
        let journal = self.journal.take();
        let outcome = match write_journal(&root, &record)
            .and_then(|()| check_commit(&root, &record, &self.old.files, false))
        {
            Ok(()) => finish(&root, &record, &self.old.files),
            Err(e) => {
                // Nothing renamed yet: undone now, as the next run would.
                for s in &staged {
                    let _ = std::fs::remove_file(root.join(&s.from));
                }
                let _ = std::fs::remove_file(root.join(JOURNAL_FILE));
                remove_empty_dirs(&root, &self.made);
                Err(e)
            }
        };
        self.made.clear();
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
    /// A run that ends without its commit: its staged files, the
    /// directories it made (if empty) and its staging record go; the
    /// previous set is as it was.
    fn drop(&mut self) {
        let staged = std::mem::take(&mut *self.staged_list());
        for s in staged {
            let _ = std::fs::remove_file(self.root.join(&s.from));
        }
        if self.journal.take().is_some() {
            remove_empty_dirs(&self.root, &self.made);
            let _ = std::fs::remove_file(self.root.join(JOURNAL_FILE));
        }
    }
}

/// Removes those of the directories `made` (relative to `root`) that are
/// empty, innermost first, each through [`DirAt`]; returns the others
/// that are still there (real directories).
fn remove_empty_dirs(root: &Path, made: &[String]) -> Vec<String> {
    let mut by_depth: Vec<&String> = made.iter().collect();
    by_depth.sort_by_key(|d| std::cmp::Reverse(d.matches('/').count()));
    let mut kept = Vec::new();
    for d in by_depth {
        let real = dirs_are_real(root, d)
            && std::fs::symlink_metadata(root.join(d)).is_ok_and(|m| m.is_dir());
        if !real {
            continue;
        }
        // Fails, and keeps it, unless it is empty.
        let removed = DirAt::open(root, dir_of(d)).and_then(|p| p.remove_dir(name_of(d)));
        if removed.is_err() {
            kept.push(d.clone());
        }
    }
    kept.sort();
    kept
}

/// What a control file (`what`: "lock file", "manifest", "journal") is
/// when it cannot be ema's: anything but a regular file of this user, or
/// (`bounded`) larger than [`MAX_CONTROL_BYTES`].
fn control_problem(m: &std::fs::Metadata, bounded: bool) -> Option<String> {
    let t = m.file_type();
    if t.is_symlink() {
        return Some("it is a symbolic link".into());
    }
    if t.is_dir() {
        return Some("it is a directory".into());
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return Some("it is a named pipe".into());
        }
        if t.is_char_device() || t.is_block_device() {
            return Some("it is a device".into());
        }
        if t.is_socket() {
            return Some("it is a socket".into());
        }
    }
    if !t.is_file() {
        return Some("it is not a regular file".into());
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let me = crate::fsio::euid();
        if m.uid() != me {
            return Some(format!(
                "it belongs to uid {}, not to you (uid {me})",
                m.uid()
            ));
        }
    }
    if bounded && m.len() > MAX_CONTROL_BYTES {
        return Some(format!("it is larger than {} MiB", MAX_CONTROL_BYTES >> 20));
    }
    None
}

/// The error of a control file that is not ema's.
fn not_ema_file(path: PathBuf, what: &str, why: &str) -> FileError {
    fail(
        path,
        format!(
            "is not ema's {what}: {why}; ema uses only its own: remove it, or choose another \
             output directory"
        ),
    )
}

/// Reads the control file `name` of `root` (`what` it is, for messages),
/// if there is one: only a regular file of this user of at most
/// [`MAX_CONTROL_BYTES`], opened without following a link and without
/// blocking (a named pipe or a device is never opened for reading).
fn read_control(root: &Path, name: &str, what: &str) -> Result<Option<Vec<u8>>, FileError> {
    let path = root.join(name);
    let io_err = |source| FileError {
        path: path.clone(),
        source,
    };
    match std::fs::symlink_metadata(&path) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(io_err(e)),
        Ok(m) => {
            if let Some(why) = control_problem(&m, true) {
                return Err(not_ema_file(path, what, &why));
            }
        }
    }
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    no_follow_nonblocking(&mut options);
    let file = match options.open(&path) {
        Ok(f) => f,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
        Err(e) if is_link_refused(&e) => {
            return Err(not_ema_file(path, what, "it is a symbolic link"));
        }
        Err(e) => return Err(io_err(e)),
    };
    // What was opened, which may not be what was looked at.
    let m = file.metadata().map_err(io_err)?;
    if let Some(why) = control_problem(&m, true) {
        return Err(not_ema_file(path, what, &why));
    }
    let mut bytes = Vec::new();
    (&file)
        .take(MAX_CONTROL_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io_err)?;
    if bytes.len() as u64 > MAX_CONTROL_BYTES {
        let why = format!("it is larger than {} MiB", MAX_CONTROL_BYTES >> 20);
        return Err(not_ema_file(path, what, &why));
    }
    Ok(Some(bytes))
}

/// Takes the directory's lock, or says that another run holds it. The
/// lock file is made new (never through a link), or opened without
/// following a link and without blocking; it must be a regular file of
/// this user.
fn take_lock(root: &Path) -> Result<std::fs::File, FileError> {
    let path = root.join(LOCK_FILE);
    // A failure to make or open it is the directory's (an unwritable one,
    // say); a file in its place that is not ema's is named.
    let io_err = |source| FileError {
        path: root.to_path_buf(),
        source,
    };
    let mut tries = 0;
    let file = loop {
        tries += 1;
        match std::fs::symlink_metadata(&path) {
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                let mut options = std::fs::OpenOptions::new();
                options.read(true).write(true).create_new(true);
                #[cfg(unix)]
                {
                    use std::os::unix::fs::OpenOptionsExt;
                    options.mode(0o644);
                }
                match options.open(&path) {
                    Ok(f) => break f,
                    // Made meanwhile, by another run: looked at again.
                    Err(e) if e.kind() == io::ErrorKind::AlreadyExists && tries < 10 => continue,
                    Err(e) => return Err(io_err(e)),
                }
            }
            Err(e) => return Err(io_err(e)),
            Ok(m) => {
                if let Some(why) = control_problem(&m, false) {
                    return Err(not_ema_file(path, "lock file", &why));
                }
                let mut options = std::fs::OpenOptions::new();
                // A lock needs no write access.
                options.read(true);
                no_follow_nonblocking(&mut options);
                match options.open(&path) {
                    Ok(f) => break f,
                    Err(e) if e.kind() == io::ErrorKind::NotFound && tries < 10 => continue,
                    Err(e) if is_link_refused(&e) => {
                        return Err(not_ema_file(path, "lock file", "it is a symbolic link"));
                    }
                    Err(e) => return Err(io_err(e)),
                }
            }
        }
    };
    let m = file.metadata().map_err(io_err)?;
    if let Some(why) = control_problem(&m, false) {
        return Err(not_ema_file(path, "lock file", &why));
    }
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(fail(
            root.to_path_buf(),
            "is in use by another ema run (it holds the directory's lock): wait for that \
             run to end, or choose another output directory",
        )),
        Err(std::fs::TryLockError::Error(e)) => Err(io_err(e)),
    }
}

/// The manifest of `root` (empty if there is none), read as a control
/// file ([`read_control`]) and checked: every path a plain one that names
/// no control file.
fn read_manifest(root: &Path) -> Result<Manifest, FileError> {
    let path = root.join(MANIFEST_FILE);
    let Some(text) = read_control(root, MANIFEST_FILE, "manifest")? else {
        return Ok(Manifest::default());
    };
    match serde_json::from_slice::<Manifest>(&text) {
        Ok(m)
            if m.ema_manifest == 1
                && m.files.iter().all(|f| is_recordable(&f.path))
                && m.dirs.iter().all(|d| is_recordable(d)) =>
        {
            Ok(m)
        }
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

/// Whether a recorded path may be an output: a plain one ([`is_plain`])
/// none of whose components is a control file's name
/// ([`is_control_name`]).
fn is_recordable(path: &str) -> bool {
    is_plain(path) && path.split('/').all(|c| !is_control_name(c))
}

/// Refuses the run if a file in an output's place, or one of the earlier
/// set that the run would remove, is not in the manifest as it is; gives
/// those of `remove` that are in place as recorded (each looked at once).
fn check_against_manifest(
    root: &Path,
    outputs: &[String],
    old: &[FileStamp],
    remove: &[FileStamp],
) -> Result<Vec<FileStamp>, FileError> {
    let known: HashMap<&str, &FileStamp> = old.iter().map(|f| (f.path.as_str(), f)).collect();
    let mut refused: Vec<(String, &str)> = Vec::new();
    for o in outputs {
        let Ok(m) = std::fs::symlink_metadata(root.join(o)) else {
            continue;
        };
        let known = known.get(o.as_str());
        if !known.is_some_and(|f| m.is_file() && FileStamp::of(o, &m) == **f) {
            refused.push((o.clone(), "this run would replace it"));
        }
    }
    let mut in_place = Vec::new();
    for f in remove {
        // Reached through a link, it is not the file ema wrote there (and
        // is never removed).
        if !dirs_are_real(root, &f.path) {
            continue;
        }
        match std::fs::symlink_metadata(root.join(&f.path)) {
            Ok(m) if m.is_file() && FileStamp::of(&f.path, &m) == *f => in_place.push(f.clone()),
            Ok(_) => refused.push((
                f.path.clone(),
                "this run would remove it, as a file of the earlier run",
            )),
            Err(_) => {}
        }
    }
    let Some((first, what)) = refused.first() else {
        return Ok(in_place);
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

/// Whether a journal's record is one ema writes: its token is a token,
/// every path a recordable one ([`is_recordable`]), each rename from the
/// staged name of its place in that token's run, and the new manifest the
/// places of the renames.
fn is_sound(record: &Record) -> bool {
    let dirs_ok = |dirs: &[String]| dirs.iter().all(|d| d.is_empty() || is_recordable(d));
    match record {
        Record::Staging { token, dirs, made } => {
            is_token(token) && dirs_ok(dirs) && made.iter().all(|d| is_recordable(d))
        }
        Record::Commit {
            token,
            dirs,
            renames,
            remove,
            manifest,
            made,
        } => {
            is_token(token)
                && dirs_ok(dirs)
                && made.iter().all(|d| is_recordable(d))
                && renames
                    .iter()
                    .all(|r| is_recordable(&r.to) && r.from == staged_name(token, &r.to))
                && remove.iter().all(|f| is_recordable(&f.path))
                && manifest
                    .iter()
                    .all(|f| renames.iter().any(|r| r.to == f.path))
        }
    }
}

/// Reads the journal a run left, if any ([`read_control`], [`is_sound`]).
fn read_journal(root: &Path) -> Result<Option<Record>, FileError> {
    let path = root.join(JOURNAL_FILE);
    let Some(text) = read_control(root, JOURNAL_FILE, "journal")? else {
        return Ok(None);
    };
    match serde_json::from_slice::<Journal>(&text) {
        Ok(j) if j.ema_journal == 1 && is_sound(&j.record) => Ok(Some(j.record)),
        _ => Err(fail(
            path,
            "is not a journal this ema can read: an earlier run may have been stopped in \
             its commit; check the directory's files, then remove it",
        )),
    }
}

/// Finishes what a dead run left: its commit (roll forward) or its staged
/// files (roll back). Called with the directory's lock held, so that run
/// is dead. A roll-forward that would replace a file that is not the
/// earlier run's is not begun: the run is refused, naming the file.
fn recover(root: &Path) -> Result<(), FileError> {
    match read_journal(root)? {
        None => Ok(()),
        Some(Record::Staging { token, dirs, made }) => {
            remove_staged(root, &token, &dirs);
            remove_empty_dirs(root, &made);
            let path = root.join(JOURNAL_FILE);
            std::fs::remove_file(&path).map_err(|source| FileError { path, source })?;
            sync_dir(root);
            Ok(())
        }
        Some(record) => {
            let old = read_manifest(root)?;
            check_commit(root, &record, &old.files, true)?;
            finish(root, &record, &old.files)
        }
    }
}

/// Checks a commit's renames before any is made: each into a place whose
/// directories below `root` are real ones, from a staged file that is a
/// regular file (a rename already made has none), over nothing or over
/// the earlier run's file as `old` records it. `killed`: the commit is a
/// dead run's, rolled forward (it is then left for the user to sort out),
/// or this run's (undone).
fn check_commit(
    root: &Path,
    record: &Record,
    old: &[FileStamp],
    killed: bool,
) -> Result<(), FileError> {
    let Record::Commit { renames, .. } = record else {
        return Ok(());
    };
    let known: HashMap<&str, &FileStamp> = old.iter().map(|f| (f.path.as_str(), f)).collect();
    let io_err = |path: PathBuf| move |source| FileError { path, source };
    let (who, abandoned) = if killed {
        (
            "the commit of a run that was killed",
            format!(
                "that commit is not finished: move the file away and run again (or remove {} \
                 to give up that run's files)",
                root.join(JOURNAL_FILE).display()
            ),
        )
    } else {
        (
            "this run",
            "the run is undone: move it away, or choose another output directory".to_string(),
        )
    };
    for r in renames {
        let (from, to) = (root.join(&r.from), root.join(&r.to));
        if !dirs_are_real(root, &r.to) {
            return Err(fail(
                to,
                format!(
                    "is not reached through real directories (a symbolic link, or a \
                     directory gone), and {who} would rename a file into it: {abandoned}"
                ),
            ));
        }
        match std::fs::symlink_metadata(&from) {
            Ok(m) if m.is_file() => {}
            // Renamed already.
            Err(e) if e.kind() == io::ErrorKind::NotFound => continue,
            Ok(_) => {
                return Err(fail(
                    from,
                    format!("is not a staged file of ema: {abandoned}"),
                ));
            }
            Err(e) => return Err(io_err(from)(e)),
        }
        match std::fs::symlink_metadata(&to) {
            Err(e) if e.kind() == io::ErrorKind::NotFound => {}
            Ok(m)
                if m.is_file()
                    && known
                        .get(r.to.as_str())
                        .is_some_and(|f| FileStamp::of(&r.to, &m) == **f) => {}
            Ok(_) => {
                return Err(fail(
                    to,
                    format!(
                        "is not a file of an earlier ema run into {} (it is not in the \
                         directory's manifest, or it has changed since ema wrote it), and \
                         {who} would replace it: {abandoned}",
                        root.display()
                    ),
                ));
            }
            Err(e) => return Err(io_err(to)(e)),
        }
    }
    Ok(())
}

/// The commit after its record (and [`check_commit`]): the renames (those
/// not done yet), the removals of the earlier run's files (those `old`
/// records as they are), the staged files' and the empty directories'
/// removal, the manifest, and the record's removal.
fn finish(root: &Path, record: &Record, old: &[FileStamp]) -> Result<(), FileError> {
    let Record::Commit {
        token,
        dirs,
        renames,
        remove,
        manifest,
        made,
    } = record
    else {
        return Ok(());
    };
    let mut synced = BTreeSet::new();
    for r in renames {
        let from = root.join(&r.from);
        if std::fs::symlink_metadata(&from).is_ok_and(|m| m.is_file()) {
            DirAt::open(root, dir_of(&r.to))
                .and_then(|d| d.rename(name_of(&r.from), name_of(&r.to)))
                .map_err(|source| FileError {
                    path: root.join(&r.to),
                    source,
                })?;
        }
        synced.insert(dir_of(&r.to).to_string());
    }
    let known: HashMap<&str, &FileStamp> = old.iter().map(|f| (f.path.as_str(), f)).collect();
    for f in remove {
        // Only the earlier run's file, as recorded and as it is: one
        // changed since is no longer the earlier run's, and stays.
        if known.get(f.path.as_str()).is_some_and(|k| *k == f) && f.matches(root) {
            remove_below(root, &f.path)?;
            synced.insert(dir_of(&f.path).to_string());
        }
    }
    remove_staged(root, token, dirs);
    let kept = remove_empty_dirs(root, made);
    for d in &synced {
        if dirs_are_real(root, &format!("{d}/x")) {
            sync_dir(&at(root, d));
        }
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
        dirs: kept,
    })
    .map_err(|e| fail(root.join(MANIFEST_FILE), e.to_string()))?;
    write_file_unregistered(root, &root.join(MANIFEST_FILE), &text).map_err(|source| {
        FileError {
            path: root.join(MANIFEST_FILE),
            source,
        }
    })?;
    let path = root.join(JOURNAL_FILE);
    std::fs::remove_file(&path).map_err(|source| FileError { path, source })?;
    sync_dir(root);
    Ok(())
}

/// Removes the staged files of the run `token` from its directories:
/// regular files of that name only, in real directories only.
fn remove_staged(root: &Path, token: &str, dirs: &[String]) {
    let prefix = format!("{STAGE_PREFIX}{token}-");
    for d in dirs {
        let Ok(handle) = DirAt::open(root, d) else {
            continue;
        };
        let Ok(entries) = std::fs::read_dir(at(root, d)) else {
            continue;
        };
        for e in entries.flatten() {
            let name = e.file_name();
            let Some(name) = name.to_str().filter(|n| n.starts_with(&prefix)) else {
                continue;
            };
            if e.file_type().is_ok_and(|t| t.is_file()) {
                let _ = handle.remove_file(name);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_empty_path_is_no_output_directory() {
        let e = OutDir::open(Path::new(""), &outputs(), &[]).unwrap_err();
        assert_eq!(
            e.to_string() + ": " + &e.source.to_string(),
            "\"\": an empty path is no directory (`.` is the current one)"
        );
    }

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
        let m = read_manifest(&root).unwrap().files;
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
        let before = read_manifest(root).unwrap().files;
        drop(run(root, "2"));
        assert_eq!(read(root, "a.csv"), "a 1");
        assert_eq!(read(root, "sub/b.json"), "b 1");
        assert_eq!(names(root), [LOCK_FILE, MANIFEST_FILE, "a.csv", "sub"]);
        assert_eq!(names(&root.join("sub")), ["b.json"]);
        assert_eq!(read_manifest(root).unwrap().files, before);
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
            made: Vec::new(),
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
        let m = read_manifest(root).unwrap().files;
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

    /// Runs `f` in a thread and fails the test if it takes more than 10 s
    /// (a blocked open), instead of hanging it.
    fn within_10_s<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(f());
        });
        rx.recv_timeout(std::time::Duration::from_secs(10))
            .expect("blocked: did not return within 10 s")
    }

    #[cfg(unix)]
    fn mkfifo(path: &Path) -> bool {
        std::process::Command::new("mkfifo")
            .arg(path)
            .status()
            .is_ok_and(|s| s.success())
    }

    /// Whether this process may make files of another user (root).
    #[cfg(unix)]
    fn as_root() -> bool {
        rustix::process::geteuid().is_root()
    }

    /// The message of `OutDir::open` into `root` for the default outputs.
    fn refusal(root: &Path) -> FileError {
        let root = root.to_path_buf();
        within_10_s(move || OutDir::open(&root, &outputs(), &[]).map(drop).unwrap_err())
    }

    /// A lock, manifest or journal that is a symbolic link, a named pipe,
    /// a directory, another user's file or (manifest and journal) larger
    /// than 16 MiB is not ema's: the run is refused, naming it, at once
    /// (nothing blocks, nothing is read through a link or created at its
    /// target).
    #[cfg(unix)]
    #[test]
    fn control_files_that_are_not_emas_are_refused() {
        for (name, what) in [
            (LOCK_FILE, "lock file"),
            (MANIFEST_FILE, "manifest"),
            (JOURNAL_FILE, "journal"),
        ] {
            let dir = tempfile::tempdir().unwrap();
            let root = dir.path().join("out");
            std::fs::create_dir(&root).unwrap();
            let path = root.join(name);
            let says = |e: &FileError, why: &str| {
                assert_eq!(e.path, path, "{name}: {e:#}");
                let m = e.source.to_string();
                assert!(
                    m.starts_with(&format!("is not ema's {what}: {why}")),
                    "{name}: {m}"
                );
            };
            // A link to a file outside, existing or not.
            let victim = dir.path().join("victim");
            std::os::unix::fs::symlink(&victim, &path).unwrap();
            says(&refusal(&root), "it is a symbolic link");
            assert!(!victim.exists(), "{name}: created through the link");
            std::fs::write(&victim, "{}").unwrap();
            says(&refusal(&root), "it is a symbolic link");
            std::fs::remove_file(&path).unwrap();
            std::os::unix::fs::symlink("/dev/zero", &path).unwrap();
            says(&refusal(&root), "it is a symbolic link");
            std::fs::remove_file(&path).unwrap();
            if mkfifo(&path) {
                says(&refusal(&root), "it is a named pipe");
                std::fs::remove_file(&path).unwrap();
            }
            std::fs::create_dir(&path).unwrap();
            says(&refusal(&root), "it is a directory");
            std::fs::remove_dir(&path).unwrap();
            if name != LOCK_FILE {
                let big = std::fs::File::create(&path).unwrap();
                big.set_len(MAX_CONTROL_BYTES + 1).unwrap();
                says(&refusal(&root), "it is larger than 16 MiB");
                std::fs::remove_file(&path).unwrap();
            }
            if as_root() {
                std::fs::write(&path, "").unwrap();
                std::os::unix::fs::chown(&path, Some(1234), Some(1234)).unwrap();
                says(
                    &refusal(&root),
                    "it belongs to uid 1234, not to you (uid 0)",
                );
                std::fs::remove_file(&path).unwrap();
            }
            assert_eq!(std::fs::read(&victim).unwrap(), b"{}");
            // And the directory is usable again.
            run(&root, "1").commit().unwrap();
        }
    }

    /// The journal of a run killed in its commit, with `renames` (from,
    /// to) and the manifest's entries for them, as JSON.
    fn journal_text(token: &str, dirs: &[&str], renames: &[(&str, &str)]) -> String {
        serde_json::to_string(&serde_json::json!({
            "ema_journal": 1,
            "state": "commit",
            "token": token,
            "dirs": dirs,
            "renames": renames
                .iter()
                .map(|(f, t)| serde_json::json!({"from": f, "to": t}))
                .collect::<Vec<_>>(),
            "remove": [],
            "manifest": [],
        }))
        .unwrap()
    }

    /// A journal that is not ema's (forged, with this user's rights: the
    /// ownership check is above) renames nothing outside the directory,
    /// nothing that is not a staged file of its own token, nothing into a
    /// control file's place, and nothing through a symbolic link.
    #[cfg(unix)]
    #[test]
    fn a_forged_journal_renames_nothing_outside_or_unstaged() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("out");
        run(&root, "1").commit().unwrap();
        let victim = dir.path().join("victim");
        std::fs::create_dir(&victim).unwrap();
        std::fs::write(victim.join("p3.txt"), "the victim's").unwrap();
        std::fs::write(root.join("payload"), "the attacker's").unwrap();
        std::os::unix::fs::symlink("../victim", root.join("link")).unwrap();
        let token = "0123456789abc";
        let staged_in_victim = format!("{STAGE_PREFIX}{token}-p3.txt");
        std::fs::write(victim.join(&staged_in_victim), "the attacker's").unwrap();
        let staged_lock = format!("{STAGE_PREFIX}{token}-{LOCK_FILE}");
        std::fs::write(root.join(&staged_lock), "x").unwrap();
        let through_link = format!("link/{staged_in_victim}");
        for (text, unreadable) in [
            // Not a staged file.
            (
                journal_text(token, &[""], &[("payload", "link/p3.txt")]),
                true,
            ),
            (journal_text(token, &[""], &[("payload", "a.csv")]), true),
            // Out of the directory.
            (
                journal_text(token, &[""], &[("../x", "../victim/p3.txt")]),
                true,
            ),
            // Into a control file's place.
            (
                journal_text(token, &[""], &[(&staged_lock, LOCK_FILE)]),
                true,
            ),
            // Not a token of ema.
            (journal_text("../../x", &[""], &[]), true),
            // Staged, but through a link.
            (
                journal_text(token, &["", "link"], &[(&through_link, "link/p3.txt")]),
                false,
            ),
        ] {
            std::fs::write(root.join(JOURNAL_FILE), &text).unwrap();
            let e = OutDir::open(&root, &outputs(), &[]).unwrap_err();
            let m = e.source.to_string();
            if unreadable {
                assert_eq!(e.path, root.join(JOURNAL_FILE), "{text}: {m}");
                assert!(m.starts_with("is not a journal this ema can read"), "{m}");
            } else {
                assert_eq!(e.path, root.join("link/p3.txt"), "{text}: {m}");
                assert!(m.contains("not reached through real directories"), "{m}");
            }
            assert_eq!(
                std::fs::read_to_string(victim.join("p3.txt")).unwrap(),
                "the victim's"
            );
            assert!(victim.join(&staged_in_victim).exists());
            assert_eq!(read(&root, "payload"), "the attacker's");
            assert_eq!(read(&root, "a.csv"), "a 1");
        }
    }

    /// A run killed in its commit, and a file the user put in the place of
    /// one of its outputs meanwhile: the next run does not replace it (nor
    /// finish that commit), says so, and finishes it once the file is moved
    /// away.
    #[test]
    fn a_killed_commit_never_replaces_a_file_put_in_place_since() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        run(root, "1").commit().unwrap();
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
            remove: Vec::new(),
            manifest: staged.iter().map(|s| s.stamp.clone()).collect(),
            made: Vec::new(),
        };
        write_journal(root, &record).unwrap();
        drop(staged);
        kill(dead);
        std::fs::write(root.join("sub/b.json"), "the user's, put there since").unwrap();
        let e = OutDir::open(root, &outputs(), &[]).unwrap_err();
        assert_eq!(e.path, root.join("sub/b.json"));
        let m = e.source.to_string();
        assert!(
            m.contains("the commit of a run that was killed would replace it")
                && m.contains("move the file away and run again"),
            "{m}"
        );
        assert_eq!(read(root, "sub/b.json"), "the user's, put there since");
        assert_eq!(read(root, "a.csv"), "a 1", "nothing of that commit done");
        assert!(root.join(JOURNAL_FILE).exists());
        std::fs::rename(root.join("sub/b.json"), root.join("mine.json")).unwrap();
        drop(OutDir::open(root, &outputs(), &[]).unwrap());
        assert_eq!(
            (read(root, "a.csv"), read(root, "sub/b.json")),
            ("a 2".into(), "b 2".into())
        );
        assert_eq!(read(root, "mine.json"), "the user's, put there since");
    }

    /// The manifest is this user's (above); what it lists is checked too:
    /// a file reached through a symbolic link is never removed (it is not
    /// the file ema wrote there), and a manifest listing a control file is
    /// not read.
    #[cfg(unix)]
    #[test]
    fn a_forged_manifest_removes_nothing_ema_did_not_write() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("out");
        run(&root, "1").commit().unwrap();
        let victim = dir.path().join("victim");
        std::fs::create_dir(&victim).unwrap();
        std::fs::write(victim.join("v.txt"), "the victim's").unwrap();
        std::os::unix::fs::symlink("../victim", root.join("link")).unwrap();
        let m = std::fs::metadata(victim.join("v.txt")).unwrap();
        let mut manifest = read_manifest(&root).unwrap();
        manifest.files.push(FileStamp::of("link/v.txt", &m));
        let forged = serde_json::to_vec(&manifest).unwrap();
        std::fs::write(root.join(MANIFEST_FILE), &forged).unwrap();
        run(&root, "2").commit().unwrap();
        assert_eq!(
            std::fs::read_to_string(victim.join("v.txt")).unwrap(),
            "the victim's"
        );
        let listed = read_manifest(&root).unwrap();
        assert!(listed.files.iter().all(|f| f.path != "link/v.txt"));
        for name in [
            LOCK_FILE,
            JOURNAL_FILE,
            ".ema-stage-0123456789abc-a.csv",
            ".ema-x.tmp",
        ] {
            let mut forged = manifest.clone();
            let lock = std::fs::metadata(root.join(LOCK_FILE)).unwrap();
            forged.files.push(FileStamp::of(name, &lock));
            std::fs::write(
                root.join(MANIFEST_FILE),
                serde_json::to_vec(&forged).unwrap(),
            )
            .unwrap();
            let e = OutDir::open(&root, &outputs(), &[]).unwrap_err();
            assert_eq!(e.path, root.join(MANIFEST_FILE), "{name}: {e:#}");
            assert!(root.join(LOCK_FILE).exists());
        }
        // An output below a link is refused too: nothing is written or
        // replaced through it.
        std::fs::remove_file(root.join(MANIFEST_FILE)).unwrap();
        let through = [PathBuf::from("link/out.csv")];
        let e = OutDir::open(&root, &through, &[]).unwrap_err();
        assert_eq!(e.path, root.join("link"));
        assert!(
            e.source.to_string().starts_with("is a symbolic link"),
            "{e:#}"
        );
        assert_eq!(std::fs::read_dir(&victim).unwrap().count(), 1);
    }

    /// The directories ema made for a run go when a later run leaves them
    /// empty; one the user made, or one holding a file of the user's, stays.
    #[test]
    fn directories_ema_made_go_when_left_empty() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        std::fs::create_dir(root.join("mine")).unwrap();
        let first = ["a.csv", "sub/deep/b.json", "mine/c.csv", "keep/d.csv"].map(PathBuf::from);
        let out = OutDir::open(root, &first, &[]).unwrap();
        for f in &first {
            out.stage(f, |w| w.write_all(b"x")).unwrap();
        }
        out.commit().unwrap();
        let m = read_manifest(root).unwrap();
        assert_eq!(m.dirs, ["keep", "sub", "sub/deep"]);
        std::fs::write(root.join("keep/notes.txt"), "the user's").unwrap();
        let out = OutDir::open(root, &first[..1], &[]).unwrap();
        out.stage(&first[0], |w| w.write_all(b"y")).unwrap();
        out.commit().unwrap();
        assert_eq!(
            names(root),
            [LOCK_FILE, MANIFEST_FILE, "a.csv", "keep", "mine"]
        );
        assert!(names(&root.join("mine")).is_empty());
        assert_eq!(read_manifest(root).unwrap().dirs, ["keep"]);
        // A run that fails removes the directories it made.
        let out = OutDir::open(root, &[PathBuf::from("new/e.csv")], &[]).unwrap();
        assert!(root.join("new").is_dir());
        drop(out);
        assert!(!root.join("new").exists());
    }

    /// The temporary files of dead writers are looked for once in each
    /// directory, however many files the manifest lists there.
    #[test]
    fn each_directory_is_scanned_once() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        run(root, "1").commit().unwrap();
        let mut manifest = read_manifest(root).unwrap();
        for k in 0..5000 {
            manifest.files.push(FileStamp {
                path: format!("gone{k}.csv"),
                size: 1,
                mtime_s: 0,
                mtime_ns: 0,
            });
        }
        std::fs::write(
            root.join(MANIFEST_FILE),
            serde_json::to_vec(&manifest).unwrap(),
        )
        .unwrap();
        let before = crate::fsio::DIRECTORY_SCANS.with(|n| n.get());
        let start = std::time::Instant::now();
        let out = OutDir::open(root, &outputs(), &[]).unwrap();
        let scans = crate::fsio::DIRECTORY_SCANS.with(|n| n.get()) - before;
        // The root and sub (for the outputs and the manifest), and the
        // writability checks of both.
        assert!(scans <= 4, "{scans} scans");
        assert!(start.elapsed().as_secs_f64() < 5.0);
        drop(out);
    }
}
