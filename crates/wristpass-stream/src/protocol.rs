//! The interface between the server loop and a robot controller's wire protocol.
//!
//! A protocol turns one datagram from the controller into a fixed [`RobotState`] and one [`Reply`] into
//! bytes in a caller-owned buffer. The loop (`server.rs`) sees only this trait, so another protocol (ABB
//! EGM over UDP + protobuf, a ROS 2 bridge) is a new implementation, not a change of the loop.
//!
//! Joints cross this interface in radians, in the controller's own axis convention (the server maps them
//! to the Table-I convention of the robot model with its `JointConvention`).

use core::fmt;

use wristpass::kinematics::Joints;

/// What the controller reported in one cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotState {
    /// Actual axis positions (rad, controller convention).
    pub actual: Joints,
    /// The controller's time stamp of this cycle (RSI: IPOC, in ms); the reply echoes it.
    pub stamp: u64,
    /// Late or missing replies so far, as counted by the controller (RSI: `Delay D`), if it says.
    pub late_replies: Option<u64>,
    /// The position the commands are expressed relative to (rad, controller convention; RSI: the `ASPos`
    /// of the session's first datagram), if the protocol has one. The server checks it against the
    /// program's start, as it checks `actual`: a command relative to another position would be a step.
    pub reference: Option<Joints>,
}

/// What to command in one reply.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Command {
    /// The protocol's "no motion": stay at the position the controller started the streaming from
    /// (RSI: a zero axis correction).
    Neutral,
    /// Absolute axis positions (rad, controller convention).
    Joints(Joints),
}

/// One reply to the controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reply {
    /// The command.
    pub command: Command,
    /// The time stamp of the cycle being answered ([`RobotState::stamp`]).
    pub stamp: u64,
}

/// Why a datagram was rejected. Field names are the protocol's own (e.g. `AIPos.A3`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DecodeError {
    /// Not well-formed: the byte offset where parsing failed.
    Syntax {
        /// Byte offset in the datagram.
        offset: usize,
    },
    /// The root element is not the expected one.
    UnexpectedRoot {
        /// What was expected (e.g. `Rob`).
        expected: &'static str,
    },
    /// Elements nested deeper than the protocol allows.
    TooDeep,
    /// A required element or attribute is missing.
    Missing {
        /// The field.
        field: &'static str,
    },
    /// An element or attribute appears twice.
    Duplicate {
        /// The field.
        field: &'static str,
    },
    /// A value is not a number.
    NotANumber {
        /// The field.
        field: &'static str,
    },
    /// A number is not finite or outside its physically meaningful range.
    OutOfRange {
        /// The field.
        field: &'static str,
        /// The value read.
        value: f64,
        /// The accepted range, in words.
        expected: &'static str,
    },
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Syntax { offset } => write!(f, "not well-formed XML (at byte {offset})"),
            Self::UnexpectedRoot { expected } => write!(f, "the root element is not <{expected}>"),
            Self::TooDeep => write!(f, "elements nested too deep"),
            Self::Missing { field } => write!(f, "`{field}` is missing"),
            Self::Duplicate { field } => write!(f, "`{field}` appears twice"),
            Self::NotANumber { field } => write!(f, "`{field}` is not a number"),
            Self::OutOfRange { field, value, expected } => {
                write!(f, "`{field}` = {}: expected {expected}", wristpass::math::Shown(*value))
            }
        }
    }
}

impl std::error::Error for DecodeError {}

/// Why a reply could not be encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EncodeError {
    /// The buffer is too small.
    BufferTooSmall,
    /// No datagram was decoded yet, so the protocol has no reference to express the command in.
    NoReference,
    /// A commanded value is not finite.
    NotFinite,
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BufferTooSmall => write!(f, "the reply does not fit its buffer"),
            Self::NoReference => write!(f, "no datagram decoded yet: no reference for the correction"),
            Self::NotFinite => write!(f, "a commanded joint is not finite"),
        }
    }
}

impl std::error::Error for EncodeError {}

/// A controller's wire protocol, as the server loop uses it. Implementations must not allocate, lock or
/// block in `decode` and `encode`: both run on the per-cycle path.
pub trait Protocol {
    /// The protocol's name, for reports (e.g. `"KUKA RSI"`).
    fn name(&self) -> &'static str;

    /// The wire names of axis `axis` (1..=6) in the actual position and in the reference
    /// ([`RobotState::reference`]), for messages (RSI: `AIPos.A1`, `ASPos.A1`).
    fn axis_names(&self, axis: usize) -> (&'static str, &'static str) {
        let _ = axis;
        ("actual", "reference")
    }

    /// Time stamps per second ([`RobotState::stamp`]; RSI: IPOC in ms, 1000), if the stamps count time.
    /// The server then reads a stamp that advanced by more than one cycle as cycles whose datagrams it
    /// never got: the robot had no reply in them and kept its setpoint.
    fn stamps_per_second(&self) -> Option<f64> {
        None
    }

    /// Forgets the session (the reference of the first datagram): the next datagram starts a new one.
    fn reset(&mut self);

    /// Decodes one datagram. The first datagram of a session sets the protocol's reference.
    ///
    /// # Errors
    /// A [`DecodeError`] naming the field.
    fn decode(&mut self, datagram: &[u8]) -> Result<RobotState, DecodeError>;

    /// Encodes `reply` into `buf` and returns the length used.
    ///
    /// # Errors
    /// An [`EncodeError`]; `buf` is then unspecified.
    fn encode(&self, reply: &Reply, buf: &mut [u8]) -> Result<usize, EncodeError>;
}
