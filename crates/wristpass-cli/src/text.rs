//! User strings echoed to the terminal or into plots (titles, names in error messages) go through
//! [`printable`], so that an ANSI escape sequence or a control character in a file cannot drive the
//! user's terminal.

/// `text` with every control character (C0, DEL, C1: ESC among them) and every bidirectional override
/// written as a visible `\u{XX}` escape; everything else unchanged.
pub fn printable(text: &str) -> String {
    if !text.chars().any(is_unsafe) {
        return text.to_string();
    }
    let mut out = String::with_capacity(text.len() + 16);
    for c in text.chars() {
        if is_unsafe(c) {
            out.push_str(&format!("\\u{{{:x}}}", u32::from(c)));
        } else {
            out.push(c);
        }
    }
    out
}

/// Writes `line` and a newline to stdout, each of its lines through [`printable`] (a file name or a path
/// with an escape sequence cannot drive the terminal).
///
/// # Errors
/// An I/O error (exit 1) naming stdout, e.g. a full disk (`> /dev/full`): `println!` would panic there. (A
/// closed pipe ends the process by SIGPIPE first: `main` restores its default action, except for `serve`,
/// which gets the EPIPE error here and still reports how its session ended.)
pub fn write_line(line: std::fmt::Arguments<'_>) -> Result<(), crate::error::CliError> {
    use std::io::Write;
    let text = line.to_string();
    let mut out = std::io::stdout().lock();
    let mut write = || -> std::io::Result<()> {
        for (i, piece) in text.split('\n').enumerate() {
            if i > 0 {
                out.write_all(b"\n")?;
            }
            out.write_all(printable(piece).as_bytes())?;
        }
        out.write_all(b"\n")?;
        out.flush()
    };
    write().map_err(|e| crate::error::CliError::failure(format!("cannot write to stdout: {e}")))
}

/// `println!` for the commands: through [`write_line`], returning its error with `?`.
#[macro_export]
macro_rules! say {
    () => {
        $crate::text::write_line(format_args!(""))?
    };
    ($($arg:tt)*) => {
        $crate::text::write_line(format_args!($($arg)*))?
    };
}

fn is_unsafe(c: char) -> bool {
    c.is_control() || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_are_made_visible() {
        assert_eq!(printable("Fig. 10 — θ"), "Fig. 10 — θ");
        assert_eq!(printable("a\u{1b}[31mred\u{7}"), "a\\u{1b}[31mred\\u{7}");
        assert_eq!(printable("x\ny\u{202e}"), "x\\u{a}y\\u{202e}");
        assert_eq!(printable("\u{9b}2J"), "\\u{9b}2J");
    }
}
