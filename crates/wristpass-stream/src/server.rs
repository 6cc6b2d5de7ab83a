//! The per-datagram loop: receive → decode → next command → safety → encode → send, and a log record.
//!
//! [`serve`] allocates nothing, takes no lock and blocks only in the socket's receive (with a timeout, so
//! that an interrupt or a silent robot is noticed) and send. Its log is a caller-owned `Vec` with the
//! capacity reserved up front; records beyond it are counted, not stored. What the server does on each
//! fault is listed in `docs/serve.md`.

use core::fmt;
use std::io;
use std::net::{IpAddr, SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use wristpass::kinematics::{JointConvention, JointLimits, Joints};
use wristpass::sas::{JointBounds, StrictChecker, Violation};
use wristpass::{ControllerError, Status};

use crate::protocol::{Command, DecodeError, EncodeError, Protocol, Reply};
use crate::safety::{largest_difference, Brake};
use crate::source::JointSource;

/// Largest datagram read; a longer one is truncated by the socket and then fails to decode.
pub const MAX_DATAGRAM: usize = 4096;
/// Largest reply written.
const MAX_REPLY: usize = 1024;
/// Socket or encode failures in a row (receive, encode or send; a reply sent resets the count) after which
/// the server gives up. Before that, each one is a cycle without a reply: the motion stops and the brake
/// goes on with the next datagram.
pub const MAX_ERRORS_IN_ROW: u32 = 10;
/// Missed cycles (a stamp that jumped) replayed into the checker one by one; beyond that the robot stands
/// anyway, and the rest are only counted (bounded work per datagram).
const MAX_REPLAYED_GAP: u64 = 3;

/// How the server runs. Angles in rad, times in s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServeConfig {
    /// The controller's cycle T (s): the sample time of the program and of the bound checks.
    pub cycle: f64,
    /// Joint velocity and acceleration bounds (Table-I convention).
    pub bounds: JointBounds,
    /// Controller axes ↔ Table-I joints of the robot model.
    pub convention: JointConvention,
    /// Joint position limits (rad, Table-I convention) every command is checked against, as the
    /// velocity and acceleration bounds are. Default unlimited: set the robot's (`Robot::limits`).
    pub limits: JointLimits,
    /// Largest |first actual position − program start| accepted, per joint (rad); the same for the
    /// reference the commands are relative to (RSI: the first `ASPos`).
    pub start_tolerance: f64,
    /// Largest |actual position − setpoint the robot applied| accepted, per joint (rad): the previous command,
    /// unless the robot held the one before.
    pub max_tracking: f64,
    /// After the program (and after a braking stop), answer this many more cycles; `None`: until the
    /// robot stops sending.
    pub hold_cycles: Option<u64>,
    /// No datagram for this long (s) means the robot stopped sending.
    pub silence: f64,
    /// How long to wait for the first datagram (s); `None`: until interrupted.
    pub first_wait: Option<f64>,
    /// The robot is already moving at the program's start speed when the streaming starts: do not check
    /// the first two steps against a robot at rest.
    pub moving_start: bool,
    /// Accept datagrams only from this address (and port, if given); others are counted
    /// ([`Report::foreign`]) and ignored before decoding, also before the first datagram. `None`: the
    /// first sender of a well-formed datagram becomes the robot.
    pub robot: Option<(IpAddr, Option<u16>)>,
}

