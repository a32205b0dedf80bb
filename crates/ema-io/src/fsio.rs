//! Atomic file output: write to a temporary file beside the target, then
//! rename, so an interrupted run never leaves a truncated file that looks
//! whole.
//!
//! A temporary file is `.ema-<random>.tmp`, made new, and held under an
//! exclusive lock by its writer until it is renamed or removed; a signal
//! that stops the program removes it ([`remove_temporary_files`]), and one
//! left by a writer killed outright is removed by the next write into its
//! directory ([`remove_dead_temporary_files`]: the lock is free). Messages
//! name the output, never a temporary file. A replaced file keeps its
//! permission bits (and owner and group, where the process may set them).
//! Symbolic links are followed as the kernel's `fs.protected_symlinks`
//! allows ([`may_follow_link`], every link on the way: [`resolve_links`]),
//! for outputs and inputs ([`open_input`]) alike, and a loop is an error.
//! An output is told from an input by its metadata, never by opening it
//! ([`check_not_inputs`]). The CSV readers bound the length of a line
//! ([`LineIndexed`], [`MAX_LINE_BYTES`]), and a text input read whole is
//! bounded too ([`read_text_input`]), so no input grows memory without
//! bound.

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

/// The most symbolic links followed in a row before a path is taken for a
/// loop (as the kernel, which gives up after 40).
const MAX_LINK_HOPS: usize = 40;

/// "Too many levels of symbolic links", as the system says it.
fn link_loop() -> io::Error {
    #[cfg(unix)]
    {
        io::Error::from(rustix::io::Errno::LOOP)
    }
    #[cfg(not(unix))]
    {
        io::Error::other("too many levels of symbolic links")
    }
}

fn plan(path: &Path) -> io::Result<Plan> {
    // Follow symbolic links to the file they name (a dangling link names a
    // file to create, relative to the link's directory), each as the
    // kernel's `fs.protected_symlinks` would allow it, and no more of them
    // than the kernel follows.
    let target = resolve_links(path)?;
    match std::fs::symlink_metadata(&target) {
        // Resolved, yet a link: one swapped in meanwhile. Not followed.
        Ok(m) if m.file_type().is_symlink() => Err(link_loop()),
        Ok(m) if m.is_dir() => Err(io::Error::new(
            io::ErrorKind::IsADirectory,
            "is a directory, not a file",
        )),
        Ok(m) if !m.is_file() => Ok(Plan::InPlace(target)),
        Ok(_) => Ok(atomic(target)),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(atomic(target)),
        Err(e) => Err(e),
    }
}

fn atomic(target: PathBuf) -> Plan {
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Plan::Atomic { target, dir }
}

/// `path` with its symbolic links followed as the kernel follows them,
/// each only if [`may_follow_link`] allows it to this process: every link,
/// in any component and in the targets of links, is checked in the
/// directory it is in. A dangling link gives the path it names; where a
/// component cannot be looked at (it does not exist, or is not a
/// directory), the rest is kept as written. A refused link is an error
/// naming it (as "is a symbolic link" when it is `path` itself), and a loop
/// of links the system's "Too many levels of symbolic links".
pub fn resolve_links(path: &Path) -> io::Result<PathBuf> {
    use std::collections::VecDeque;
    use std::ffi::OsString;
    use std::path::Component;
    enum Part {
        Root,
        Parent,
        Name(OsString),
    }
    fn parts(p: &Path) -> Vec<Part> {
        p.components()
            .filter_map(|c| match c {
                Component::RootDir => Some(Part::Root),
                Component::ParentDir => Some(Part::Parent),
                Component::Normal(n) => Some(Part::Name(n.to_os_string())),
                Component::CurDir | Component::Prefix(_) => None,
            })
            .collect()
    }
    let mut pending: VecDeque<Part> = parts(path).into();
    let mut resolved = PathBuf::new();
    let mut hops = 0;
    while let Some(part) = pending.pop_front() {
        let name = match part {
            Part::Root => {
                resolved = PathBuf::from("/");
                continue;
            }
            Part::Parent => {
                // `resolved` holds no link: its parent is the real one.
                if resolved.as_os_str().is_empty() || resolved.ends_with("..") {
                    resolved.push("..");
                } else if resolved.parent().is_some() {
                    resolved.pop();
                }
                continue;
            }
            Part::Name(name) => name,
        };
        let candidate = resolved.join(&name);
        let link = match std::fs::symlink_metadata(&candidate) {
            Ok(m) if m.file_type().is_symlink() => m,
            Ok(_) => {
                resolved = candidate;
                continue;
            }
            Err(_) => {
                // Nothing further to follow: the rest as written.
                resolved = candidate;
                for part in pending {
                    match part {
                        Part::Root => resolved = PathBuf::from("/"),
                        Part::Parent => resolved.push(".."),
                        Part::Name(n) => resolved.push(n),
                    }
                }
                return Ok(resolved);
            }
        };
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            let dir = if resolved.as_os_str().is_empty() {
                Path::new(".")
            } else {
                resolved.as_path()
            };
            let d = std::fs::metadata(dir)?;
            if !may_follow_link(d.mode(), d.uid(), link.uid(), euid()) {
                return Err(refused_link(path, &candidate));
            }
        }
        #[cfg(not(unix))]
        let _ = link;
        if hops == MAX_LINK_HOPS {
            return Err(link_loop());
        }
        hops += 1;
        let target = std::fs::read_link(&candidate)?;
        for part in parts(&target).into_iter().rev() {
            pending.push_front(part);
        }
    }
    if resolved.as_os_str().is_empty() {
        resolved.push(".");
    }
    Ok(resolved)
}

