//! Regressions of issue #11 (hardening), as a user meets them: absurd numbers refused by name, input sizes
//! capped, terminal escapes neutralised, output directories all-or-nothing (never a user's files replaced,
//! the previous result kept on a full disk, exit 1 for I/O), temporaries removed on SIGINT/SIGTERM and
//! swept after SIGKILL. Every command must answer within 10 s.

mod common;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{assert_input_error, repo_root, stderr, stdout};

fn fig10() -> String {
    fs::read_to_string(repo_root().join("examples/fig10.toml")).unwrap()
}

/// Runs `wristpass` and asserts it answered within 10 s; one that did not is killed (a hang fails the test
/// instead of stalling it).
fn timed<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    use std::io::{Read, Seek};
    let start = Instant::now();
    // Files, not pipes: a child that writes more than a pipe holds would otherwise block until killed.
    let (mut out, mut err) = (tempfile::tempfile().unwrap(), tempfile::tempfile().unwrap());
    let mut child = Command::new(env!("CARGO_BIN_EXE_wristpass"))
        .args(args)
        .current_dir(repo_root())
        .stdout(out.try_clone().unwrap())
        .stderr(err.try_clone().unwrap())
        .spawn()
        .expect("run wristpass");
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        if start.elapsed() > Duration::from_secs(10) {
            child.kill().ok();
            let _ = child.wait();
            panic!("no answer within 10 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let read = |f: &mut fs::File| {
        let mut bytes = Vec::new();
        f.rewind().unwrap();
        f.read_to_end(&mut bytes).unwrap();
        bytes
    };
    Output { status, stdout: read(&mut out), stderr: read(&mut err) }
}

fn run_file(dir: &Path, name: &str, text: &str) -> Output {
    let file = dir.join(name);
    fs::write(&file, text).unwrap();
    timed(["run", file.to_str().unwrap(), "--out", dir.join("out").to_str().unwrap()])
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

fn assert_no_temporaries(dir: &Path) {
    for name in names(dir) {
        assert!(!name.contains("wristpass-tmp") && !name.contains("wristpass-old"), "leftover {name} in {dir:?}");
    }
}

#[test]
fn absurd_numbers_in_a_trajectory_file_are_refused_by_name() {
    let tmp = tempfile::tempdir().unwrap();
    let text = fig10();
    for (from, to, field) in [
        ("joint_velocity = 10.0", "joint_velocity = 1e308", "limits.joint_velocity"),
        ("joint_acceleration = 25.0", "joint_acceleration = 1e308", "limits.joint_acceleration"),
        ("speed = 0.4 ", "speed = 1e308 ", "segments[0].speed"),
        ("max_deviation_rad = 0.18", "max_deviation_rad = 0.18\ngamma = 1e300", "sas.gamma"),
        ("to = [1.1838396115694156,", "to = [1e200,", "segments[0].to[0]"),
        ("near_joints = [0.0,", "near_joints = [1e9,", "initial.near_joints[0]"),
        // Tiny ones too: a 1e-300 rad/s bound was accepted and printed a 300-digit bound ratio.
        ("joint_velocity = 10.0", "joint_velocity = 1e-300", "limits.joint_velocity"),
        (
            "joint_acceleration = 25.0",
            "joint_acceleration = [25, 25, 25, 1e-9, 25, 25]",
            "limits.joint_acceleration[3]",
        ),
        ("speed = 0.4 ", "speed = 1e-300 ", "segments[0].speed"),
        ("speed = 0.4 ", "speed = -1e300 ", "segments[0].speed"),
        ("sample_time_s = 0.002", "sample_time_s = 1e-300", "sample_time_s"),
        // SAS settings below their physical minimums: the SAS never acted, with no word.
        ("max_deviation_rad = 0.18", "max_deviation_rad = 1e-300", "sas.max_deviation_rad"),
        ("max_deviation_rad = 0.18", "max_deviation_rad = 0.18\nwindow = \"1e-300,1,star\"", "sas.window"),
        ("max_deviation_rad = 0.18", "max_deviation_rad = 0.18\nstar_distance = \"speed:1e-300\"", "sas.star_distance"),
    ] {
        assert!(text.contains(from), "{from}");
        let o = run_file(tmp.path(), "bad.toml", &text.replacen(from, to, 1));
        assert_input_error(&o, &[field, "bad.toml:"]);
        // Every number is shown in its shortest form: no 300-digit message.
        assert!(stderr(&o).len() < 400, "{}", stderr(&o));
    }
    assert!(!tmp.path().join("out").exists());
}

#[test]
fn input_sizes_are_capped() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    if Path::new("/dev/zero").exists() {
        let zero = ["/dev/zero", "not a regular file"];
        assert_input_error(&timed(["run", "/dev/zero", "--out", out.to_str().unwrap()]), &zero);
        let text =
            fig10().replace("max_deviation_rad = 0.18", "max_deviation_rad = 0.18\ncoefficients = \"/dev/zero\"");
        assert_input_error(&run_file(tmp.path(), "zero.toml", &text), &["sas.coefficients", "not a regular file"]);
    }
    // A FIFO without a writer: opening it to read waited for ever.
    #[cfg(unix)]
    {
        let fifo = tmp.path().join("fifo.toml");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: a valid NUL-terminated path; mkfifo only creates the node.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        assert_input_error(
            &timed(["run", fifo.to_str().unwrap(), "--out", out.to_str().unwrap()]),
            &["fifo.toml", "not a regular file"],
        );
        let text = fig10().replace(
            "max_deviation_rad = 0.18",
            &format!("max_deviation_rad = 0.18\ncoefficients = \"{}\"", fifo.display()),
        );
        assert_input_error(
            &run_file(tmp.path(), "fifo_coefficients.toml", &text),
            &["sas.coefficients", "not a regular file"],
        );
        let dir = tmp.path().join("dir.toml");
        fs::create_dir(&dir).unwrap();
        assert_input_error(
            &timed(["run", dir.to_str().unwrap(), "--out", out.to_str().unwrap()]),
            &["dir.toml", "not a regular file"],
        );
    }
    let big = tmp.path().join("big.toml");
    fs::write(&big, format!("{}\n# {}\n", fig10(), "x".repeat(2 << 20))).unwrap();
    assert_input_error(&timed(["run", big.to_str().unwrap(), "--out", out.to_str().unwrap()]), &["big.toml", "bytes"]);
    let long_title = fig10().replacen("title = \"", &format!("title = \"{}", "t".repeat(300)), 1);
    assert_input_error(&run_file(tmp.path(), "title.toml", &long_title), &["`title`", "200"]);
}