impl ServeConfig {
    /// The defaults for a cycle `cycle` (s) and `bounds`: start within 0.01°, tracking within 5°, hold
    /// until the robot stops sending, silence 0.5 s, wait forever for the first datagram.
    pub fn new(cycle: f64, bounds: JointBounds) -> Self {
        Self {
            cycle,
            bounds,
            convention: JointConvention::IDENTITY,
            limits: JointLimits::unlimited(),
            start_tolerance: 0.01_f64.to_radians(),
            max_tracking: 5.0_f64.to_radians(),
            hold_cycles: None,
            silence: 0.5,
            first_wait: None,
            moving_start: false,
            robot: None,
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// The field's name and what it must be.
    pub fn validate(&self) -> Result<(), &'static str> {
        let positive = |v: f64, max: f64| v.is_finite() && v > 0.0 && v <= max;
        if !positive(self.cycle, 1.0) {
            return Err("cycle: must be in (0, 1] s");
        }
        if !positive(self.start_tolerance, 0.1) {
            return Err("start_tolerance: must be in (0, 0.1] rad");
        }
        if !positive(self.max_tracking, 1.0) {
            return Err("max_tracking: must be in (0, 1] rad");
        }
        if !positive(self.silence, 60.0) || self.silence < self.cycle {
            return Err("silence: must be at least one cycle and at most 60 s");
        }
        if self.first_wait.is_some_and(|w| !positive(w, 1e6)) {
            return Err("first_wait: must be in (0, 1e6] s");
        }
        if self.bounds.validate().is_err() {
            return Err("bounds: invalid joint bounds");
        }
        Ok(())
    }

    fn start_history(&self, start: &Joints) -> StrictChecker {
        let checker = StrictChecker::with_limits(self.limits, self.bounds, self.cycle);
        if self.moving_start {
            checker
        } else {
            // At rest at the start: the first steps are checked against zero velocity.
            checker.with_history(*start, *start, 2)
        }
    }
}

/// Which part of the session a cycle belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Following the program.
    Motion,
    /// After the program: braking to rest if it ended moving, then holding.
    Hold,
    /// After a fault or an interrupt: braking to rest, then holding.
    Stop,
}

impl Phase {
    /// The name used in the outputs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Motion => "motion",
            Self::Hold => "hold",
            Self::Stop => "stop",
        }
    }
}

/// Why the motion stopped early.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// The first actual position, or the reference the commands are relative to (RSI: `ASPos`), is not
    /// the program's start (nothing moved).
    StartMismatch {
        /// The field, in the protocol's words (RSI: `AIPos.A3` or `ASPos.A3`).
        field: &'static str,
        /// Joint 1..=6.
        joint: usize,
        /// |value − start| (rad).
        off: f64,
        /// The value received (rad, controller convention).
        value: f64,
        /// The program's start for that axis (rad, controller convention).
        start: f64,
        /// The accepted |value − start| (rad): `ServeConfig::start_tolerance`.
        tolerance: f64,
    },
    /// The configuration is invalid ([`ServeConfig::validate`]'s message: the field and what it must be);
    /// nothing was received or sent.
    InvalidConfig(&'static str),
    /// A datagram could not be decoded (not answered).
    Malformed(DecodeError),
    /// A time stamp did not increase.
    StampNotIncreasing {
        /// The previous stamp.
        previous: u64,
        /// The stamp received.
        got: u64,
    },
    /// The actual position is too far from the setpoint the robot applied (the previous command, unless it
    /// held the one before).
    Tracking {
        /// Joint 1..=6.
        joint: usize,
        /// |actual − setpoint applied| (rad).
        error: f64,
    },
    /// The controller reported a typed failure (IK, invalid sample, a segment that cannot start).
    Controller(ControllerError),
    /// A commanded step would break a joint bound (not sent).
    Bound(Violation),
    /// The robot stood for a cycle (a datagram not answered, a reply the controller counted late, or a
    /// stamp that advanced by more than one cycle: a datagram that never arrived), and sending it the
    /// next command from where it stood would break a joint bound (not sent).
    MissedReply(Violation),
    /// The robot stopped sending during the motion.
    RobotSilent,
    /// The reply could not be encoded (that cycle is not answered; the motion stops and the brake goes on).
    Encode(EncodeError),
    /// The socket failed (that cycle is not answered; the motion stops and the brake goes on, until
    /// [`MAX_ERRORS_IN_ROW`] failures in a row or the silence).
    Socket(io::ErrorKind),
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::StartMismatch { field, off, value, start, tolerance, .. } => write!(
                f,
                "the robot is not at the program's start: `{field}` = {:.4}°, the program starts at {:.4}° \
                 ({:.4}° off, accepted: {:.4}°); nothing moved",
                value.to_degrees(),
                start.to_degrees(),
                off.to_degrees(),
                tolerance.to_degrees()
            ),
            Self::InvalidConfig(e) => write!(f, "invalid configuration: {e}"),
            Self::Malformed(e) => write!(f, "malformed datagram: {e}"),
            Self::StampNotIncreasing { previous, got } => {
                write!(f, "the time stamp did not increase: {got} after {previous}")
            }
            Self::Tracking { joint, error } => {
                write!(
                    f,
                    "tracking error of joint {joint}: {:.4}° between the actual position and the setpoint the robot applied",
                    error.to_degrees()
                )
            }
            Self::Controller(e) => write!(f, "the controller failed: {e}"),
            Self::Bound(v) => write_step_violation(f, v),
            Self::MissedReply(v) => {
                write!(f, "a reply was missed or late and the robot stood for a cycle; catching up: ")?;
                write_step_violation(f, v)
            }
            Self::RobotSilent => write!(f, "the robot stopped sending during the motion"),
            Self::Encode(e) => write!(f, "cannot encode the reply: {e}"),
            Self::Socket(kind) => write!(f, "socket error: {kind}"),
        }
    }
}

