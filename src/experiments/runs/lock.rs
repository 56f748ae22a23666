//! The lock of a run directory (docs/choices.md §4, "What a run trusts"): while a run (or a
//! merge) writes into a directory it holds an advisory lock on the file `.lock` in it, which
//! records its PID. A second run into the same directory is refused with that PID. The operating
//! system releases the lock when its process ends, however it ends, so the lock of a killed run is
//! taken over by the next one; the file itself is removed when the run ends normally.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// The lock file's name inside a run directory.
pub const LOCK_FILE: &str = ".lock";

/// Attempts to lock before giving up, when each attempt finds the file replaced under it (a
/// holder that ended and another run that took over, again and again).
const ATTEMPTS: usize = 100;

/// Why a directory could not be locked.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another process holds it.
    #[error("another run (PID {pid}) is writing into it; wait for it to end, or give another --out")]
    Held {
        /// The PID its lock file records (`unknown` if it records none).
        pid: String,
    },
    /// The lock file cannot be created, read or locked.
    #[error("cannot lock {}: {source}", path.display())]
    Io {
        /// The lock file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
}

/// A held lock on a directory; dropping it removes the lock file and releases the lock.
#[derive(Debug)]
pub struct DirLock {
    file: File,
    path: PathBuf,
}

impl DirLock {
    /// Locks the existing directory `dir` for this process, recording its PID.
    pub fn acquire(dir: &Path) -> Result<DirLock, LockError> {
        let path = dir.join(LOCK_FILE);
        let io = |source| LockError::Io { path: path.clone(), source };
        for _ in 0..ATTEMPTS {
            let mut file =
                OpenOptions::new().read(true).write(true).create(true).truncate(false).open(&path).map_err(io)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    let mut pid = String::new();
                    let _ = file.read_to_string(&mut pid);
                    let pid = pid.trim();
                    return Err(LockError::Held { pid: if pid.is_empty() { "unknown".into() } else { pid.into() } });
                }
                Err(TryLockError::Error(e)) => return Err(io(e)),
            }
            // The holder before us may have removed the file between our open and our lock: then
            // we locked a file no one else will see, and must lock the one at `path` instead.
            if !same_file(&file, &path) {
                continue;
            }
            file.set_len(0).map_err(io)?;
            file.rewind().map_err(io)?;
            writeln!(file, "{}", std::process::id()).map_err(io)?;
            file.flush().map_err(io)?;
            return Ok(DirLock { file, path });
        }
        let replaced = std::io::Error::other(format!("replaced by other processes in each of {ATTEMPTS} attempts"));
        Err(io(replaced))
    }
}

/// Whether the open `file` is the file at `path` now.
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => (a.dev(), a.ino()) == (b.dev(), b.ino()),
        _ => false,
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        // Removed while still locked, so no other process can lock this file after us.
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_with_the_pid_and_a_dropped_lock_leaves_no_file() {
        let dir = std::env::temp_dir().join(format!("activepi-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let held = DirLock::acquire(&dir).unwrap();
        let pid = std::process::id().to_string();
        assert_eq!(std::fs::read_to_string(dir.join(LOCK_FILE)).unwrap().trim(), pid);
        match DirLock::acquire(&dir) {
            Err(LockError::Held { pid: p }) => assert_eq!(p, pid),
            other => panic!("{other:?}"),
        }
        drop(held);
        assert!(!dir.join(LOCK_FILE).exists());
        // A lock file left by a killed run (no process holds it) is taken over.
        std::fs::write(dir.join(LOCK_FILE), "999999999\n").unwrap();
        let taken = DirLock::acquire(&dir).unwrap();
        assert_eq!(std::fs::read_to_string(dir.join(LOCK_FILE)).unwrap().trim(), pid);
        drop(taken);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
