//! A whole session of `serve` allocates nothing on the server's thread once its log is reserved: the
//! per-datagram path (receive, decode, the controller's update, safety, encode, send, log) is
//! allocation-free. Runs the predictive controller through the Fig. 10 singularity.

use std::net::UdpSocket;
use std::sync::atomic::AtomicBool;

use nalgebra::Vector3;
use wristpass::kinematics::{presets, Joints};
use wristpass::sas::{JointBounds, SasConfig};
use wristpass::trajectory::{Line, Orientation, Path, Program, Segment, TimeLaw};
use wristpass::{Controller, ControllerConfig, InitialState, Mode};
use wristpass_stream::emulator::{self, EmulatorConfig, Pace};
use wristpass_stream::rsi::{decode, Rsi};
use wristpass_stream::server::{serve, Ending, ServeConfig};
use wristpass_stream::source::{ControllerSource, JointSource};

// The core's counting allocator, shared by every no-allocation test.
#[path = "../../wristpass/tests/common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

#[test]
fn decoding_allocates_nothing() {
    let datagram = br#"<Rob TYPE="KUKA"><RIst X="1" Y="2" Z="3" A="4" B="5" C="6"/><AIPos A1="0.0" A2="-90.0" A3="90.0" A4="0.0" A5="90.0" A6="0.0"/><ASPos A1="0.0" A2="-90.0" A3="90.0" A4="0.0" A5="90.0" A6="0.0"/><Delay D="0"/><IPOC>123</IPOC></Rob>"#;
    let before = allocations();
    for _ in 0..100 {
        assert!(decode(datagram).is_ok());
        assert!(decode(b"<Rob><AIPos A1=\"x\"/></Rob>").is_err());
    }
    assert_eq!(allocations() - before, 0);
}

/// The Fig. 10 line (0.58 m at 0.4 m/s through q5 = 0 of the Comau Smart SiX) on a 4 ms cycle, driven by
/// the predictive controller with its look-ahead spread over the cycles.
fn fig10_controller() -> Controller<1> {
    let robot = presets::comau_smart_six();
    let q_sing = Joints::new(0.0, -std::f64::consts::FRAC_PI_4, 0.0, 0.0, 0.0, 0.0);
    let (centre, rotation) = robot.forward_matrix(&q_sing);
    let centre = centre + Vector3::new(0.0, 0.0, 1e-4);
    let dir = Vector3::y();
    let line = Line::new(centre - dir * 0.29, centre + dir * 0.29).unwrap();
    let segment =
        Segment::new(Path::Line(line), Orientation::constant(rotation), TimeLaw::constant_speed(0.58, 0.4).unwrap())
            .unwrap();
    let mut program = Program::<1>::new(0.004).unwrap();
    program.push(segment).unwrap();
    let config = ControllerConfig {
        samples_per_cycle: Some(500),
        sas: SasConfig { sample_time: 0.004, max_deviation: 0.18, ..SasConfig::default() },
        ..ControllerConfig::new(Mode::Predictive)
    };
    Controller::new(robot, JointBounds::symmetric(10.0, 25.0), config, program, InitialState::AtStartNear(q_sing))
        .unwrap()
}

#[test]
fn a_session_allocates_nothing() {
    let mut source = ControllerSource::new(fig10_controller());
    let start = source.start();
    let start_deg: [f64; 6] = core::array::from_fn(|i| start[i].to_degrees());
    let server_socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let address = server_socket.local_addr().unwrap();
    let mut config = ServeConfig::new(0.004, JointBounds::symmetric(10.0, 25.0));
    config.hold_cycles = Some(5);
    config.first_wait = Some(5.0);
    config.moving_start = true;
    let interrupt = AtomicBool::new(false);
    let robot = std::thread::spawn(move || {
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        socket.connect(address).unwrap();
        let config = EmulatorConfig { pace: Pace::Lockstep, ..EmulatorConfig::new(start_deg, 500) };
        emulator::run(&socket, &config).unwrap()
    });
    let mut protocol = Rsi::new();
    let mut log = Vec::with_capacity(1000);
    let before = allocations();
    let report = serve(&server_socket, &mut protocol, &mut source, &config, &mut log, &interrupt);
    let during = allocations() - before;
    robot.join().unwrap();
    assert_eq!(report.ending, Ending::Completed, "{report:?}");
    assert_eq!(report.program_cycles, 363);
    assert!(report.statuses.active > 50, "{:?}", report.statuses);
    assert_eq!(during, 0, "serve allocated {during} times over {} cycles", report.cycles);
}