fn write_step_violation(f: &mut fmt::Formatter<'_>, v: &Violation) -> fmt::Result {
    match v {
        Violation::Velocity { joint, value, .. } => {
            write!(f, "the next step would move joint {joint} at {value:.4} rad/s, beyond its bound")
        }
        Violation::Acceleration { joint, value, .. } => {
            write!(f, "the next step would accelerate joint {joint} at {value:.4} rad/s², beyond its bound")
        }
        Violation::Position { joint, value, .. } => {
            write!(f, "the next step would take joint {joint} to {value:.4} rad, beyond its limits")
        }
    }
}

/// How the session ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ending {
    /// The program ran to its end and the hold is over.
    Completed,
    /// A fault stopped the motion at `cycle` (0-based reply count).
    Fault {
        /// The cycle of the fault.
        cycle: u64,
        /// The fault.
        fault: Fault,
    },
    /// Interrupted (SIGINT) at `cycle`; the robot was braked to rest first if it was moving.
    Interrupted {
        /// The cycle of the interrupt.
        cycle: u64,
    },
    /// No datagram came within the first wait.
    NoRobot,
}

/// Program cycles per outcome of the controller's update.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StatusCounts {
    /// `Status::Nominal`.
    pub nominal: u64,
    /// `Status::Active`.
    pub active: u64,
    /// `Status::BoundsInfeasible` (degraded: the bound guard decides).
    pub bounds_infeasible: u64,
    /// `ControllerError::IkFailed`.
    pub ik_failed: u64,
    /// `ControllerError::InvalidSample`.
    pub invalid_sample: u64,
    /// Any other controller error (a segment that cannot start).
    pub other_failure: u64,
}

impl StatusCounts {
    fn add(&mut self, result: &Result<Status, ControllerError>) {
        let slot = match result {
            Ok(Status::Nominal) => &mut self.nominal,
            Ok(Status::Active) => &mut self.active,
            Ok(Status::BoundsInfeasible) => &mut self.bounds_infeasible,
            Ok(Status::Finished) => return,
            Err(ControllerError::IkFailed { .. }) => &mut self.ik_failed,
            Err(ControllerError::InvalidSample { .. }) => &mut self.invalid_sample,
            Err(_) => &mut self.other_failure,
        };
        *slot += 1;
    }

    /// Program cycles that failed.
    pub fn failures(&self) -> u64 {
        self.ik_failed + self.invalid_sample + self.other_failure
    }
}

/// One answered cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleRecord {
    /// The controller's time stamp.
    pub stamp: u64,
    /// When the datagram arrived, after the first one (s).
    pub received: f64,
    /// Phase of the session.
    pub phase: Phase,
    /// The controller's result for this cycle (program cycles only).
    pub status: Option<Result<Status, ControllerError>>,
    /// Actual joints reported (rad, Table-I convention).
    pub actual: Joints,
    /// Commanded joints sent (rad, Table-I convention).
    pub command: Joints,
    /// Largest |actual − the setpoint the robot applied| over the joints (rad): what the tracking rule
    /// checks (the applied setpoint is the previous command, unless the robot held for a cycle).
    pub tracking_error: f64,
    /// Receive → send (ns).
    pub latency_ns: u64,
    /// The controller's late-reply count, if it sent one.
    pub late_replies: Option<u64>,
    /// Samples the source's spread look-ahead simulated in this cycle (program cycles only; else 0).
    pub lookahead_samples: usize,
}

