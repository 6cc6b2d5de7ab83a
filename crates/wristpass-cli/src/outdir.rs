//! All-or-nothing output directories, shared by `run`, `campaign` and `tune`.
//!
//! A command writes its files into a temporary directory `.{NAME}.wristpass-tmp-{PID}` next to the target
//! `NAME`, then renames it onto the target. The previous result is moved aside to
//! `.{NAME}.wristpass-old-{PID}` only for the instant of the swap, and put back if the swap fails, so a
//! failure at any point (full disk, bad plot, signal) leaves the previous result as it was.
//!
//! * Every directory the tool writes holds a marker file, [`MARKER`], naming the command. A non-empty
//!   target is replaced only if it has the marker of the same command and nothing but that command's files:
//!   a user's own `records.csv` is never replaced.
//! * SIGINT and SIGTERM remove the temporaries in flight ([`install_signal_cleanup`], called by the
//!   binary), then the process exits with 128 + the signal number (130, 143).
//! * SIGKILL cannot be caught: the next run towards the same parent directory sweeps the temporaries of
//!   processes that no longer exist ([`OutputDir::begin`]).

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::error::CliError;

/// The marker file in every output directory the tool writes; its content is `wristpass COMMAND`.
pub const MARKER: &str = ".wristpass-output";

/// Infix of the temporary directory names (`.{NAME}{TMP_INFIX}{PID}`).
const TMP_INFIX: &str = ".wristpass-tmp-";
/// Infix of the previous result while it is moved aside (`.{NAME}{OLD_INFIX}{PID}`).
const OLD_INFIX: &str = ".wristpass-old-";

/// What the signal handler removes: the temporary directories of this process that are not committed yet
/// (with their contents), and the directories it created for them (deepest first, each only if empty).
/// Locked for the whole swap so that a signal never interrupts it half-way.
static IN_FLIGHT: Mutex<InFlight> = Mutex::new(InFlight { temporaries: Vec::new(), created: Vec::new() });

struct InFlight {
    temporaries: Vec<PathBuf>,
    created: Vec<PathBuf>,
}

impl InFlight {
    fn forget(&mut self, out: &OutputDir) {
        self.temporaries.retain(|p| p != &out.tmp);
        self.created.retain(|p| !out.created.contains(p));
    }
}

/// Removes the directories `created` (deepest first) that are empty: one a concurrent command wrote its own
/// output into, or a user filled meanwhile, stays.
fn remove_created(created: &[PathBuf]) {
    for dir in created {
        let _ = fs::remove_dir(dir);
    }
}

/// `dir` without a trailing separator (`out/` is `out`, so that a symlink or a file named `out` is seen as
/// such, not followed).
fn normalized(dir: &Path) -> PathBuf {
    let path: PathBuf = dir.components().collect();
    if path.as_os_str().is_empty() {
        dir.to_path_buf()
    } else {
        path
    }
}

/// The largest marker read (its text is `wristpass COMMAND`).
const MARKER_MAX_BYTES: u64 = 256;

/// What a command writes: its name (in the marker) and every file it may write.
#[derive(Clone, Copy, Debug)]
pub struct Outputs {
    /// The command, e.g. `run`.
    pub command: &'static str,
    /// Every file name the command may write into the directory (the marker excepted).
    pub files: &'static [&'static str],
}