/// The error of a link that [`may_follow_link`] refuses, for the path
/// `named` that leads to it.
fn refused_link(named: &Path, link: &Path) -> io::Error {
    let plain = |p: &Path| -> Vec<std::path::PathBuf> {
        p.components()
            .filter(|c| !matches!(c, std::path::Component::CurDir))
            .map(|c| PathBuf::from(c.as_os_str()))
            .collect()
    };
    let which = if plain(named) == plain(link) {
        "is a symbolic link".to_string()
    } else {
        format!("leads through the symbolic link {}", link.display())
    };
    io::Error::new(
        io::ErrorKind::PermissionDenied,
        format!(
            "{which} in a sticky, world-writable directory, owned by neither you nor the \
             directory's owner: not followed (the rule of the kernel's fs.protected_symlinks)"
        ),
    )
}

/// Whether a process of the user `follower_uid` may follow a symbolic link
/// owned by `link_uid` in a directory of mode `dir_mode` owned by
/// `dir_uid`: the rule of the Linux kernel's `fs.protected_symlinks`, which
/// this toolkit applies whether or not the kernel does. In a sticky,
/// world-writable directory (`/tmp`) anyone may plant a link, so one is
/// followed only if it is the follower's own or the directory owner's;
/// elsewhere, always.
pub fn may_follow_link(dir_mode: u32, dir_uid: u32, link_uid: u32, follower_uid: u32) -> bool {
    const STICKY: u32 = 0o1000;
    const WORLD_WRITABLE: u32 = 0o002;
    let open_to_all = dir_mode & STICKY != 0 && dir_mode & WORLD_WRITABLE != 0;
    !open_to_all || link_uid == follower_uid || link_uid == dir_uid
}

/// The effective user of this process.
#[cfg(unix)]
pub(crate) fn euid() -> u32 {
    rustix::process::geteuid().as_raw()
}

/// Fails if following the symbolic links of `path` (in any component, and
/// in the links' targets) would follow one that [`may_follow_link`]
/// refuses to this process: the link is named, and nothing is followed
/// ([`resolve_links`]).
pub fn check_protected_symlinks(path: &Path) -> io::Result<()> {
    resolve_links(path).map(drop)
}

/// Writes `path` atomically: `write` fills a buffered temporary file in the
/// same directory, which is flushed, synced and renamed over `path` only if
/// `write` succeeds. On error the temporary file is removed and `path` is
/// untouched. A symbolic link is followed (the link stays, its target is
/// replaced), but not one that [`may_follow_link`] refuses, and not a loop.
/// A path that exists and is not a regular file (`/dev/null`, a pipe) is
/// written in place: there is no file to replace.
///
/// A file that is replaced keeps its permission bits, and its owner and
/// group where the process may set them; a new file is readable by all
/// (0644 under the usual umask). Before the write, the temporary files that
/// a dead writer left in the directory are removed
/// ([`remove_dead_temporary_files`]).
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
            let mut options = std::fs::OpenOptions::new();
            options.write(true);
            no_follow(&mut options);
            let file = options.open(&target).map_err(err)?;
            let mut w = BufWriter::new(file);
            write(&mut w).map_err(err)?;
            w.flush().map_err(err)?;
            return Ok(());
        }
        Plan::Atomic { target, dir } => (target, dir),
    };
    if !dir.is_dir() {
        return Err(err(io::Error::new(
            io::ErrorKind::NotFound,
            format!("its directory {} does not exist", dir.display()),
        )));
    }
    remove_dead_temporary_files(&dir);
    let existing = std::fs::symlink_metadata(&target)
        .ok()
        .filter(std::fs::Metadata::is_file);
    let tmp = TempFile::create_in(&dir, existing.as_ref()).map_err(err)?;
    let mut w = BufWriter::new(tmp.file());
    write(&mut w).map_err(err)?;
    w.flush().map_err(err)?;
    drop(w);
    tmp.file().sync_all().map_err(err)?;
    tmp.persist(&target).map_err(err)?;
    Ok(())
}

/// Opens without following a symbolic link in the last component (on
/// Unix), so a link swapped in after a path was checked is not written
/// through.
fn no_follow(options: &mut std::fs::OpenOptions) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(rustix::fs::OFlags::NOFOLLOW.bits() as i32);
    }
    #[cfg(not(unix))]
    let _ = options;
}

/// [`no_follow`], and without blocking on the open: a named pipe in the
/// file's place (which a plain open would wait on for a writer) opens at
/// once, and is then told by its metadata.
pub(crate) fn no_follow_nonblocking(options: &mut std::fs::OpenOptions) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        let flags = rustix::fs::OFlags::NOFOLLOW | rustix::fs::OFlags::NONBLOCK;
        options.custom_flags(flags.bits() as i32);
    }
    #[cfg(not(unix))]
    let _ = options;
}

