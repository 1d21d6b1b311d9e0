//! The `prsviz` binary: parses the command line, runs it, prints any error once with its causes.
//! Exit status: 0 on success, 1 on an error, 130 when SIGINT or SIGTERM stopped it.

use std::process::ExitCode;

use clap::Parser;
use prsviz_core::interrupt;

/// SIGINT and SIGTERM raise the library's stop flag, which the work loops poll; a command that
/// has not stopped [`interrupt::GRACE`] later (one that does not poll, or is blocked writing to
/// ffmpeg) has its child processes killed and its temporary files removed, and exits 130 here.
/// `PRSVIZ_SIGNAL_GRACE_SECS` sets another grace: the tests give minutes, so that a loaded
/// machine's slow step is not taken for a command that does not stop.
/// Whether the process's exit has been claimed, by `main` returning or by the signal's backstop:
/// two threads in `exit` at once run its handlers (the Vulkan driver's among them) together,
/// which killed the process by a signal instead of exiting 130 (seen under load: a test).
static EXIT_CLAIMED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Claims the exit; false when the other side has claimed it already.
fn claim_exit() -> bool {
    !EXIT_CLAIMED.swap(true, std::sync::atomic::Ordering::SeqCst)
}

fn install_signal_handler() -> Result<(), ctrlc::Error> {
    let grace = signal_grace();
    ctrlc::set_handler(move || {
        if interrupt::request() {
            return;
        }
        std::thread::sleep(grace);
        // `main` is exiting already: it says how the command ended.
        if !claim_exit() {
            return;
        }
        for pid in interrupt::child_processes() {
            if let Ok(pid) = libc::pid_t::try_from(pid) {
                // SAFETY: kill(2) with a process id and a signal number has no memory effects.
                unsafe { libc::kill(pid, libc::SIGKILL) };
            }
        }
        interrupt::remove_temporary_files();
        eprintln!("error: interrupted; no partial file was left behind");
        // At once, without the exit handlers: the command's threads (the renderer's, a
        // writer's) are still running, and the Vulkan driver's handlers tearing it down under
        // them killed the process by a signal now and then (a test, under load). Nothing is
        // left to flush: the message above is unbuffered, and a partial output is not wanted.
        // SAFETY: _exit(2) ends the process; it touches no memory of ours.
        unsafe { libc::_exit(i32::from(interrupt::EXIT_CODE)) };
    })
}

/// The grace a command has to stop after a signal: `PRSVIZ_SIGNAL_GRACE_SECS` if it is set to a
/// number of seconds (0 to a day), else [`interrupt::GRACE`]; another value is named in a
/// warning and the default kept.
fn signal_grace() -> std::time::Duration {
    let Some(text) = std::env::var_os("PRSVIZ_SIGNAL_GRACE_SECS") else {
        return interrupt::GRACE;
    };
    match text.to_str().and_then(|t| t.trim().parse::<f64>().ok()) {
        Some(secs) if (0.0..=86_400.0).contains(&secs) => std::time::Duration::from_secs_f64(secs),
        _ => {
            eprintln!(
                "warning: PRSVIZ_SIGNAL_GRACE_SECS = {text:?} is not a number of seconds from 0 \
                 to 86400; the grace after a signal stays {} s",
                interrupt::GRACE.as_secs_f64()
            );
            interrupt::GRACE
        }
    }
}

fn main() -> ExitCode {
    let cli = prsviz::cli::Cli::parse();
    if prsviz::cli::Command::uses_gpu(cli.command.as_ref()) {
        // Before any thread starts: it sets an environment variable.
        prsviz_render::runtime_dir::ensure();
    }
    let is_window = matches!(cli.command, None | Some(prsviz::cli::Command::View(_)));
    // The window closes on a signal as any program does; the other commands stop cleanly.
    if !is_window && let Err(e) = install_signal_handler() {
        eprintln!("warning: cannot handle SIGINT and SIGTERM: {e}");
    }
    let code = match prsviz::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            // Stopped by a signal: the error says so, or a stop was asked and the work failed
            // on it where the error lost its type (an encoder's I/O error keeps only the
            // message).
            if prsviz_core::output::is_interrupted(&e) || interrupt::requested() {
                ExitCode::from(interrupt::EXIT_CODE)
            } else {
                ExitCode::FAILURE
            }
        }
    };
    // The backstop is exiting (130, its temporary files removed): it alone exits.
    if !claim_exit() {
        loop {
            std::thread::park();
        }
    }
    code
}