/// What happened in a session.
#[must_use = "the ending says whether the motion completed or why it stopped"]
#[derive(Clone, Copy, Debug)]
pub struct Report {
    /// How it ended.
    pub ending: Ending,
    /// Datagrams answered.
    pub cycles: u64,
    /// Program cycles commanded.
    pub program_cycles: u64,
    /// Largest late-reply count the controller reported.
    pub late_replies: u64,
    /// Cycles in which the robot stood because it had no reply in time: a datagram the server did not
    /// answer, a reply the controller counted late (its late count rose), or a datagram that never
    /// arrived (its stamp skipped a cycle).
    pub held_cycles: u64,
    /// Datagrams that could not be decoded (never answered).
    pub malformed: u64,
    /// Datagrams from another address than the robot's, or than `ServeConfig::robot` (ignored).
    pub foreign: u64,
    /// Records that did not fit the log.
    pub dropped_records: u64,
    /// Largest tracking error |actual − setpoint applied|: (joint 1..=6, rad).
    pub max_tracking: (usize, f64),
    /// Program cycles per controller outcome.
    pub statuses: StatusCounts,
    /// The robot's address.
    pub peer: Option<SocketAddr>,
    /// The strict checker over the setpoints the robot applied (from rest unless `moving_start`): every
    /// command sent, and the previous setpoint again in each held cycle.
    pub checker: StrictChecker,
}

impl Report {
    /// Nothing broke: completed, every program cycle succeeded, and every setpoint the robot applied kept
    /// the bounds.
    pub fn feasible(&self) -> bool {
        self.ending == Ending::Completed && self.checker.feasible() && self.statuses.failures() == 0
    }
}

/// The mutable state of a session.
struct Session {
    phase: Phase,
    /// The last two commands sent (Table-I): newest, previous.
    sent: [Joints; 2],
    /// The last two setpoints the robot applied (Table-I): newest, previous. A robot without a reply in
    /// time keeps its setpoint for that cycle, so these are `sent` with the held cycles repeated. The brake
    /// and the bound checks start from them.
    robot: [Joints; 2],
    /// The previous datagram was answered.
    answered: bool,
    /// The controller's late-reply count in the previous datagram.
    late_seen: Option<u64>,
    /// The brake, built at its first step from `robot` (a stop decided before this cycle's datagram is
    /// read must start from where the robot is then).
    brake: Option<Brake>,
    /// Cycles answered since the robot came to rest after the program or a stop.
    held: u64,
    stopping_for_interrupt: bool,
}

