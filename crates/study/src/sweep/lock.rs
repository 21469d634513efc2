//! The lock file `sweep.lock` of an output folder: one `sweep` or `merge` at a time writes into
//! a folder.
//!
//! The lock is created with `create_new` (atomic: of two runs, exactly one creates it) and holds
//! the owner's pid, host and process start time as one JSON line. It is removed when the run
//! ends, also on an error (the guard's `Drop`) and, on Unix, on SIGINT, SIGTERM and SIGHUP (a
//! signal handler removes it and lets the signal end the process as before). After a SIGKILL or
//! a crash it stays behind; the next run on the same host sees that its process is gone and takes
//! it over, saying so. A lock written on another host cannot be checked from here: the run
//! refuses and says which file to delete if nothing runs there any more.

use crate::StudyError;
use crate::UsageError;
use serde::{Deserialize, Serialize};
use std::fs::OpenOptions;
use std::io::{ErrorKind, Write};
use std::path::{Path, PathBuf};

/// File name of the lock inside an output folder.
pub const LOCK: &str = "sweep.lock";

/// Who holds a lock: the content of the lock file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Owner {
    /// Process id.
    pub pid: u32,
    /// Host name (`/proc/sys/kernel/hostname` on Linux).
    pub host: String,
    /// Start time of the process in clock ticks after boot (field 22 of `/proc/PID/stat`), which
    /// tells a reused pid from the owner; absent where there is no `/proc`.
    #[serde(default)]
    pub start: Option<u64>,
    /// The subcommand, `sweep` or `merge`.
    pub command: String,
}

/// Whether a lock's owner is still running.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Liveness {
    /// It is running on this host.
    Alive,
    /// It ran on this host and has ended (or its pid now belongs to another process).
    Gone,
    /// It ran on another host, or this system cannot tell.
    Unknown,
}

impl Owner {
    /// This process.
    pub fn me(command: &str) -> Owner {
        let pid = std::process::id();
        Owner { pid, host: host_name(), start: proc_stat(pid).map(|s| s.1), command: command.to_string() }
    }

    /// Whether this owner is still running, seen from this process.
    pub fn liveness(&self) -> Liveness {
        if self.host != host_name() || proc_stat(std::process::id()).is_none() {
            return Liveness::Unknown;
        }
        match proc_stat(self.pid) {
            None => Liveness::Gone,
            Some((state, _)) if state == 'Z' || state == 'X' => Liveness::Gone,
            Some((_, start)) if self.start.is_some_and(|s| s != start) => Liveness::Gone,
            Some(_) => Liveness::Alive,
        }
    }
}

/// The host name, or `unknown`.
fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

/// State letter and start time of a process, from `/proc/PID/stat` (Linux).
fn proc_stat(pid: u32) -> Option<(char, u64)> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // "pid (comm) state ppid ..."; comm may hold spaces and parentheses, so split after the last ')'
    let rest = &text[text.rfind(')')? + 1..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let state = fields.first()?.chars().next()?;
    let start = fields.get(19)?.parse().ok()?; // field 22 of the line, the 20th after comm
    Some((state, start))
}

/// A held lock; dropping it removes the file.
#[derive(Debug)]
pub struct Lock {
    path: PathBuf,
}

impl Lock {
    /// Lock `dir` (which must exist) for `command`, or refuse with a usage error (exit code 2)
    /// naming the lock file and its owner. A lock whose owner is gone is taken over, with a note.
    pub fn acquire(dir: &Path, command: &str) -> Result<Lock, StudyError> {
        let path = dir.join(LOCK);
        let me = Owner::me(command);
        let mut line = serde_json::to_string(&me)?;
        line.push('\n');
        for _ in 0..3 {
            match OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(mut f) => {
                    // the guard first, so that a failed write still removes the file
                    let lock = Lock { path };
                    f.write_all(line.as_bytes())
                        .and_then(|_| f.flush())
                        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", lock.path.display()))?;
                    signals::arm(&lock.path);
                    return Ok(lock);
                }
                Err(e) if e.kind() == ErrorKind::AlreadyExists => {}
                Err(e) => return Err(anyhow::anyhow!("cannot create the lock file {}: {e}", path.display()).into()),
            }
            let text = match std::fs::read_to_string(&path) {
                Ok(t) => t,
                Err(e) if e.kind() == ErrorKind::NotFound => continue, // just released: try again
                Err(e) => return Err(anyhow::anyhow!("cannot read the lock file {}: {e}", path.display()).into()),
            };
            let Ok(owner) = serde_json::from_str::<Owner>(&text) else {
                return Err(refuse(format!(
                    "{} is locked: {} exists but does not name its owner (a run may be starting); \
                     if no softswitch run writes into that folder, delete the file",
                    dir.display(),
                    path.display()
                ))
                .into());
            };
            let who = format!("`softswitch {}` (pid {} on {})", owner.command, owner.pid, owner.host);
            match owner.liveness() {
                Liveness::Alive => {
                    return Err(refuse(format!(
                        "{} is in use by {who}: it holds {}; wait for it to end or choose another --out",
                        dir.display(),
                        path.display()
                    ))
                    .into());
                }
                Liveness::Unknown => {
                    return Err(refuse(format!(
                        "{} is locked by {who}, which cannot be checked from {}; if it is no longer \
                         running, delete {} and run again",
                        dir.display(),
                        me.host,
                        path.display()
                    ))
                    .into());
                }
                Liveness::Gone => {
                    // remove it only if it is still the stale lock just read (another run may have
                    // taken it over meanwhile), then create ours
                    if std::fs::read_to_string(&path).is_ok_and(|t| t == text) {
                        eprintln!(
                            "note: {}: taking over the lock of {who}, which is no longer running",
                            path.display()
                        );
                        let _ = std::fs::remove_file(&path);
                    }
                }
            }
        }
        Err(refuse(format!("{} is in use: could not take its lock {}", dir.display(), path.display())).into())
    }

    /// Path of the lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        signals::disarm();
        let _ = std::fs::remove_file(&self.path);
    }
}

