//! `wristpass`: the command-line tool of the wristpass project (see `docs/cli.md`).

use std::process::ExitCode;

use clap::Parser;
use wristpass_cli::{dispatch, Cli};

/// Rust ignores SIGPIPE, so printing into a closed pipe (`wristpass robots | head -1`) would panic. Unix
/// tools end quietly there instead: restore the default disposition.
fn restore_default_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first in `main`, before any other thread exists; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// `serve` must report how the session ended even when its stdout is a closed pipe: a write there then
/// fails with EPIPE (and the ending goes to stderr) instead of killing the process mid-session.
fn ignore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called in `main` before any other thread exists; SIG_IGN is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_IGN);
    }
}

fn main() -> ExitCode {
    restore_default_sigpipe();
    let cli = Cli::parse();
    if matches!(cli.command, wristpass_cli::Command::Serve(_)) {
        ignore_sigpipe();
    }
    // SIGINT / SIGTERM: remove the temporary output directory in flight, exit 130 / 143 (docs/cli.md);
    // `serve` handles them itself (it brakes the robot first).
    if !cli.command.handles_signals() {
        if let Err(e) = wristpass_cli::outdir::install_signal_cleanup() {
            eprintln!("warning: no cleanup on SIGINT/SIGTERM: {e}");
        }
    }
    match dispatch(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if !e.message.is_empty() {
                // The message may quote user input: no terminal escapes get through.
                eprintln!("error: {}", wristpass_cli::text::printable(&e.message));
            }
            ExitCode::from(e.code)
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    #[test]
    fn cli_definition_is_consistent() {
        wristpass_cli::Cli::command().debug_assert();
    }
}
