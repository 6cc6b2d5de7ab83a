//! Where the server's commands come from, one controller cycle at a time.
//!
//! The server loop calls [`JointSource::next`] once per datagram. The core's [`Controller`] is the
//! source: one `update` per cycle plans the segments, spreads the look-ahead and steps the SAS.
//! [`Replay`] plays back commands computed before (a recorded run; tests and benches).

use wristpass::kinematics::Joints;
use wristpass::{Controller, ControllerError, ControllerOutput, Status};

/// A stream of commanded joints (rad, Table-I convention of the robot model), one per cycle.
pub trait JointSource {
    /// The joints the program starts from (called once, before the first [`next`](Self::next)): the
    /// robot must stand there before anything moves.
    fn start(&self) -> Joints;

    /// Writes the next cycle's commanded joints into `q`. `Ok(Status::Finished)` once the program is
    /// over; an error is a typed failure of the cycle (the server stops the motion). Must not allocate,
    /// lock or block.
    ///
    /// # Errors
    /// The controller's typed failure of this cycle.
    fn next(&mut self, q: &mut Joints) -> Result<Status, ControllerError>;

    /// Samples the source's spread look-ahead simulated in the last [`next`](Self::next) (0 if it has
    /// none).
    fn lookahead_samples(&self) -> usize {
        0
    }
}

/// The controller drives the stream; its output buffer lives with it.
#[derive(Clone, Debug)]
pub struct ControllerSource<const N: usize> {
    controller: Controller<N>,
    out: ControllerOutput,
}

impl<const N: usize> ControllerSource<N> {
    /// Streams `controller`'s program from its current state.
    pub fn new(controller: Controller<N>) -> Self {
        Self { controller, out: ControllerOutput::default() }
    }

    /// The controller (its predictions, its state).
    pub fn controller(&self) -> &Controller<N> {
        &self.controller
    }

    /// The last cycle's full output (sample, SAS state).
    pub fn output(&self) -> &ControllerOutput {
        &self.out
    }
}

impl<const N: usize> JointSource for ControllerSource<N> {
    fn start(&self) -> Joints {
        *self.controller.joints()
    }

    fn next(&mut self, q: &mut Joints) -> Result<Status, ControllerError> {
        let status = self.controller.update(&mut self.out)?;
        if status != Status::Finished {
            *q = self.out.command.q;
        }
        Ok(status)
    }

    fn lookahead_samples(&self) -> usize {
        self.out.lookahead_samples
    }
}

/// Replays commands computed before (allocated up front, read per cycle).
#[derive(Clone, Debug)]
pub struct Replay {
    start: Joints,
    steps: Vec<(Joints, Result<Status, ControllerError>)>,
    next: usize,
}

impl Replay {
    /// A replay of `steps` (commanded joints and the cycle's result) from `start`.
    pub fn new(start: Joints, steps: Vec<(Joints, Result<Status, ControllerError>)>) -> Self {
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

    fn next(&mut self, q: &mut Joints) -> Result<Status, ControllerError> {
        let Some((joints, result)) = self.steps.get(self.next) else { return Ok(Status::Finished) };
        self.next += 1;
        *q = *joints;
        *result
    }
}