fn parent_of(dir: &Path) -> &Path {
    dir.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

fn base_of(dir: &Path) -> String {
    dir.file_name().map_or_else(|| "out".to_string(), |n| n.to_string_lossy().into_owned())
}

fn marker_text(command: &str) -> String {
    format!("wristpass {command}\n")
}

/// Checks that `dir` can receive the outputs of `outputs.command`: missing, empty, or a previous output
/// of the same command (its marker, and none but its files). `flag` names the option in messages.
///
/// # Errors
/// An input error (exit 2) when `dir` is not a directory or holds anything the tool did not write; an
/// I/O error (exit 1) when it cannot be listed.
pub fn check(flag: &str, dir: &Path, outputs: Outputs) -> Result<(), CliError> {
    let dir = &normalized(dir);
    if dir.file_name().is_none() {
        // `.`, `..` or `/`: the result would be swapped in for the working directory (or its parent) itself.
        return Err(CliError::input(format!(
            "{flag}: `{}` does not name a directory of its own; give one, e.g. `{flag} results`",
            dir.display()
        )));
    }
    let meta = match fs::symlink_metadata(dir) {
        Ok(meta) => meta,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(CliError::input(format!("{flag}: cannot use `{}`: {e}", dir.display()))),
    };
    if !meta.is_dir() {
        return Err(CliError::input(format!("{flag}: `{}` exists and is not a directory", dir.display())));
    }
    let list_error = |e: std::io::Error| CliError::failure(format!("{flag}: cannot list `{}`: {e}", dir.display()));
    let mut names = Vec::new();
    for entry in fs::read_dir(dir).map_err(list_error)? {
        let entry = entry.map_err(list_error)?;
        let is_file = entry.file_type().is_ok_and(|t| t.is_file());
        names.push((entry.file_name().to_string_lossy().into_owned(), is_file));
    }
    if names.is_empty() {
        return Ok(());
    }
    let refuse = |why: String| {
        CliError::input(format!(
            "{flag}: `{}` already exists and {why}; refusing to replace it (choose another directory or empty it)",
            dir.display()
        ))
    };
    // A regular file only (a FIFO or a link to /dev/zero is not read), and no more than a marker holds.
    let marker = if names.iter().any(|(n, is_file)| n == MARKER && *is_file) {
        use std::io::Read;
        let mut text = String::new();
        let read = fs::File::open(dir.join(MARKER)).and_then(|f| f.take(MARKER_MAX_BYTES).read_to_string(&mut text));
        if read.is_ok() {
            text
        } else {
            String::new()
        }
    } else {
        String::new()
    };
    if marker != marker_text(outputs.command) {
        let first = names.iter().map(|(n, _)| n.as_str()).find(|n| *n != MARKER).unwrap_or(MARKER);
        let owner = marker.trim();
        return Err(refuse(if owner.is_empty() {
            format!("holds `{}`, but it was not written by `wristpass {}` (no {MARKER} marker)", first, outputs.command)
        } else {
            format!("was written by `{owner}`, not by `wristpass {}`", outputs.command)
        }));
    }
    if let Some((name, _)) =
        names.iter().find(|(n, is_file)| !is_file || (n != MARKER && !outputs.files.contains(&n.as_str())))
    {
        return Err(refuse(format!("holds `{name}`, which is not a `wristpass {}` output", outputs.command)));
    }
    Ok(())
}

/// A temporary output directory being filled; [`OutputDir::commit`] renames it onto the target. Dropped
/// without commit, it removes the temporary directory and the ancestors it created.
#[derive(Debug)]
pub struct OutputDir {
    flag: String,
    target: PathBuf,
    tmp: PathBuf,
    old: PathBuf,
    /// The ancestors of the target this command created, deepest first (removed again on failure, each
    /// only while empty).
    created: Vec<PathBuf>,
    outputs: Outputs,
    committed: bool,
}

impl OutputDir {
    /// Checks the target again ([`check`]), sweeps the stale temporaries of dead processes next to it,
    /// creates the missing parents and the temporary directory with its marker.
    ///
    /// # Errors
    /// As [`check`]; an I/O error (exit 1) when a directory cannot be created.
    pub fn begin(flag: &str, dir: &Path, outputs: Outputs) -> Result<Self, CliError> {
        let dir = &normalized(dir);
        if dir.file_name().is_some() {
            // Swept first: a previous result put back by the sweep is then checked like any other.
            let parent = parent_of(dir);
            if parent.exists() {
                sweep_stale(parent, &base_of(dir));
            }
        }
        check(flag, dir, outputs)?;
        let (parent, base) = (parent_of(dir), base_of(dir));
        let io = |what: &str, path: &Path, e: std::io::Error| {
            CliError::failure(format!("{flag} `{}`: cannot {what} `{}`: {e}", dir.display(), path.display()))
        };
        let mut created = Vec::new();
        let mut missing = Some(parent);
        while let Some(p) = missing.filter(|p| !p.as_os_str().is_empty() && fs::symlink_metadata(p).is_err()) {
            created.push(p.to_path_buf());
            missing = p.parent();
        }
        if !created.is_empty() {
            fs::create_dir_all(parent).map_err(|e| io("create", parent, e))?;
        }
        let pid = std::process::id();
        let out = Self {
            flag: flag.to_string(),
            target: dir.to_path_buf(),
            tmp: parent.join(format!(".{base}{TMP_INFIX}{pid}")),
            old: parent.join(format!(".{base}{OLD_INFIX}{pid}")),
            created,
            outputs,
            committed: false,
        };
        if let Ok(mut list) = IN_FLIGHT.lock() {
            list.temporaries.push(out.tmp.clone());
            list.created.extend(out.created.iter().cloned());
        }
        let _ = fs::remove_dir_all(&out.tmp);
        fs::create_dir(&out.tmp).map_err(|e| io("create", &out.tmp, e))?;
        fs::write(out.tmp.join(MARKER), marker_text(outputs.command))
            .map_err(|e| io("write", &out.tmp.join(MARKER), e))?;
        Ok(out)
    }

    /// The temporary directory to write the files into.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// `path().join(name)`.
    pub fn file(&self, name: &str) -> PathBuf {
        self.tmp.join(name)
    }

    /// The final directory.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// An I/O error (exit 1) about this output, e.g. a file that could not be written.
    pub fn failure(&self, message: impl std::fmt::Display) -> CliError {
        CliError::failure(format!("{} `{}`: {message}", self.flag, self.target.display()))
    }

    /// Renames the temporary directory onto the target, replacing a previous result of the same command.
    /// The target is checked again first: something written there since [`OutputDir::begin`] (by the user,
    /// or another command) is never replaced; this result is then kept next to it, under a name given in
    /// the error.
    ///
    /// # Errors
    /// An input error (exit 2) when the target no longer passes [`check`]; an I/O error (exit 1); the
    /// previous result is then left in place.
    pub fn commit(mut self) -> Result<(), CliError> {
        // Held for the whole swap: the signal handler waits, so the swap is never cut in half.
        let mut list = IN_FLIGHT.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Err(e) = check(&self.flag, &self.target, self.outputs) {
            let kept = self.keep_aside();
            if kept.is_some() {
                self.committed = true;
                list.forget(&self);
            }
            drop(list);
            let where_ = kept.map_or_else(
                || "this run's result is lost".to_string(),
                |p| format!("this run's result is kept in `{}`", p.display()),
            );
            return Err(CliError::input(format!("{} (it changed during the run; {where_})", e.message)));
        }
        let result = self.swap();
        if result.is_ok() {
            self.committed = true;
            list.forget(&self);
        }
        drop(list);
        result.map_err(|e| self.failure(e))
    }

    /// Renames the finished temporary directory to a visible name next to the target,
    /// `NAME.wristpass-PID` (not one the sweep of stale temporaries removes); `None` if that fails.
    fn keep_aside(&self) -> Option<PathBuf> {
        let kept = parent_of(&self.target).join(format!("{}.wristpass-{}", base_of(&self.target), std::process::id()));
        (fs::symlink_metadata(&kept).is_err() && fs::rename(&self.tmp, &kept).is_ok()).then_some(kept)
    }

    fn swap(&self) -> Result<(), String> {
        let moved_aside = fs::symlink_metadata(&self.target).is_ok();
        if moved_aside {
            fs::rename(&self.target, &self.old).map_err(|e| format!("cannot move the previous result aside: {e}"))?;
        }
        if let Err(e) = fs::rename(&self.tmp, &self.target) {
            if moved_aside {
                let _ = fs::rename(&self.old, &self.target);
            }
            return Err(format!("cannot rename `{}` onto it: {e}", self.tmp.display()));
        }
        if moved_aside {
            let _ = fs::remove_dir_all(&self.old);
        }
        Ok(())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        let _ = fs::remove_dir_all(&self.tmp);
        remove_created(&self.created);
        if let Ok(mut list) = IN_FLIGHT.lock() {
            list.forget(self);
        }
    }
}

/// Whether process `pid` still exists (a process we may not signal exists too).
fn alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    #[cfg(unix)]
    {
        let Ok(pid) = libc::pid_t::try_from(pid) else { return false };
        // SAFETY: signal 0 only checks whether the process exists; nothing is sent.
        let r = unsafe { libc::kill(pid, 0) };
        r == 0 || std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
    }
    #[cfg(not(unix))]
    {
        true
    }
}

