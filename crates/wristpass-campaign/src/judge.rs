//! The success criterion of `docs/campaign.md`, applied sample by sample to a commanded joint
//! sequence: the strict joint-bound checker (backward differences, ratio ≤ 1 + 1e-9), the position kept
//! (‖p_FK(q_k) − p_k‖ ≤ [`POSITION_KEPT_M`]) and the orientation deviation within the maximum
//! (angle(R_kᵀ R_FK(q_k)) ≤ max + [`DEVIATION_SLACK_RAD`]), the IK existing everywhere, and every joint
//! inside its position limits (`docs/sas.md`, joint position limits).

use serde::Serialize;
use wristpass::kinematics::{Joints, Robot};
use wristpass::math::rotation_angle_between;
use wristpass::sas::{JointBounds, StrictChecker, Violation};
use wristpass::tolerances::POSITION_KEPT_M;
use wristpass::trajectory::Sample;

/// Floating-point slack on the maximum orientation deviation (rad).
pub const DEVIATION_SLACK_RAD: f64 = 1e-12;

/// The loose path tolerance reported for baselines that do not keep the path (DLS): 1 mm.
pub const LOOSE_POSITION_M: f64 = 1e-3;

/// Why a trajectory failed (the first failure in time; within one sample in this order: ik, position,
/// deviation, limits, velocity, acceleration).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Failure {
    /// The IK failed (or the nominal path left the workspace at planning time).
    Ik,
    /// The tool position left the path by more than [`POSITION_KEPT_M`].
    Position,
    /// The orientation deviated by more than the configured maximum.
    Deviation,
    /// A joint velocity bound was exceeded (backward difference).
    Velocity,
    /// A joint acceleration bound was exceeded (second backward difference).
    Acceleration,
    /// A joint left its position limits (or the SAS held the joints there).
    Limits,
}

impl Failure {
    /// Every failure, in the order of the enum.
    pub const ALL: [Failure; 6] =
        [Self::Ik, Self::Position, Self::Deviation, Self::Velocity, Self::Acceleration, Self::Limits];

    /// The failure called `name` (as in the records), if any.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Lower-case name, as in the records.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ik => "ik",
            Self::Position => "position",
            Self::Deviation => "deviation",
            Self::Velocity => "velocity",
            Self::Acceleration => "acceleration",
            Self::Limits => "limits",
        }
    }
}

/// Streaming judge of one run.
#[derive(Clone, Copy, Debug)]
pub struct Judge {
    robot: Robot,
    /// The strict checker (its peaks are the peak ratios of the run).
    pub checker: StrictChecker,
    max_deviation: f64,
    /// Largest ‖p_FK(q_k) − p_k‖ so far (m).
    pub max_position_error: f64,
    /// Largest angle(R_kᵀ R_FK(q_k)) so far (rad).
    pub max_deviation_seen: f64,
    /// First failure and its sample index.
    pub first_failure: Option<(usize, Failure)>,
    /// First joint-bound violation (sample, failure) — also set when an earlier failure of another kind
    /// was recorded, so that "bounds respected" can be reported separately from "path kept".
    pub first_bound_violation: Option<(usize, Failure)>,
    /// First path failure (position or deviation).
    pub first_path_failure: Option<(usize, Failure)>,
    samples: usize,
}

impl Judge {
    /// A judge for joint bounds `bounds` at sample time `sample_time` (s) with maximum deviation
    /// `max_deviation` (rad).
    pub fn new(robot: Robot, bounds: JointBounds, sample_time: f64, max_deviation: f64) -> Self {
        Self {
            robot,
            checker: StrictChecker::new(&robot, bounds, sample_time),
            max_deviation,
            max_position_error: 0.0,
            max_deviation_seen: 0.0,
            first_failure: None,
            first_bound_violation: None,
            first_path_failure: None,
            samples: 0,
        }
    }

    fn fail(&mut self, k: usize, f: Failure) {
        if self.first_failure.is_none() {
            self.first_failure = Some((k, f));
        }
    }

    /// Judges the commanded joints `q` for the nominal sample `sample`; returns false once failed.
    pub fn push(&mut self, sample: &Sample, q: &Joints) -> bool {
        let k = self.samples;
        self.samples += 1;
        let (p, r) = self.robot.forward_matrix(q);
        let position_error = (p - sample.position).norm();
        let deviation = rotation_angle_between(&sample.rotation, &r);
        self.max_position_error = self.max_position_error.max(position_error);
        self.max_deviation_seen = self.max_deviation_seen.max(deviation);
        if position_error.is_nan() || position_error > POSITION_KEPT_M {
            self.fail(k, Failure::Position);
            self.first_path_failure.get_or_insert((k, Failure::Position));
        }
        if deviation.is_nan() || deviation > self.max_deviation + DEVIATION_SLACK_RAD {
            self.fail(k, Failure::Deviation);
            self.first_path_failure.get_or_insert((k, Failure::Deviation));
        }
        let had = self.checker.first_violation.is_some();
        self.checker.push(q);
        if !had {
            if let Some(v) = self.checker.first_violation {
                let f = match v {
                    Violation::Velocity { .. } => Failure::Velocity,
                    Violation::Acceleration { .. } => Failure::Acceleration,
                    Violation::Position { .. } => Failure::Limits,
                };
                self.fail(k, f);
                self.first_bound_violation = Some((k, f));
            }
        }
        self.first_failure.is_none()
    }

    /// Records an IK failure at the next sample.
    pub fn ik_failed(&mut self) {
        let k = self.samples;
        self.fail(k, Failure::Ik);
    }

    /// Records, at the next sample, that the SAS held the joints at a position limit.
    pub fn out_of_limits(&mut self) {
        let k = self.samples;
        self.fail(k, Failure::Limits);
        self.first_bound_violation.get_or_insert((k, Failure::Limits));
    }

    /// Samples judged.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// Position within [`LOOSE_POSITION_M`] and deviation within the maximum at every sample so far.
    pub fn path_within_loose(&self) -> bool {
        self.max_position_error <= LOOSE_POSITION_M
            && self.max_deviation_seen <= self.max_deviation + DEVIATION_SLACK_RAD
    }

    /// True while nothing failed.
    pub fn success(&self) -> bool {
        self.first_failure.is_none()
    }
}
