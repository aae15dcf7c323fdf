//! One writer at a time on a memory file, and a replace that cannot be hijacked.
//!
//! * **Lock.** [`MemoryFileLock::acquire`] takes an advisory lock (`flock`, through
//!   [`std::fs::File::try_lock`]) on a lock file beside the memory, `.NAME.lock`, held across
//!   the whole read–modify–write. The lock file, not the memory, is locked because the
//!   atomic replace puts a new inode at the memory's path: a lock on the old inode would
//!   protect nothing once renamed over. A second writer waits up to its timeout, then fails
//!   naming the holder (the PID and host the holder wrote into the lock file). The operating
//!   system releases the lock when its holder dies, so a crashed run never blocks the next.
//!   Readers need no lock: the path always names a complete old or new file.
//! * **Replace.** [`MemoryFileLock::replace`] resolves the memory path first (writing
//!   through a symlink updates its target, the link stays a link), refuses a read-only or
//!   unwritable target rather than replacing it, creates the temporary exclusively
//!   (`O_CREAT | O_EXCL`, which never follows a symlink) under an unpredictable name in the
//!   target's folder, gives it the target's mode and owner before writing a byte, fsyncs it,
//!   renames it over the target and fsyncs the folder.
//! * **Stale temporaries.** A run killed between creating and renaming its temporary leaves
//!   it behind. Temporaries are named `.NAME.<12 random characters>.lense-tmp` (and were
//!   `.NAME.tmp-PID` in earlier versions); [`MemoryFileLock::acquire`] removes those of
//!   `NAME` once it holds the lock — while it does, no other writer is alive.
//! * **Bounded read.** [`read_memory`] reads exactly the length the file's header declares
//!   (refusing trailing bytes) and never more than the global cap of
//!   [`crate::bounded_read`].

use crate::bounded_read;
use std::cell::RefCell;
use std::fs::{self, File, OpenOptions};
use std::io::{self, Read, Seek, Write};
use std::path::{Path, PathBuf};
use std::rc::{Rc, Weak};
use std::time::{Duration, Instant};

/// How long a writer waits for another by default (`--lock-timeout`).
pub const DEFAULT_LOCK_TIMEOUT: Duration = Duration::from_secs(30);

/// Suffix of this module's temporaries.
const TMP_SUFFIX: &str = ".lense-tmp";
/// Random characters in a temporary's name.
const TMP_RANDOM: usize = 12;

// Guards of this thread, so that a thread holding a memory's lock (a command around its
// read–modify–write) can save through code that takes the lock again (`write_atomic`)
// without waiting for itself. Other threads and processes still wait.
thread_local! {
    static HELD: RefCell<Vec<(PathBuf, Weak<Held>)>> = const { RefCell::new(Vec::new()) };
}

/// An open, locked lock file; the lock ends when it is dropped.
struct Held {
    file: File,
}

impl Drop for Held {
    fn drop(&mut self) {
        // Forget the holder before releasing; closing the file releases the lock.
        self.file.set_len(0).ok();
        self.file.unlock().ok();
    }
}

/// The exclusive right to rewrite one memory file, until dropped.
pub struct MemoryFileLock {
    target: PathBuf,
    _held: Rc<Held>,
}

impl std::fmt::Debug for MemoryFileLock {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MemoryFileLock")
            .field("target", &self.target)
            .finish()
    }
}

