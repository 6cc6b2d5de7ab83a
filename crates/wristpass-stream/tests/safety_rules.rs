//! The server against the emulator on loopback (127.0.0.1, OS-chosen port), one test per safety rule.
//! The program is a synthetic rest-to-rest motion of every joint, within the bounds; the emulator runs
//! in lockstep with a 20 ms reply deadline (a reply missed under load would stop the motion at speed; the
//! tests that need one inject it), so each test takes about a second.

use std::net::UdpSocket;
use std::sync::atomic::{AtomicBool, Ordering};

use wristpass::kinematics::{IkError, Joints};
use wristpass::sas::JointBounds;
use wristpass::{ControllerError, Status};
use wristpass_stream::emulator::{self, EmulatorConfig, EmulatorReport, Injection, Pace};
use wristpass_stream::rsi::Rsi;
use wristpass_stream::server::{serve, CycleRecord, Ending, Fault, Phase, Report, ServeConfig};
use wristpass_stream::source::Replay;

const CYCLE: f64 = 0.004;
const START_DEG: [f64; 6] = [10.0, -45.0, 20.0, 0.0, 30.0, -5.0];

fn bounds() -> JointBounds {
    JointBounds::symmetric(1.0, 5.0)
}

fn start() -> Joints {
    Joints::from_fn(|i, _| START_DEG[i].to_radians())
}

/// A cosine ramp of 0.2 rad on every joint over `n` cycles, rest to rest (peak 0.63 rad/s, 3.9 rad/s²
/// at n = 125).
fn ramp(n: usize) -> Vec<(Joints, Result<Status, ControllerError>)> {
    (0..n)
        .map(|k| {
            let s = 0.5 - 0.5 * (std::f64::consts::PI * k as f64 / (n - 1) as f64).cos();
            (start().add_scalar(0.2 * s), Ok(Status::Nominal))
        })
        .collect()
}

struct Outcome {
    report: Report,
    log: Vec<CycleRecord>,
    robot: EmulatorReport,
}

fn session(
    steps: Vec<(Joints, Result<Status, ControllerError>)>,
    emulator: EmulatorConfig,
    interrupt_after: Option<std::time::Duration>,
) -> Outcome {
    let server_socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let address = server_socket.local_addr().unwrap();
    let mut config = ServeConfig::new(CYCLE, bounds());
    config.hold_cycles = Some(10);
    config.silence = 0.2;
    config.first_wait = Some(5.0);
    let interrupt = AtomicBool::new(false);
    let mut log = Vec::with_capacity(steps.len() + 400);
    let mut source = Replay::new(start(), steps);
    let (report, robot) = std::thread::scope(|scope| {
        let server = scope.spawn(|| serve(&server_socket, &mut Rsi::new(), &mut source, &config, &mut log, &interrupt));
        let robot_socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        robot_socket.connect(address).unwrap();
        let robot = scope.spawn(move || emulator::run(&robot_socket, &emulator).unwrap());
        if let Some(after) = interrupt_after {
            std::thread::sleep(after);
            interrupt.store(true, Ordering::Relaxed);
        }
        let report = server.join().unwrap();
        (report, robot.join().unwrap())
    });
    Outcome { report, log, robot }
}

fn lockstep(cycles: usize) -> EmulatorConfig {
    EmulatorConfig {
        pace: Pace::Lockstep,
        reply_deadline: 0.02,
        max_late_in_row: 15,
        ..EmulatorConfig::new(START_DEG, cycles)
    }
}

