//! SIGINT and SIGTERM: a long command stops at the next whole unit of work (a frame, a block of
//! sweep rows, a buffer of output), removes its temporary files and exits 130.
//!
//! This module is the library's half: a flag that the work loops poll ([`requested`], [`check`])
//! and the list of temporary files to remove. The front end owns the signal: the `prsviz`
//! binary installs a handler (ctrlc) that calls [`request`], and if the command has not ended
//! [`GRACE`] after the signal (a computation that does not poll) removes every temporary file
//! still registered ([`remove_temporary_files`]) and exits 130 itself. The library never
//! installs a handler and never prints.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

/// How long a command has to stop by itself after a signal.
pub const GRACE: Duration = Duration::from_secs(2);

/// The exit status of a command stopped by a signal (128 + SIGINT, as shells report it).
pub const EXIT_CODE: u8 = 130;

static REQUESTED: AtomicBool = AtomicBool::new(false);
/// How many stops have been asked: a call that saw it change while it ran may have skipped
/// work even after the stop was withdrawn ([`clear`]) by another caller.
static STOPS: AtomicU64 = AtomicU64::new(0);
static TEMPORARY: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
static CHILDREN: Mutex<Vec<u32>> = Mutex::new(Vec::new());

/// The error a command returns when it stopped on a signal; `main` turns it into exit 130.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("interrupted{detail}")]
pub struct Interrupted {
    /// What was done before it stopped, beginning with `: ` (or empty).
    pub detail: String,
}

impl Interrupted {
    pub fn new(done: impl AsRef<str>) -> Self {
        let done = done.as_ref();
        Self {
            detail: if done.is_empty() {
                String::new()
            } else {
                format!(": {done}")
            },
        }
    }
}

/// Asks every polling loop to stop; returns whether a stop had been asked already.
pub fn request() -> bool {
    STOPS.fetch_add(1, Ordering::SeqCst);
    REQUESTED.swap(true, Ordering::SeqCst)
}

/// The number of stops asked so far. A front end that runs several computations at once
/// (Python's threads) reads it before and after each: where it changed, the computation may
/// have skipped work after a stop that another caller then withdrew, so its result is not to
/// be used ([`crate::sweep::sweep_matrices`] leaves skipped poses zero, a check skipped
/// samples unexamined).
pub fn stops() -> u64 {
    STOPS.load(Ordering::SeqCst)
}

/// Withdraws a stop that has been dealt with, for a front end that goes on after it (Python,
/// after raising `KeyboardInterrupt`). The command line never does: it exits.
pub fn clear() {
    REQUESTED.store(false, Ordering::SeqCst);
}

/// Whether a signal asked the command to stop.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// `Err(Interrupted)` once a signal has asked to stop.
pub fn check(done: impl FnOnce() -> String) -> Result<(), Interrupted> {
    if requested() {
        Err(Interrupted::new(done()))
    } else {
        Ok(())
    }
}

/// An entry of one of the lists a signal's backstop acts on, removed from it on drop.
struct Registration<T: PartialEq + Clone + 'static> {
    list: &'static Mutex<Vec<T>>,
    item: T,
}

impl<T: PartialEq + Clone + 'static> Registration<T> {
    fn new(list: &'static Mutex<Vec<T>>, item: T) -> Self {
        if let Ok(mut l) = list.lock() {
            l.push(item.clone());
        }
        Self { list, item }
    }
}

impl<T: PartialEq + Clone + 'static> Drop for Registration<T> {
    fn drop(&mut self) {
        if let Ok(mut l) = self.list.lock()
            && let Some(i) = l.iter().position(|p| *p == self.item)
        {
            l.swap_remove(i);
        }
    }
}

/// A temporary file to remove if the process is stopped before it is renamed into place;
/// dropping the guard unregisters it.
pub struct TemporaryFile {
    _registration: Registration<PathBuf>,
}

impl TemporaryFile {
    pub fn register(path: &Path) -> Self {
        Self {
            _registration: Registration::new(&TEMPORARY, path.to_owned()),
        }
    }
}

/// A child process (ffmpeg) to end if the process is stopped before it has waited for it;
/// dropping the guard unregisters it.
pub struct ChildProcess {
    _registration: Registration<u32>,
}

impl ChildProcess {
    pub fn register(pid: u32) -> Self {
        Self {
            _registration: Registration::new(&CHILDREN, pid),
        }
    }
}

/// The child processes still registered, for a signal handler to end before it exits.
pub fn child_processes() -> Vec<u32> {
    CHILDREN.lock().map(|l| l.clone()).unwrap_or_default()
}

/// Removes every temporary file still registered (a signal handler's last act).
pub fn remove_temporary_files() {
    if let Ok(list) = TEMPORARY.lock() {
        for path in list.iter() {
            let _ = std::fs::remove_file(path);
        }
    }
}