/// Serves one session on `socket` (already bound) until it ends. Writes one [`CycleRecord`] per
/// answered datagram into `log` while it has spare capacity (reserve it before: the loop never grows
/// it). `interrupt` is polled every cycle and at every receive timeout.
pub fn serve<P: Protocol, S: JointSource>(
    socket: &UdpSocket,
    protocol: &mut P,
    source: &mut S,
    config: &ServeConfig,
    log: &mut Vec<CycleRecord>,
    interrupt: &AtomicBool,
) -> Report {
    let start = source.start();
    let valid = config.validate();
    let mut report = Report {
        ending: Ending::Completed,
        cycles: 0,
        program_cycles: 0,
        late_replies: 0,
        held_cycles: 0,
        malformed: 0,
        foreign: 0,
        dropped_records: 0,
        max_tracking: (1, 0.0),
        statuses: StatusCounts::default(),
        peer: None,
        checker: config.start_history(&start),
    };
    if let Err(e) = valid {
        report.ending = Ending::Fault { cycle: 0, fault: Fault::InvalidConfig(e) };
        return report;
    }
    let mut input = [0u8; MAX_DATAGRAM];
    let mut output = [0u8; MAX_REPLY];
    let poll = Duration::from_secs_f64(config.silence.min(0.05));
    if let Err(e) = socket.set_read_timeout(Some(poll)) {
        report.ending = Ending::Fault { cycle: 0, fault: Fault::Socket(e.kind()) };
        return report;
    }
    protocol.reset();
    let waiting_since = Instant::now();
    let mut first_at: Option<Instant> = None;
    let mut last_at = Instant::now();
    let mut last_stamp = 0u64;
    // Robot cycles already accounted for since `last_stamp` (malformed datagrams).
    let mut accounted = 0u64;
    let mut errors_in_row = 0u32;
    let mut session = Session {
        phase: Phase::Motion,
        sent: [start; 2],
        robot: [start; 2],
        answered: false,
        late_seen: None,
        brake: None,
        held: 0,
        stopping_for_interrupt: false,
    };
    let mut fault: Option<(u64, Fault)> = None;
    let mut interrupted_at: Option<u64> = None;

    loop {
        if interrupt.load(Ordering::Relaxed) && !session.stopping_for_interrupt {
            if first_at.is_none() {
                report.ending = Ending::Interrupted { cycle: 0 };
                return report;
            }
            session.stopping_for_interrupt = true;
            interrupted_at = Some(report.cycles);
            session.enter_stop();
        }
        // Checked on every pass, not only at a receive timeout: datagrams that are not answered (from
        // another address, malformed) must not keep a silent robot's session alive.
        if first_at.is_some() && last_at.elapsed().as_secs_f64() > config.silence {
            if session.phase == Phase::Motion {
                fault.get_or_insert((report.cycles, Fault::RobotSilent));
            }
            return finish(report, &session, fault, interrupted_at);
        }
        let (n, from) = match socket.recv_from(&mut input) {
            Ok(received) => received,
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
                ) =>
            {
                if first_at.is_none() && config.first_wait.is_some_and(|w| waiting_since.elapsed().as_secs_f64() > w) {
                    report.ending = Ending::NoRobot;
                    return report;
                }
                continue;
            }
            Err(e) => {
                fault.get_or_insert((report.cycles, Fault::Socket(e.kind())));
                errors_in_row += 1;
                if first_at.is_none() || errors_in_row >= MAX_ERRORS_IN_ROW {
                    return finish(report, &session, fault, interrupted_at);
                }
                // Transient: stop the motion; the brake answers the next datagram (the stamps tell how
                // many cycles the robot went without a reply).
                session.enter_stop();
                continue;
            }
        };
        let allowed = config.robot.is_none_or(|filter| from_controller(filter, from));
        if !allowed || report.peer.is_some_and(|peer| peer != from) {
            report.foreign += 1;
            continue;
        }
        let received_at = Instant::now();
        let state = match protocol.decode(input.get(..n).unwrap_or(&[])) {
            Ok(state) => state,
            Err(e) => {
                report.malformed += 1;
                if first_at.is_none() {
                    // Not a session yet: nothing to answer, nothing moved.
                    protocol.reset();
                    report.ending = Ending::Fault { cycle: 0, fault: Fault::Malformed(e) };
                    return report;
                }
                // Still one of the robot's cycles: it applied the last reply if it had one.
                session.robot_cycle(!session.answered, &mut report);
                accounted += 1;
                if session.phase != Phase::Stop {
                    fault.get_or_insert((report.cycles, Fault::Malformed(e)));
                    session.enter_stop();
                }
                // Not answered: the robot keeps its setpoint for the next cycle.
                session.answered = false;
                continue;
            }
        };
        report.peer = Some(from);
        last_at = received_at;
        let first = first_at.is_none();
        let t0 = *first_at.get_or_insert(received_at);
        if let Some(late) = state.late_replies {
            report.late_replies = report.late_replies.max(late);
        }
        let actual = config.convention.to_table(&state.actual);
        // Cycles whose datagram never came (the stamp skipped them): the robot had no reply in them and
        // kept its setpoint, whether or not it reports a late count.
        let missed = if first { 0 } else { missed_cycles(protocol, config, last_stamp, state.stamp, accounted) };
        let late_rise = match (session.late_seen, state.late_replies) {
            (Some(before), Some(now)) => now.saturating_sub(before),
            _ => 0,
        };
        // What the robot applied in this cycle: the last reply, unless it had none in time (a datagram not
        // answered, or the controller's late count rose beyond the missed cycles, which it counts too), in
        // which case it kept its setpoint. Then the missed cycles, held.
        let held = !first && (!session.answered || late_rise > missed);
        if !first {
            session.robot_cycle(held, &mut report);
            for _ in 0..missed.min(MAX_REPLAYED_GAP) {
                session.robot_cycle(true, &mut report);
            }
            report.held_cycles = report.held_cycles.saturating_add(missed.saturating_sub(MAX_REPLAYED_GAP));
        }
        if state.late_replies.is_some() {
            session.late_seen = state.late_replies;
        }

        // Before anything moves: the robot must stand at the program's start.
        if first {
            // Both the actual position and the reference of the commands (RSI: AK is relative to the first
            // ASPos): a reference off the start would make the first command a step.
            if let Some(mismatch) = start_mismatch(protocol, config, &start, &state) {
                let reply = Reply { command: Command::Neutral, stamp: state.stamp };
                if let Ok(len) = protocol.encode(&reply, &mut output) {
                    let _ = socket.send_to(output.get(..len).unwrap_or(&[]), from);
                    report.cycles = 1;
                }
                report.ending = Ending::Fault { cycle: 0, fault: mismatch };
                return report;
            }
        } else if session.phase != Phase::Stop && state.stamp <= last_stamp {
            fault.get_or_insert((report.cycles, Fault::StampNotIncreasing { previous: last_stamp, got: state.stamp }));
            session.enter_stop();
        }
        // A datagram whose stamp did not advance is still one of the robot's cycles.
        if first || state.stamp > last_stamp {
            accounted = 0;
        } else {
            accounted += 1;
        }
        last_stamp = last_stamp.max(state.stamp);

        let (joint, error) = largest_difference(&actual, &session.robot[0]);
        if !(error <= report.max_tracking.1) {
            report.max_tracking = (joint, error);
        }
        if !(error <= config.max_tracking) && session.phase != Phase::Stop {
            fault.get_or_insert((report.cycles, Fault::Tracking { joint, error }));
            session.enter_stop();
        }

        let mut command = session.sent[0];
        let mut status = None;
        let mut lookahead_samples = 0;
        if session.phase == Phase::Motion && held {
            // The robot missed the last command: send it again, and the program waits a cycle, if that keeps
            // the bounds from where the robot stands; else stop there.
            let mut probe = report.checker;
            if !probe.push(&command) {
                let violation =
                    probe.first_violation.unwrap_or(Violation::Velocity { k: 0, joint: 1, value: f64::NAN });
                fault.get_or_insert((report.cycles, Fault::MissedReply(violation)));
                session.enter_stop();
            }
        } else if session.phase == Phase::Motion {
            let result = source.next(&mut command);
            lookahead_samples = source.lookahead_samples();
            if result == Ok(Status::Finished) {
                session.phase = Phase::Hold;
                session.start_brake();
            } else {
                report.statuses.add(&result);
                report.program_cycles += 1;
                status = Some(result);
                let mut probe = report.checker;
                if let Err(e) = result {
                    fault.get_or_insert((report.cycles, Fault::Controller(e)));
                    session.enter_stop();
                } else if !probe.push(&command) {
                    let violation =
                        probe.first_violation.unwrap_or(Violation::Velocity { k: 0, joint: 1, value: f64::NAN });
                    // After missed cycles the robot stood: resuming from there is what breaks the bound.
                    let f = if missed > 0 { Fault::MissedReply(violation) } else { Fault::Bound(violation) };
                    fault.get_or_insert((report.cycles, f));
                    session.enter_stop();
                }
            }
        }
        if session.phase != Phase::Motion {
            command = session.brake_next(config);
        }

        let reply = Reply { command: Command::Joints(config.convention.to_maker(&command)), stamp: state.stamp };
        let sent = match protocol.encode(&reply, &mut output) {
            Ok(len) => {
                socket.send_to(output.get(..len).unwrap_or(&[]), from).map(|_| ()).map_err(|e| Fault::Socket(e.kind()))
            }
            Err(e) => Err(Fault::Encode(e)),
        };
        if let Err(f) = sent {
            // Not answered: the robot keeps its setpoint this cycle. Stop the motion and go on braking from
            // where it stands with the next datagram, unless the failures persist.
            fault.get_or_insert((report.cycles, f));
            session.answered = false;
            session.enter_stop();
            errors_in_row += 1;
            if errors_in_row >= MAX_ERRORS_IN_ROW {
                return finish(report, &session, fault, interrupted_at);
            }
            continue;
        }
        errors_in_row = 0;
        let latency_ns = u64::try_from(received_at.elapsed().as_nanos()).unwrap_or(u64::MAX);
        session.answered = true;
        session.sent = [command, session.sent[0]];
        report.cycles += 1;
        let record = CycleRecord {
            stamp: state.stamp,
            received: received_at.duration_since(t0).as_secs_f64(),
            phase: session.phase,
            status,
            actual,
            command,
            tracking_error: error,
            latency_ns,
            late_replies: state.late_replies,
            lookahead_samples,
        };
        if log.len() < log.capacity() {
            log.push(record);
        } else {
            report.dropped_records += 1;
        }

        // The end of a hold: at rest, and held long enough (an interrupt does not wait).
        if session.phase != Phase::Motion && session.brake.is_some_and(|b| b.at_rest()) {
            let done = if session.stopping_for_interrupt {
                true
            } else {
                config.hold_cycles.is_some_and(|h| session.held >= h)
            };
            if done {
                return finish(report, &session, fault, interrupted_at);
            }
            session.held += 1;
        }
    }
}

