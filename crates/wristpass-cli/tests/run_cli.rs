//! `wristpass run`: every example, the Fig. 10 case with and without the SAS, output files, and every class
//! of bad input (exit code 2, a message naming file / line / field, nothing left behind).

mod common;

use std::fs;
use std::path::{Path, PathBuf};

use common::{assert_input_error, repo_root, rest_to_rest_line, stderr, stdout, wristpass};

const SUMMARY_KEYS: [&str; 14] = [
    "feasible",
    "max_deviation_rad",
    "peak_velocity_ratio",
    "peak_acceleration_ratio",
    "predicted_manageable",
    "step_time_ns",
    "first_violation",
    "sample_count",
    "segments",
    "sample_time_s",
    "max_position_error_m",
    "sas_enabled",
    "status_counts",
    "warnings",
];

fn example_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = fs::read_dir(repo_root().join("examples"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

fn run_ok(args: &[&str]) -> serde_json::Value {
    let o = wristpass(args);
    assert!(o.status.success(), "wristpass {args:?} failed: {}", stderr(&o));
    let out = args.iter().position(|a| *a == "--out").map(|i| PathBuf::from(args[i + 1])).unwrap();
    check_outputs(&out)
}

/// Checks the four files of a run and returns the summary.
fn check_outputs(dir: &Path) -> serde_json::Value {
    let summary: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in SUMMARY_KEYS {
        assert!(summary.get(key).is_some(), "summary.json lacks `{key}`");
    }
    assert!(summary["step_time_ns"]["mean"].as_f64().unwrap() > 0.0);
    assert!(summary["step_time_ns"]["max"].as_f64().unwrap() > 0.0);
    let csv = fs::read_to_string(dir.join("joints.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut expected = vec!["t".to_string()];
    for p in ["q", "qd", "qdd"] {
        expected.extend((1..=6).map(|i| format!("{p}{i}")));
    }
    expected.extend(["theta", "active", "deviation_rad", "position_error_m", "status"].map(String::from));
    assert_eq!(&header[..expected.len()], expected.iter().map(String::as_str).collect::<Vec<_>>().as_slice());
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len() as u64, summary["sample_count"].as_u64().unwrap(), "one CSV row per sample");
    let last: Vec<&str> = rows.last().unwrap().split(',').collect();
    assert_eq!(last.len(), header.len());
    let t_end: f64 = last[0].parse().unwrap();
    // Samples lie on the controller's grid: the last one is within one period of the end (after it for a
    // program ending at rest, which holds the end pose; not after it for one ending in motion).
    let duration = summary["duration_s"].as_f64().unwrap();
    let ts = summary["sample_time_s"].as_f64().unwrap_or(0.002);
    assert!((t_end - duration).abs() < ts * (1.0 + 1e-9), "last sample at {t_end} s, end at {duration} s");
    for value in &last[..expected.len() - 1] {
        if *value != last[expected.len() - 1] {
            let _: f64 = value.parse().unwrap_or_else(|_| panic!("not a number: {value}"));
        }
    }
    for png in ["joints.png", "deviation.png"] {
        let bytes = fs::read(dir.join(png)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{png} is not a PNG");
        assert!(bytes.len() > 20_000, "{png} is suspiciously small ({} bytes)", bytes.len());
    }
    summary
}

#[test]
fn every_example_runs_and_is_feasible_with_the_sas() {
    let files = example_files();
    assert!(files.len() >= 7, "{files:?}");
    let tmp = tempfile::tempdir().unwrap();
    for file in files {
        let stem = file.file_stem().unwrap().to_string_lossy().into_owned();
        let out = tmp.path().join(&stem);
        let summary = run_ok(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(summary["feasible"], true, "{stem}: {summary}");
        assert_eq!(summary["predicted_manageable"], true, "{stem}");
        assert!(summary["max_deviation_rad"].as_f64().unwrap() <= 0.18 + 1e-12, "{stem}");
        assert!(summary["max_position_error_m"].as_f64().unwrap() <= 1e-9, "{stem}");
        assert_eq!(summary["joint_limits_respected"], true, "{stem}");
        assert_eq!(summary["warnings"].as_array().unwrap().len(), 0, "{stem}: {}", summary["warnings"]);
        // The same file is embedded: `--example NAME` gives the same run.
        let out2 = tmp.path().join(format!("{stem}-embedded"));
        let embedded = run_ok(&["run", "--example", &stem, "--out", out2.to_str().unwrap()]);
        assert_eq!(embedded["sample_count"], summary["sample_count"], "{stem}: embedded copy differs from the file");
        assert_eq!(embedded["max_deviation_rad"], summary["max_deviation_rad"], "{stem}");
    }
}

#[test]
fn fig10_is_feasible_with_the_sas_and_infeasible_without() {
    let tmp = tempfile::tempdir().unwrap();
    let with = tmp.path().join("with");
    let s = run_ok(&["run", "examples/fig10.toml", "--out", with.to_str().unwrap()]);
    assert_eq!(s["feasible"], true);
    assert_eq!(s["sas_enabled"], true);
    assert!(s["first_violation"].is_null());
    assert!(s["peak_velocity_ratio"].as_f64().unwrap() <= 1.0);
    assert!(s["peak_acceleration_ratio"].as_f64().unwrap() <= 1.0 + 1e-9);
    assert!(s["max_deviation_rad"].as_f64().unwrap() > 0.01, "the SAS turns the orientation");
    assert_eq!(s["sample_count"], 726);
    assert_eq!(s["segments"][0]["prediction"]["manageability"], "manageable");
    assert!(s["segments"][0]["prediction"]["plan"]["theta_rad"].as_f64().unwrap() > 0.0);
    let csv = fs::read_to_string(with.join("joints.csv")).unwrap();
    assert!(csv.lines().skip(1).any(|l| l.contains(",active,")), "some samples are active");

    let without = tmp.path().join("without");
    let n = run_ok(&["run", "examples/fig10.toml", "--out", without.to_str().unwrap(), "--no-sas"]);
    assert_eq!(n["feasible"], false);
    assert_eq!(n["sas_enabled"], false);
    assert!(n["peak_velocity_ratio"].as_f64().unwrap() > 1.0);
    assert!(!n["first_violation"].is_null());
    assert!(n["max_deviation_rad"].as_f64().unwrap() < 1e-12, "no orientation change without the SAS");
    assert!(n["predicted_manageable"].is_null(), "no prediction without the SAS");

    let predictive = tmp.path().join("predictive");
    let p = run_ok(&["run", "examples/fig10.toml", "--out", predictive.to_str().unwrap(), "--predictive"]);
    assert_eq!(p["predictive"], true);
    assert_eq!(p["feasible"], true);
    assert!(p["segments"][0]["prediction"]["lookahead"]["candidates_tried"].as_u64().unwrap() >= 1);
    assert_eq!(p["segments"][0]["prediction"]["lookahead"]["cycles"], 1);

    // The same look-ahead spread over the control cycles, 200 simulated samples per cycle.
    let spread = tmp.path().join("spread");
    let args = ["run", "examples/fig10.toml", "--out", spread.to_str().unwrap(), "--predictive"];
    let q = run_ok(&[&args[..], &["--samples-per-cycle", "200"]].concat());
    assert_eq!(q["feasible"], true);
    assert_eq!(q["predicted_manageable"], true);
    let lookahead = &q["segments"][0]["prediction"]["lookahead"];
    assert!(lookahead["cycles"].as_u64().unwrap() > 1, "{lookahead}");
    let per_cycle = lookahead["samples_simulated"].as_u64().unwrap() / lookahead["cycles"].as_u64().unwrap();
    assert!(per_cycle <= 200, "{lookahead}");
    // Every cycle within its share, and the share used (the search ran over several cycles).
    assert_eq!(q["lookahead_samples_per_cycle_max"], 200, "{q}");
    assert_eq!(p["lookahead_samples_per_cycle_max"], 0, "the look-ahead ran at once: {p}");
    let bad = wristpass([&args[..], &["--samples-per-cycle", "0"]].concat());
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("--samples-per-cycle: 0"), "{}", stderr(&bad));
}

#[test]
fn builtin_example_and_listing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("fig10");
    let s = run_ok(&["run", "--example", "fig10", "--out", out.to_str().unwrap()]);
    assert_eq!(s["feasible"], true);
    let list = stdout(&wristpass(["run", "--example", "list"]));
    for file in example_files() {
        let stem = file.file_stem().unwrap().to_string_lossy().into_owned();
        assert!(list.contains(&stem), "`run --example list` misses {stem}: {list}");
    }
    assert_input_error(
        &wristpass(["run", "--example", "nope", "--out", out.to_str().unwrap()]),
        &["--example", "nope"],
    );
}

#[test]
fn require_feasible_exits_1_after_writing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let o = wristpass([
        "run",
        "examples/fig10.toml",
        "--out",
        out.to_str().unwrap(),
        "--no-sas",
        "--require-feasible",
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("NOT feasible"));
    assert!(stdout(&o).is_empty(), "--quiet");
    check_outputs(&out);
}

#[test]
fn output_directory_is_replaced_but_never_clobbered() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("nested/deeper/run");
    run_ok(&["run", "examples/fig10.toml", "--out", out.to_str().unwrap()]);
    // A second run replaces the previous outputs.
    run_ok(&["run", "examples/fig10.toml", "--out", out.to_str().unwrap(), "--no-sas"]);
    let s: serde_json::Value = serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["sas_enabled"], false);
    // A directory with other files is refused and left alone.
    let foreign = tmp.path().join("foreign");
    fs::create_dir(&foreign).unwrap();
    fs::write(foreign.join("notes.txt"), "keep me").unwrap();
    assert_input_error(
        &wristpass(["run", "examples/fig10.toml", "--out", foreign.to_str().unwrap()]),
        &["--out", "notes.txt"],
    );
    assert_eq!(fs::read_to_string(foreign.join("notes.txt")).unwrap(), "keep me");
    assert_eq!(fs::read_dir(&foreign).unwrap().count(), 1);
    // No temporary directories are left next to the outputs.
    for dir in [tmp.path().to_path_buf(), out.parent().unwrap().to_path_buf()] {
        for entry in fs::read_dir(dir).unwrap() {
            let name = entry.unwrap().file_name().to_string_lossy().into_owned();
            assert!(!name.contains("wristpass-tmp") && !name.contains("wristpass-old"), "leftover {name}");
        }
    }
}

#[test]
fn coefficients_file_in_the_tune_format() {
    let tmp = tempfile::tempdir().unwrap();
    // The default preset's coefficients (v2: the paper's, with a = 0.04 and theta0 = 0.08).
    let coefficients = "[theta_law]\na = 0.04\nb = 0.1033\nc = 1.6\ntheta0 = 0.08\nreference_speed = 0.4\n\n\
                        [activation_law]\nk = 0.1\nd0 = -0.027\nd1 = 0.147\nq_bar = -0.8\nreference_speed = 0.4\n";
    fs::write(tmp.path().join("tuned.toml"), coefficients).unwrap();
    let fig10 = fs::read_to_string(repo_root().join("examples/fig10.toml")).unwrap();
    let with_file =
        fig10.replace("max_deviation_rad = 0.18", "max_deviation_rad = 0.18\ncoefficients = \"tuned.toml\"");
    assert_ne!(with_file, fig10);
    let trajectory = tmp.path().join("traj.toml");
    fs::write(&trajectory, &with_file).unwrap();
    let out = tmp.path().join("o");
    let s = run_ok(&["run", trajectory.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(s["coefficients"].as_str().unwrap().ends_with("tuned.toml"), "{}", s["coefficients"]);
    assert_eq!(s["feasible"], true);
    // Same coefficients as the defaults: the same run.
    let reference = run_ok(&["run", "examples/fig10.toml", "--out", tmp.path().join("r").to_str().unwrap()]);
    assert_eq!(s["max_deviation_rad"], reference["max_deviation_rad"]);

    // Errors inside the coefficients file name that file and line.
    fs::write(tmp.path().join("tuned.toml"), coefficients.replace("q_bar = -0.8", "qbar = -0.8")).unwrap();
    let bad_out = tmp.path().join("bad");
    let o = wristpass(["run", trajectory.to_str().unwrap(), "--out", bad_out.to_str().unwrap()]);
    assert_input_error(&o, &["tuned.toml:12:", "qbar", "activation_law"]);
    fs::write(tmp.path().join("tuned.toml"), coefficients.replace("q_bar = -0.8", "q_bar = 0.8")).unwrap();
    assert_input_error(
        &wristpass(["run", trajectory.to_str().unwrap(), "--out", bad_out.to_str().unwrap()]),
        &["tuned.toml:12:", "activation_law.q_bar", "< 0"],
    );
    fs::remove_file(tmp.path().join("tuned.toml")).unwrap();
    assert_input_error(
        &wristpass(["run", trajectory.to_str().unwrap(), "--out", bad_out.to_str().unwrap()]),
        &["traj.toml:", "sas.coefficients", "cannot read"],
    );
    assert!(!bad_out.exists());
}

/// Writes `text` as a trajectory file, runs it, and checks: exit 2, one line naming the file, the line
/// (1-based) of `line_of` in `text`, and `needles`; no output directory.
fn assert_bad_input(name: &str, text: &str, line_of: &str, needles: &[&str]) {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join(format!("{name}.toml"));
    fs::write(&file, text).unwrap();
    let out = tmp.path().join("out");
    let o = wristpass(["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let line =
        text.lines().position(|l| l.contains(line_of)).unwrap_or_else(|| panic!("`{line_of}` not in {name}")) + 1;
    let location = format!("{name}.toml:{line}:");
    let mut all = vec![location.as_str()];
    all.extend_from_slice(needles);
    assert_input_error(&o, &all);
    assert!(!out.exists(), "{name}: the output directory must not exist after an error");
    let leftovers: Vec<_> = fs::read_dir(tmp.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(leftovers.len(), 1, "{name}: only the input file may remain: {leftovers:?}");
}

fn fig10() -> String {
    fs::read_to_string(repo_root().join("examples/fig10.toml")).unwrap()
}

fn replaced(from: &str, to: &str) -> String {
    let text = fig10();
    assert!(text.contains(from), "`{from}` not in fig10.toml");
    text.replacen(from, to, 1)
}

const FIG10_TO: &str = "to = [1.1838396115694156, 0.29, -0.015505846660787182]";

#[test]
fn a_tiny_speed_names_the_segment_not_the_sample_time() {
    // 1e-300 m/s is below the speed range: refused by name, in the shortest notation.
    assert_bad_input(
        "tiny_speed",
        &replaced("speed = 0.4 ", "speed = 1e-300 "),
        "speed = 1e-300",
        &["segments[0].speed", "at least 0.0001 m/s, got 1e-300"],
    );
    // The slowest speed in range makes the 0.58 m line last 5800 s, 2.9 million samples: the error names
    // the segment's speed, not the sample time.
    assert_bad_input(
        "slow_speed",
        &replaced("speed = 0.4 ", "speed = 0.0001 "),
        "speed = 0.0001",
        &["segments[0].speed", "5800.000 s", "this segment alone lasts that long at 0.0001 m/s"],
    );
    // At 0.4 m/s with a tiny acceleration, the ramps last: the error names `max_acceleration`.
    let ramp = replaced("time_law = \"constant\"", "time_law = \"trapezoid\"\nmax_acceleration = 0.0001")
        .replace("sample_time_s = 0.002", "sample_time_s = 0.00001");
    assert_bad_input(
        "slow_ramp",
        &ramp,
        "max_acceleration = 0.0001",
        &["segments[0].max_acceleration", "with max_acceleration = 0.0001 m/s²"],
    );
    // A double-S whose acceleration ramp is the long one names max_acceleration too (a set jerk was blamed).
    let double_s =
        replaced("time_law = \"constant\"", "time_law = \"double-s\"\nmax_acceleration = 0.0001\nmax_jerk = 10")
            .replace("sample_time_s = 0.002", "sample_time_s = 0.00001");
    assert_bad_input("slow_double_s", &double_s, "max_acceleration = 0.0001", &["segments[0].max_acceleration"]);
    let jerk = replaced("time_law = \"constant\"", "time_law = \"double-s\"\nmax_acceleration = 1\nmax_jerk = 0.0001")
        .replace("sample_time_s = 0.002", "sample_time_s = 0.00001");
    assert_bad_input("slow_jerk", &jerk, "max_jerk = 0.0001", &["segments[0].max_jerk", "with max_jerk = 0.0001 m/s³"]);
}

#[test]
fn malformed_toml() {
    assert_bad_input(
        "malformed",
        &replaced("speed = 0.4 ", "speed = 0.4 0.3 "),
        "speed = 0.4 0.3",
        &["segments[0].speed"],
    );
    assert_bad_input("unclosed", &replaced("[limits]", "[limits"), "[limits", &[]);
    assert_bad_input(
        "wrong_type",
        &replaced("speed = 0.4 ", "speed = \"fast\" "),
        "speed = \"fast\"",
        &["segments[0].speed"],
    );
}

#[test]
fn unknown_or_misspelled_fields() {
    assert_bad_input(
        "misspelled",
        &replaced("speed = 0.4 ", "sped = 0.4 "),
        "sped =",
        &["segments[0].sped", "unknown field"],
    );
    assert_bad_input(
        "sas_field",
        &replaced("enabled = true", "enable = true"),
        "enable =",
        &["sas.enable", "unknown field"],
    );
    assert_bad_input(
        "top_level",
        &format!("sampletime = 0.002\n{}", fig10()),
        "sampletime",
        &["sampletime", "unknown field"],
    );
    assert_bad_input(
        "bad_variant",
        &replaced("kind = \"line\"", "kind = \"spline\""),
        "kind = \"spline\"",
        &["segments[0].kind", "spline"],
    );
}

#[test]
fn wrong_array_lengths() {
    let short_to = replaced(FIG10_TO, "to = [1.18, 0.29]");
    assert_bad_input("short_to", &short_to, "to = [1.18, 0.29]", &["segments[0].to", "3 numbers", "got 2"]);
    let joints = replaced("near_joints = [0.0, -0.7853981633974483, 0.0, 0.0, 0.0, 0.0]", "near_joints = [0.0, 0.0]");
    assert_bad_input("near", &joints, "near_joints", &["initial.near_joints", "6 numbers"]);
    let bounds = replaced("joint_velocity = 10.0 ", "joint_velocity = [10.0, 10.0, 10.0] ");
    assert_bad_input("bounds", &bounds, "joint_velocity", &["limits.joint_velocity", "6 numbers", "got an array of 3"]);
}

#[test]
fn nan_and_infinity() {
    assert_bad_input(
        "nan_speed",
        &replaced("speed = 0.4 ", "speed = nan "),
        "speed = nan",
        &["segments[0].speed", "finite"],
    );
    let inf_to = replaced(FIG10_TO, "to = [1.1838396115694156, inf, -0.015505846660787182]");
    assert_bad_input("inf_to", &inf_to, "inf,", &["segments[0].to[1]", "finite"]);
    let nan_bound = replaced("joint_acceleration = 25.0 ", "joint_acceleration = -nan ");
    assert_bad_input("nan_bound", &nan_bound, "joint_acceleration", &["limits.joint_acceleration", "finite"]);
}

#[test]
fn unreachable_start() {
    let text = replaced("position = [1.1838396115694156, -0.29", "position = [3.1838396115694156, -0.29");
    assert_bad_input("far_start", &text, "position = [3.18", &["initial.position", "out of reach"]);
}

#[test]
fn unreachable_segment() {
    let text = replaced(FIG10_TO, "to = [1.1838396115694156, 2.29, -0.015505846660787182]");
    assert_bad_input(
        "far_segment",
        &text,
        "to = [1.1838396115694156, 2.29",
        &["segments[0].to", "leaves the workspace"],
    );
}

#[test]
fn inconsistent_limits() {
    let negative = replaced("joint_velocity = 10.0 ", "joint_velocity = -10.0 ");
    assert_bad_input("negative_bound", &negative, "joint_velocity", &["limits.joint_velocity", "> 0"]);
    let zero = replaced("joint_acceleration = 25.0 ", "joint_acceleration = [25.0, 25.0, 0.0, 25.0, 25.0, 25.0] ");
    assert_bad_input("zero_bound", &zero, "joint_acceleration", &["limits.joint_acceleration[2]", "> 0"]);
    let robot = replaced(
        "robot = \"comau-smart-six\"",
        "[robot]\npreset = \"comau-smart-six\"\nlower_limits_deg = [-170.0, -175.0, 90.0, -210.0, -130.0, -2700.0]\nupper_limits_deg = [170.0, 65.0, 80.0, 210.0, 130.0, 2700.0]",
    );
    // A [robot] table must come after the top-level keys: move it to the end of the file.
    let (head, table) = robot.split_once("[robot]").unwrap();
    let (table, rest) = table.split_once("sample_time_s").unwrap();
    let robot = format!("{head}sample_time_s{rest}\n[robot]{table}");
    assert_bad_input(
        "robot_limits",
        &robot,
        "lower_limits_deg",
        &["robot.lower_limits_deg[2]", "inconsistent", "joint 3"],
    );
}

#[test]
fn other_semantic_errors_name_their_field() {
    let unit = replaced("quaternion = [0.0, 0.9238795325112867", "quaternion = [0.5, 0.9238795325112867");
    assert_bad_input("quaternion", &unit, "quaternion = [0.5", &["initial.quaternion", "unit quaternion"]);
    let robot = replaced("robot = \"comau-smart-six\"", "robot = \"comau\"");
    assert_bad_input("robot", &robot, "robot = \"comau\"", &["robot", "comau-smart-six"]);
    let law = replaced("time_law = \"constant\"", "time_law = \"trapezoid\"");
    assert_bad_input("law", &law, "time_law = \"trapezoid\"", &["segments[0].max_acceleration", "missing"]);
    let extra = replaced("speed = 0.4 ", "speed = 0.4\nmax_jerk = 3.0 ");
    assert_bad_input("extra", &extra, "max_jerk", &["segments[0].max_jerk", "only used by"]);
    let arc = replaced("kind = \"line\"", "kind = \"arc\"");
    assert_bad_input("arc", &arc, "kind = \"arc\"", &["segments[0].via", "missing"]);
    let degenerate = replaced(FIG10_TO, "to = [1.1838396115694156, -0.29, -0.015505846660787182]");
    assert_bad_input("degenerate", &degenerate, "to = [1.1838396115694156, -0.29", &["segments[0].to", "degenerate"]);
    let both = replaced("[initial]", "[initial]\njoints = [0.0, -0.7, 0.0, 0.0, 0.3, 0.0]");
    assert_bad_input("both", &both, "joints = [0.0, -0.7", &["initial.joints", "not both"]);
    let missing = replaced("speed = 0.4 ", "# no speed ");
    assert_bad_input("missing", &missing, "[[segments]]", &["segments[0]", "missing field `speed`"]);
    let second = format!("{}\n[[segments]]\nkind = \"line\"\nto = [1.0, 0.29, -0.0155]\nspeed = 0.2\n", fig10());
    assert_bad_input("discontinuous", &second, "speed = 0.2", &["segments[1].speed", "continuous"]);
    // A hint whose turn takes q6 outside its limits (whole turns of it are inside): the hint is at fault, not
    // the start pose.
    let hint = replaced("0.0, 0.0, 0.0, 0.0]", "0.0, 0.0, 0.0, 999.0]");
    assert_bad_input(
        "hint",
        &hint,
        "near_joints = [",
        &["initial.near_joints", "outside its limits", "the turn this hint chose"],
    );
    // The predictive look-ahead with the SAS off was dropped without a word.
    let off = replaced("enabled = true", "enabled = false\npredictive = true");
    assert_bad_input("off", &off, "enabled = false", &["sas.enabled", "predictive look-ahead"]);
}

#[test]
fn missing_file_is_an_input_error() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let o = wristpass(["run", "does/not/exist.toml", "--out", out.to_str().unwrap()]);
    assert_input_error(&o, &["does/not/exist.toml", "cannot read"]);
    assert!(!out.exists());
}

/// A line whose paper turn takes q4 past +210° with preset `v4` (the case of
/// `crates/wristpass/tests/joint_limits.rs`): the run is held at the limit and reported not feasible; the
/// predictive SAS turns the other way, and so does the default paper SAS (`v5`, `v6`) (its sign rule checks the
/// limits).
/// q4 started at 135°: the paper SAS (preset `v4`) turns it past +210°, the predictive SAS does not.
const Q4_LIMIT: &str = r#"
title = "q4 started at 135°: the paper's turn passes +210°"
robot = "comau-smart-six"
sample_time_s = 0.002

[limits]
joint_velocity = 10.0
joint_acceleration = 25.0

[initial]
position = [0.9787786450253169, -0.20506096654409875, -0.01460584666078718]
quaternion = [0.36964381061438606, -0.2391176183943345, 0.8923991008325228, -0.0990457605412876]
near_joints = [0.0, -0.7853981633974483, 0.0, 2.6179938779914944, 0.0, 0.0]

[sas]
enabled = true
max_deviation_rad = 0.18
preset = "v4"

[[segments]]
kind = "line"
to = [1.3889005781135144, 0.20506096654409875, -0.01460584666078718]
speed = 0.4
time_law = "constant"
"#;

#[test]
fn joint_position_limits_make_a_run_infeasible() {
    let tmp = tempfile::tempdir().unwrap();
    let trajectory = tmp.path().join("q4_limit.toml");
    fs::write(&trajectory, Q4_LIMIT).unwrap();
    let paper = tmp.path().join("paper");
    let s = run_ok(&["run", trajectory.to_str().unwrap(), "--out", paper.to_str().unwrap()]);
    assert_eq!(s["feasible"], false, "{s}");
    assert_eq!(s["joint_limits_respected"], false);
    assert_eq!(s["first_joint_limit_violation"]["joint"], 4);
    assert!(s["status_counts"]["out_of_limits"].as_u64().unwrap() > 0);
    assert_eq!(s["predicted_manageable"], false);
    assert!(s["segments"][0]["prediction"]["reason"].as_str().unwrap().contains("joint 4 position"), "{s}");
    let predictive = tmp.path().join("predictive");
    let p = run_ok(&["run", trajectory.to_str().unwrap(), "--out", predictive.to_str().unwrap(), "--predictive"]);
    assert_eq!(p["feasible"], true, "{p}");
    assert_eq!(p["joint_limits_respected"], true);
    assert_eq!(p["status_counts"]["out_of_limits"], 0);
    let default_file = tmp.path().join("q4_limit_default.toml");
    fs::write(&default_file, fs::read_to_string(&trajectory).unwrap().replace("preset = \"v4\"\n", "")).unwrap();
    let default = tmp.path().join("default");
    let d = run_ok(&["run", default_file.to_str().unwrap(), "--out", default.to_str().unwrap()]);
    assert_eq!(d["joint_limits_respected"], true, "{d}");
    assert_eq!(d["feasible"], true, "{d}");
}

/// `first_violation.sample` is the row of joints.csv that holds the value (it was two samples late for a
/// program that starts at rest: the checker counted its rest history), and the verdict names the first
/// reason, a joint held at its limit included (it said "0 IK failure(s)").
#[test]
fn the_first_violation_and_the_verdict_name_the_right_sample() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("line");
    let o = wristpass(["run", "--example", "line_trapezoid", "--no-sas", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = check_outputs(&out);
    let v = &s["first_violation"];
    let (k, joint) = (v["sample"].as_u64().unwrap() as usize, v["joint"].as_u64().unwrap());
    let csv = fs::read_to_string(out.join("joints.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = csv.lines().nth(k + 1).unwrap().split(',').collect();
    let column = |name: &str| row[header.iter().position(|h| *h == name).unwrap()].parse::<f64>().unwrap();
    let prefix = if v["kind"] == "velocity" { "qd" } else { "qdd" };
    assert_eq!(column(&format!("{prefix}{joint}")), v["value"].as_f64().unwrap(), "{v}");
    assert_eq!(column("t"), v["t_s"].as_f64().unwrap(), "{v}");
    assert!(stdout(&o).contains(&format!("at t = {:.3} s", column("t"))), "{}", stdout(&o));

    let trajectory = tmp.path().join("q4_limit.toml");
    fs::write(&trajectory, Q4_LIMIT).unwrap();
    let held = tmp.path().join("held");
    let o = wristpass(["run", trajectory.to_str().unwrap(), "--out", held.to_str().unwrap()]);
    let text = stdout(&o);
    assert!(text.contains("NOT feasible: q4 = ") && text.contains("outside its position limits"), "{text}");
}

#[test]
fn sas_study_keys_and_preset_in_the_trajectory_file() {
    let tmp = tempfile::tempdir().unwrap();
    let text = replaced(
        "max_deviation_rad = 0.18",
        "preset = \"v1\"\nmax_deviation_rad = 0.18\ndelta_mm = 20\nslope = \"asymptote\"\nstar_distance = \"width:1\"\n\
         axis = \"arm-jacobian\"\ngamma_sign = \"fixed\"\nmargin = 0.95\nwindow = \"1.2,1,singular\"\n\
         least_violation = \"exact\"\nrest_end = \"cut\"\nactivation = \"needed:0.9\"\n\
         clipped_window = \"skip-narrow\"",
    );
    let file = tmp.path().join("study.toml");
    fs::write(&file, &text).unwrap();
    let s = run_ok(&["run", file.to_str().unwrap(), "--out", tmp.path().join("o").to_str().unwrap()]);
    assert_eq!(s["sas_enabled"], true);
    assert_bad_input(
        "bad_preset",
        &replaced("enabled = true", "enabled = true\npreset = \"v0\""),
        "preset",
        &["sas.preset", "v0"],
    );
    assert_bad_input(
        "bad_slope",
        &replaced("enabled = true", "enabled = true\nslope = \"steep\""),
        "slope",
        &["sas.slope", "steep"],
    );
    assert_bad_input(
        "bad_delta",
        &replaced("enabled = true", "enabled = true\ndelta_mm = -3"),
        "delta_mm",
        &["sas.delta_mm", "-3"],
    );
    assert_bad_input(
        "bad_margin",
        &replaced("enabled = true", "enabled = true\nmargin = 2.0"),
        "margin",
        &["sas.margin", "2"],
    );
    assert_bad_input(
        "bad_window",
        &replaced("enabled = true", "enabled = true\nwindow = \"1,0,star\""),
        "window",
        &["sas.window", "1,0,star"],
    );
    assert_bad_input(
        "bad_least_violation",
        &replaced("enabled = true", "enabled = true\nleast_violation = \"fast\""),
        "least_violation",
        &["sas.least_violation", "fast"],
    );
    assert_bad_input(
        "bad_rest_end",
        &replaced("enabled = true", "enabled = true\nrest_end = \"brake\""),
        "rest_end",
        &["sas.rest_end", "brake"],
    );
    assert_bad_input(
        "bad_activation",
        &replaced("enabled = true", "enabled = true\nactivation = \"needed:1.5\""),
        "activation",
        &["sas.activation", "1.5"],
    );
    assert_bad_input(
        "bad_clipped_window",
        &replaced("enabled = true", "enabled = true\nclipped_window = \"skip\""),
        "clipped_window",
        &["sas.clipped_window", "skip"],
    );
}

#[test]
fn a_segment_that_ends_at_rest_is_cut_to_end_at_rest_or_warns() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |name: &str, length: f64, extra: &[&str]| {
        let file = tmp.path().join(format!("{name}.toml"));
        fs::write(&file, rest_to_rest_line(length)).unwrap();
        let out = tmp.path().join(name);
        let mut args = vec!["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        run_ok(&args)
    };
    // 0.6 m: the look-ahead cuts the window's end, and the line ends at the nominal orientation.
    let cut = run("cut", 0.6, &[]);
    let lookahead = &cut["segments"][0]["prediction"]["lookahead"];
    assert_eq!(lookahead["ended_tilted"], false, "{cut}");
    let s_d = lookahead["rest_cut_m"].as_f64().expect("a cut");
    assert!(s_d > 0.3 && s_d < 0.6, "{s_d}");
    assert!(cut["final_deviation_rad"].as_f64().unwrap() < 1e-12, "{cut}");
    assert_eq!(cut["warnings"].as_array().unwrap().len(), 0, "{}", cut["warnings"]);
    // 0.45 m: no plan gets back in time; the run is feasible, ends tilted and says so.
    let tilted = run("tilted", 0.45, &[]);
    assert_eq!(tilted["feasible"], true, "{tilted}");
    assert_eq!(tilted["segments"][0]["prediction"]["lookahead"]["ended_tilted"], true);
    assert!(tilted["final_deviation_rad"].as_f64().unwrap() > 1e-3);
    let warnings = tilted["warnings"].to_string();
    assert!(warnings.contains("ends at rest") && warnings.contains("--predictive"), "{warnings}");
    // With the rule off, the 0.6 m line ends tilted and nothing is reported.
    let file = tmp.path().join("ignore.toml");
    fs::write(&file, rest_to_rest_line(0.6) + "\n[sas]\nrest_end = \"ignore\"\n").unwrap();
    let out = tmp.path().join("ignore");
    let ignore = run_ok(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(ignore["final_deviation_rad"].as_f64().unwrap() > 1e-4, "{ignore}");
    assert_eq!(ignore["segments"][0]["prediction"]["lookahead"]["ended_tilted"], false);
}

#[test]
fn a_nearly_straight_arc_is_refused_on_its_via_point_not_on_a_speed() {
    // A line to y = -0.1, then an arc whose via point lies 2e-10 m off the straight line: the circle has a
    // radius of about 1e8 m, whose recomputed start missed the line's end by 7e-9 m; the program refused
    // the junction, and the tool called it a speed jump ("starts at 0.4 m/s but segments[0] ends at 0.4 m/s").
    let text = replaced(FIG10_TO, "to = [1.1838396115694156, -0.1, -0.015505846660787182]")
        + "\n[[segments]]\nkind = \"arc\"\nvia = [1.1838396117694156, 0.1, -0.015505846660787182]\n\
           to = [1.1838396115694156, 0.29, -0.015505846660787182]\nspeed = 0.4\n";
    assert_bad_input(
        "nearly_straight_arc",
        &text,
        "via = [1.1838396117694156",
        &["segments[1].via", "radius of 9499", "more than the 10000 m supported", "kind = \"line\""],
    );
}

#[test]
fn a_half_turn_of_the_tool_is_refused_by_name() {
    // The start orientation turned by π about the tool z axis: rounding picked the direction of the turn.
    let text =
        replaced("speed = 0.4 ", "speed = 0.4\norientation_to = [-0.3826834323650897, 0.0, -0.9238795325112867, 0.0] ");
    assert_bad_input(
        "half_turn",
        &text,
        "orientation_to",
        &["segments[0].orientation_to", "3.14159", "180.000000°", "split the turn"],
    );
}

#[test]
fn the_sample_limit_counts_samples_as_the_program_does() {
    // 0.58 m at 0.00029 m/s: 2000 s, 1 000 001 samples at 2 ms (t = 0 is one). The error named the sample
    // time, though the speed alone makes the program too long.
    assert_bad_input(
        "samples_2000_s",
        &replaced("speed = 0.4 ", "speed = 0.00029 "),
        "speed = 0.00029",
        &["segments[0].speed", "2000.000 s", "1000001 samples", "more than the 1000000 supported"],
    );
}

#[test]
fn a_last_trapezoid_that_ends_in_motion_is_told_to_end_at_rest() {
    // A trapezoid that ends at 0.4 m/s off the grid: the warning said "End with a trapezoid / double-S".
    let text = replaced("time_law = \"constant\"", "time_law = \"trapezoid\"\nmax_acceleration = 1.5\nend_speed = 0.4");
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("moving_end.toml");
    fs::write(&file, &text).unwrap();
    let out = tmp.path().join("out");
    let summary = run_ok(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"]);
    let warnings = summary["warnings"].to_string();
    assert!(warnings.contains("ends at non-zero speed (0.4 m/s)"), "{warnings}");
    assert!(warnings.contains("end_speed = 0") && !warnings.contains("End with a trapezoid"), "{warnings}");
}
