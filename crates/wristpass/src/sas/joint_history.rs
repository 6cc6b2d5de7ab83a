//! The last two commanded joint positions and their backward differences, which is what a drive and the
//! strict checker see: q̇_k = (q_k − q_{k−1})/T and q̈_k = (q_k − 2q_{k−1} + q_{k−2})/T².

use crate::kinematics::Joints;

/// q_{k−1}, q_{k−2} and how many positions have been commanded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointHistory {
    last: Joints,
    before: Joints,
    count: usize,
}

impl JointHistory {
    /// Nothing commanded yet; the robot is at rest at `q` (both slots hold it).
    pub fn at_rest(q: Joints) -> Self {
        Self { last: q, before: q, count: 0 }
    }

    /// A known history: the newest and the previous position, and `count` positions commanded so far.
    pub fn from_parts(newest: Joints, previous: Joints, count: usize) -> Self {
        Self { last: newest, before: previous, count }
    }

    /// q_{k−1}, the last commanded position.
    pub fn last(&self) -> &Joints {
        &self.last
    }

    /// q_{k−2}.
    pub fn before(&self) -> &Joints {
        &self.before
    }

    /// Positions commanded so far (saturates).
    pub fn count(&self) -> usize {
        self.count
    }

    /// At least one position commanded: [`Self::velocity`] is meaningful.
    pub fn has_velocity(&self) -> bool {
        self.count >= 1
    }

    /// At least two positions commanded: [`Self::acceleration`] is meaningful.
    pub fn has_acceleration(&self) -> bool {
        self.count >= 2
    }

    /// (q − q_{k−1})/T (rad/s) if `q` were commanded next.
    pub fn velocity(&self, q: &Joints, sample_time: f64) -> Joints {
        (q - self.last) / sample_time
    }

    /// (q − 2q_{k−1} + q_{k−2})/T² (rad/s²) if `q` were commanded next.
    pub fn acceleration(&self, q: &Joints, sample_time: f64) -> Joints {
        (q - self.last * 2.0 + self.before) / (sample_time * sample_time)
    }

    /// `q` has been commanded.
    pub fn push(&mut self, q: Joints) {
        self.before = self.last;
        self.last = q;
        self.count = self.count.saturating_add(1);
    }
}

/// `value` over its bound on its side: value/upper for value ≥ 0, value/lower below (lower < 0 < upper, as
/// [`super::JointBounds`] validates), which is the larger of value/upper and value/lower (the other has the
/// opposite sign), with one division.
#[inline]
pub(crate) fn bound_ratio(value: f64, lower: f64, upper: f64) -> f64 {
    if value >= 0.0 {
        value / upper
    } else {
        value / lower
    }
}