impl MemoryFileLock {
    /// Locks the memory file `path` (which need not exist yet), waiting at most `timeout`
    /// for another writer; then removes stale temporaries of crashed runs beside it.
    ///
    /// Fails when the path cannot be resolved, the lock file cannot be opened (it must be a
    /// regular file: a symlink there is refused), or another process still holds the lock
    /// after `timeout` — the message names it (PID and host) and the option to wait longer.
    pub fn acquire(path: &Path, timeout: Duration) -> io::Result<Self> {
        let target = resolve(path)?;
        let lock_path = sibling(&target, ".lock")?;
        let reused = HELD.with(|held| {
            let mut held = held.borrow_mut();
            held.retain(|(_, weak)| weak.strong_count() > 0);
            held.iter()
                .find(|(p, _)| *p == lock_path)
                .and_then(|(_, weak)| weak.upgrade())
        });
        if let Some(held) = reused {
            return Ok(MemoryFileLock {
                target,
                _held: held,
            });
        }
        let file = open_lock_file(&lock_path)?;
        let started = Instant::now();
        let mut pause = Duration::from_millis(5);
        loop {
            match file.try_lock() {
                Ok(()) => break,
                Err(fs::TryLockError::WouldBlock) => {
                    let waited = started.elapsed();
                    if waited >= timeout {
                        return Err(held_elsewhere(&target, &lock_path, timeout));
                    }
                    std::thread::sleep(pause.min(timeout - waited));
                    pause = (pause * 2).min(Duration::from_millis(100));
                }
                Err(fs::TryLockError::Error(e)) => {
                    return Err(io::Error::new(
                        e.kind(),
                        format!("cannot lock {}: {e}", lock_path.display()),
                    ));
                }
            }
        }
        let mut held = Held { file };
        write_holder(&mut held.file);
        remove_stale_temporaries(&target)?;
        let held = Rc::new(held);
        HELD.with(|h| h.borrow_mut().push((lock_path, Rc::downgrade(&held))));
        Ok(MemoryFileLock {
            target,
            _held: held,
        })
    }

    /// The memory file's resolved path (symlinks followed), which the lock protects.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Replaces the memory file by `bytes` atomically and safely (module documentation).
    pub fn replace(&self, bytes: &[u8]) -> io::Result<()> {
        replace_resolved(&self.target, bytes)
    }
}

/// The path a write to `path` must update: `path` itself with every symlink (of the folder
/// and of the file) followed; a new file's folder must exist. A dangling symlink is refused.
pub fn resolve(path: &Path) -> io::Result<PathBuf> {
    match fs::symlink_metadata(path) {
        Ok(meta) => fs::canonicalize(path).map_err(|e| {
            if meta.file_type().is_symlink() {
                io::Error::new(
                    e.kind(),
                    "is a symlink whose target cannot be resolved: refused rather than \
                     replacing the link by a file",
                )
            } else {
                e
            }
        }),
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            let name = path.file_name().ok_or_else(|| no_file_name(path))?;
            let dir = match path.parent() {
                Some(d) if !d.as_os_str().is_empty() => d,
                _ => Path::new("."),
            };
            Ok(fs::canonicalize(dir)?.join(name))
        }
        Err(e) => Err(e),
    }
}

fn no_file_name(path: &Path) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidInput,
        format!("{} does not name a file", path.display()),
    )
}

/// `.NAME<suffix>` in the folder of `target`.
fn sibling(target: &Path, suffix: &str) -> io::Result<PathBuf> {
    let name = target.file_name().ok_or_else(|| no_file_name(target))?;
    let mut sibling = std::ffi::OsString::from(".");
    sibling.push(name);
    sibling.push(suffix);
    Ok(target.with_file_name(sibling))
}

/// Opens (creating) the lock file without following a symlink; read-only when another user
/// owns it (an advisory lock needs no write access).
fn open_lock_file(lock_path: &Path) -> io::Result<File> {
    let open = |write: bool| {
        let mut options = OpenOptions::new();
        options.read(true).write(write).create(write);
        #[cfg(unix)]
        {
            use std::os::unix::fs::OpenOptionsExt;
            options.custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK);
        }
        options.open(lock_path)
    };
    let file = match open(true) {
        Err(e) if e.kind() == io::ErrorKind::PermissionDenied => open(false),
        other => other,
    }
    .map_err(|e| {
        io::Error::new(
            e.kind(),
            format!(
                "cannot open the lock file {} (it must be a regular file, not a symlink): {e}",
                lock_path.display()
            ),
        )
    })?;
    if !file.metadata()?.is_file() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "the lock file {} is not a regular file",
                lock_path.display()
            ),
        ));
    }
    Ok(file)
}

