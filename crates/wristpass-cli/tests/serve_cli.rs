//! `wristpass serve` end to end on loopback: the binary listens on 127.0.0.1 (OS-chosen port), the RSI
//! emulator of `wristpass-stream` plays the controller, and the test checks what the emulated robot did.
//! Every run is bounded: `--wait-s` and `--silence-ms` end the server, the emulator has a cycle count.

mod common;

use std::io::{BufRead, BufReader};
use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{repo_root, rest_to_rest_line};
use wristpass::kinematics::Joints;
use wristpass::math::rotation_angle_between;
use wristpass::trajectory::Sample;
use wristpass_cli::spec::{self, Overrides, RunProgram, RunSpec, Source};
use wristpass_stream::emulator::{self, EmulatorConfig, EmulatorReport, Injection, Pace};

const CYCLE: f64 = 0.004;

/// Late replies allowed (2 % of a Fig. 10 session): zero are expected on an idle machine, but the
/// emulator's and the server's threads share the test machine's cores with everything else.
const MAX_LATE: u64 = 8;

/// The trajectory file, as `serve` plans it: on the 4 ms cycle.
fn planned(file: &Path) -> (RunSpec, RunProgram) {
    let spec = spec::load(Source::read(file).unwrap(), Overrides::default()).unwrap();
    let mut program = RunProgram::new(CYCLE).unwrap();
    for segment in spec.program.segments() {
        program.push(*segment).unwrap();
    }
    (spec, program)
}

fn start_deg(spec: &RunSpec) -> [f64; 6] {
    let q = spec.robot.parameters().convention.to_maker(&spec.initial);
    core::array::from_fn(|i| q[i].to_degrees())
}

struct Server {
    child: Child,
    address: SocketAddr,
    stdout: BufReader<std::process::ChildStdout>,
}