#[test]
fn terminal_escapes_in_the_title_are_neutralised() {
    let tmp = tempfile::tempdir().unwrap();
    let text = fig10().replacen("title = \"Fig. 10", "title = \"\\u001b[31mred\\u0007 Fig. 10", 1);
    let o = run_file(tmp.path(), "ansi.toml", &text);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(!out.contains('\u{1b}') && !out.contains('\u{7}'), "raw escape on the terminal: {out:?}");
    assert!(out.contains("\\u{1b}[31mred"), "{out}");
    // In the file's name and the output directory's, too (they were printed raw).
    let o = run_file(tmp.path(), "e\u{1b}[31mred.toml", &fig10());
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(!out.contains('\u{1b}'), "raw escape on the terminal: {out:?}");
    assert!(out.contains("e\\u{1b}[31mred.toml"), "{out}");
}

/// `--out .` (or `..`, `sub/..`) ran the whole job, then failed at the commit: its temporary directory was
/// made inside the target. It is refused at once now, and the working directory is never swapped out.
#[test]
fn an_output_directory_must_have_a_name_of_its_own() {
    for dir in [".", "..", "target/..", "/"] {
        let o = timed(["run", "--example", "fig10", "--out", dir]);
        assert_input_error(&o, &["--out", "does not name a directory of its own"]);
    }
    assert_no_temporaries(&repo_root());
}

#[test]
fn campaign_and_tune_never_replace_a_users_files() {
    let tmp = tempfile::tempdir().unwrap();
    let user = tmp.path().join("results");
    fs::create_dir(&user).unwrap();
    fs::write(user.join("records.csv"), "my week of results").unwrap();
    fs::write(user.join("coefficients.toml"), "mine").unwrap();
    let o = timed([
        "campaign",
        "--out",
        user.to_str().unwrap(),
        "--poses",
        "9",
        "--offsets-mm",
        "0",
        "--limit-lines",
        "1",
        "-q",
    ]);
    assert_input_error(&o, &["--out", "refusing"]);
    let o = timed(["tune", "--out", user.to_str().unwrap(), "--limit-lines", "1", "-q"]);
    assert_input_error(&o, &["--out", "refusing"]);
    assert_eq!(fs::read_to_string(user.join("records.csv")).unwrap(), "my week of results");
    assert_eq!(names(&user), ["coefficients.toml", "records.csv"]);
    // A run's directory is not a campaign's.
    let run_dir = tmp.path().join("run");
    assert!(timed(["run", "examples/fig10.toml", "--out", run_dir.to_str().unwrap(), "-q"]).status.success());
    let o = timed(["campaign", "--out", run_dir.to_str().unwrap(), "--limit-lines", "1", "-q"]);
    assert_input_error(&o, &["--out", "wristpass run"]);
}