impl Session {
    /// Stops following the program: brake to rest from the last two commands.
    fn enter_stop(&mut self) {
        if self.phase != Phase::Stop {
            self.phase = Phase::Stop;
            self.start_brake();
        }
    }

    /// One cycle of the robot: it applied the last reply, or kept its setpoint when it had none in time
    /// (`held`). The report's checker follows the setpoints; a brake under way lost its step, so it starts
    /// again from where the robot stands.
    fn robot_cycle(&mut self, held: bool, report: &mut Report) {
        let applied = if held { self.robot[0] } else { self.sent[0] };
        self.robot = [applied, self.robot[0]];
        report.checker.push(&applied);
        if held {
            report.held_cycles = report.held_cycles.saturating_add(1);
            self.brake = None;
        }
    }

    fn start_brake(&mut self) {
        self.brake = None;
        self.held = 0;
    }

    /// The brake's next command, braking from the robot's last two setpoints.
    fn brake_next(&mut self, config: &ServeConfig) -> Joints {
        let brake =
            self.brake.get_or_insert_with(|| Brake::new(&self.robot[0], &self.robot[1], &config.bounds, config.cycle));
        brake.step()
    }
}

/// The start check of the first datagram: the actual position, then the reference of the commands, each
/// within `start_tolerance` of the program's start.
fn start_mismatch<P: Protocol>(
    protocol: &P,
    config: &ServeConfig,
    start: &Joints,
    state: &crate::protocol::RobotState,
) -> Option<Fault> {
    let start_maker = config.convention.to_maker(start);
    for (is_reference, q) in [(false, Some(state.actual)), (true, state.reference)] {
        let Some(q) = q else { continue };
        let (joint, off) = largest_difference(&config.convention.to_table(&q), start);
        if off.is_nan() || off > config.start_tolerance {
            let (actual_name, reference_name) = protocol.axis_names(joint);
            let i = joint.clamp(1, 6) - 1;
            return Some(Fault::StartMismatch {
                field: if is_reference { reference_name } else { actual_name },
                joint,
                off,
                value: q[i],
                start: start_maker[i],
                tolerance: config.start_tolerance,
            });
        }
    }
    None
}

