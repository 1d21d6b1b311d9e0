//! The `prsviz` binary: parses the command line, runs it, prints any error once with its causes.
//! Exit status: 0 on success, 1 on an error, 130 when SIGINT or SIGTERM stopped it.

use std::process::ExitCode;

use clap::Parser;
use prsviz_core::interrupt;

/// SIGINT and SIGTERM raise the library's stop flag, which the work loops poll; a command that
/// has not stopped [`interrupt::GRACE`] later (one that does not poll, or is blocked writing to
/// ffmpeg) has its child processes killed and its temporary files removed, and exits 130 here.
fn install_signal_handler() -> Result<(), ctrlc::Error> {
    ctrlc::set_handler(|| {
        if interrupt::request() {
            return;
        }
        std::thread::sleep(interrupt::GRACE);
        for pid in interrupt::child_processes() {
            if let Ok(pid) = libc::pid_t::try_from(pid) {
                // SAFETY: kill(2) with a process id and a signal number has no memory effects.
                unsafe { libc::kill(pid, libc::SIGKILL) };
            }
        }
        interrupt::remove_temporary_files();
        eprintln!("error: interrupted; no partial file was left behind");
        std::process::exit(i32::from(interrupt::EXIT_CODE));
    })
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
    match prsviz::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            if prsviz_core::output::is_interrupted(&e) {
                ExitCode::from(interrupt::EXIT_CODE)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}