#[test]
fn campaign_and_tune_flags_are_bounded_and_lists_deduplicated() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("t");
    let o = timed(["tune", "--out", out.to_str().unwrap(), "--theta-max", "1e308"]);
    assert_input_error(&o, &["--theta-max", "1.5"]);
    let o = timed(["campaign", "--out", out.to_str().unwrap(), "--gamma", "1e308"]);
    assert_input_error(&o, &["--gamma"]);
    let o = timed(["campaign", "--out", out.to_str().unwrap(), "--arc-radius", "1e300"]);
    assert_input_error(&o, &["--arc-radius"]);
    // Negative values are values, not flags (clap refused `--gamma -0.5` as an unknown argument `-0`).
    let o = timed(["campaign", "--out", out.to_str().unwrap(), "--gamma", "-1e308"]);
    assert_input_error(&o, &["--gamma", "-1e308"]);
    let o = timed(["tune", "--out", out.to_str().unwrap(), "--gammas", "-0.5,1e308"]);
    assert_input_error(&o, &["--gammas"]);
    // The coefficients' flags have the trajectory file's ranges (the core checks only their signs).
    let o = timed(["campaign", "--out", out.to_str().unwrap(), "--theta-law", "1e300,0,1e300,0"]);
    assert_input_error(&o, &["--theta-law", "A = 1e300"]);
    let o = timed(["campaign", "--out", out.to_str().unwrap(), "--activation-law", "1e300,1e300,0,-1"]);
    assert_input_error(&o, &["--activation-law", "K = 1e300"]);
    let o = timed(["campaign", "--out", out.to_str().unwrap(), "--star-distance-max-mm", "nan"]);
    assert_input_error(&o, &["--star-distance-max-mm", "NaN"]);
    let args = ["--poses", "9", "--offsets-mm", "0,0", "--limit-lines", "2", "-q"];
    let o = timed(
        ["campaign", "--out", out.to_str().unwrap(), "--gamma", "-0.85", "--wrist-start-deg", "-20,0"]
            .iter()
            .chain(&args),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = timed(["campaign", "--out", out.to_str().unwrap(), "--speeds", "0.4,0.4"].iter().chain(&args));
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_str(&fs::read_to_string(out.join("table2.json")).unwrap()).unwrap();
    assert_eq!(json["cells"].as_array().unwrap().len(), 1, "one cell for 0.4,0.4 and 0,0");
    assert_eq!(json["cells"][0]["total"], 2, "each line run once");
    // The campaign's own directory is replaced by the next campaign.
    let o = timed(["campaign", "--out", out.to_str().unwrap(), "--speeds", "0.1"].iter().chain(&args));
    assert!(o.status.success(), "{}", stderr(&o));
    assert_no_temporaries(tmp.path());
}