/// Who holds a lock: what its holder wrote into the lock file.
fn holder_of(lock_path: &Path) -> String {
    let mut text = String::new();
    if let Ok(file) = bounded_read::open_regular(lock_path) {
        file.take(200).read_to_string(&mut text).ok();
    }
    let text = text.trim();
    if text.is_empty() || text.chars().any(char::is_control) {
        "a process that has not written its identity yet".to_owned()
    } else {
        text.to_owned()
    }
}

fn held_elsewhere(target: &Path, lock_path: &Path, timeout: Duration) -> io::Error {
    io::Error::new(
        io::ErrorKind::WouldBlock,
        format!(
            "another writer holds the lock on {} ({}); waited {:.1} s \
             (--lock-timeout SECONDS waits longer)",
            target.display(),
            holder_of(lock_path),
            timeout.as_secs_f64()
        ),
    )
}

/// Writes `pid N on HOST` into the locked file (best effort: a read-only lock file stays
/// empty and the waiting writer says so).
fn write_holder(file: &mut File) {
    let host = fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|h| h.trim().to_owned())
        .filter(|h| !h.is_empty() && !h.chars().any(char::is_control))
        .unwrap_or_else(|| "an unknown host".to_owned());
    let text = format!("pid {} on {host}\n", std::process::id());
    let written = file
        .set_len(0)
        .and_then(|()| file.rewind())
        .and_then(|()| file.write_all(text.as_bytes()));
    written.ok();
}

/// True for a name this module (or an earlier lense) gives temporaries of `name`.
fn is_our_temporary(candidate: &str, name: &str) -> bool {
    let Some(rest) = candidate
        .strip_prefix('.')
        .and_then(|c| c.strip_prefix(name))
    else {
        return false;
    };
    if let Some(random) = rest
        .strip_prefix('.')
        .and_then(|r| r.strip_suffix(TMP_SUFFIX))
    {
        return random.len() == TMP_RANDOM && random.bytes().all(|b| b.is_ascii_alphanumeric());
    }
    // `.NAME.tmp-PID` of lense before this module: stale once that process is gone.
    rest.strip_prefix(".tmp-")
        .filter(|pid| !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()))
        .is_some_and(|pid| !Path::new("/proc").join(pid).exists())
}

/// Removes the stale temporaries of `target`; call only while holding its lock.
fn remove_stale_temporaries(target: &Path) -> io::Result<()> {
    let (Some(dir), Some(name)) = (target.parent(), target.file_name()) else {
        return Ok(());
    };
    let name = name.to_string_lossy();
    for entry in fs::read_dir(dir)? {
        let entry = entry?;
        let candidate = entry.file_name();
        if !is_our_temporary(&candidate.to_string_lossy(), &name) {
            continue;
        }
        // A file or a symlink goes (removing a link never touches its target); a folder
        // of that name is not ours.
        if entry.file_type().is_ok_and(|t| !t.is_dir()) {
            match fs::remove_file(entry.path()) {
                Err(e) if e.kind() != io::ErrorKind::NotFound => return Err(e),
                _ => {}
            }
        }
    }
    Ok(())
}

/// Replaces `path` (resolved first) by `bytes` atomically and safely, without locking: for
/// a caller that holds the lock or accepts that the last writer wins.
pub fn replace(path: &Path, bytes: &[u8]) -> io::Result<()> {
    replace_resolved(&resolve(path)?, bytes)
}

fn replace_resolved(target: &Path, bytes: &[u8]) -> io::Result<()> {
    let dir = target.parent().ok_or_else(|| no_file_name(target))?;
    let name = target.file_name().ok_or_else(|| no_file_name(target))?;
    let existing = match fs::metadata(target) {
        Ok(meta) => Some(meta),
        Err(e) if e.kind() == io::ErrorKind::NotFound => None,
        Err(e) => return Err(e),
    };
    let mut builder = tempfile::Builder::new();
    let prefix = format!(".{}.", name.to_string_lossy());
    builder
        .prefix(&prefix)
        .suffix(TMP_SUFFIX)
        .rand_bytes(TMP_RANDOM);
    if let Some(meta) = &existing {
        check_replaceable(target, meta)?;
        builder.permissions(meta.permissions());
    } else {
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // As `File::create`: 0666 less the umask.
            builder.permissions(fs::Permissions::from_mode(0o666));
        }
    }
    let mut tmp = builder.tempfile_in(dir)?;
    if let Some(meta) = &existing {
        copy_mode_and_owner(tmp.as_file(), target, meta)?;
    }
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    tmp.persist(target).map_err(|e| e.error)?;
    // Persist the rename itself; not every platform can open a folder, so best effort.
    if let Ok(d) = File::open(dir) {
        d.sync_all().ok();
    }
    Ok(())
}