/// The cycles at which the joints the emulated robot reported break a bound, by backward differences at the
/// 4 ms cycle from rest at the start. The wire carries 1e-6°: the differences are taken on quantised values,
/// so the bounds get the quantisation's share (a half unit on each of the three samples of a second
/// difference).
fn robot_violations(robot: &EmulatorReport) -> Vec<(usize, f64, f64)> {
    let (v_max, a_max) = (1.0, 5.0);
    let unit = 0.5e-6_f64.to_radians();
    let (v_tol, a_tol) = (2.0 * unit / CYCLE, 4.0 * unit / (CYCLE * CYCLE));
    let q: Vec<Joints> = std::iter::repeat_n(start(), 2)
        .chain(robot.joints_deg.iter().map(|d| Joints::from_fn(|i, _| d[i].to_radians())))
        .collect();
    (2..q.len())
        .filter_map(|k| {
            let v = (q[k] - q[k - 1]) / CYCLE;
            let a = (q[k] - 2.0 * q[k - 1] + q[k - 2]) / (CYCLE * CYCLE);
            (v.amax() > v_max + v_tol || a.amax() > a_max + a_tol).then_some((k - 2, v.amax(), a.amax()))
        })
        .collect()
}

/// The robot's joints kept the bounds, except in the cycles where it stood for want of a reply in time (the
/// cycle after each late one): that stop is the controller's, and no command can undo it. What the server
/// sends after it must keep the bounds from where the robot stood.
fn robot_within_bounds(robot: &EmulatorReport) -> Result<(), String> {
    let stood: Vec<usize> = robot.late_cycles.iter().map(|c| c + 1).collect();
    match robot_violations(robot).into_iter().find(|(k, _, _)| !stood.contains(k)) {
        None => Ok(()),
        Some((k, v, a)) => Err(format!("cycle {k}: |q̇| {v} rad/s, |q̈| {a} rad/s² (the robot stood at {stood:?})")),
    }
}

#[test]
fn a_program_runs_and_the_robot_follows_one_cycle_later() {
    let steps = ramp(125);
    let out = session(steps.clone(), lockstep(1000), None);
    assert_eq!(out.report.ending, Ending::Completed, "{:?}", out.report);
    assert!(out.report.feasible());
    assert_eq!(out.report.program_cycles, 125);
    eprintln!("late replies: {} (emulator), {} (reported)", out.robot.late, out.report.late_replies);
    assert!(out.robot.late <= 5, "{} late replies", out.robot.late);
    // Every program command reached the robot exactly one cycle later (when its reply was in time).
    let motion: Vec<&CycleRecord> = out.log.iter().filter(|r| r.phase == Phase::Motion).collect();
    assert_eq!(motion.len(), 125);
    for (k, (record, (q, _))) in motion.iter().zip(&steps).enumerate() {
        assert!((record.command - q).amax() < 1e-15, "cycle {k}");
        if out.robot.late == 0 {
            let robot = out.robot.joints_deg[k + 1];
            for i in 0..6 {
                assert!((robot[i].to_radians() - q[i]).abs() < 1e-7, "cycle {k} joint {i}");
            }
        }
    }
    // Then it held the final position for the hold cycles.
    let hold: Vec<&CycleRecord> = out.log.iter().filter(|r| r.phase == Phase::Hold).collect();
    assert!(hold.len() >= 10);
    assert!(hold.iter().all(|r| (r.command - steps[124].0).amax() < 1e-15));
    // The robot's own motion kept the bounds too (`feasible` above checks what it applied).
    assert_eq!(out.robot.late, 0);
    robot_within_bounds(&out.robot).unwrap();
}

