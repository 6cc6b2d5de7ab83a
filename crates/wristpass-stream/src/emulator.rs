//! The controller's side of RSI on loopback, for tests and demos.
//!
//! Every cycle the emulator sends `<Rob>` with its axis positions, then waits one cycle for the `<Sen>`
//! reply echoing the IPOC. A reply in time becomes the position of the *next* cycle
//! (ASPos of the first cycle + AK), as a real controller applies a correction one cycle later; a reply
//! that misses its deadline counts as late (`Delay`) and the robot keeps its position. The emulator
//! stops after its cycle count, or when the replies stay late for `max_late_in_row` cycles in a row
//! (a controller's limit on late replies).

use std::io;
use std::net::UdpSocket;
use std::time::{Duration, Instant};

use crate::rsi::{decode_reply, encode_rob, RobFrame};

/// When the next datagram is sent.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pace {
    /// On the cycle's clock, as a controller does.
    RealTime,
    /// As soon as the reply came (or its deadline passed): faster than real time, for tests.
    Lockstep,
}

/// A fault the emulator injects at one cycle, to test the server's safety rules.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Injection {
    /// Send bytes that are not an RSI datagram.
    Garbage,
    /// Send the previous cycle's IPOC again.
    RepeatStamp,
    /// Ignore the server's reply to this cycle, as a controller ignores one that came too late: the robot
    /// keeps its position and the late count rises.
    DropReply,
    /// Lose this cycle's datagram (it is not sent, as if the network dropped it): the server never sees
    /// the cycle, the robot gets no reply and keeps its position, the late count rises, and the next IPOC
    /// is two cycles on.
    Lose,
    /// Report this joint (1..=6) off by this many degrees from this cycle on.
    Offset {
        /// Joint 1..=6.
        joint: usize,
        /// Degrees.
        deg: f64,
    },
}

/// The emulated controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmulatorConfig {
    /// Axis positions at the start (°, controller convention).
    pub start_deg: [f64; 6],
    /// Cycle (s).
    pub cycle: f64,
    /// How long it waits for each reply (s); a reply later than that is late. A controller waits one cycle;
    /// tests that are not about timing give a loaded machine more.
    pub reply_deadline: f64,
    /// Most cycles sent.
    pub cycles: usize,
    /// Pace.
    pub pace: Pace,
    /// Stop after this many late replies in a row.
    pub max_late_in_row: usize,
    /// IPOC of the first cycle (ms).
    pub first_ipoc: u64,
    /// Spelling of the root's type attribute (`"Type"` or `"TYPE"`).
    pub type_attribute: &'static str,
    /// A fault to inject, at a cycle.
    pub inject: Option<(usize, Injection)>,
    /// Send `<Delay D="n"/>` (a controller configured without it sends none).
    pub send_delay: bool,
}

/// Most cycles an emulator run sends (the report keeps every position, 48 bytes a cycle): 10⁶, 48 MB,
/// 66 min at 4 ms.
pub const MAX_CYCLES: usize = 1_000_000;

impl EmulatorConfig {
    /// A 4 ms controller at `start_deg`, real time, waiting one cycle for each reply, at most `cycles`
    /// cycles, stopping after 25 late replies in a row.
    pub fn new(start_deg: [f64; 6], cycles: usize) -> Self {
        Self {
            start_deg,
            cycle: 0.004,
            reply_deadline: 0.004,
            cycles,
            pace: Pace::RealTime,
            max_late_in_row: 25,
            first_ipoc: 1_000_000,
            type_attribute: "Type",
            inject: None,
            send_delay: true,
        }
    }
}

/// Why the emulator stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EmulatorEnd {
    /// It sent its cycle count.
    Cycles,
    /// The replies stayed late for `max_late_in_row` cycles.
    ServerSilent,
}

/// What the emulated robot did.
#[derive(Clone, Debug, PartialEq)]
pub struct EmulatorReport {
    /// The axis positions it reported, one per cycle sent (°).
    pub joints_deg: Vec<[f64; 6]>,
    /// Replies that missed their cycle's deadline, not counting the final run of missing replies
    /// after the server stopped answering ([`EmulatorEnd::ServerSilent`]).
    pub late: u64,
    /// The cycles whose reply missed its deadline (the robot kept its position into the next cycle), as
    /// counted by `late`.
    pub late_cycles: Vec<usize>,
    /// Replies that came in time.
    pub answered: usize,
    /// Why it stopped.
    pub end: EmulatorEnd,
}