/// Whether `e` is the error of an open that refused to follow a symbolic
/// link ([`no_follow`]).
pub(crate) fn is_link_refused(e: &io::Error) -> bool {
    #[cfg(unix)]
    {
        e.raw_os_error() == Some(rustix::io::Errno::LOOP.raw_os_error())
    }
    #[cfg(not(unix))]
    {
        let _ = e;
        false
    }
}

/// How the toolkit's temporary files are named: `.ema-` and `.tmp` around
/// a random part. Nothing else of the toolkit has both.
pub const TEMP_PREFIX: &str = ".ema-";
/// See [`TEMP_PREFIX`].
pub const TEMP_SUFFIX: &str = ".tmp";

/// Whether `name` is that of a temporary file of the toolkit.
pub fn is_temporary_name(name: &std::ffi::OsStr) -> bool {
    name.to_str().is_some_and(|n| {
        n.len() > TEMP_PREFIX.len() + TEMP_SUFFIX.len()
            && n.starts_with(TEMP_PREFIX)
            && n.ends_with(TEMP_SUFFIX)
    })
}

/// A random name part: 13 characters of `[0-9a-z]`.
pub(crate) fn random_token() -> String {
    use std::hash::{BuildHasher, RandomState};
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let mut n = RandomState::new().hash_one((
        COUNTER.fetch_add(1, Ordering::Relaxed),
        std::process::id(),
        now,
    ));
    let mut s = String::with_capacity(13);
    for _ in 0..13 {
        s.push(char::from(
            b"0123456789abcdefghijklmnopqrstuvwxyz"[(n % 36) as usize],
        ));
        n /= 36;
    }
    s
}

/// Creates the new file `path` for writing (it must not exist). With
/// `replacing`, the metadata of the file it is to replace, it gets that
/// file's permission bits, owner and group (the owner and group where the
/// process may set them: as root, or the group of a member); without, it
/// is 0644 under the umask, as `File::create` makes it.
pub(crate) fn create_new_file(
    path: &Path,
    replacing: Option<&std::fs::Metadata>,
) -> io::Result<std::fs::File> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true).write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        // Private until it has the replaced file's mode.
        options.mode(if replacing.is_some() { 0o600 } else { 0o644 });
    }
    let file = options.open(path)?;
    #[cfg(unix)]
    if let Some(old) = replacing {
        use std::os::unix::fs::{MetadataExt, PermissionsExt};
        let new = file.metadata()?;
        if (new.uid(), new.gid()) != (old.uid(), old.gid())
            && std::os::unix::fs::fchown(&file, Some(old.uid()), Some(old.gid())).is_err()
            && new.gid() != old.gid()
        {
            // Not root: the group alone, if this user is one of it.
            let _ = std::os::unix::fs::fchown(&file, None, Some(old.gid()));
        }
        file.set_permissions(std::fs::Permissions::from_mode(old.mode() & 0o777))?;
    }
    #[cfg(not(unix))]
    let _ = replacing;
    Ok(file)
}

/// A temporary file of the toolkit ([`TEMP_PREFIX`]...[`TEMP_SUFFIX`]):
/// created new, held under an exclusive lock for as long as it lives (so a
/// cleaner that can take the lock knows its writer is dead), known to
/// [`remove_temporary_files`], and removed when dropped unless it was
/// renamed into place.
pub(crate) struct TempFile {
    path: PathBuf,
    file: std::fs::File,
    persisted: bool,
    /// Held for its effect: the registration ends with the file.
    _registered: Option<Registered>,
}

impl TempFile {
    /// A new temporary file in `dir` (see [`create_new_file`] for
    /// `replacing`), registered.
    pub(crate) fn create_in(dir: &Path, replacing: Option<&std::fs::Metadata>) -> io::Result<Self> {
        Self::create(dir, replacing, true)
    }

    /// [`TempFile::create_in`], not registered: for a caller that holds
    /// the registry already ([`registry`]), so no signal can come between.
    pub(crate) fn create_unregistered(dir: &Path) -> io::Result<Self> {
        Self::create(dir, None, false)
    }

    fn create(
        dir: &Path,
        replacing: Option<&std::fs::Metadata>,
        register: bool,
    ) -> io::Result<Self> {
        for _ in 0..100 {
            let path = dir.join(format!("{TEMP_PREFIX}{}{TEMP_SUFFIX}", random_token()));
            // Created with the registry locked, so a signal's
            // `remove_temporary_files` either finds it or comes before it
            // exists (the creating thread then waits on the lock until the
            // exit).
            let mut list = register.then(registry);
            let file = match create_new_file(&path, replacing) {
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
                other => other?,
            };
            // A cleaner may have locked the file between its creation and
            // this lock (and then removed it): it is ours only if this
            // lock is taken and the file is still there under its name.
            let ours = file.try_lock().is_ok() && same_file_at(&file, &path);
            if !ours {
                continue;
            }
            let registered = list
                .as_mut()
                .map(|list| Registered::push(path.clone(), list));
            drop(list);
            return Ok(TempFile {
                path,
                file,
                persisted: false,
                _registered: registered,
            });
        }
        Err(io::Error::other("no temporary file could be created"))
    }

    /// The open file.
    pub(crate) fn file(&self) -> &std::fs::File {
        &self.file
    }