/// Cycles between two decoded datagrams whose datagrams never arrived: the stamp's advance in cycles,
/// less the one expected and those already seen (`accounted`, malformed datagrams). 0 when the protocol's
/// stamps do not count time, or the stamp did not advance.
fn missed_cycles<P: Protocol>(protocol: &P, config: &ServeConfig, previous: u64, now: u64, accounted: u64) -> u64 {
    let Some(per_second) = protocol.stamps_per_second() else { return 0 };
    let step = (config.cycle * per_second).round().max(1.0);
    let advance = now.saturating_sub(previous) as f64 / step;
    // Saturating conversion; jitter of less than half a cycle rounds away.
    let cycles = advance.round() as u64;
    cycles.saturating_sub(1).saturating_sub(accounted)
}

/// The report at the end of a session. The last reply sent counts as applied (no later datagram says
/// otherwise).
fn finish(mut report: Report, session: &Session, fault: Option<(u64, Fault)>, interrupted_at: Option<u64>) -> Report {
    if session.answered {
        report.checker.push(&session.sent[0]);
    }
    report.ending = match (fault, interrupted_at) {
        (Some((cycle, fault)), _) => Ending::Fault { cycle, fault },
        (None, Some(cycle)) => Ending::Interrupted { cycle },
        (None, None) => Ending::Completed,
    };
    report
}

