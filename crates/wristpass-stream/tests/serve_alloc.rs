//! A whole session of `serve` allocates nothing on the server's thread once its log is reserved: the
//! per-datagram path (receive, decode, next command, safety, encode, send, log) is allocation-free.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::net::UdpSocket;
use std::sync::atomic::AtomicBool;

use wristpass::kinematics::Joints;
use wristpass::sas::{JointBounds, SasStatus};
use wristpass_stream::emulator::{self, EmulatorConfig, Pace};
use wristpass_stream::rsi::{decode, Rsi};
use wristpass_stream::server::{serve, Ending, ServeConfig};
use wristpass_stream::source::Replay;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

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

#[test]
fn a_session_allocates_nothing() {
    let start = Joints::new(0.1, -0.5, 0.3, 0.0, 0.4, 0.0);
    let start_deg: [f64; 6] = core::array::from_fn(|i| start[i].to_degrees());
    let steps: Vec<(Joints, SasStatus)> = (0..100)
        .map(|k| {
            let s = 0.5 - 0.5 * (std::f64::consts::PI * f64::from(k) / 99.0).cos();
            (start.add_scalar(0.1 * s), SasStatus::Active)
        })
        .collect();
    let server_socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let address = server_socket.local_addr().unwrap();
    let mut config = ServeConfig::new(0.004, JointBounds::symmetric(2.0, 10.0));
    config.hold_cycles = Some(5);
    config.first_wait = Some(5.0);
    let interrupt = AtomicBool::new(false);
    let robot = std::thread::spawn(move || {
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        socket.connect(address).unwrap();
        let config = EmulatorConfig { pace: Pace::Lockstep, ..EmulatorConfig::new(start_deg, 300) };
        emulator::run(&socket, &config).unwrap()
    });
    let mut source = Replay::new(start, steps);
    let mut protocol = Rsi::new();
    let mut log = Vec::with_capacity(1000);
    let before = allocations();
    let report = serve(&server_socket, &mut protocol, &mut source, &config, &mut log, &interrupt);
    let during = allocations() - before;
    robot.join().unwrap();
    assert_eq!(report.ending, Ending::Completed, "{report:?}");
    assert!(report.cycles >= 105);
    assert_eq!(during, 0, "serve allocated {during} times over {} cycles", report.cycles);
}