    /// Renames it to `target` (still locked, so no cleaner takes it on the
    /// way).
    pub(crate) fn persist(mut self, target: &Path) -> io::Result<()> {
        std::fs::rename(&self.path, target)?;
        self.persisted = true;
        Ok(())
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.persisted {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// Writes `bytes` to `target` atomically, synced, through a temporary file
/// in `dir` (its directory) that is not registered: for a caller holding
/// the registry ([`registry`]). The directory is synced after the rename.
pub(crate) fn write_file_unregistered(dir: &Path, target: &Path, bytes: &[u8]) -> io::Result<()> {
    let tmp = TempFile::create_unregistered(dir)?;
    tmp.file().write_all(bytes)?;
    tmp.file().sync_all()?;
    tmp.persist(target)?;
    sync_dir(dir);
    Ok(())
}

/// Syncs the directory `dir` (its entries: a rename or a removal in it
/// survives a power cut), where the system allows it.
pub(crate) fn sync_dir(dir: &Path) {
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Whether the open `file` is the file named `path` (and still has a name).
fn same_file_at(file: &std::fs::File, path: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (file.metadata(), std::fs::symlink_metadata(path)) {
            (Ok(a), Ok(b)) => a.nlink() > 0 && a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = file;
        path.exists()
    }
}

/// Removes from `dir` the temporary files of the toolkit
/// ([`is_temporary_name`]) whose writer is dead: regular files of this
/// user whose lock it can take (a live writer holds its file's lock until
/// it renames or removes it). Anything else, and any file it cannot look
/// at, is left alone; nothing here fails. A run killed outright (`SIGKILL`,
/// a power cut) leaves such files; the next write into the directory
/// removes them.
pub fn remove_dead_temporary_files(dir: &Path) {
    #[cfg(test)]
    DIRECTORY_SCANS.with(|n| n.set(n.get() + 1));
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        if !is_temporary_name(&entry.file_name()) {
            continue;
        }
        let path = entry.path();
        let Ok(m) = std::fs::symlink_metadata(&path) else {
            continue;
        };
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            if m.uid() != euid() {
                continue;
            }
        }
        if !m.is_file() {
            continue;
        }
        let mut options = std::fs::OpenOptions::new();
        options.read(true);
        no_follow(&mut options);
        let Ok(file) = options.open(&path) else {
            continue;
        };
        // Removed with the lock held, so a writer that took the lock
        // before finds its file gone (and makes another).
        if file.try_lock().is_ok() && same_file_at(&file, &path) {
            let _ = std::fs::remove_file(&path);
        }
    }
}

#[cfg(test)]
thread_local! {
    /// The directories [`remove_dead_temporary_files`] has scanned in this
    /// thread: a test's count of its passes.
    pub(crate) static DIRECTORY_SCANS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// The temporary files of the writes in progress, in every thread.
static IN_PROGRESS: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// A file's entry in [`IN_PROGRESS`], for as long as it lives.
#[derive(Debug)]
pub(crate) struct Registered(PathBuf);

impl Registered {
    /// Registers `path` in the registry already held by `list`.
    pub(crate) fn push(path: PathBuf, list: &mut Vec<PathBuf>) -> Self {
        list.push(path.clone());
        Registered(path)
    }

    /// Deregisters, with the registry already held by `list`.
    pub(crate) fn release(self, list: &mut Vec<PathBuf>) {
        if let Some(i) = list.iter().position(|p| *p == self.0) {
            list.swap_remove(i);
        }
        std::mem::forget(self);
    }
}

/// The registry of files in progress, locked: while it is held, a signal's
/// [`remove_temporary_files`] waits (and so does the exit it leads to).
pub(crate) fn registry() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    IN_PROGRESS.lock().unwrap_or_else(|e| e.into_inner())
}

impl Drop for Registered {
    fn drop(&mut self) {
        let mut list = registry();
        if let Some(i) = list.iter().position(|p| *p == self.0) {
            list.swap_remove(i);
        }
    }
}

/// Removes the temporary files of the atomic writes in progress: for a
/// program stopped by a signal (Ctrl-C, `kill`), which runs no destructor,
/// so an interrupted write leaves no `.ema-*.tmp` behind. A write that has
/// just renamed its file has nothing left to remove; the result it renamed
/// is whole. An output directory's commit ([`crate::outdir`]) holds the
/// registry from its commit record to its new manifest, so a signal then
/// waits for the whole set to be in place. Afterwards no write of this process may finish: call
/// it only on the way out.
pub fn remove_temporary_files() {
    let list = registry();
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
    check_protected_symlinks(dir).map_err(err)?;
    std::fs::create_dir_all(dir).map_err(err)?;
    TempFile::create_in(dir, None).map(drop).map_err(err)
}

/// Opens the input file `path` for reading. Its symbolic links are
/// followed as [`resolve_links`] allows (not a stranger's link in a sticky,
/// world-writable directory). A directory is refused at once ("is a
/// directory, expected `what`"): on some systems it opens, and fails only
/// at the first read with a less helpful message.
pub fn open_input(path: &Path, what: &str) -> io::Result<std::fs::File> {
    check_protected_symlinks(path)?;
    if path.is_dir() {
        return Err(io::Error::other(format!("is a directory, expected {what}")));
    }
    std::fs::File::open(path)
}

/// [`open_input`] for an input that must be a regular file (a
/// configuration, a profile): a pipe or a device is refused before it is
/// opened, which would wait for a writer that may never come.
pub fn open_regular_input(path: &Path, what: &str) -> io::Result<std::fs::File> {
    check_protected_symlinks(path)?;
    let meta = std::fs::metadata(path)?;
    if meta.is_dir() {
        return Err(io::Error::other(format!("is a directory, expected {what}")));
    }
    if !meta.is_file() {
        return Err(io::Error::other(format!(
            "is not a regular file (a pipe, a socket or a device), expected {what}"
        )));
    }
    std::fs::File::open(path)
}

/// The most bytes of a text input read whole (a configuration file).
pub const MAX_TEXT_INPUT_BYTES: u64 = 16 << 20;

/// Reads the text input `path` whole ([`open_regular_input`]; `what` says what it
/// should be): at most [`MAX_TEXT_INPUT_BYTES`], so that `/dev/zero` or a
/// runaway file is refused rather than read into memory.
pub fn read_text_input(path: &Path, what: &str) -> io::Result<String> {
    use std::io::Read;
    let file = open_regular_input(path, what)?;
    let mut bytes = Vec::new();
    file.take(MAX_TEXT_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_TEXT_INPUT_BYTES {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!(
                "is larger than {} MiB: not {what}",
                MAX_TEXT_INPUT_BYTES >> 20
            ),
        ));
    }
    String::from_utf8(bytes).map_err(|_| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("is not UTF-8 text: {what} is"),
        )
    })
}