/// Whether a datagram from `from` comes from the controller `(ip, port)` of `ServeConfig::robot`. Canonical
/// forms: on a dual-stack socket an IPv4 sender arrives as ::ffff:a.b.c.d.
fn from_controller((ip, port): (IpAddr, Option<u16>), from: SocketAddr) -> bool {
    ip.to_canonical() == from.ip().to_canonical() && port.is_none_or(|p| p == from.port())
}

#[cfg(test)]
mod tests {

    #[test]
    fn the_controller_filter_matches_an_ipv4_sender_on_a_dual_stack_socket() {
        let controller: IpAddr = "192.168.1.20".parse().unwrap();
        let mapped: SocketAddr = "[::ffff:192.168.1.20]:49152".parse().unwrap();
        assert!(from_controller((controller, None), mapped));
        assert!(from_controller((controller, Some(49152)), mapped));
        assert!(!from_controller((controller, Some(49153)), mapped));
        assert!(!from_controller(("192.168.1.21".parse().unwrap(), None), mapped));
    }
    use super::*;

    #[test]
    fn a_stamp_that_skips_cycles_counts_them_as_missed() {
        let config = ServeConfig::new(0.004, JointBounds::symmetric(10.0, 25.0));
        let rsi = crate::rsi::Rsi::new();
        let missed = |previous, now, accounted| missed_cycles(&rsi, &config, previous, now, accounted);
        assert_eq!(missed(1000, 1004, 0), 0);
        assert_eq!(missed(1000, 1005, 0), 0, "jitter under half a cycle");
        assert_eq!(missed(1000, 1007, 0), 1);
        assert_eq!(missed(1000, 1008, 0), 1);
        assert_eq!(missed(1000, 1012, 0), 2);
        assert_eq!(missed(1000, 1008, 1), 0, "a malformed datagram in between was that cycle");
        assert_eq!(missed(1000, 1000, 0), 0);
        assert_eq!(missed(1000, 996, 0), 0);
        assert!(missed(0, u64::MAX, 0) > 1 << 60);
    }

    #[test]
    fn the_configuration_is_validated_field_by_field() {
        let good = ServeConfig::new(0.004, JointBounds::symmetric(10.0, 25.0));
        assert_eq!(good.validate(), Ok(()));
        let cases: [(ServeConfig, &str); 6] = [
            (ServeConfig { cycle: f64::NAN, ..good }, "cycle"),
            (ServeConfig { cycle: 2.0, ..good }, "cycle"),
            (ServeConfig { start_tolerance: 0.0, ..good }, "start_tolerance"),
            (ServeConfig { max_tracking: f64::INFINITY, ..good }, "max_tracking"),
            (ServeConfig { silence: 0.001, ..good }, "silence"),
            (ServeConfig { first_wait: Some(-1.0), ..good }, "first_wait"),
        ];
        for (config, field) in cases {
            let e = config.validate().unwrap_err();
            assert!(e.starts_with(field), "{e}");
        }
    }
}
