//! Reply latency of the server, receive → send, over one loopback session against the emulator in
//! lockstep (as fast as the replies come, 4 ms deadline). Prints the median, p99 and max of the server's
//! own per-cycle measurement, and the emulator's late replies.
//!
//! `cargo bench -p wristpass-stream --bench reply_latency` (optional argument: the cycle count).

use std::net::UdpSocket;
use std::sync::atomic::AtomicBool;

use wristpass::kinematics::Joints;
use wristpass::sas::{JointBounds, SasStatus};
use wristpass_stream::emulator::{self, EmulatorConfig, Pace};
use wristpass_stream::rsi::Rsi;
use wristpass_stream::server::{serve, Ending, ServeConfig};
use wristpass_stream::source::Replay;

fn main() {
    let cycles: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(20_000);
    let start = Joints::new(0.0, -0.7, 0.2, 0.1, 0.5, -0.3);
    let start_deg: [f64; 6] = core::array::from_fn(|i| start[i].to_degrees());
    // A slow rest-to-rest sweep of every joint (0.2 rad over the session), inside the bounds.
    let steps: Vec<(Joints, SasStatus)> = (0..cycles)
        .map(|k| {
            let s = 0.5 - 0.5 * (std::f64::consts::PI * k as f64 / (cycles - 1) as f64).cos();
            (start.add_scalar(0.2 * s), SasStatus::Active)
        })
        .collect();
    let server_socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let address = server_socket.local_addr().unwrap();
    let mut config = ServeConfig::new(0.004, JointBounds::symmetric(10.0, 25.0));
    config.hold_cycles = Some(0);
    config.first_wait = Some(10.0);
    let robot = std::thread::spawn(move || {
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        socket.connect(address).unwrap();
        let config = EmulatorConfig { pace: Pace::Lockstep, ..EmulatorConfig::new(start_deg, cycles + 10) };
        emulator::run(&socket, &config).unwrap()
    });
    let mut source = Replay::new(start, steps);
    let mut log = Vec::with_capacity(cycles + 100);
    let report = serve(&server_socket, &mut Rsi::new(), &mut source, &config, &mut log, &AtomicBool::new(false));
    let robot = robot.join().unwrap();
    assert_eq!(report.ending, Ending::Completed, "{report:?}");
    let mut ns: Vec<u64> = log.iter().map(|r| r.latency_ns).collect();
    ns.sort_unstable();
    let at = |q: f64| ns[((ns.len() - 1) as f64 * q).round() as usize] as f64 / 1000.0;
    println!(
        "reply latency (receive -> send) over {} cycles: median {:.1} us, p99 {:.1} us, p99.9 {:.1} us, max {:.1} us; \
         late replies {}",
        ns.len(),
        at(0.5),
        at(0.99),
        at(0.999),
        at(1.0),
        robot.late
    );
}
