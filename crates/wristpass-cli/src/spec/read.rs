//! Trajectory files, reading: the size cap, the TOML parse, and the `FILE:LINE:COL: `field`` locations of
//! every message (the field path of a TOML error is recovered from the enclosing table header and key).

use std::fmt::Display;
use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;

use crate::error::CliError;

/// Largest trajectory or coefficients file read (bytes): a real file is a few kB; `/dev/zero` fails fast.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// The text of an input file and how to name it in messages.
#[derive(Clone, Debug)]
pub struct Source {
    /// Name used in messages (the path as given, or `builtin:NAME.toml`).
    pub name: String,
    /// The file's text.
    pub text: String,
    /// Directory against which relative paths in the file are resolved (`None`: the working directory).
    pub dir: Option<PathBuf>,
}

/// Reads a regular UTF-8 text file of at most [`MAX_FILE_BYTES`] (never more is read).
///
/// A FIFO, a device (`/dev/zero`) or a directory is refused before anything is read: opening a FIFO
/// without a writer would wait for ever. On Unix the file is opened without blocking and its type is
/// checked on the open descriptor, so a path swapped for a FIFO after a check cannot hang either.
///
/// # Errors
/// The I/O error, or a message giving the limit or saying that it is not a regular file.
pub fn read_capped(path: &Path) -> Result<String, String> {
    use std::io::Read;
    let not_regular = || "not a regular file (a FIFO, a pipe, a device or a directory is not read)".to_string();
    // Checked before opening, so that a device is never opened, and again on the open descriptor.
    if !std::fs::metadata(path).map_err(|e| e.to_string())?.is_file() {
        return Err(not_regular());
    }
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path).map_err(|e| e.to_string())?;
    if !file.metadata().map_err(|e| e.to_string())?.is_file() {
        return Err(not_regular());
    }
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes).map_err(|e| e.to_string())?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(format!("larger than the limit of {MAX_FILE_BYTES} bytes (a trajectory file is a few kB)"));
    }
    String::from_utf8(bytes).map_err(|e| format!("not UTF-8 text: {e}"))
}

impl Source {
    /// Parses the text as the TOML document `T`; a syntax or schema error names the line and the field.
    ///
    /// # Errors
    /// A one-line input error naming the file, line, column and, when it can be told, the field.
    pub fn parse<T: DeserializeOwned>(&self) -> Result<T, CliError> {
        toml::from_str(&self.text).map_err(|e| self.toml_error(&e))
    }

    /// Reads `path` (UTF-8).
    ///
    /// # Errors
    /// An input error naming the file when it cannot be read.
    pub fn read(path: &Path) -> Result<Self, CliError> {
        let text = read_capped(path)
            .map_err(|e| CliError::input(format!("{}: cannot read the trajectory file: {e}", path.display())))?;
        Ok(Self { name: path.display().to_string(), text, dir: path.parent().map(Path::to_path_buf) })
    }

    /// 1-based line and column (in characters) of byte `offset`.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = self.text.get(..offset).unwrap_or(&self.text);
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let col = before.get(line_start..).map_or(0, |s| s.chars().count()) + 1;
        (line, col)
    }

    fn location(&self, span: Option<&Range<usize>>) -> String {
        match span {
            Some(span) => {
                let (line, col) = self.line_col(span.start);
                format!("{}:{line}:{col}", self.name)
            }
            None => self.name.clone(),
        }
    }

    /// `NAME:LINE:COL: `field`: message`.
    pub fn error(&self, span: &Range<usize>, field: &str, message: impl Display) -> CliError {
        CliError::input(format!("{}: `{field}`: {message}", self.location(Some(span))))
    }

    /// A TOML syntax or schema error, with the field path guessed from the enclosing table header and key.
    fn toml_error(&self, e: &toml::de::Error) -> CliError {
        let span = e.span();
        let location = self.location(span.as_ref());
        let message = e.message().trim();
        // A missing field is reported at its table: the key on that line is not the culprit.
        let path = span.and_then(|s| self.field_path_at(s.start, !message.starts_with("missing field")));
        match path {
            Some(path) => CliError::input(format!("{location}: `{path}`: {message}")),
            None => CliError::input(format!("{location}: {message}")),
        }
    }

    /// The dotted path of the key at byte `offset`: the last table header before it (`[[segments]]` headers
    /// are counted, giving `segments[N]`) and the key on that line, if any.
    fn field_path_at(&self, offset: usize, with_key: bool) -> Option<String> {
        let (line, _) = self.line_col(offset);
        let lines: Vec<&str> = self.text.lines().collect();
        let current = lines.get(line.checked_sub(1)?)?;
        let header_of = |l: &str| -> Option<(String, bool)> {
            let t = l.split('#').next().unwrap_or("").trim();
            if let Some(inner) = t.strip_prefix("[[").and_then(|r| r.strip_suffix("]]")) {
                Some((inner.trim().to_string(), true))
            } else {
                t.strip_prefix('[').and_then(|r| r.strip_suffix(']')).map(|inner| (inner.trim().to_string(), false))
            }
        };
        let mut table: Option<String> = None;
        for index in (0..line).rev() {
            let Some((name, is_array)) = lines.get(index).and_then(|l| header_of(l)) else { continue };
            table = Some(if is_array {
                let count = lines[..=index].iter().filter(|l| header_of(l) == Some((name.clone(), true))).count();
                format!("{name}[{}]", count.saturating_sub(1))
            } else {
                name
            });
            break;
        }
        let key = if !with_key || header_of(current).is_some() {
            None
        } else {
            let code = current.split('#').next().unwrap_or("");
            let key = code.split('=').next().filter(|_| code.contains('=')).map(str::trim);
            key.filter(|k| !k.is_empty() && !k.contains('[') && !k.contains('{')).map(str::to_string)
        };
        match (table, key) {
            (Some(t), Some(k)) => Some(format!("{t}.{k}")),
            (Some(t), None) => Some(t),
            (None, Some(k)) => Some(k),
            (None, None) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn source(text: &str) -> Source {
        Source { name: "t.toml".into(), text: text.into(), dir: None }
    }

    #[test]
    fn field_paths_from_positions() {
        let s = source("robot = 1\n[limits]\njoint_velocity = 3\n[[segments]]\nkind = 1\n[[segments]]\nto = [1]\n");
        let at = |needle: &str| s.field_path_at(s.text.find(needle).unwrap(), true);
        assert_eq!(at("1\n[limits]").as_deref(), Some("robot"));
        assert_eq!(at("3").as_deref(), Some("limits.joint_velocity"));
        assert_eq!(at("kind").as_deref(), Some("segments[0].kind"));
        assert_eq!(at("[1]").as_deref(), Some("segments[1].to"));
        assert_eq!(s.line_col(s.text.find("3").unwrap()), (3, 18));
        assert_eq!(s.field_path_at(s.text.find("kind").unwrap(), false).as_deref(), Some("segments[0]"));
        assert_eq!(s.field_path_at(0, false), None);
    }
}
