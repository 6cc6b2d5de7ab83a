//! Helpers shared by the CLI integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `wristpass` binary with `args` from the repository root.
pub fn wristpass<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    Command::new(env!("CARGO_BIN_EXE_wristpass")).args(args).current_dir(repo_root()).output().expect("run wristpass")
}

/// The repository root (the workspace directory).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("repository root")
}

/// stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts a user error: exit code 2 and exactly one line on stderr containing every `needle`.
pub fn assert_input_error(o: &Output, needles: &[&str]) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "expected exit code 2; stderr: {err}; stdout: {}", stdout(o));
    assert_eq!(err.trim_end().lines().count(), 1, "expected one line on stderr, got: {err}");
    for needle in needles {
        assert!(err.contains(needle), "stderr should contain `{needle}`: {err}");
    }
    err
}

/// Parses stdout as JSON.
pub fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "command failed: {}", stderr(o));
    serde_json::from_str(&stdout(o)).unwrap_or_else(|e| panic!("invalid JSON ({e}): {}", stdout(o)))
}

/// A JSON array of numbers as a Vec.
pub fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().expect("array").iter().map(|x| x.as_f64().expect("number")).collect()
}

/// One rest-to-rest line through the wrist singularity at 0.3 m (the first line of `serve_cli.rs`'s
/// two-segment program), `length` m long (docs/sas.md, "A segment that ends at rest").
pub fn rest_to_rest_line(length: f64) -> String {
    let (start, end) = ([1.097635, -0.287348, -0.015506], [1.270044, 0.287348, -0.015506]);
    let to: Vec<String> = start.iter().zip(end).map(|(a, b)| format!("{:.6}", a + (b - a) * length / 0.6)).collect();
    format!(
        "robot = \"comau-smart-six\"\nsample_time_s = 0.002\n\n[limits]\njoint_velocity = 10.0\n\
         joint_acceleration = 25.0\n\n[initial]\nposition = [{}]\nquaternion = [0.0, 0.9238795325112867, 0.0, \
         0.3826834323650897]\nnear_joints = [0.0, -0.7853981633974483, 0.0, 0.0, 0.0, 0.0]\n\n[[segments]]\n\
         kind = \"line\"\nto = [{}]\nspeed = 0.5\ntime_law = \"trapezoid\"\nmax_acceleration = 1.5\n",
        start.map(|v| v.to_string()).join(", "),
        to.join(", ")
    )
}
