//! Mesa's complaint about a missing runtime folder, kept off the terminal without touching the
//! environment.
//!
//! Without `XDG_RUNTIME_DIR`, Mesa's device-selection layer (installed with lavapipe) prints
//! `error: XDG_RUNTIME_DIR is invalid or not set in the environment.` twice when the renderer
//! starts, which reads like a failure of a render that succeeded. The command line sets the
//! variable before it starts any thread; a Python interpreter has threads (a Jupyter kernel's
//! among them) that may read the environment at any moment, so changing it there is not sound.
//! Instead, while the renderer starts (once a process, about 0.3 s), standard error's
//! descriptor is pointed at a pipe, and what arrives is written back when it ends, less those
//! lines. Writes of other threads in that time arrive late, not lost (a writer that fills the
//! pipe waits for its drainer). A child process another thread starts in that time inherits
//! the pipe as its standard error: what it writes until 0.1 s after the start arrives too, and
//! its writes after that fail (EPIPE, or SIGPIPE where the child does not ignore it: a window of
//! 0.3 s once a process). Nothing changes when the variable names a folder.

use std::io::{Read, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// The line Mesa prints (libwayland-client's, through the device-selection layer).
const COMPLAINT: &str = "error: XDG_RUNTIME_DIR is invalid or not set in the environment.";

/// Whether `XDG_RUNTIME_DIR` names a folder (then there is nothing to hide).
fn runtime_dir_is_set() -> bool {
    std::env::var_os("XDG_RUNTIME_DIR")
        .filter(|v| !v.is_empty())
        .is_some_and(|v| std::path::Path::new(&v).is_dir())
}

/// Runs `f` (the renderer's start) with Mesa's complaint left out of standard error.
pub fn without_runtime_dir_complaint<T>(f: impl FnOnce() -> T) -> T {
    if runtime_dir_is_set() {
        return f();
    }
    // Standard error is pointed back when the capture drops, after `f` (or its panic).
    let _capture = Capture::start();
    f()
}

/// Standard error pointed at a pipe, drained by a thread of its own (so that no writer ever
/// blocks on a full pipe), until the capture drops: then it is pointed back and what came is
/// written, less Mesa's complaint.
struct Capture {
    saved_stderr: libc::c_int,
    done: Arc<AtomicBool>,
    drainer: Option<std::thread::JoinHandle<Vec<u8>>>,
}

impl Capture {
    fn start() -> Option<Self> {
        let mut fds = [0 as libc::c_int; 2];
        // SAFETY: plain descriptor calls on descriptors this function owns. O_CLOEXEC keeps
        // both ends out of children (descriptor 2 itself, made by `dup2`, is inherited, as a
        // standard error must be). Only the read end is non-blocking: a writer that fills the
        // pipe waits for the drainer, and loses nothing.
        if unsafe { libc::pipe2(fds.as_mut_ptr(), libc::O_CLOEXEC) } != 0 {
            return None;
        }
        let (read_fd, write_fd) = (fds[0], fds[1]);
        // SAFETY: as above, on the read end this function owns.
        unsafe {
            let flags = libc::fcntl(read_fd, libc::F_GETFL);
            libc::fcntl(read_fd, libc::F_SETFL, flags | libc::O_NONBLOCK);
        }
        // SAFETY: as above.
        let saved_stderr = unsafe { libc::fcntl(2, libc::F_DUPFD_CLOEXEC, 3) };
        if saved_stderr < 0 {
            // SAFETY: both ends are ours.
            unsafe {
                libc::close(read_fd);
                libc::close(write_fd);
            }
            return None;
        }
        let done = Arc::new(AtomicBool::new(false));
        let drainer = {
            let done = done.clone();
            // SAFETY: `read_fd` is ours and moves into the file, which closes it.
            let mut pipe =
                unsafe { <std::fs::File as std::os::fd::FromRawFd>::from_raw_fd(read_fd) };
            std::thread::Builder::new()
                .name("prsviz-stderr".into())
                .spawn(move || {
                    let mut captured = Vec::new();
                    let mut buf = [0u8; 4096];
                    let mut finished_at = None;
                    loop {
                        let finished = done.load(Ordering::SeqCst);
                        if finished && finished_at.is_none() {
                            finished_at = Some(std::time::Instant::now());
                        }
                        // After the end, a child that another thread started meanwhile may
                        // still hold the pipe and write on: what it wrote is read for at most
                        // 0.1 s more, then the pipe is closed (its further writes fail).
                        if finished_at.is_some_and(|t| t.elapsed().as_millis() > 100) {
                            break;
                        }
                        match pipe.read(&mut buf) {
                            Ok(0) => break,
                            Ok(n) => captured.extend_from_slice(&buf[..n]),
                            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                                // Empty: after the end, everything written has been read.
                                if finished {
                                    break;
                                }
                                std::thread::sleep(std::time::Duration::from_millis(5));
                            }
                            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                            Err(_) => break,
                        }
                    }
                    captured
                })
                .ok()
        };
        let Some(drainer) = drainer else {
            // SAFETY: both are ours.
            unsafe {
                libc::close(saved_stderr);
                libc::close(write_fd);
            }
            return None;
        };
        // SAFETY: `dup2` replaces descriptor 2 atomically; `write_fd` is then closed, the pipe
        // held open by descriptor 2 alone.
        unsafe {
            libc::dup2(write_fd, 2);
            libc::close(write_fd);
        }
        Some(Self {
            saved_stderr,
            done,
            drainer: Some(drainer),
        })
    }
}

impl Drop for Capture {
    /// Points standard error back and writes what came meanwhile, less Mesa's complaint.
    fn drop(&mut self) {
        let Some(drainer) = self.drainer.take() else {
            return;
        };
        // SAFETY: `saved_stderr` is ours; after `dup2` descriptor 2 is the terminal's again.
        unsafe {
            libc::dup2(self.saved_stderr, 2);
            libc::close(self.saved_stderr);
        }
        self.done.store(true, Ordering::SeqCst);
        let captured = drainer.join().unwrap_or_default();
        let text = String::from_utf8_lossy(&captured);
        let kept: String = text
            .split_inclusive('\n')
            .filter(|line| line.trim_end() != COMPLAINT)
            .collect();
        if !kept.is_empty() {
            let _ = std::io::stderr().write_all(kept.as_bytes());
        }
    }
}