/// A tmpfs of `size` mounted on a fresh directory (root only); unmounted on drop.
struct TinyFs(PathBuf, #[allow(dead_code)] tempfile::TempDir);

impl TinyFs {
    fn mount(size: &str) -> Option<Self> {
        let dir = tempfile::tempdir().ok()?;
        let point = dir.path().join("fs");
        fs::create_dir(&point).ok()?;
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs", point.to_str()?])
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        ok.then_some(Self(point, dir))
    }

    /// Fills the file system up to `keep` free bytes.
    fn fill(&self, keep: u64) {
        let free = fs2_free(&self.0);
        let filler = free.saturating_sub(keep);
        let f = fs::File::create(self.0.join("filler")).unwrap();
        use std::io::Write;
        let mut w = std::io::BufWriter::new(f);
        let chunk = vec![0u8; 4096];
        let mut left = filler;
        while left > 0 {
            let n = left.min(4096) as usize;
            if w.write_all(&chunk[..n]).is_err() {
                break;
            }
            left -= n as u64;
        }
        let _ = w.flush();
    }
}

impl Drop for TinyFs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

/// Free bytes of the file system holding `path` (from `df`, to stay dependency-free).
fn fs2_free(path: &Path) -> u64 {
    let o = Command::new("df").args(["-B1", "--output=avail"]).arg(path).output().unwrap();
    String::from_utf8_lossy(&o.stdout).lines().nth(1).unwrap().trim().parse().unwrap()
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_disk_keeps_the_previous_result_and_exits_1() {
    let Some(tiny) = TinyFs::mount("4m") else {
        eprintln!("skipped: cannot mount a tmpfs here (needs root)");
        return;
    };
    let run_out = tiny.0.join("run");
    let campaign_out = tiny.0.join("campaign");
    assert!(timed(["run", "examples/fig10.toml", "--out", run_out.to_str().unwrap(), "-q"]).status.success());
    let campaign = |out: &Path| {
        timed([
            "campaign",
            "--out",
            out.to_str().unwrap(),
            "--poses",
            "9",
            "--offsets-mm",
            "0",
            "--speeds",
            "0.4",
            "--limit-lines",
            "2",
            "-q",
        ])
    };
    assert!(campaign(&campaign_out).status.success());
    let before = |dir: &Path| -> Vec<(String, Vec<u8>)> {
        names(dir).into_iter().map(|n| (n.clone(), fs::read(dir.join(&n)).unwrap())).collect()
    };
    let (run_before, campaign_before) = (before(&run_out), before(&campaign_out));
    tiny.fill(8 * 1024);
    let o = timed(["run", "examples/fig10.toml", "--out", run_out.to_str().unwrap(), "-q", "--no-sas"]);
    assert_eq!(o.status.code(), Some(1), "I/O error: {}", stderr(&o));
    assert!(stderr(&o).contains("--out"), "{}", stderr(&o));
    let o = campaign(&campaign_out);
    assert_eq!(o.status.code(), Some(1), "I/O error: {}", stderr(&o));
    assert_eq!(before(&run_out), run_before, "the previous run is intact");
    assert_eq!(before(&campaign_out), campaign_before, "the previous campaign is intact");
    assert_no_temporaries(&tiny.0);
}

#[cfg(unix)]
#[test]
fn a_signal_removes_the_temporary_directory() {
    let tmp = tempfile::tempdir().unwrap();
    // A long, slow line: about 300 000 samples, so that writing the outputs takes a while.
    let text = fig10().replacen("speed = 0.4 ", "speed = 0.001 ", 1);
    let file = tmp.path().join("long.toml");
    fs::write(&file, text).unwrap();
    for (signal, code) in [("INT", 130), ("TERM", 143)] {
        let out = tmp.path().join(format!("out-{signal}"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_wristpass"))
            .args(["run", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"])
            .current_dir(repo_root())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let tmp_name = format!(".out-{signal}.wristpass-tmp-{}", child.id());
        let start = Instant::now();
        while !tmp.path().join(&tmp_name).exists() {
            assert!(child.try_wait().unwrap().is_none(), "the run ended before its outputs were being written");
            assert!(start.elapsed() < Duration::from_secs(60), "no temporary directory after 60 s");
            std::thread::sleep(Duration::from_millis(1));
        }
        let killed = Command::new("kill").args([format!("-{signal}"), child.id().to_string()]).status().unwrap();
        assert!(killed.success());
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(code), "SIG{signal}");
        assert!(!out.exists(), "no half result");
        assert_no_temporaries(tmp.path());
    }
}

#[test]
fn temporaries_of_killed_runs_are_swept_by_the_next_run() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    // A run killed by SIGKILL left its temporary directory (with the marker) behind; its PID is gone.
    let stale = tmp.path().join(".out.wristpass-tmp-4194400");
    fs::create_dir(&stale).unwrap();
    fs::write(stale.join(".wristpass-output"), "wristpass run\n").unwrap();
    fs::write(stale.join("joints.csv"), "partial").unwrap();
    assert!(timed(["run", "examples/fig10.toml", "--out", out.to_str().unwrap(), "-q"]).status.success());
    assert_eq!(names(tmp.path()), ["out"]);
}

/// A stdout that cannot take the report (a full disk: `> /dev/full`) is an I/O error, exit 1 with one line;
/// `println!` panicked there (exit 101 and a backtrace), after the outputs were committed.
#[test]
fn an_unwritable_stdout_is_an_error_not_a_panic() {
    if !Path::new("/dev/full").exists() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let fig10_pose = ["--robot", "comau-smart-six", "--joints", "0.1,-0.5,0.3,0.4,0.5,0.6"];
    for args in [
        vec!["run", "--example", "fig10", "--out", out.to_str().unwrap()],
        vec!["run", "--example", "list"],
        [["fk"].as_slice(), &fig10_pose].concat(),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_wristpass"))
            .args(&args)
            .current_dir(repo_root())
            .stdout(fs::File::create("/dev/full").unwrap())
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("cannot write to stdout") && !err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
}
