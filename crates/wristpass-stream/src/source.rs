//! Where the server's commands come from, one controller cycle at a time.
//!
//! The server loop only calls [`JointSource::next`] once per datagram. Today the CLI feeds it a run
//! planned before the first datagram ([`Replay`]); the per-cycle controller of the core plugs in here
//! without touching the loop.

use wristpass::kinematics::Joints;
use wristpass::sas::SasStatus;

/// A stream of commanded joints (rad, Table-I convention of the robot model), one per cycle.
pub trait JointSource {
    /// The joints the program starts from: the robot must stand there before anything moves.
    fn start(&self) -> Joints;

    /// Writes the next cycle's commanded joints into `q` and returns the SAS status of that cycle, or
    /// `None` once the program is over (`q` is then left alone). Must not allocate, lock or block.
    fn next(&mut self, q: &mut Joints) -> Option<SasStatus>;
}

/// How the server treats a cycle's status.
pub fn is_failure(status: &SasStatus) -> bool {
    // `BoundsInfeasible` is degraded, not failed: the joints are still on the path, and the server's
    // bound guard stops the motion if a step would actually break a bound.
    matches!(status, SasStatus::IkFailed(_) | SasStatus::InvalidSample | SasStatus::NotReady)
}

/// Replays commands computed before the streaming started (allocated up front, read per cycle).
#[derive(Clone, Debug)]
pub struct Replay {
    start: Joints,
    steps: Vec<(Joints, SasStatus)>,
    next: usize,
}

impl Replay {
    /// A replay of `steps` (commanded joints and status per cycle) from `start`.
    pub fn new(start: Joints, steps: Vec<(Joints, SasStatus)>) -> Self {
        Self { start, steps, next: 0 }
    }

    /// Cycles in the program.
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    /// True for an empty program.
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }
}

impl JointSource for Replay {
    fn start(&self) -> Joints {
        self.start
    }

    fn next(&mut self, q: &mut Joints) -> Option<SasStatus> {
        let (joints, status) = self.steps.get(self.next)?;
        self.next += 1;
        *q = *joints;
        Some(*status)
    }
}
