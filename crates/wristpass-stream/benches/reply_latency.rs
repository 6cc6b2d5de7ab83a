//! Reply latency of the server, receive → send, measured by the server itself on every cycle of
//! loopback sessions against the emulator in lockstep (as fast as the replies come, 4 ms deadline).
//!
//! Each session streams the Fig. 10 line (0.58 m at 0.4 m/s through q5 = 0 of the Comau Smart SiX, 363
//! cycles of 4 ms). Three sources, sessions interleaved in the same process:
//! * `replay`: the same commands computed before (the protocol and the loop alone, the baseline);
//! * `paper`: the controller's `update` per cycle, paper SAS;
//! * `predictive-spread`: the predictive SAS, look-ahead spread at most 500 samples per cycle.
//!
//! `cargo bench -p wristpass-stream --bench reply_latency` (optional argument: sessions per source, 30).

use std::net::UdpSocket;
use std::sync::atomic::AtomicBool;

use nalgebra::Vector3;
use wristpass::kinematics::{presets, Joints};
use wristpass::sas::{JointBounds, SasConfig};
use wristpass::trajectory::{Line, Orientation, Path, Program, Segment, TimeLaw};
use wristpass::{Controller, ControllerConfig, ControllerError, InitialState, Mode, Status};
use wristpass_stream::emulator::{self, EmulatorConfig, Pace};
use wristpass_stream::rsi::Rsi;
use wristpass_stream::server::{serve, Ending, ServeConfig};
use wristpass_stream::source::{ControllerSource, JointSource, Replay};

const CYCLE: f64 = 0.004;

fn controller(mode: Mode, samples_per_cycle: Option<usize>) -> Controller<1> {
    let robot = presets::comau_smart_six();
    let q_sing = Joints::new(0.0, -std::f64::consts::FRAC_PI_4, 0.0, 0.0, 0.0, 0.0);
    let (centre, rotation) = robot.forward_matrix(&q_sing);
    let centre = centre + Vector3::new(0.0, 0.0, 1e-4);
    let line = Line::new(centre - Vector3::y() * 0.29, centre + Vector3::y() * 0.29).unwrap();
    let segment =
        Segment::new(Path::Line(line), Orientation::constant(rotation), TimeLaw::constant_speed(0.58, 0.4).unwrap())
            .unwrap();
    let mut program = Program::<1>::new(CYCLE).unwrap();
    program.push(segment).unwrap();
    let config = ControllerConfig {
        samples_per_cycle,
        sas: SasConfig { sample_time: CYCLE, max_deviation: 0.18, ..SasConfig::default() },
        ..ControllerConfig::new(mode)
    };
    Controller::new(robot, JointBounds::symmetric(10.0, 25.0), config, program, InitialState::AtStartNear(q_sing))
        .unwrap()
}

/// One session: the server's latencies (ns) and the emulator's late replies.
fn session(source: &mut impl JointSource) -> (Vec<u64>, u64) {
    let start = source.start();
    let start_deg: [f64; 6] = core::array::from_fn(|i| start[i].to_degrees());
    let server_socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let address = server_socket.local_addr().unwrap();
    let mut config = ServeConfig::new(CYCLE, JointBounds::symmetric(10.0, 25.0));
    config.hold_cycles = Some(0);
    config.first_wait = Some(10.0);
    config.moving_start = true;
    let robot = std::thread::spawn(move || {
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        socket.connect(address).unwrap();
        // More cycles than the session needs: the emulator stops when the server does (25 missing replies in
        // a row, not counted as late). It waits up to 50 ms for each reply: a reply it counted late would stop
        // the motion at speed (the server's rule), and the latency is what the server measures anyway.
        let config =
            EmulatorConfig { pace: Pace::Lockstep, reply_deadline: 0.05, ..EmulatorConfig::new(start_deg, 2000) };
        emulator::run(&socket, &config).unwrap()
    });
    let mut log = Vec::with_capacity(1000);
    let report = serve(&server_socket, &mut Rsi::new(), source, &config, &mut log, &AtomicBool::new(false));
    let robot = robot.join().unwrap();
    assert_eq!(report.ending, Ending::Completed, "{report:?}");
    // The program's cycles only (the hold after it does no SAS work).
    (log.iter().filter(|r| r.status.is_some()).map(|r| r.latency_ns).collect(), robot.late)
}

fn main() {
    let sessions: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(30);
    // The baseline's commands: the paper controller's, computed before.
    let mut recorder = ControllerSource::new(controller(Mode::Paper, None));
    let start = recorder.start();
    let mut steps: Vec<(Joints, Result<Status, ControllerError>)> = Vec::new();
    let mut q = start;
    loop {
        let result = recorder.next(&mut q);
        if result == Ok(Status::Finished) {
            break;
        }
        steps.push((q, result));
    }
    let names = ["replay", "paper", "predictive-spread"];
    let mut latencies: [Vec<u64>; 3] = Default::default();
    let mut late = [0u64; 3];
    for _ in 0..sessions {
        for (i, name) in names.iter().enumerate() {
            let (ns, l) = match *name {
                "replay" => session(&mut Replay::new(start, steps.clone())),
                "paper" => session(&mut ControllerSource::new(controller(Mode::Paper, None))),
                _ => session(&mut ControllerSource::new(controller(Mode::Predictive, Some(500)))),
            };
            latencies[i].extend(ns);
            late[i] += l;
        }
    }
    let median = |v: &[u64]| v[v.len() / 2] as f64 / 1000.0;
    for (i, name) in names.iter().enumerate() {
        let v = &mut latencies[i];
        v.sort_unstable();
        let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize] as f64 / 1000.0;
        println!(
            "{name:<18} {} cycles: median {:.1} us, p99 {:.1} us, p99.9 {:.1} us, max {:.1} us; late replies {}",
            v.len(),
            at(0.5),
            at(0.99),
            at(0.999),
            at(1.0),
            late[i]
        );
    }
    println!(
        "median ratio to replay: paper {:.2}, predictive-spread {:.2}",
        median(&latencies[1]) / median(&latencies[0]),
        median(&latencies[2]) / median(&latencies[0])
    );
}
