//! The CLI's error type: a one-line message and an exit code.

/// Exit code for bad arguments and bad input files (clap's usage errors use it too).
pub const EXIT_INPUT: u8 = 2;
/// Exit code for I/O failures and `--require-feasible` on an infeasible run.
pub const EXIT_FAILURE: u8 = 1;

/// A failure of a command: printed as `error: {message}` on stderr, then the process exits with `code`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CliError {
    /// Exit code.
    pub code: u8,
    /// One line, without the `error: ` prefix (empty: print nothing).
    pub message: String,
}

impl CliError {
    /// A bad argument or bad input (exit code 2). Newlines are folded so that the message stays on one line.
    pub fn input(message: impl Into<String>) -> Self {
        Self { code: EXIT_INPUT, message: one_line(message.into()) }
    }

    /// An I/O or runtime failure (exit code 1).
    pub fn failure(message: impl Into<String>) -> Self {
        Self { code: EXIT_FAILURE, message: one_line(message.into()) }
    }
}

/// A validation message (`--flag: ...`) is a bad-input error (exit code 2); I/O failures are built with
/// [`CliError::failure`].
impl From<String> for CliError {
    fn from(message: String) -> Self {
        Self::input(message)
    }
}

impl From<&str> for CliError {
    fn from(message: &str) -> Self {
        Self::input(message)
    }
}

/// Replaces line breaks (and the indentation after them) by `"; "` so that a message fits on one line.
fn one_line(message: String) -> String {
    if !message.contains('\n') {
        return message;
    }
    message.lines().map(str::trim).filter(|l| !l.is_empty()).collect::<Vec<_>>().join("; ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_folded_to_one_line() {
        assert_eq!(CliError::input("a\n  b\n\nc").message, "a; b; c");
        assert_eq!(CliError::failure("x").code, EXIT_FAILURE);
    }
}