/// Refuses to replace what is not a regular file, or a file its mode marks read-only, or one
/// this process may not write: renaming over it would change what the user protected.
fn check_replaceable(target: &Path, meta: &fs::Metadata) -> io::Result<()> {
    let refuse = |why: String| {
        Err(io::Error::new(
            io::ErrorKind::PermissionDenied,
            format!("{}: {why}", target.display()),
        ))
    };
    if !meta.is_file() {
        return refuse("is not a regular file: refused rather than replaced".into());
    }
    if meta.permissions().readonly() {
        return refuse(
            "is read-only: refused rather than replaced (make it writable, e.g. chmod u+w, \
             to update it)"
                .into(),
        );
    }
    if let Err(e) = OpenOptions::new().write(true).open(target) {
        return refuse(format!(
            "cannot be written ({e}): refused rather than replaced"
        ));
    }
    Ok(())
}

/// Gives the temporary the target's exact mode (the umask may have narrowed it) and owner.
fn copy_mode_and_owner(tmp: &File, target: &Path, meta: &fs::Metadata) -> io::Result<()> {
    tmp.set_permissions(meta.permissions())?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let now = tmp.metadata()?;
        if (now.uid(), now.gid()) != (meta.uid(), meta.gid())
            && let Err(e) = std::os::unix::fs::fchown(tmp, Some(meta.uid()), Some(meta.gid()))
        {
            return Err(io::Error::new(
                e.kind(),
                format!(
                    "{} belongs to uid {} gid {}, which this process cannot give the new \
                     version ({e}): refused rather than changing its owner",
                    target.display(),
                    meta.uid(),
                    meta.gid()
                ),
            ));
        }
    }
    Ok(())
}

/// Reads a memory file: a regular file of exactly the length its 16-byte header declares
/// ([`lense_core::learning::persist`]: header, then `body length` bytes), refusing trailing
/// bytes and anything above the global cap before reading the body. Bytes that do not start
/// with the memory magic are returned as read (at most the header) for the parser to name
/// the problem.
pub fn read_memory(path: &Path) -> io::Result<Vec<u8>> {
    use lense_core::learning::persist::{HEADER_LEN, MAGIC};
    let mut file = bounded_read::open_regular(path)?;
    let size = file.metadata()?.len();
    let mut header = Vec::with_capacity(HEADER_LEN);
    (&mut file)
        .take(HEADER_LEN as u64)
        .read_to_end(&mut header)?;
    let declared = match header.get(8..12).map(<[u8; 4]>::try_from) {
        Some(Ok(len)) if header.starts_with(&MAGIC) => u32::from_le_bytes(len),
        _ => return Ok(header),
    };
    let expected = HEADER_LEN as u64 + u64::from(declared);
    if size > expected {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!(
                "not a valid lense memory: {} trailing bytes after the {expected} bytes its \
                 header declares",
                size - expected
            ),
        ));
    }
    let limit = bounded_read::read_limit();
    if expected > limit {
        return Err(bounded_read::too_large("the memory", expected, limit));
    }
    let mut bytes = header;
    bytes.reserve_exact(
        usize::try_from(size)
            .unwrap_or(0)
            .saturating_sub(HEADER_LEN),
    );
    file.take(expected - HEADER_LEN as u64)
        .read_to_end(&mut bytes)?;
    Ok(bytes)
}

#[cfg(test)]
mod tests;