/// Removes `.{base}.wristpass-tmp-PID` directories of dead processes in `parent` (only those holding the
/// marker, or empty: nothing the tool did not write). A stale `.{base}.wristpass-old-PID` is a previous
/// result caught mid-swap: it is put back if the target is missing, removed otherwise.
pub fn sweep_stale(parent: &Path, base: &str) {
    let Ok(entries) = fs::read_dir(parent) else { return };
    let tmp_prefix = format!(".{base}{TMP_INFIX}");
    let old_prefix = format!(".{base}{OLD_INFIX}");
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let path = entry.path();
        let stale = |prefix: &str| {
            name.strip_prefix(prefix).and_then(|pid| pid.parse::<u32>().ok()).is_some_and(|pid| !alive(pid))
        };
        if stale(&tmp_prefix) {
            let ours = path.join(MARKER).is_file() || fs::read_dir(&path).is_ok_and(|mut d| d.next().is_none());
            if ours {
                let _ = fs::remove_dir_all(&path);
            }
        } else if stale(&old_prefix) && path.join(MARKER).is_file() {
            let target = parent.join(base);
            if fs::symlink_metadata(&target).is_err() {
                let _ = fs::rename(&path, &target);
            } else {
                let _ = fs::remove_dir_all(&path);
            }
        }
    }
}

