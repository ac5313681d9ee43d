//! Atomic file output (SPEC §8): everything is written to a temporary file in the destination's folder and
//! renamed into place only once complete, so a failed run never leaves a partial file behind.
//!
//! Rules for the temporary files, each against a way a file was lost or written where it should not be:
//! - **Created exclusively under an unpredictable name** (`.rv-` and 16 random hex digits, `create_new`): an
//!   existing file or a planted symbolic link at that name is never opened or followed. The name is short,
//!   so a target name up to the file system's limit still has room beside it.
//! - **Removed when dropped** unless committed, and listed in a registry that [`remove_temporaries`] empties: the
//!   binary calls it on SIGINT, SIGTERM and SIGHUP, so an interrupted run leaves no hidden file.
//! - **The target's permissions are kept**: a replaced file keeps its mode; a read-only target is refused, not
//!   replaced.
//! - **A pair commits together** ([`commit_pair`]): a `.gltf` and its `.bin` are renamed under a lock on their
//!   folder, so two runs writing the same pair cannot interleave their renames, and if the second rename fails the
//!   first file's previous contents are put back.

use std::collections::hash_map::RandomState;
use std::fs::{self, File, OpenOptions};
use std::hash::{BuildHasher, Hasher};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// The temporary files of this process not yet committed or removed.
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Removes every temporary file this process has open (for a signal handler: the run is being abandoned).
/// Safe to call at any time; files being written are simply gone, and their later commit fails.
pub fn remove_temporaries() {
    let paths = match TEMPORARIES.lock() {
        Ok(mut g) => std::mem::take(&mut *g),
        Err(poisoned) => std::mem::take(&mut *poisoned.into_inner()),
    };
    for p in paths {
        let _ = fs::remove_file(p);
    }
}

fn register(path: &Path) {
    if let Ok(mut g) = TEMPORARIES.lock() {
        g.push(path.to_path_buf());
    }
}

fn unregister(path: &Path) {
    if let Ok(mut g) = TEMPORARIES.lock() {
        g.retain(|p| p != path);
    }
}

/// 64 bits no other process can predict: the standard library's per-process random hash keys, mixed with a
/// counter and the time.
fn random_suffix() -> u64 {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let mut h = RandomState::new().build_hasher();
    h.write_u64(COUNTER.fetch_add(1, Ordering::Relaxed));
    h.write_u32(std::process::id());
    if let Ok(t) = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH) {
        h.write_u128(t.as_nanos());
    }
    h.finish()
}

/// The error for a target that exists and is read-only.
fn read_only(target: &Path) -> io::Error {
    io::Error::new(
        io::ErrorKind::PermissionDenied,
        format!(
            "the file is read-only: revolve does not replace it (make {} writable, or choose another name)",
            target
                .file_name()
                .map(|n| n.to_string_lossy())
                .unwrap_or_default()
        ),
    )
}

/// A temporary file beside its target, removed when dropped unless [`TempFile::commit`]ted.
#[derive(Debug)]
pub struct TempFile {
    path: PathBuf,
    target: PathBuf,
    file: Option<File>,
}

impl TempFile {
    /// Creates a new temporary file in `target`'s folder, exclusively, under an unpredictable name. Refuses a
    /// read-only `target`.
    pub fn create(target: &Path) -> io::Result<TempFile> {
        if fs::metadata(target).is_ok_and(|m| m.is_file() && m.permissions().readonly()) {
            return Err(read_only(target));
        }
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        loop {
            let path = dir.join(format!(".rv-{:016x}.tmp", random_suffix()));
            match OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(file) => {
                    register(&path);
                    return Ok(TempFile {
                        path,
                        target: target.to_path_buf(),
                        file: Some(file),
                    });
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(e),
            }
        }
    }

    /// The temporary file's own path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The file, for writing.
    pub fn file(&mut self) -> &mut File {
        self.file.as_mut().expect("open until committed")
    }

    /// Syncs and closes the file and gives it the target's permissions (when the target exists), ready to be
    /// renamed; the file stays registered.
    fn finish(&mut self) -> io::Result<()> {
        if let Some(file) = self.file.take() {
            file.sync_all()?;
        }
        if let Ok(meta) = fs::metadata(&self.target) {
            if meta.is_file() && meta.permissions().readonly() {
                return Err(read_only(&self.target));
            }
            if meta.is_file() {
                fs::set_permissions(&self.path, meta.permissions())?;
            }
        }
        Ok(())
    }

    /// Syncs the file and renames it over its target.
    pub fn commit(mut self) -> io::Result<()> {
        self.finish()?;
        fs::rename(&self.path, &self.target)?;
        unregister(&self.path);
        self.path = PathBuf::new();
        Ok(())
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.path.as_os_str().is_empty() {
            drop(self.file.take());
            let _ = fs::remove_file(&self.path);
            unregister(&self.path);
        }
    }
}

/// Renames `first` and then `second` over their targets, as one step for any other revolve process: under an
/// exclusive lock on the folder of `second`'s target. If the second rename fails, `first`'s target gets its
/// previous contents back (or is removed if it did not exist), so a failed pair leaves both old files as they
/// were. An error names the target it concerns.
pub fn commit_pair(mut first: TempFile, mut second: TempFile) -> Result<(), (PathBuf, io::Error)> {
    let at = |t: &TempFile| {
        let target = t.target.clone();
        move |e| (target.clone(), e)
    };
    first.finish().map_err(at(&first))?;
    second.finish().map_err(at(&second))?;
    let dir = match second.target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let lock = File::open(&dir).map_err(at(&second))?;
    lock.lock().map_err(at(&second))?;
    // Keep the old first target under a temporary name, to put back if the second rename fails.
    let backup = if first.target.is_file() {
        let b = dir.join(format!(".rv-{:016x}.old", random_suffix()));
        fs::hard_link(&first.target, &b).map_err(at(&first))?;
        register(&b);
        Some(b)
    } else {
        None
    };
    let result = (|| {
        fs::rename(&first.path, &first.target).map_err(at(&first))?;
        unregister(&first.path);
        first.path = PathBuf::new();
        if let Err(e) = fs::rename(&second.path, &second.target) {
            match &backup {
                Some(b) => {
                    let _ = fs::rename(b, &first.target);
                }
                None => {
                    let _ = fs::remove_file(&first.target);
                }
            }
            return Err((second.target.clone(), e));
        }
        unregister(&second.path);
        second.path = PathBuf::new();
        Ok(())
    })();
    if let Some(b) = backup {
        let _ = fs::remove_file(&b);
        unregister(&b);
    }
    drop(lock);
    result
}

/// Writes `path` atomically: `write` fills a buffered temporary file beside it ([`TempFile`]), which is
/// flushed, synced and renamed over `path` only if `write` succeeds. On any error the temporary file is
/// removed and `path` is left as it was.
pub fn write_atomic<E>(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> Result<(), E>,
) -> Result<(), E>
where
    E: From<io::Error>,
{
    let mut tmp = TempFile::create(path)?;
    {
        let mut w = BufWriter::with_capacity(1 << 20, tmp.file());
        write(&mut w)?;
        w.flush()?;
    }
    tmp.commit()?;
    Ok(())
}

/// True when `a` and `b` name the same existing file (used to refuse overwriting an input).
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (fs::canonicalize(a), fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}
