//! The `prsviz` binary: parses the command line, runs it, prints any error once with its causes.
//! Exit status: 0 on success, 1 on an error, 130 when SIGINT or SIGTERM stopped it.

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = prsviz::cli::Cli::parse();
    if prsviz::cli::Command::uses_gpu(cli.command.as_ref()) {
        // Before any thread starts: it sets an environment variable.
        prsviz::runtime_dir::ensure();
    }
    let is_window = matches!(cli.command, None | Some(prsviz::cli::Command::View(_)));
    // The window closes on a signal as any program does; the other commands stop cleanly.
    if !is_window && let Err(e) = prsviz::interrupt::install() {
        eprintln!("warning: cannot handle SIGINT and SIGTERM: {e}");
    }
    match prsviz::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            if prsviz::output::is_interrupted(&e) {
                ExitCode::from(prsviz::interrupt::EXIT_CODE)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}