fn spawn(file: &Path, out: &Path, extra: &[&str]) -> Server {
    let mut child = Command::new(env!("CARGO_BIN_EXE_wristpass"))
        .arg("serve")
        .arg(file)
        .args(["--rsi", "127.0.0.1:0", "--wait-s", "20", "--silence-ms", "300", "--out"])
        .arg(out)
        .args(extra)
        .current_dir(repo_root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    stdout.read_line(&mut line).unwrap();
    let address = line
        .split("listening on ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .unwrap_or_else(|| panic!("no address in `{line}`"))
        .parse()
        .unwrap();
    Server { child, address, stdout }
}

/// Waits (at most 30 s) for the server to exit: (exit code, stdout, stderr).
fn finish(mut server: Server) -> (Option<i32>, String, String) {
    let deadline = Instant::now() + Duration::from_secs(30);
    let status = loop {
        if let Some(status) = server.child.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > deadline {
            let _ = server.child.kill();
            panic!("wristpass serve did not exit");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let mut out = String::new();
    std::io::Read::read_to_string(&mut server.stdout, &mut out).unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(server.child.stderr.as_mut().unwrap(), &mut err).unwrap();
    (status.code(), out, err)
}

fn robot(address: SocketAddr, config: &EmulatorConfig) -> EmulatorReport {
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    socket.connect(address).unwrap();
    emulator::run(&socket, config).unwrap()
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// Cycles near a late reply: the robot stood still for a cycle there, as a real one does.
fn near_late(robot: &EmulatorReport, k: usize) -> bool {
    robot.late_cycles.iter().any(|&l| k + 1 >= l && k <= l + 3)
}

/// The robot's joints follow the program one cycle later: position on the path within 1e-6 m (FK),
/// orientation deviation within its bound; backward differences (from `first_checked` on) within the
/// bounds, up to the wire's 1e-6° quantisation.
#[allow(clippy::needless_range_loop)] // joints i of three consecutive cycles
fn check_robot(spec: &RunSpec, program: &RunProgram, robot: &EmulatorReport, first_checked: usize) {
    let q: Vec<Joints> = robot
        .joints_deg
        .iter()
        .map(|d| spec.robot.parameters().convention.to_table(&Joints::from_fn(|i, _| d[i].to_radians())))
        .collect();
    let n = program.sample_count();
    assert!(q.len() > n + 1, "the robot ran {} cycles for {n} samples", q.len());
    let mut sample = Sample::default();
    let (mut worst_position, mut worst_deviation) = (0.0_f64, 0.0_f64);
    for k in 0..n {
        assert!(program.sample(k, &mut sample));
        if near_late(robot, k) {
            continue;
        }
        let (p, r) = spec.robot.forward_matrix(&q[k + 1]);
        worst_position = worst_position.max((p - sample.position).norm());
        worst_deviation = worst_deviation.max(rotation_angle_between(&sample.rotation, &r));
    }
    eprintln!("robot: position error {worst_position:.3e} m, deviation {worst_deviation:.4} rad");
    assert!(worst_position <= 1e-6, "{worst_position} m off the path");
    assert!(worst_deviation <= spec.config.max_deviation + 1e-6, "deviation {worst_deviation} rad");
    let unit = 0.5e-6_f64.to_radians();
    let b = &spec.bounds;
    let (mut peak_v, mut peak_a) = (0.0_f64, 0.0_f64);
    for k in first_checked.max(2)..q.len() {
        if near_late(robot, k) || near_late(robot, k.saturating_sub(1)) {
            continue;
        }
        for i in 0..6 {
            let v = (q[k][i] - q[k - 1][i]) / CYCLE;
            let a = (q[k][i] - 2.0 * q[k - 1][i] + q[k - 2][i]) / (CYCLE * CYCLE);
            let (v_tol, a_tol) = (2.0 * unit / CYCLE, 4.0 * unit / (CYCLE * CYCLE));
            assert!(
                v <= b.velocity_max[i] + v_tol && v >= b.velocity_min[i] - v_tol,
                "cycle {k} q{}: {v} rad/s",
                i + 1
            );
            assert!(
                a <= b.acceleration_max[i] + a_tol && a >= b.acceleration_min[i] - a_tol,
                "cycle {k} q{}: {a} rad/s²",
                i + 1
            );
            peak_v = peak_v.max(v.abs() / b.velocity_max[i]);
            peak_a = peak_a.max(a.abs() / b.acceleration_max[i]);
        }
    }
    eprintln!("robot: peak |dq|/bound {peak_v:.4}, |ddq|/bound {peak_a:.4}");
}

/// The emulator in lockstep, waiting up to 20 ms for each reply: for the tests that are not about timing (a
/// reply late under load would stop the motion at speed, `docs/serve.md`).
fn lockstep(start_deg: [f64; 6], cycles: usize) -> EmulatorConfig {
    EmulatorConfig { pace: Pace::Lockstep, reply_deadline: 0.02, ..EmulatorConfig::new(start_deg, cycles) }
}

fn out_dir(name: &str) -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join(name);
    (tmp, out)
}

#[test]
fn fig10_through_the_singularity_at_4_ms() {
    let file = repo_root().join("examples/fig10.toml");
    let (spec, program) = planned(&file);
    let (_tmp, out) = out_dir("fig10");
    let server = spawn(&file, &out, &["--moving-start"]);
    // Real time, as a controller: 363 program cycles, a short braking stop, a few cycles of hold.
    let config = EmulatorConfig::new(start_deg(&spec), program.sample_count() + 40);
    let robot = robot(server.address, &config);
    let (code, stdout, stderr) = finish(server);
    eprintln!("{stdout}{stderr}");
    eprintln!("late replies: {} at cycles {:?} (zero expected on an idle machine)", robot.late, robot.late_cycles);
    let s = summary(&out);
    if robot.late > 0 && code == Some(1) {
        // Under load a reply can miss its 4 ms: the robot stood for a cycle, and catching up at this speed
        // would break a bound, so the server stopped there (safety_rules.rs tests that rule exactly).
        assert_eq!(s["ending"]["fault"], "missed-reply", "{stderr}");
        assert!(s["robot_held_cycles"].as_u64().unwrap() >= 1, "{s}");
        return;
    }
    assert_eq!(code, Some(0), "{stderr}");
    assert!(robot.late <= MAX_LATE, "{} late replies", robot.late);
    assert_eq!(s["robot_held_cycles"], robot.late, "{s}");
    // The robot enters moving: its first two steps are not checked against rest.
    check_robot(&spec, &program, &robot, 3);
    assert_eq!(s["ending"]["kind"], "completed");
    assert_eq!(s["feasible"], true);
    assert_eq!(s["sample_time_s"]["file"], 0.002);
    assert_eq!(s["sample_time_s"]["used"], 0.004);
    assert_eq!(s["program_cycles"], program.sample_count());
    assert!(s["sas_status_counts"]["active"].as_u64().unwrap() > 50, "{s}");
    assert!(stdout.contains("sample_time_s = 0.002 s was replaced"), "{stdout}");
    let csv = std::fs::read_to_string(out.join("joints.csv")).unwrap();
    assert!(csv.starts_with("cycle,ipoc,t_s,phase,status,q1_cmd_rad"), "{}", &csv[..80]);
    assert_eq!(csv.lines().count(), 1 + s["cycles"].as_u64().unwrap() as usize);
}

const TWO_SEGMENTS: &str = r#"
title = "Two rest-to-rest lines, the first through the wrist singularity"
robot = "comau-smart-six"
sample_time_s = 0.002

[limits]
joint_velocity = 10.0
joint_acceleration = 25.0

# The default SAS (preset v6; v4 and v5 behave the same here). With v3 the first line ends at rest (its window is cut, docs/sas.md, "A
# segment that ends at rest") but the second line's plan is infeasible: θ̃ is stopped at the plan's θ while
# still rising (q4 at 6.8 times its acceleration bound); v4 bounds θ̃ by the maximum deviation instead.

[initial]
position = [1.097635, -0.287348, -0.015506]
quaternion = [0.0, 0.9238795325112867, 0.0, 0.3826834323650897]
near_joints = [0.0, -0.7853981633974483, 0.0, 0.0, 0.0, 0.0]

[[segments]]
kind = "line"
to = [1.270044, 0.287348, -0.015506]
speed = 0.5
time_law = "trapezoid"
max_acceleration = 1.5

[[segments]]
kind = "line"
to = [1.170044, 0.287348, -0.115506]
speed = 0.3
time_law = "trapezoid"
max_acceleration = 1.5
"#;

#[test]
fn a_two_segment_program_rest_to_rest() {
    let (tmp, out) = out_dir("two");
    let file = tmp.path().join("two.toml");
    std::fs::write(&file, TWO_SEGMENTS).unwrap();
    let (spec, program) = planned(&file);
    // The predictive SAS, its look-ahead spread over the cycles (the second segment is planned ahead).
    let server = spawn(&file, &out, &["--hold-s", "0.04", "--predictive", "--samples-per-cycle", "50"]);
    let config = EmulatorConfig { pace: Pace::Lockstep, ..lockstep(start_deg(&spec), program.sample_count() + 200) };
    let robot = robot(server.address, &config);
    let (code, stdout, stderr) = finish(server);
    eprintln!("{stdout}{stderr}");
    eprintln!("late replies: {} at cycles {:?}", robot.late, robot.late_cycles);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(robot.late <= MAX_LATE, "{} late replies", robot.late);
    // From rest to rest: every step is checked, the first one included.
    check_robot(&spec, &program, &robot, 0);
    let s = summary(&out);
    assert_eq!(s["ending"]["kind"], "completed");
    assert_eq!(s["feasible"], true);
    assert_eq!(s["commands"]["checked_from_rest"], true);
    assert_eq!(s["program_cycles"], program.sample_count());
    // --hold-s 0.04 at 4 ms: 10 cycles at rest after the end (the program ends at rest).
    assert_eq!(s["hold_cycles"], 11, "{s}");
    // Every cycle kept the look-ahead's budget, and the look-ahead used it.
    assert_eq!(s["lookahead_samples_per_cycle_max"], 50, "{s}");
    let csv = std::fs::read_to_string(out.join("joints.csv")).unwrap();
    let column = csv.lines().next().unwrap().split(',').position(|c| c == "lookahead_samples").unwrap();
    let per_cycle: Vec<u64> = csv.lines().skip(1).map(|l| l.split(',').nth(column).unwrap().parse().unwrap()).collect();
    assert!(per_cycle.iter().all(|&n| n <= 50) && per_cycle.iter().filter(|&&n| n > 0).count() > 5);
}

/// A rest-to-rest line too short for the window's return (docs/sas.md, "A segment that ends at rest"): the
/// robot stops with the tool still tilted. `serve` says so before anything moves, as `run` does, and keeps
/// the warning in summary.json; a line long enough to return has no warning.
#[test]
fn a_program_that_ends_tilted_is_reported_before_it_moves() {
    let session = |name: &str, length: f64| {
        let (tmp, out) = out_dir(name);
        let file = tmp.path().join(format!("{name}.toml"));
        std::fs::write(&file, rest_to_rest_line(length)).unwrap();
        let (spec, program) = planned(&file);
        let mut server = spawn(&file, &out, &["--hold-s", "0.02"]);
        let mut before = String::new();
        if name == "tilted" {
            // Said before the first datagram: read while the server still waits for the robot.
            BufReader::new(server.child.stderr.as_mut().unwrap()).read_line(&mut before).unwrap();
        }
        let config = lockstep(start_deg(&spec), program.sample_count() + 100);
        let robot = robot(server.address, &config);
        let (code, stdout, stderr) = finish(server);
        assert_eq!(code, Some(0), "{stdout}{stderr}");
        check_robot(&spec, &program, &robot, 0);
        (summary(&out), before + &stderr, tmp)
    };
    let (tilted, stderr, _tmp) = session("tilted", 0.45);
    assert_eq!(tilted["feasible"], true, "{tilted}");
    let warnings = tilted["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].as_str().unwrap().contains("ends at rest"), "{warnings:?}");
    assert!(stderr.contains("warning: segments[0]: the segment ends at rest"), "{stderr}");
    assert!(tilted["planned_final_deviation_rad"].as_f64().unwrap() > 1e-3, "{tilted}");
    let (back, stderr, _tmp) = session("back", 0.6);
    assert_eq!(back["warnings"].as_array().unwrap().len(), 0, "{back}");
    assert!(!stderr.contains("warning"), "{stderr}");
    assert!(back["planned_final_deviation_rad"].as_f64().unwrap() < 1e-12, "{back}");
}

#[test]
fn a_robot_off_the_start_exits_1_and_never_moves() {
    let file = repo_root().join("examples/line_trapezoid.toml");
    let (spec, _) = planned(&file);
    let (_tmp, out) = out_dir("off");
    let server = spawn(&file, &out, &[]);
    let mut start = start_deg(&spec);
    start[1] += 0.05;
    // A 50 ms reply deadline (the emulator's cycle): the one reply is counted even on a loaded machine.
    let config = EmulatorConfig { pace: Pace::Lockstep, cycle: 0.05, ..EmulatorConfig::new(start, 50) };
    let robot = robot(server.address, &config);
    let (code, _, stderr) = finish(server);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.contains("`AIPos.A2` = ") && stderr.contains("(0.0500° off, accepted: 0.0100°)"), "{stderr}");
    assert!(robot.joints_deg.iter().all(|q| *q == start), "the robot moved");
    assert_eq!(robot.answered, 1, "one zero correction");
    assert_eq!(summary(&out)["ending"]["fault"], "start-mismatch");
}

#[test]
fn a_tracking_error_stops_and_exits_1() {
    let file = repo_root().join("examples/line_trapezoid.toml");
    let (spec, _) = planned(&file);
    let (_tmp, out) = out_dir("tracking");
    let server = spawn(&file, &out, &["--max-tracking-deg", "1"]);
    let inject = Some((100, Injection::Offset { joint: 6, deg: 1.5 }));
    let config = EmulatorConfig { inject, ..lockstep(start_deg(&spec), 300) };
    robot(server.address, &config);
    let (code, _, stderr) = finish(server);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.contains("stopped at cycle 100: tracking error of joint 6"), "{stderr}");
    assert!(stderr.contains("between the actual position and the setpoint the robot applied"), "{stderr}");
    let s = summary(&out);
    assert_eq!(s["ending"]["fault"], "tracking-error");
    assert_eq!(s["commands"]["first_violation"], serde_json::Value::Null, "the stop kept the bounds: {s}");
    // joints.csv's tracking column is what the rule checks: its largest value is the summary's.
    let csv = std::fs::read_to_string(out.join("joints.csv")).unwrap();
    let column = csv.lines().next().unwrap().split(',').position(|c| c == "tracking_error_rad").unwrap();
    let largest =
        csv.lines().skip(1).map(|l| l.split(',').nth(column).unwrap().parse::<f64>().unwrap()).fold(0.0, f64::max);
    assert_eq!(largest, s["max_tracking_error"]["rad"].as_f64().unwrap(), "{s}");
}

/// Sends `signal` 0.4 s into a real-time session: the server brakes, writes its outputs and exits with
/// 128 + the signal's number.
#[cfg(unix)]
fn interrupt_with(signal: &str, code: i32) {
    let file = repo_root().join("examples/line_trapezoid.toml");
    let (spec, _) = planned(&file);
    let (_tmp, out) = out_dir("signal");
    let server = spawn(&file, &out, &[]);
    let pid = server.child.id().to_string();
    let address = server.address;
    let start = start_deg(&spec);
    // A 20 ms reply deadline: the test is about the signal, and a reply late under load would stop the motion.
    let config = EmulatorConfig { reply_deadline: 0.02, ..EmulatorConfig::new(start, 400) };
    let robot = std::thread::spawn(move || robot(address, &config));
    std::thread::sleep(Duration::from_millis(400));
    assert!(Command::new("kill").args([signal, &pid]).status().unwrap().success());
    let (code_seen, _, stderr) = finish(server);
    robot.join().unwrap();
    assert_eq!(code_seen, Some(code), "{stderr}");
    assert!(stderr.contains("interrupted at cycle"), "{stderr}");
    let s = summary(&out);
    assert_eq!(s["ending"]["kind"], "interrupted");
    assert!(s["stop_cycles"].as_u64().unwrap() >= 1);
    assert_eq!(s["commands"]["first_violation"], serde_json::Value::Null, "{s}");
}

#[cfg(unix)]
#[test]
fn sigint_brakes_writes_the_outputs_and_exits() {
    interrupt_with("-INT", 130);
}

#[cfg(unix)]
#[test]
fn sigterm_brakes_writes_the_outputs_and_exits() {
    interrupt_with("-TERM", 143);
}

#[test]
fn bad_arguments_are_named() {
    let o = common::wristpass(["serve", "examples/fig10.toml", "--rsi", "127.0.0.1:0", "--out", "/nonexistent/x"]);
    common::assert_input_error(&o, &["starts at 0.4 m/s", "--moving-start"]);
    let base = ["serve", "examples/line_trapezoid.toml", "--out", "/nonexistent/x"];
    let cases: [(&[&str], &str); 9] = [
        (&["--rsi", "127.0.0.1:0", "--controller", "127.0.0.1:99999"], "--controller"),
        (&["--rsi", "127.0.0.1:0", "--controller", "127.0.0.1:x"], "--controller"),
        (&["--rsi", "127.0.0.1:0", "--controller", "127.0.0.1:0"], "port 0"),
        (&["--rsi", "127.0.0.1:0", "--cycle-ms", "nan"], "--cycle-ms"),
        (&["--rsi", "127.0.0.1:0", "--cycle-ms", "5000"], "--cycle-ms"),
        (&["--rsi", "127.0.0.1:0", "--hold-s=-1"], "--hold-s"),
        (&["--rsi", "127.0.0.1:0", "--max-tracking-deg", "0"], "--max-tracking-deg"),
        (&["--rsi", "127.0.0.1:0", "--samples-per-cycle", "0"], "--samples-per-cycle"),
        (&["--rsi", "no-port"], "--rsi"),
    ];
    for (extra, needle) in cases {
        let o = common::wristpass(base.iter().chain(extra));
        common::assert_input_error(&o, &[needle]);
    }
}

#[test]
fn the_emulator_subcommand_drives_serve() {
    let file = repo_root().join("examples/line_trapezoid.toml");
    let (_tmp, out) = out_dir("demo");
    let server = spawn(&file, &out, &["--hold-s", "0.02"]);
    let robot = common::wristpass([
        "rsi-emulator",
        &server.address.to_string(),
        "--file",
        "examples/line_trapezoid.toml",
        "--lockstep",
        "--cycles",
        "1000",
    ]);
    let (code, _, stderr) = finish(server);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(robot.status.success(), "{}", common::stderr(&robot));
    assert!(common::stdout(&robot).contains("the server stopped answering"), "{}", common::stdout(&robot));
    assert_eq!(summary(&out)["ending"]["kind"], "completed");
}

/// examples/line_trapezoid.toml with q1 limited to [-20°, 10°]: the line turns q1 from -15.6° to +13.4°.
const LIMITED: &str = r#"
title = "Line, trapezoidal time law, q1 limited"
sample_time_s = 0.002

[robot]
preset = "comau-smart-six"
lower_limits_deg = [-20.0, -175.0, -90.0, -210.0, -130.0, -2700.0]
upper_limits_deg = [10.0, 65.0, 80.0, 210.0, 130.0, 2700.0]

[limits]
joint_velocity = 10.0
joint_acceleration = 25.0

[initial]
position = [1.097635, -0.287348, -0.015506]
quaternion = [0.0, 0.9238795325112867, 0.0, 0.3826834323650897]
near_joints = [0.0, -0.7853981633974483, 0.0, 0.0, 0.0, 0.0]

[[segments]]
kind = "line"
to = [1.270044, 0.287348, -0.015506]
speed = 0.5
time_law = "trapezoid"
max_acceleration = 1.5
"#;

#[test]
fn a_program_leaving_the_position_limits_is_refused() {
    let (tmp, out) = out_dir("limits");
    let file = tmp.path().join("limits.toml");
    std::fs::write(&file, LIMITED).unwrap();
    let o = common::wristpass([
        "serve".as_ref(),
        file.as_os_str(),
        "--rsi".as_ref(),
        "127.0.0.1:0".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", common::stderr(&o));
    assert!(common::stderr(&o).contains("q1 = 10.0"), "{}", common::stderr(&o));
    assert!(common::stdout(&o).is_empty(), "nothing may be bound: {}", common::stdout(&o));
    assert!(!out.exists());
}

#[test]
fn a_closed_stdout_does_not_lose_the_ending() {
    // The reader of stdout goes away after the first lines: the summary lines cannot be written, but the
    // process is not killed by SIGPIPE, and stderr and the exit code say how the session ended.
    let file = repo_root().join("examples/line_trapezoid.toml");
    let (spec, _) = planned(&file);
    let (_tmp, out) = out_dir("closed");
    let mut server = spawn(&file, &out, &["--hold-s", "0.02"]);
    let mut line = String::new();
    server.stdout.read_line(&mut line).unwrap();
    assert!(line.contains("must stand at"), "{line}");
    let Server { mut child, address, stdout } = server;
    drop(stdout);
    let robot = robot(address, &lockstep(start_deg(&spec), 2000));
    assert!(robot.answered > 100);
    let deadline = Instant::now() + Duration::from_secs(30);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        assert!(Instant::now() < deadline, "wristpass serve did not exit");
        std::thread::sleep(Duration::from_millis(10));
    };
    let mut err = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(0), "{status:?}: {err}");
    assert!(err.contains("wristpass serve: completed") && err.contains("cannot write to stdout"), "{err}");
    assert_eq!(summary(&out)["ending"]["kind"], "completed");
}

#[test]
fn outputs_that_cannot_be_written_are_reported_with_the_ending() {
    // Something else writes into --out during the session: the result cannot replace it, and the error
    // says both that the session completed and that the outputs are not where asked.
    let file = repo_root().join("examples/line_trapezoid.toml");
    let (spec, _) = planned(&file);
    let (_tmp, out) = out_dir("taken");
    let server = spawn(&file, &out, &["--hold-s", "0.02"]);
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let robot = robot(server.address, &lockstep(start_deg(&spec), 2000));
    assert!(robot.answered > 100);
    let (code, _, stderr) = finish(server);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("the session completed") && stderr.contains("the outputs were not written"), "{stderr}");
}

#[test]
fn the_emulator_refuses_a_cycle_count_it_cannot_hold() {
    for cycles in ["18446744073709551615", "100000000000", "0"] {
        let o = common::wristpass(["rsi-emulator", "127.0.0.1:9", "--start-deg", "0,0,0,0,0,0", "--cycles", cycles]);
        let e = common::assert_input_error(&o, &["--cycles"]);
        assert!(e.contains(cycles), "{e}");
    }
}