fn refuse(msg: String) -> anyhow::Error {
    anyhow::Error::new(UsageError(msg))
}

/// Remove the lock file when SIGINT, SIGTERM or SIGHUP ends the process.
///
/// The handler calls only async-signal-safe functions (`unlink`, `signal`, `raise`): it removes
/// the file, restores the signal's previous action and raises the signal again, so the process
/// ends as it would have without the handler. A signal the process ignores (`nohup`) stays
/// ignored. The three functions are declared here from the C library that std links anyway,
/// rather than adding a dependency for them.
#[cfg(unix)]
mod signals {
    use std::ffi::{CString, c_char, c_int};
    use std::os::unix::ffi::OsStrExt;
    use std::path::Path;
    use std::sync::atomic::{AtomicPtr, AtomicUsize, Ordering};

    // the same numbers on every Unix (POSIX.1, XSI)
    const SIGNALS: [c_int; 3] = [1, 2, 15]; // SIGHUP, SIGINT, SIGTERM
    const SIG_DFL: usize = 0;
    const SIG_IGN: usize = 1;
    const SIG_ERR: usize = usize::MAX;

    unsafe extern "C" {
        fn signal(signum: c_int, handler: usize) -> usize;
        fn raise(sig: c_int) -> c_int;
        fn unlink(path: *const c_char) -> c_int;
    }

    /// The lock file's path while a lock is held (a leaked `CString`), else null.
    static PATH: AtomicPtr<c_char> = AtomicPtr::new(std::ptr::null_mut());
    /// Each signal's action before `arm`.
    static PREVIOUS: [AtomicUsize; 3] =
        [AtomicUsize::new(SIG_DFL), AtomicUsize::new(SIG_DFL), AtomicUsize::new(SIG_DFL)];

    extern "C" fn on_signal(sig: c_int) {
        let p = PATH.swap(std::ptr::null_mut(), Ordering::SeqCst);
        let previous = SIGNALS.iter().position(|&s| s == sig).map_or(SIG_DFL, |i| PREVIOUS[i].load(Ordering::SeqCst));
        // SAFETY: `p` is null or a NUL-terminated string leaked by `arm` that only this swap
        // owns now; unlink, signal and raise are async-signal-safe.
        unsafe {
            if !p.is_null() {
                unlink(p);
            }
            signal(sig, previous);
            raise(sig);
        }
    }

    /// Remove `path` if one of the signals arrives.
    pub fn arm(path: &Path) {
        let Ok(c) = CString::new(path.as_os_str().as_bytes()) else { return };
        let old = PATH.swap(c.into_raw(), Ordering::SeqCst);
        if !old.is_null() {
            // SAFETY: `old` came from `CString::into_raw` in an earlier `arm`, and the swap took it
            drop(unsafe { CString::from_raw(old) });
        }
        for (i, &sig) in SIGNALS.iter().enumerate() {
            // SAFETY: `on_signal` has the C signature of a handler and is async-signal-safe
            let prev = unsafe { signal(sig, on_signal as extern "C" fn(c_int) as usize) };
            if prev == SIG_IGN {
                // SAFETY: restoring the ignored disposition
                unsafe { signal(sig, SIG_IGN) };
            }
            if prev != SIG_ERR && prev != on_signal as extern "C" fn(c_int) as usize {
                PREVIOUS[i].store(prev, Ordering::SeqCst);
            }
        }
    }

    /// Stop removing the file on a signal; restore the previous actions.
    pub fn disarm() {
        let old = PATH.swap(std::ptr::null_mut(), Ordering::SeqCst);
        if old.is_null() {
            return;
        }
        // SAFETY: as in `arm`
        drop(unsafe { CString::from_raw(old) });
        for (i, &sig) in SIGNALS.iter().enumerate() {
            // SAFETY: restores the action `arm` found
            unsafe { signal(sig, PREVIOUS[i].load(Ordering::SeqCst)) };
        }
    }
}

#[cfg(not(unix))]
mod signals {
    pub fn arm(_: &std::path::Path) {}
    pub fn disarm() {}
}