/// The longest line (or record: a quoted field may run over line ends) a
/// CSV reader of the toolkit reads, bytes: beyond it the input is refused
/// ([`LineTooLong`]), so a file with no line end (`/dev/zero`) cannot grow
/// the reader's memory without bound.
pub const MAX_LINE_BYTES: u64 = 1 << 20;

/// A line of a CSV input longer than [`MAX_LINE_BYTES`]: the error of a
/// [`LineIndexed`] reader (its I/O error's inner error).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LineTooLong {
    /// The line where the record starts, from 1.
    pub line: u64,
    /// Whether a quoted field (a quote not closed) runs on.
    pub quoted: bool,
}

impl std::fmt::Display for LineTooLong {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mib = MAX_LINE_BYTES >> 20;
        if self.quoted {
            write!(
                f,
                "line {}: a quote opens a field and is not closed within {mib} MiB (a field \
                 may not run over several lines)",
                self.line
            )
        } else {
            write!(f, "line {} is longer than {mib} MiB", self.line)
        }
    }
}

impl std::error::Error for LineTooLong {}

impl LineTooLong {
    /// The [`LineTooLong`] a CSV reader's error carries, if it is one.
    pub fn of(e: &csv::Error) -> Option<LineTooLong> {
        match e.kind() {
            csv::ErrorKind::Io(io) => io.get_ref()?.downcast_ref::<LineTooLong>().copied(),
            _ => None,
        }
    }
}

/// Where a CSV reader (the csv crate's, with its default quoting: a quote
/// opens a field only at its start, `""` within is a quote) stands in a
/// record, as far as its end is concerned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Quoting {
    /// At the start of a field.
    FieldStart,
    /// In a field that opened without a quote (a line end ends it).
    Plain,
    /// In a quoted field (a line end is part of it).
    Quoted,
    /// A quote within a quoted field: closes it, or is doubled.
    QuoteInQuoted,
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
    /// Where the CSV reader stands in the current record.
    quoting: Quoting,
    /// Bytes of the current record so far.
    record_len: u64,
    /// The line where the current record starts.
    record_line: u64,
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
            quoting: Quoting::FieldStart,
            record_len: 0,
            record_line: 1,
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
            // The record's end, as the csv reader finds it (LF, CR, CRLF
            // outside a quoted field), and its length.
            let line_end = b == b'\n' || b == b'\r';
            self.quoting = match (self.quoting, b) {
                (Quoting::FieldStart, b'"') | (Quoting::QuoteInQuoted, b'"') => Quoting::Quoted,
                (Quoting::Quoted, b'"') => Quoting::QuoteInQuoted,
                (Quoting::Quoted, _) => Quoting::Quoted,
                (_, b',') => Quoting::FieldStart,
                (_, _) if line_end => Quoting::FieldStart,
                _ => Quoting::Plain,
            };
            if line_end && self.quoting == Quoting::FieldStart {
                self.record_len = 0;
            } else {
                if self.record_len == 0 {
                    self.record_line = self.line;
                }
                self.record_len += 1;
                if self.record_len > MAX_LINE_BYTES {
                    return Err(io::Error::new(
                        io::ErrorKind::InvalidData,
                        LineTooLong {
                            line: self.record_line,
                            quoted: matches!(
                                self.quoting,
                                Quoting::Quoted | Quoting::QuoteInQuoted
                            ),
                        },
                    ));
                }
            }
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
        Err(e) => match std::fs::symlink_metadata(dir) {
            // A link to nothing: no directory can be created there.
            Ok(l) if l.file_type().is_symlink() => match std::fs::read_link(dir) {
                Ok(to) if e.kind() == io::ErrorKind::NotFound => fail(format!(
                    "is a symbolic link to {}, which does not exist",
                    to.display()
                )),
                _ => fail(format!("cannot be followed to a directory: {e}")),
            },
            // Made meanwhile (by another run into it).
            Ok(l) if l.is_dir() => Ok(()),
            Ok(_) => fail("exists and is not a directory".into()),
            Err(_) => Ok(()),
        },
    }
}