/// Removes every temporary directory in flight (the signal handler's job).
fn remove_in_flight() {
    let list = IN_FLIGHT.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    for path in &list.temporaries {
        // The main thread may still be creating files in it: retry until it is gone.
        for _ in 0..100 {
            if fs::remove_dir_all(path).is_ok() || fs::symlink_metadata(path).is_err() {
                break;
            }
        }
    }
    remove_created(&list.created);
}

/// Exit code after a signal: 128 + its number (130 for SIGINT, 143 for SIGTERM), as shells report it.
pub const fn signal_exit_code(signal: i32) -> i32 {
    128 + signal
}

/// Catches SIGINT and SIGTERM on a background thread: removes the temporaries in flight, then exits with
/// [`signal_exit_code`]. Called once by the binary (a library user keeps its own signal handling).
///
/// # Errors
/// A message when the handler cannot be installed.
pub fn install_signal_cleanup() -> Result<(), String> {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]).map_err(|e| e.to_string())?;
        std::thread::Builder::new()
            .name("signal-cleanup".into())
            .spawn(move || {
                if let Some(signal) = signals.forever().next() {
                    remove_in_flight();
                    std::process::exit(signal_exit_code(signal));
                }
            })
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const OUT: Outputs = Outputs { command: "test", files: &["a.txt", "b.txt"] };

    fn write_result(dir: &Path, text: &str) -> Result<(), CliError> {
        let out = OutputDir::begin("--out", dir, OUT)?;
        fs::write(out.file("a.txt"), text).map_err(|e| out.failure(e))?;
        out.commit()
    }

    #[test]
    fn a_result_replaces_only_a_result_of_the_same_command() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("x/y/out");
        write_result(&dir, "1").unwrap();
        assert_eq!(fs::read_to_string(dir.join("a.txt")).unwrap(), "1");
        write_result(&dir, "2").unwrap();
        assert_eq!(fs::read_to_string(dir.join("a.txt")).unwrap(), "2");
        let other = Outputs { command: "other", files: &["a.txt"] };
        let e = check("--out", &dir, other).unwrap_err();
        assert!(e.code == 2 && e.message.contains("wristpass test"), "{}", e.message);
        // A user's file in a previous result, or a directory without the marker, is never replaced.
        fs::write(dir.join("notes.txt"), "mine").unwrap();
        assert!(write_result(&dir, "3").unwrap_err().message.contains("notes.txt"));
        let user = tmp.path().join("user");
        fs::create_dir(&user).unwrap();
        fs::write(user.join("a.txt"), "mine").unwrap();
        let e = write_result(&user, "3").unwrap_err();
        assert!(e.code == 2 && e.message.contains("a.txt") && e.message.contains(MARKER), "{}", e.message);
        assert_eq!(fs::read_to_string(user.join("a.txt")).unwrap(), "mine");
        // An empty directory is fine; a file is not a directory.
        let empty = tmp.path().join("empty");
        fs::create_dir(&empty).unwrap();
        write_result(&empty, "4").unwrap();
        fs::write(tmp.path().join("file"), "").unwrap();
        assert!(check("--out", &tmp.path().join("file"), OUT).unwrap_err().message.contains("not a directory"));
    }

    #[test]
    fn a_failure_keeps_the_previous_result_and_leaves_nothing() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("out");
        write_result(&dir, "good").unwrap();
        {
            let out = OutputDir::begin("--out", &dir, OUT).unwrap();
            fs::write(out.file("a.txt"), "half").unwrap();
            // Dropped without commit, as when a later file fails to write.
        }
        assert_eq!(fs::read_to_string(dir.join("a.txt")).unwrap(), "good");
        let names: Vec<String> =
            fs::read_dir(tmp.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        assert_eq!(names, ["out"]);
        // A target under a directory that did not exist: the created ancestors go too.
        {
            let _out = OutputDir::begin("--out", &tmp.path().join("new/deeper/out"), OUT).unwrap();
        }
        assert!(!tmp.path().join("new").exists());
    }

    #[test]
    fn a_failure_removes_only_the_created_directories_that_stayed_empty() {
        let tmp = tempfile::tempdir().unwrap();
        // Another command commits its output into the directory this one created, while this one runs.
        {
            let _out = OutputDir::begin("--out", &tmp.path().join("new/a/out"), OUT).unwrap();
            write_result(&tmp.path().join("new/b"), "other").unwrap();
            fs::write(tmp.path().join("new/a/notes.txt"), "mine").unwrap();
        }
        assert_eq!(fs::read_to_string(tmp.path().join("new/b/a.txt")).unwrap(), "other");
        assert_eq!(fs::read_to_string(tmp.path().join("new/a/notes.txt")).unwrap(), "mine");
        assert!(!tmp.path().join("new/a/out").exists());
    }

    #[test]
    fn a_target_written_during_the_run_is_not_replaced() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("out");
        let out = OutputDir::begin("--out", &dir, OUT).unwrap();
        fs::write(out.file("a.txt"), "new").unwrap();
        // The user makes the directory while the command runs.
        fs::create_dir(&dir).unwrap();
        fs::write(dir.join("notes.txt"), "mine").unwrap();
        let e = out.commit().unwrap_err();
        assert!(e.code == 2 && e.message.contains("notes.txt") && e.message.contains("kept in"), "{}", e.message);
        assert_eq!(fs::read_to_string(dir.join("notes.txt")).unwrap(), "mine");
        let kept = tmp.path().join(format!("out.wristpass-{}", std::process::id()));
        assert_eq!(fs::read_to_string(kept.join("a.txt")).unwrap(), "new", "this run's result is kept");
    }

    #[cfg(unix)]
    #[test]
    fn links_files_and_special_markers_are_refused_before_anything_runs() {
        let tmp = tempfile::tempdir().unwrap();
        let real = tmp.path().join("real");
        write_result(&real, "1").unwrap();
        let link = tmp.path().join("latest");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        for dir in [link.clone(), tmp.path().join("latest/")] {
            let e = check("--out", &dir, OUT).unwrap_err();
            assert!(e.code == 2 && e.message.contains("not a directory"), "{}", e.message);
        }
        fs::write(tmp.path().join("file"), "").unwrap();
        let e = check("--out", &tmp.path().join("file/"), OUT).unwrap_err();
        assert!(e.code == 2 && e.message.contains("not a directory"), "{}", e.message);
        // A marker that is a FIFO (or a link to /dev/zero) is not read: refused at once.
        let fifo = tmp.path().join("fifo");
        fs::create_dir(&fifo).unwrap();
        if std::process::Command::new("mkfifo").arg(fifo.join(MARKER)).status().is_ok_and(|s| s.success()) {
            let e = check("--out", &fifo, OUT).unwrap_err();
            assert_eq!(e.code, 2, "{}", e.message);
        }
        let zero = tmp.path().join("zero");
        fs::create_dir(&zero).unwrap();
        std::os::unix::fs::symlink("/dev/zero", zero.join(MARKER)).unwrap();
        assert_eq!(check("--out", &zero, OUT).unwrap_err().code, 2);
    }

    #[test]
    fn a_failed_swap_puts_the_previous_result_back() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("out");
        write_result(&dir, "good").unwrap();
        let out = OutputDir::begin("--out", &dir, OUT).unwrap();
        // The temporary directory vanishes before the rename (as when the disk is lost).
        fs::remove_dir_all(out.path()).unwrap();
        let e = out.commit().unwrap_err();
        assert_eq!(e.code, 1, "{}", e.message);
        assert_eq!(fs::read_to_string(dir.join("a.txt")).unwrap(), "good");
    }

    #[test]
    fn stale_temporaries_of_dead_processes_are_swept() {
        let tmp = tempfile::tempdir().unwrap();
        // A process id that cannot exist (above the kernel's pid_max limit of 2^22).
        let dead = 4_194_305 + 17;
        let stale = tmp.path().join(format!(".out{TMP_INFIX}{dead}"));
        fs::create_dir(&stale).unwrap();
        fs::write(stale.join(MARKER), marker_text("test")).unwrap();
        let foreign = tmp.path().join(format!(".out{TMP_INFIX}{}", dead + 1));
        fs::create_dir(&foreign).unwrap();
        fs::write(foreign.join("user.txt"), "").unwrap();
        let old = tmp.path().join(format!(".out{OLD_INFIX}{dead}"));
        fs::create_dir(&old).unwrap();
        fs::write(old.join(MARKER), marker_text("test")).unwrap();
        fs::write(old.join("a.txt"), "previous").unwrap();
        let live = tmp.path().join(format!(".out{TMP_INFIX}{}", std::process::id()));
        fs::create_dir(&live).unwrap();
        sweep_stale(tmp.path(), "out");
        assert!(!stale.exists(), "a dead process's temporary is removed");
        assert!(foreign.exists(), "a directory without the marker is not ours");
        assert!(live.exists(), "a live process's temporary is kept");
        assert_eq!(fs::read_to_string(tmp.path().join("out/a.txt")).unwrap(), "previous", "put back");
        assert_eq!(signal_exit_code(2), 130);
    }
}
