//! The strict feasibility checker of the success criterion (`docs/campaign.md`), as a streaming, allocation-free
//! object: backward differences of the commanded joint positions, no tolerance beyond floating-point
//! noise ([`STRICT_BOUND_RATIO`]), and every commanded position inside the robot's joint position limits
//! (a real controller faults at a limit; `docs/sas.md`, joint position limits).

use super::config::JointBounds;
use super::joint_history::{bound_ratio, JointHistory};
use crate::kinematics::{JointLimits, Joints, Robot};
use crate::tolerances::STRICT_BOUND_RATIO;

/// The first violation found, if any.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Violation {
    /// |q̇ᵢ| above its bound at sample `k`.
    Velocity {
        /// Sample index: 0 for the first sample pushed (a history given by
        /// [`StrictChecker::with_history`] does not count).
        k: usize,
        /// Joint, 1..=6.
        joint: usize,
        /// Backward-difference velocity (rad/s).
        value: f64,
    },
    /// |q̈ᵢ| above its bound at sample `k`.
    Acceleration {
        /// Sample index: 0 for the first sample pushed (a history given by
        /// [`StrictChecker::with_history`] does not count).
        k: usize,
        /// Joint, 1..=6.
        joint: usize,
        /// Second backward difference (rad/s²).
        value: f64,
    },
    /// qᵢ outside its position limits `[lower, upper]` at sample `k`.
    Position {
        /// Sample index: 0 for the first sample pushed (a history given by
        /// [`StrictChecker::with_history`] does not count).
        k: usize,
        /// Joint, 1..=6.
        joint: usize,
        /// The commanded position (rad).
        value: f64,
    },
}

impl Violation {
    /// The sample index of the violation.
    pub fn k(&self) -> usize {
        match *self {
            Self::Velocity { k, .. } | Self::Acceleration { k, .. } | Self::Position { k, .. } => k,
        }
    }
}

/// Streaming strict checker: push every commanded q_k in order.
#[derive(Clone, Copy, Debug)]
pub struct StrictChecker {
    bounds: JointBounds,
    limits: JointLimits,
    sample_time: f64,
    history: JointHistory,
    /// `history.count()` before the first push: what [`StrictChecker::with_history`] gave, so that sample
    /// indices count the pushed samples only.
    origin: usize,
    /// Largest |q̇ᵢ|/bound over joints and samples so far.
    pub peak_velocity_ratio: f64,
    /// Largest |q̈ᵢ|/bound over joints and samples so far.
    pub peak_acceleration_ratio: f64,
    /// The first violation, if any.
    pub first_violation: Option<Violation>,
    /// Index of the last sample with a violation, if any.
    pub last_violation_k: Option<usize>,
}

impl StrictChecker {
    /// A checker for `bounds` at sample time `sample_time` (s), with the position limits of `robot`.
    pub fn new(robot: &Robot, bounds: JointBounds, sample_time: f64) -> Self {
        Self::with_limits(*robot.limits(), bounds, sample_time)
    }

    /// A checker for `bounds` at sample time `sample_time` (s) and position limits `limits`
    /// ([`JointLimits::unlimited`] checks no position).
    pub fn with_limits(limits: JointLimits, bounds: JointBounds, sample_time: f64) -> Self {
        Self {
            bounds,
            limits,
            sample_time,
            history: JointHistory::at_rest(Joints::zeros()),
            origin: 0,
            peak_velocity_ratio: 0.0,
            peak_acceleration_ratio: 0.0,
            first_violation: None,
            last_violation_k: None,
        }
    }

    /// Starts from a known history (the last two commanded positions, newest first), e.g. to check a
    /// continuation; `count` is the number of samples already seen (≥ 2 for both to be used). Sample
    /// indices ([`Violation::k`], [`StrictChecker::count`]) still start at 0 with the first push.
    pub fn with_history(mut self, newest: Joints, previous: Joints, count: usize) -> Self {
        self.history = JointHistory::from_parts(newest, previous, count);
        self.origin = self.history.count();
        self
    }

    /// Adds q_k; returns false once any violation has been seen.
    pub fn push(&mut self, q: &Joints) -> bool {
        let k = self.count();
        let t = self.sample_time;
        for i in 0..6 {
            if !(q[i] >= self.limits.lower[i] && q[i] <= self.limits.upper[i]) {
                self.last_violation_k = Some(k);
                if self.first_violation.is_none() {
                    self.first_violation = Some(Violation::Position { k, joint: i + 1, value: q[i] });
                }
            }
        }
        if self.history.has_velocity() {
            let velocity = self.history.velocity(q, t);
            let acceleration = self.history.acceleration(q, t);
            for i in 0..6 {
                let v = velocity[i];
                let r = bound_ratio(v, self.bounds.velocity_min[i], self.bounds.velocity_max[i]);
                self.peak_velocity_ratio = self.peak_velocity_ratio.max(r);
                if !(r <= 1.0 + STRICT_BOUND_RATIO) {
                    self.last_violation_k = Some(k);
                    if self.first_violation.is_none() {
                        self.first_violation = Some(Violation::Velocity { k, joint: i + 1, value: v });
                    }
                }
                if self.history.has_acceleration() {
                    let a = acceleration[i];
                    let r = bound_ratio(a, self.bounds.acceleration_min[i], self.bounds.acceleration_max[i]);
                    self.peak_acceleration_ratio = self.peak_acceleration_ratio.max(r);
                    if !(r <= 1.0 + STRICT_BOUND_RATIO) {
                        self.last_violation_k = Some(k);
                        if self.first_violation.is_none() {
                            self.first_violation = Some(Violation::Acceleration { k, joint: i + 1, value: a });
                        }
                    }
                }
            }
        }
        self.history.push(*q);
        self.first_violation.is_none()
    }

    /// Samples pushed (the history of [`StrictChecker::with_history`] not counted): the index the next
    /// one will have.
    pub fn count(&self) -> usize {
        self.history.count() - self.origin
    }

    /// True while no violation has been seen.
    pub fn feasible(&self) -> bool {
        self.first_violation.is_none()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::presets;

    /// Sample indices count the pushed samples only: a history given by `with_history` used to shift them
    /// (`wristpass run` reported a violation two samples late for a program that starts at rest).
    #[test]
    fn indices_start_at_the_first_pushed_sample() {
        let robot = presets::comau_smart_six();
        let q = Joints::zeros();
        let mut checker = StrictChecker::new(&robot, JointBounds::symmetric(10.0, 25.0), 0.002).with_history(q, q, 2);
        assert_eq!(checker.count(), 0);
        assert!(checker.push(&q));
        let mut jump = q;
        jump[0] = 0.1; // 50 rad/s
        assert!(!checker.push(&jump));
        assert_eq!(checker.count(), 2);
        assert_eq!(checker.first_violation.map(|v| v.k()), Some(1));
        assert_eq!(checker.last_violation_k, Some(1));
    }
}