/// Fails if a directory stands where the output file `path` is to be
/// written; creates and removes nothing.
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
/// does not exist yet is no input. Call it before anything is replaced.
pub fn check_not_inputs(outputs: &[PathBuf], inputs: &[(&str, &Path)]) -> Result<(), FileError> {
    for (flag, input) in inputs {
        let Ok(id) = file_id(input) else {
            continue;
        };
        for out in outputs {
            if file_id(out).is_ok_and(|o| o == id) {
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

/// Which file a path names (its links followed), told by its metadata
/// alone: the file is never opened, so a named pipe (which would block an
/// open until a writer comes) or a device is compared as safely as a file.
#[cfg(unix)]
type FileId = (u64, u64);
#[cfg(not(unix))]
type FileId = PathBuf;

fn file_id(path: &Path) -> io::Result<FileId> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let m = std::fs::metadata(path)?;
        Ok((m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        std::fs::canonicalize(path)
    }
}

/// Whether the paths `a` and `b` name the same existing file (under any
/// name: a link, `./`), told by their metadata (device and inode) without
/// opening either: a named pipe would block the open.
pub fn is_same_file(a: &Path, b: &Path) -> bool {
    match (file_id(a), file_id(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pipe_as_a_configuration_is_refused_without_waiting() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("fifo");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .is_ok_and(|s| s.success());
        assert!(made, "mkfifo");
        // No writer: opening it would block; it is refused first.
        let e = read_text_input(&fifo, "a TOML configuration file").unwrap_err();
        assert!(e.to_string().contains("is not a regular file"), "{e}");
        let e = open_regular_input(dir.path(), "a CSV file").unwrap_err();
        assert!(e.to_string().contains("is a directory"), "{e}");
    }

    #[test]
    fn a_directory_in_an_outputs_place_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
        check_file_path(&b).unwrap();
        std::fs::create_dir(&b).unwrap();
        let e = check_file_path(&b).unwrap_err().source.to_string();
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

    /// The kernel's `fs.protected_symlinks` rule, case by case: in a
    /// sticky, world-writable directory only the follower's own links and
    /// the directory owner's are followed.
    #[test]
    fn protected_symlinks_rule() {
        let (me, owner, other) = (1000, 0, 1234);
        for (dir_mode, link_uid, follow) in [
            (0o1777, me, true),
            (0o1777, owner, true),
            (0o1777, other, false),
            (0o1773, other, false), // world-writable, not readable: still open to all
            (0o0777, other, true),  // not sticky
            (0o1775, other, true),  // sticky, not world-writable
            (0o0755, other, true),
        ] {
            assert_eq!(
                may_follow_link(dir_mode, owner, link_uid, me),
                follow,
                "mode {dir_mode:o}, link of {link_uid}"
            );
        }
        // The directory's owner too follows only its own links there.
        assert!(!may_follow_link(0o1777, 500, other, 500));
        assert!(may_follow_link(0o1777, 500, 500, me));
    }

    /// In a sticky, world-writable directory, one's own link is followed
    /// as anywhere; as root (who can make a link owned by another user) a
    /// stranger's link is refused and its target left alone.
    #[cfg(unix)]
    #[test]
    fn a_strangers_link_in_a_sticky_directory_is_not_followed() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let sticky = dir.path().join("tmp");
        std::fs::create_dir(&sticky).unwrap();
        std::fs::set_permissions(&sticky, std::fs::Permissions::from_mode(0o1777)).unwrap();
        let real = dir.path().join("real.csv");
        std::fs::write(&real, "old").unwrap();
        let link = sticky.join("out.csv");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_atomic(&link, |w| w.write_all(b"mine")).unwrap();
        assert_eq!(std::fs::read(&real).unwrap(), b"mine");
        // A link under a stranger's directory link: each component counts.
        let via = sticky.join("via");
        std::os::unix::fs::symlink(dir.path(), &via).unwrap();
        write_atomic(&via.join("real.csv"), |w| w.write_all(b"via")).unwrap();
        assert_eq!(std::fs::read(&real).unwrap(), b"via");
        if std::os::unix::fs::lchown(&link, Some(4321), Some(4321)).is_err() {
            eprintln!("not root: a link of another user cannot be made; the rule is tested above");
            return;
        }
        std::os::unix::fs::lchown(&via, Some(4321), Some(4321)).unwrap();
        let e = write_atomic(&link, |w| w.write_all(b"theirs")).unwrap_err();
        assert_eq!(e.path, link);
        assert_eq!(e.source.kind(), io::ErrorKind::PermissionDenied);
        assert!(
            e.source
                .to_string()
                .starts_with("is a symbolic link in a sticky"),
            "{e:#}"
        );
        let e = write_atomic(&via.join("real.csv"), |w| w.write_all(b"theirs")).unwrap_err();
        assert!(
            e.source
                .to_string()
                .contains("leads through the symbolic link"),
            "{e:#}"
        );
        assert_eq!(std::fs::read(&real).unwrap(), b"via");
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
    }

    /// A link loop is an error, as the system gives it for an input, and
    /// the link stays a link.
    #[cfg(unix)]
    #[test]
    fn a_symbolic_link_loop_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
        std::os::unix::fs::symlink("b.csv", &a).unwrap();
        std::os::unix::fs::symlink("a.csv", &b).unwrap();
        let e = write_atomic(&a, |w| w.write_all(b"x")).unwrap_err();
        let input = std::fs::File::open(&a).unwrap_err();
        assert_eq!(e.source.to_string(), input.to_string());
        assert!(
            std::fs::symlink_metadata(&a)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert!(
            std::fs::symlink_metadata(&b)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
        // A chain of 40 links is followed, as the kernel follows it.
        std::fs::write(dir.path().join("l40"), "old").unwrap();
        for k in 0..40 {
            std::os::unix::fs::symlink(format!("l{}", k + 1), dir.path().join(format!("l{k}")))
                .unwrap();
        }
        write_atomic(&dir.path().join("l0"), |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read(dir.path().join("l40")).unwrap(), b"new");
    }

    /// A replaced file keeps its permission bits, owner and group (where
    /// the process may set them: the owner as root only).
    #[cfg(unix)]
    #[test]
    fn a_replaced_file_keeps_its_mode_and_owner() {
        use std::os::unix::fs::{MetadataExt, PermissionsExt};
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("private.csv");
        std::fs::write(&path, "old").unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600)).unwrap();
        let as_root = std::os::unix::fs::chown(&path, Some(4321), Some(4322)).is_ok();
        write_atomic(&path, |w| w.write_all(b"new")).unwrap();
        let m = std::fs::metadata(&path).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        assert_eq!(m.mode() & 0o7777, 0o600);
        if as_root {
            assert_eq!((m.uid(), m.gid()), (4321, 4322));
        }
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o640)).unwrap();
        write_atomic(&path, |w| w.write_all(b"newer")).unwrap();
        assert_eq!(std::fs::metadata(&path).unwrap().mode() & 0o7777, 0o640);
    }

    /// A temporary file whose writer is dead (its lock free) goes; a live
    /// writer's, another name, and another user's file stay.
    #[test]
    fn dead_temporary_files_are_removed_and_live_ones_kept() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::write(d.join(".ema-dead01.tmp"), "half a file").unwrap();
        std::fs::write(d.join(".ema-dead02.tmp"), "").unwrap();
        let live = std::fs::File::create(d.join(".ema-live01.tmp")).unwrap();
        live.lock().unwrap();
        for keep in [
            ".ema-manifest",
            ".ema-.tmp",
            "x.tmp",
            ".ema-notes.txt",
            "ema-a.tmp",
        ] {
            std::fs::write(d.join(keep), "user's").unwrap();
        }
        #[cfg(unix)]
        let strangers = {
            let p = d.join(".ema-theirs.tmp");
            std::fs::write(&p, "x").unwrap();
            std::os::unix::fs::chown(&p, Some(4321), None).is_ok()
        };
        std::fs::create_dir(d.join(".ema-dir.tmp")).unwrap();
        write_atomic(&d.join("out.csv"), |w| w.write_all(b"x")).unwrap();
        let mut left: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        let mut expected = vec![
            ".ema-.tmp",
            ".ema-dir.tmp",
            ".ema-live01.tmp",
            ".ema-manifest",
            ".ema-notes.txt",
            "ema-a.tmp",
            "out.csv",
            "x.tmp",
        ];
        #[cfg(unix)]
        {
            // Another user's file is kept (as root it is one; otherwise it
            // is this user's and dead).
            if strangers {
                expected.push(".ema-theirs.tmp");
            }
        }
        expected.sort();
        assert_eq!(left, expected);
        drop(live);
    }

    /// A failure to make the temporary file names the output, never the
    /// temporary file.
    #[test]
    fn errors_name_no_temporary_file() {
        let dir = Path::new("/proc/self");
        if !dir.is_dir() {
            return;
        }
        let e = ensure_writable_dir(dir).unwrap_err();
        assert!(
            !format!("{e}: {}", e.source).contains(TEMP_PREFIX),
            "{e}: {}",
            e.source
        );
        let e = write_atomic(&dir.join("out.csv"), |w| w.write_all(b"x")).unwrap_err();
        assert_eq!(e.path, dir.join("out.csv"));
        assert!(!e.source.to_string().contains(TEMP_PREFIX), "{}", e.source);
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

    /// Reads `input` through a CSV reader over [`LineIndexed`] to its end
    /// or its first error.
    fn read_all(input: impl io::Read) -> Result<usize, csv::Error> {
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .from_reader(LineIndexed::new(input));
        let mut record = csv::ByteRecord::new();
        let mut n = 0;
        while rdr.read_byte_record(&mut record)? {
            n += 1;
        }
        Ok(n)
    }

    /// A line (a record) longer than 1 MiB is refused as soon as it is:
    /// an endless input with no line end (`/dev/zero`), a long line after
    /// short ones, a quote that is never closed over many short lines. A
    /// line of just under 1 MiB, and a quoted field with line ends that
    /// closes, are read.
    #[test]
    fn a_line_longer_than_1_mib_is_refused() {
        let e = read_all(io::repeat(b'0')).unwrap_err();
        assert_eq!(
            LineTooLong::of(&e),
            Some(LineTooLong {
                line: 1,
                quoted: false
            })
        );
        assert_eq!(
            csv_error_message(&e),
            "line 1 is longer than 1 MiB",
            "the words of a message"
        );
        let long = format!(
            "a,b\n1,2\r\n\n{}\n",
            "x".repeat(MAX_LINE_BYTES as usize + 1)
        );
        let e = read_all(long.as_bytes()).unwrap_err();
        assert_eq!(LineTooLong::of(&e).map(|l| l.line), Some(4));
        let open = io::Read::chain(&b"a,b\n1,\"2\n"[..], io::repeat(b'\n'));
        let e = read_all(open).unwrap_err();
        assert_eq!(
            LineTooLong::of(&e),
            Some(LineTooLong {
                line: 2,
                quoted: true
            })
        );
        let fits = format!("a,b\n{},2\n3,4\n", "y".repeat(MAX_LINE_BYTES as usize - 3));
        assert_eq!(read_all(fits.as_bytes()).unwrap(), 3);
        let quoted = format!("a,\"b\n\"\"{}\"\"\",c\n1,2,3\n", "z".repeat(1000));
        assert_eq!(read_all(quoted.as_bytes()).unwrap(), 2);
        // Many lines of a total far beyond the bound are fine.
        let many = "1,2\n".repeat(MAX_LINE_BYTES as usize);
        assert_eq!(read_all(many.as_bytes()).unwrap(), MAX_LINE_BYTES as usize);
    }

    /// An output is told from an input by their metadata: a named pipe
    /// (which an open would block on, waiting for a writer) is compared
    /// without being opened.
    #[cfg(unix)]
    #[test]
    fn inputs_are_compared_without_opening_them() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("ff");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !made.is_ok_and(|s| s.success()) {
            eprintln!("no mkfifo here: test skipped");
            return;
        }
        let config = dir.path().join("c.toml");
        std::fs::write(&config, "").unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        let (f, c) = (fifo.clone(), config.clone());
        std::thread::spawn(move || {
            let other = check_not_inputs(std::slice::from_ref(&f), &[("--config", &c)]).is_ok();
            let same = check_not_inputs(std::slice::from_ref(&f), &[("--input", &f)]).is_err();
            let _ = tx.send((other, same, is_same_file(&f, &c), is_same_file(&f, &f)));
        });
        let got = rx
            .recv_timeout(std::time::Duration::from_secs(10))
            .expect("blocked on the named pipe");
        assert_eq!(got, (true, true, false, true));
    }

    /// A link that leads to a stranger's link in a sticky directory names
    /// that link (not the path given, which is not in such a directory),
    /// for an output and for an input alike.
    #[cfg(unix)]
    #[test]
    fn a_link_to_a_strangers_link_names_it() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let sticky = dir.path().join("tmp");
        std::fs::create_dir(&sticky).unwrap();
        std::fs::set_permissions(&sticky, std::fs::Permissions::from_mode(0o1777)).unwrap();
        let real = dir.path().join("real.csv");
        std::fs::write(&real, "time_s,theta_demand_rad\n0,0\n").unwrap();
        let theirs = sticky.join("theirs");
        std::os::unix::fs::symlink(&real, &theirs).unwrap();
        let mine = dir.path().join("mylink");
        std::os::unix::fs::symlink(&theirs, &mine).unwrap();
        // Followed while it is this user's.
        assert_eq!(resolve_links(&mine).unwrap(), real);
        open_input(&mine, "a CSV file").unwrap();
        if std::os::unix::fs::lchown(&theirs, Some(4321), Some(4321)).is_err() {
            eprintln!("not root: a link of another user cannot be made; that half is skipped");
            return;
        }
        let e = write_atomic(&mine, |w| w.write_all(b"x")).unwrap_err();
        assert_eq!(e.path, mine);
        let m = e.source.to_string();
        assert!(
            m.starts_with(&format!(
                "leads through the symbolic link {} in a sticky",
                theirs.display()
            )),
            "{m}"
        );
        for path in [&mine, &theirs] {
            let e = open_input(path, "a CSV file").unwrap_err();
            assert_eq!(e.kind(), io::ErrorKind::PermissionDenied, "{e}");
            let e = read_text_input(path, "a TOML configuration file").unwrap_err();
            assert!(e.to_string().contains("fs.protected_symlinks"), "{e}");
        }
        assert_eq!(
            std::fs::read_to_string(&real).unwrap(),
            "time_s,theta_demand_rad\n0,0\n"
        );
    }

    /// A text input is read whole only up to 16 MiB, and only from a
    /// regular file: `/dev/zero` is refused unopened, a large file unread
    /// beyond the bound.
    #[cfg(unix)]
    #[test]
    fn a_text_input_is_bounded() {
        let e = read_text_input(Path::new("/dev/zero"), "a TOML configuration file").unwrap_err();
        assert_eq!(
            e.to_string(),
            "is not a regular file (a pipe, a socket or a device), expected a TOML \
             configuration file"
        );
        let dir = tempfile::tempdir().unwrap();
        let big = dir.path().join("big.toml");
        std::fs::write(&big, vec![b'#'; (MAX_TEXT_INPUT_BYTES + 1) as usize]).unwrap();
        let e = read_text_input(&big, "a TOML configuration file").unwrap_err();
        assert_eq!(
            e.to_string(),
            "is larger than 16 MiB: not a TOML configuration file"
        );
    }
}