#[test]
fn a_robot_away_from_the_start_never_moves() {
    let mut off = START_DEG;
    off[2] += 0.02;
    let out = session(ramp(125), EmulatorConfig { start_deg: off, ..lockstep(200) }, None);
    match out.report.ending {
        Ending::Fault { cycle: 0, fault: Fault::StartMismatch { field: "AIPos.A3", joint: 3, off, .. } } => {
            assert!((off.to_degrees() - 0.02).abs() < 1e-9, "{off}")
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(out.report.cycles, 1, "one zero correction, then nothing");
    assert_eq!(out.robot.answered, 1);
    assert!(out.robot.joints_deg.iter().all(|q| *q == off), "the robot moved");
    // Within 0.01° it starts.
    let mut near = START_DEG;
    near[2] += 0.009;
    let out = session(ramp(125), EmulatorConfig { start_deg: near, ..lockstep(1000) }, None);
    assert!(!matches!(out.report.ending, Ending::Fault { fault: Fault::StartMismatch { .. }, .. }));
}

/// A fault at cycle `at` of the ramp: the robot is braked within the bounds and the fault reported.
fn assert_stopped(out: &Outcome, at: u64, what: &str) {
    match out.report.ending {
        Ending::Fault { cycle, .. } => assert_eq!(cycle, at, "{what}: {:?}", out.report.ending),
        other => panic!("{what}: {other:?}"),
    }
    assert!(out.log.iter().any(|r| r.phase == Phase::Stop), "{what}: never stopped");
    assert!(out.report.program_cycles < 125, "{what}: the program went on");
    // Every setpoint the robot applied kept the bounds, braking included, except where it stood for want of
    // a reply (the server's checker sees that stop as well).
    robot_within_bounds(&out.robot).map_err(|e| format!("{what}: {e}")).unwrap();
    assert_eq!(out.report.held_cycles, out.robot.late, "{what}");
    if out.robot.late == 0 {
        assert!(out.report.checker.feasible(), "{what}: {:?}", out.report.checker.first_violation);
    }
    let last = out.log.last().unwrap();
    let before = out.log[out.log.len() - 2];
    assert_eq!(last.command, before.command, "{what}: not at rest at the end");
}

#[test]
fn a_malformed_datagram_stops_the_motion() {
    let out = session(ramp(125), EmulatorConfig { inject: Some((40, Injection::Garbage)), ..lockstep(400) }, None);
    assert_stopped(&out, 40, "malformed");
    assert!(matches!(out.report.ending, Ending::Fault { fault: Fault::Malformed(_), .. }));
    assert_eq!(out.report.malformed, 1);
    // Not answered, so the robot stood at cycle 41, and it stays there: braking from where it stood (at
    // rest), not from the velocity of the commands sent before.
    assert_eq!(out.robot.late_cycles, [40]);
    let stood = out.robot.joints_deg[41];
    assert_eq!(out.robot.joints_deg[40], stood);
    assert!(out.robot.joints_deg[41..].iter().all(|q| *q == stood), "the robot moved after it stood");
}

#[test]
fn a_late_reply_at_speed_stops_where_the_robot_stood() {
    // The reply to cycle 40 comes too late for the controller (0.52 rad/s there): the robot stands for a
    // cycle. Sending it that command now would ask 130 rad/s² of it, so the motion stops where it stood.
    let out = session(ramp(125), EmulatorConfig { inject: Some((40, Injection::DropReply)), ..lockstep(400) }, None);
    assert_stopped(&out, 41, "late");
    match out.report.ending {
        Ending::Fault { fault: Fault::MissedReply(violation), .. } => {
            assert!(matches!(violation, wristpass::sas::Violation::Acceleration { .. }), "{violation:?}")
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(out.robot.late_cycles, [40]);
    assert!(!out.report.feasible());
    assert!(out.report.checker.first_violation.is_some(), "the stop at cycle 41 is in the checker");
    let stood = out.robot.joints_deg[41];
    assert!(out.robot.joints_deg[41..].iter().all(|q| *q == stood), "the robot moved after it stood");
}

#[test]
fn a_late_reply_at_low_speed_is_caught_up() {
    // At cycle 1 of the ramp the joints move at 0.008 rad/s: standing for a cycle and then getting the missed
    // command keeps the bounds, so the server sends it again and the program goes on one cycle later.
    let steps = ramp(125);
    let out =
        session(steps.clone(), EmulatorConfig { inject: Some((1, Injection::DropReply)), ..lockstep(1000) }, None);
    assert_eq!(out.report.ending, Ending::Completed, "{:?}", out.report);
    assert!(out.report.feasible(), "{:?}", out.report.checker.first_violation);
    assert_eq!((out.report.held_cycles, out.robot.late), (1, 1));
    assert_eq!(out.report.program_cycles, 125);
    robot_violations(&out.robot).is_empty().then_some(()).unwrap();
    // The robot applies program command k at cycle k + 1 up to the late reply, and at k + 2 after it.
    let robot = |c: usize| Joints::from_fn(|i, _| out.robot.joints_deg[c][i].to_radians());
    for (k, (q, _)) in steps.iter().enumerate() {
        let at = if k < 1 { k + 1 } else { k + 2 };
        assert!((robot(at) - q).amax() < 1e-7, "program command {k} at cycle {at}");
    }
    assert_eq!(out.robot.joints_deg[2], out.robot.joints_deg[1], "the robot stood at cycle 2");
    // The log's tracking error is against the setpoint the robot applied, which the emulator follows
    // exactly: about 0 throughout, also where the robot stood and the previous command was not applied.
    let largest = out.log.iter().map(|r| r.tracking_error).fold(0.0, f64::max);
    assert!(largest < 1e-7, "tracking error {largest:e} rad (the datagrams give 6 decimals of a degree)");
    let missed = out.log.windows(2).map(|w| (w[1].actual - w[0].command).amax()).fold(0.0, f64::max);
    assert!(missed > 1e-5, "against the previous command it would be {missed:e} rad");
}

#[test]
fn a_repeated_stamp_stops_the_motion() {
    let out = session(ramp(125), EmulatorConfig { inject: Some((40, Injection::RepeatStamp)), ..lockstep(400) }, None);
    assert_stopped(&out, 40, "stamp");
    assert!(matches!(
        out.report.ending,
        Ending::Fault { fault: Fault::StampNotIncreasing { previous, got }, .. } if previous == got
    ));
}

#[test]
fn a_tracking_error_stops_the_motion() {
    let inject = Injection::Offset { joint: 4, deg: 6.0 };
    let out = session(ramp(125), EmulatorConfig { inject: Some((40, inject)), ..lockstep(400) }, None);
    assert!(matches!(
        out.report.ending,
        Ending::Fault { cycle: 40, fault: Fault::Tracking { joint: 4, error } } if (error.to_degrees() - 6.0).abs() < 0.1
    ));
    assert!(out.log.iter().any(|r| r.phase == Phase::Stop));
    assert!(out.report.program_cycles < 125);
    // The commands (not the offset reports) are braked within the bounds.
    assert!(out.report.checker.feasible(), "{:?}", out.report.checker.first_violation);
}

#[test]
fn a_controller_failure_holds() {
    let mut steps = ramp(125);
    steps[60].1 = Err(ControllerError::IkFailed { k: 60, error: IkError::NonFinitePose });
    let out = session(steps, lockstep(400), None);
    assert_stopped(&out, 60, "sas");
    assert!(matches!(
        out.report.ending,
        Ending::Fault { fault: Fault::Controller(ControllerError::IkFailed { k: 60, .. }), .. }
    ));
}

#[test]
fn a_step_beyond_the_bounds_is_never_sent() {
    let mut steps = ramp(125);
    // A 0.01 rad jump: 2.5 rad/s at 4 ms, beyond 1 rad/s.
    for step in &mut steps[70..] {
        step.0[1] += 0.01;
    }
    let out = session(steps, lockstep(400), None);
    assert_stopped(&out, 70, "bound");
    assert!(matches!(out.report.ending, Ending::Fault { fault: Fault::Bound(_), .. }));
    assert!(out.report.checker.feasible());
}

#[test]
fn an_interrupt_brakes_and_ends() {
    // Real time: the interrupt comes 0.2 s into the 0.5 s ramp.
    // (With the 20 ms reply deadline of `lockstep`: the test is about the interrupt, not the timing.)
    let emulator = EmulatorConfig { pace: Pace::RealTime, ..lockstep(400) };
    let out = session(ramp(125), emulator, Some(std::time::Duration::from_millis(200)));
    eprintln!("late replies: {:?}", out.robot.late_cycles);
    match out.report.ending {
        Ending::Interrupted { .. } => {}
        // Under load a real-time reply can come late, which stops the motion before the interrupt.
        Ending::Fault { fault: Fault::MissedReply(_), .. } if out.robot.late > 0 => {}
        other => panic!("{other:?}"),
    }
    assert!(out.report.program_cycles < 125);
    assert!(out.log.iter().any(|r| r.phase == Phase::Stop));
    robot_within_bounds(&out.robot).unwrap();
    if out.robot.late == 0 {
        assert!(out.report.checker.feasible());
    }
}

#[test]
fn a_silent_robot_is_noticed_while_other_datagrams_arrive() {
    // The robot stops sending 30 cycles into the ramp while another address keeps sending well-formed
    // datagrams every 2 ms: those are ignored, and they must not keep the session alive.
    let server_socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let address = server_socket.local_addr().unwrap();
    let mut config = ServeConfig::new(CYCLE, bounds());
    config.silence = 0.2;
    config.first_wait = Some(5.0);
    let interrupt = AtomicBool::new(false);
    let done = AtomicBool::new(false);
    let mut log = Vec::with_capacity(1000);
    let mut source = Replay::new(start(), ramp(125));
    let (report, robot, elapsed) = std::thread::scope(|scope| {
        let server = scope.spawn(|| {
            let report = serve(&server_socket, &mut Rsi::new(), &mut source, &config, &mut log, &interrupt);
            done.store(true, Ordering::Relaxed);
            report
        });
        let robot_socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        robot_socket.connect(address).unwrap();
        let robot = emulator::run(&robot_socket, &lockstep(30)).unwrap();
        let robot_done = std::time::Instant::now();
        let foreign = UdpSocket::bind("127.0.0.1:0").unwrap();
        let frame = wristpass_stream::rsi::RobFrame { actual_deg: START_DEG, setpoint_deg: None, delay: None, ipoc: 1 };
        let mut buf = [0u8; 1024];
        let len = wristpass_stream::rsi::encode_rob(&frame, "Type", &mut buf).unwrap();
        // At most 5 s: far beyond the 0.2 s of silence.
        while !done.load(Ordering::Relaxed) && robot_done.elapsed().as_secs_f64() < 5.0 {
            let _ = foreign.send_to(&buf[..len], address);
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        let report = server.join().unwrap();
        (report, robot, robot_done.elapsed().as_secs_f64())
    });
    assert_eq!(robot.answered, 30);
    assert!(matches!(report.ending, Ending::Fault { fault: Fault::RobotSilent, .. }), "{:?}", report.ending);
    assert!(report.foreign > 10, "{} foreign datagrams", report.foreign);
    assert!(elapsed < 2.0, "the silence was noticed after {elapsed:.2} s");
}

/// The server in a thread, with `robot` playing the controller on its own socket (connected to the server).
fn serve_with<P: wristpass_stream::protocol::Protocol + Send, R: Send>(
    protocol: &mut P,
    config: &ServeConfig,
    steps: Vec<(Joints, Result<Status, ControllerError>)>,
    robot: impl FnOnce(UdpSocket) -> R + Send,
) -> (Report, Vec<CycleRecord>, R) {
    let server_socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let address = server_socket.local_addr().unwrap();
    let interrupt = AtomicBool::new(false);
    let mut log = Vec::with_capacity(steps.len() + 400);
    let mut source = Replay::new(start(), steps);
    let (report, r) = std::thread::scope(|scope| {
        let server = scope.spawn(|| serve(&server_socket, protocol, &mut source, config, &mut log, &interrupt));
        let robot_socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        robot_socket.connect(address).unwrap();
        robot_socket.set_read_timeout(Some(std::time::Duration::from_secs(5))).unwrap();
        let r = robot(robot_socket);
        (server.join().unwrap(), r)
    });
    (report, log, r)
}

fn test_config() -> ServeConfig {
    let mut config = ServeConfig::new(CYCLE, bounds());
    config.hold_cycles = Some(10);
    config.silence = 0.2;
    config.first_wait = Some(5.0);
    config
}

#[test]
fn a_reference_away_from_the_start_never_moves() {
    // AIPos at the start, but ASPos (the reference of AK) 3° off on A1: the first command would be a 3°
    // step. One zero correction, then nothing.
    let mut setpoint = START_DEG;
    setpoint[0] += 3.0;
    let frame = wristpass_stream::rsi::RobFrame {
        actual_deg: START_DEG,
        setpoint_deg: Some(setpoint),
        delay: Some(0),
        ipoc: 1000,
    };
    let (report, _, reply) = serve_with(&mut Rsi::new(), &test_config(), ramp(125), |socket| {
        let mut buf = [0u8; 1024];
        let len = wristpass_stream::rsi::encode_rob(&frame, "Type", &mut buf).unwrap();
        socket.send(&buf[..len]).unwrap();
        let n = socket.recv(&mut buf).unwrap();
        wristpass_stream::rsi::decode_reply(&buf[..n]).unwrap()
    });
    assert_eq!(reply.correction_deg, [0.0; 6], "the first reply moves the robot");
    match report.ending {
        Ending::Fault { cycle: 0, fault: fault @ Fault::StartMismatch { field: "ASPos.A1", joint: 1, off, .. } } => {
            assert!((off.to_degrees() - 3.0).abs() < 1e-9, "{off}");
            let message = fault.to_string();
            assert!(message.contains("`ASPos.A1` = 13.0000°") && message.contains("accepted: 0.0100°"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    assert!(!report.feasible());
    assert_eq!(report.cycles, 1);
}

#[test]
fn a_lost_datagram_without_delay_stops_where_the_robot_stood() {
    // A controller that sends no `<Delay>`; its datagram of cycle 40 (0.52 rad/s) is lost: the robot stands
    // a cycle, and the next IPOC is two cycles on. Resuming the program from there would ask ~130 rad/s².
    let emulator = EmulatorConfig { send_delay: false, inject: Some((40, Injection::Lose)), ..lockstep(400) };
    let out = session(ramp(125), emulator, None);
    match out.report.ending {
        Ending::Fault { fault: Fault::MissedReply(violation), .. } => {
            assert!(matches!(violation, wristpass::sas::Violation::Acceleration { .. }), "{violation:?}")
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(out.robot.late_cycles, [40]);
    assert_eq!(out.report.held_cycles, 1);
    assert!(!out.report.feasible());
    robot_within_bounds(&out.robot).unwrap();
    let stood = out.robot.joints_deg[41];
    assert!(out.robot.joints_deg[41..].iter().all(|q| *q == stood), "the robot moved after it stood");
}

#[test]
fn a_lost_datagram_at_low_speed_is_caught_up() {
    let emulator = EmulatorConfig { send_delay: false, inject: Some((1, Injection::Lose)), ..lockstep(1000) };
    let out = session(ramp(125), emulator, None);
    assert_eq!(out.report.ending, Ending::Completed, "{:?}", out.report);
    assert!(out.report.feasible(), "{:?}", out.report.checker.first_violation);
    assert_eq!((out.report.held_cycles, out.robot.late), (1, 1));
    assert_eq!(out.report.program_cycles, 125);
    assert!(robot_violations(&out.robot).is_empty());
}

/// RSI, but the `fail_at`-th reply (0-based) cannot be encoded.
struct FailingEncode {
    rsi: Rsi,
    calls: std::cell::Cell<u64>,
    fail_at: u64,
}

impl wristpass_stream::protocol::Protocol for FailingEncode {
    fn name(&self) -> &'static str {
        "failing"
    }
    fn reset(&mut self) {
        self.rsi.reset();
    }
    fn stamps_per_second(&self) -> Option<f64> {
        self.rsi.stamps_per_second()
    }
    fn decode(
        &mut self,
        datagram: &[u8],
    ) -> Result<wristpass_stream::protocol::RobotState, wristpass_stream::protocol::DecodeError> {
        self.rsi.decode(datagram)
    }
    fn encode(
        &self,
        reply: &wristpass_stream::protocol::Reply,
        buf: &mut [u8],
    ) -> Result<usize, wristpass_stream::protocol::EncodeError> {
        let k = self.calls.get();
        self.calls.set(k + 1);
        if k == self.fail_at {
            return Err(wristpass_stream::protocol::EncodeError::BufferTooSmall);
        }
        self.rsi.encode(reply, buf)
    }
}

#[test]
fn a_reply_that_cannot_be_sent_stops_and_brakes() {
    // At cycle 40 (0.52 rad/s) the reply cannot be encoded: that cycle goes unanswered (the robot stands),
    // and the server goes on answering with the brake instead of abandoning the robot.
    use wristpass_stream::protocol::Protocol as _;
    let _ = Rsi::new().name();
    let mut protocol = FailingEncode { rsi: Rsi::new(), calls: std::cell::Cell::new(0), fail_at: 40 };
    let emulator = lockstep(400);
    let (report, log, robot) =
        serve_with(&mut protocol, &test_config(), ramp(125), |socket| emulator::run(&socket, &emulator).unwrap());
    assert!(matches!(report.ending, Ending::Fault { cycle: 40, fault: Fault::Encode(_) }), "{:?}", report.ending);
    assert!(log.iter().filter(|r| r.phase == Phase::Stop).count() >= 10, "no braking after the failure");
    assert_eq!(robot.late_cycles, [40]);
    robot_within_bounds(&robot).unwrap();
    let stood = robot.joints_deg[41];
    assert!(robot.joints_deg[41..].iter().all(|q| *q == stood), "the robot moved after it stood");
}

#[test]
fn an_invalid_configuration_is_an_ending_not_a_panic() {
    for (config, field) in [
        (ServeConfig { silence: -1.0, ..test_config() }, "silence"),
        (ServeConfig { cycle: 0.0, ..test_config() }, "cycle"),
    ] {
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut source = Replay::new(start(), ramp(10));
        let report = serve(&socket, &mut Rsi::new(), &mut source, &config, &mut Vec::new(), &AtomicBool::new(false));
        match report.ending {
            Ending::Fault { cycle: 0, fault: Fault::InvalidConfig(e) } => assert!(e.starts_with(field), "{e}"),
            other => panic!("{other:?}"),
        }
        assert_eq!(report.cycles, 0);
    }
}

#[test]
fn datagrams_from_another_sender_than_the_robot_are_ignored() {
    // The server accepts only 127.0.0.1 at one port; the emulator sends from another port: nothing is
    // answered, every datagram is counted as foreign. From the accepted port the session runs.
    let robot_socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let robot_address = robot_socket.local_addr().unwrap();
    let run = |accepted_port: u16, cycles: usize| {
        let server_socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        robot_socket.connect(server_socket.local_addr().unwrap()).unwrap();
        let mut config = test_config();
        config.first_wait = Some(0.5);
        config.robot = Some((robot_address.ip(), Some(accepted_port)));
        let mut source = Replay::new(start(), ramp(125));
        let mut log = Vec::with_capacity(1000);
        let interrupt = AtomicBool::new(false);
        std::thread::scope(|scope| {
            let server =
                scope.spawn(|| serve(&server_socket, &mut Rsi::new(), &mut source, &config, &mut log, &interrupt));
            let emulator = EmulatorConfig { max_late_in_row: 20, ..lockstep(cycles) };
            let robot = emulator::run(&robot_socket, &emulator).unwrap();
            (server.join().unwrap(), robot)
        })
    };
    let (report, robot) = run(robot_address.port().wrapping_add(1), 20);
    assert_eq!(report.ending, Ending::NoRobot, "{report:?}");
    assert_eq!((report.foreign, report.cycles, robot.answered), (20, 0, 0));
    let (report, robot) = run(robot_address.port(), 1000);
    assert_eq!(report.ending, Ending::Completed, "{report:?}");
    assert_eq!(report.foreign, 0);
    assert!(robot.answered > 125);
}