/// Runs the emulated controller on `socket`, which is connected to the server's address.
///
/// # Errors
/// Socket errors other than timeouts; an invalid configuration (`InvalidInput`).
pub fn run(socket: &UdpSocket, config: &EmulatorConfig) -> io::Result<EmulatorReport> {
    let within = |v: f64, max: f64| v > 0.0 && v <= max;
    if !within(config.cycle, 1.0)
        || !within(config.reply_deadline, 10.0)
        || config.start_deg.iter().any(|a| !a.is_finite())
        || config.cycles > MAX_CYCLES
    {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "emulator: cycle in (0, 1] s, reply deadline in (0, 10] s, a finite start and at most 10^6 cycles",
        ));
    }
    let cycle = Duration::from_secs_f64(config.cycle);
    let reply_deadline = Duration::from_secs_f64(config.reply_deadline);
    let ipoc_step = ((config.cycle * 1000.0).round() as u64).max(1);
    let mut position = config.start_deg;
    // Grown as the cycles go (a run that stops early never holds the whole count).
    let mut joints_deg = Vec::with_capacity(config.cycles.min(1 << 16));
    let (mut late, mut late_in_row, mut answered) = (0u64, 0usize, 0usize);
    let mut late_cycles = Vec::new();
    let mut offset = [0.0; 6];
    let (mut out, mut input) = ([0u8; 1024], [0u8; 1024]);
    let t0 = Instant::now();
    let mut previous_ipoc = config.first_ipoc;
    for k in 0..config.cycles {
        let mut ipoc = config.first_ipoc + k as u64 * ipoc_step;
        let (mut garbage, mut lose) = (false, false);
        match config.inject {
            Some((at, Injection::Garbage)) if at == k => garbage = true,
            Some((at, Injection::Lose)) if at == k => lose = true,
            Some((at, Injection::RepeatStamp)) if at == k => ipoc = previous_ipoc,
            Some((at, Injection::Offset { joint, deg })) if at == k && (1..=6).contains(&joint) => {
                offset[joint - 1] = deg
            }
            _ => {}
        }
        previous_ipoc = ipoc;
        let reported: [f64; 6] = core::array::from_fn(|i| position[i] + offset[i]);
        let frame = RobFrame {
            actual_deg: reported,
            setpoint_deg: Some(config.start_deg),
            delay: config.send_delay.then_some(late),
            ipoc,
        };
        let len = encode_rob(&frame, config.type_attribute, &mut out)
            .map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e.to_string()))?;
        let sent_at = Instant::now();
        if lose {
            // Lost on the way: no reply can come; the robot waits out the deadline.
            std::thread::sleep(reply_deadline);
        } else if garbage {
            socket.send(b"<Rob><AIPos A1=\"1\"")?;
        } else {
            socket.send(&out[..len])?;
        }
        joints_deg.push(reported);
        // The reply is due `reply_deadline` after the datagram left (a late wake-up of the emulator itself
        // must not count against the server).
        let deadline = sent_at + reply_deadline;
        let mut next = None;
        while next.is_none() {
            let now = Instant::now();
            if now >= deadline {
                break;
            }
            socket.set_read_timeout(Some(deadline - now))?;
            match socket.recv(&mut input) {
                Ok(n) => {
                    if let Ok(reply) = decode_reply(&input[..n]) {
                        if reply.ipoc == ipoc {
                            next = Some(core::array::from_fn(|i| config.start_deg[i] + reply.correction_deg[i]));
                        }
                    }
                }
                Err(e) if matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut) => break,
                // The server's port is closed (ICMP unreachable on loopback): no reply this cycle.
                Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => {
                    std::thread::sleep(deadline.saturating_duration_since(Instant::now()));
                    break;
                }
                Err(e) => return Err(e),
            }
        }
        if matches!(config.inject, Some((at, Injection::DropReply)) if at == k) {
            next = None;
        }
        match next {
            Some(p) => {
                position = p;
                answered += 1;
                late_in_row = 0;
            }
            None => {
                late += 1;
                late_in_row += 1;
                late_cycles.push(k);
                if late_in_row >= config.max_late_in_row {
                    let late = late - late_in_row as u64;
                    late_cycles.truncate(late_cycles.len() - late_in_row);
                    return Ok(EmulatorReport {
                        joints_deg,
                        late,
                        late_cycles,
                        answered,
                        end: EmulatorEnd::ServerSilent,
                    });
                }
            }
        }
        if config.pace == Pace::RealTime {
            // On the controller's clock; after an overrun, at once.
            let next_send = t0 + cycle.mul_f64((k + 1) as f64);
            std::thread::sleep(next_send.saturating_duration_since(Instant::now()));
        }
    }
    Ok(EmulatorReport { joints_deg, late, late_cycles, answered, end: EmulatorEnd::Cycles })
}
