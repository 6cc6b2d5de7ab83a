//! The success criterion of `docs/campaign.md`, applied sample by sample to a commanded joint
//! sequence: the strict joint-bound checker (backward differences, ratio ≤ 1 + 1e-9), the position kept
//! (‖p_FK(q_k) − p_k‖ ≤ [`POSITION_KEPT_M`]) and the orientation deviation within the maximum
//! (angle(R_kᵀ R_FK(q_k)) ≤ max + [`DEVIATION_SLACK_RAD`]), the IK existing everywhere, and every joint
//! inside its position limits (`docs/sas.md`, joint position limits).

use serde::Serialize;
use wristpass::kinematics::{Joints, Robot};
use wristpass::math::rotation_angle_parts;
use wristpass::sas::{JointBounds, StrictChecker, Violation};
use wristpass::tolerances::POSITION_KEPT_M;
use wristpass::trajectory::Sample;

/// Floating-point slack on the maximum orientation deviation (rad).
pub const DEVIATION_SLACK_RAD: f64 = 1e-12;

/// The loose path tolerance reported for baselines that do not keep the path (DLS): 1 mm.
pub const LOOSE_POSITION_M: f64 = 1e-3;

/// Why a trajectory failed (the first failure in time; within one sample in this order: ik, position,
/// deviation, limits, then the rate bounds joint by joint, velocity before acceleration).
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

/// Relative margin of [`below_angle`]: far above the error of `atan2` (< 1 ulp) and of the test's two
/// roundings.
const BELOW_ANGLE_MARGIN: f64 = 1e-9;

/// True only if `atan2(sin_angle, cos_angle)` ≤ `angle` for sure, without computing it: in the first
/// quadrant atan2(y, x) = atan(y/x) ≤ y/x, and the test asks y/x ≤ angle·(1 − [`BELOW_ANGLE_MARGIN`]) with
/// normal numbers only (NaN, x ≤ 0 and tiny values: false, the caller computes the angle).
fn below_angle(sin_angle: f64, cos_angle: f64, angle: f64) -> bool {
    let bound = cos_angle * (angle * (1.0 - BELOW_ANGLE_MARGIN));
    cos_angle > 0.0 && cos_angle.is_finite() && bound >= f64::MIN_POSITIVE && sin_angle <= bound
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
    /// The run was stopped before its end (an IK failure, a joint held at its position limit), whatever
    /// failed first: what was judged is a prefix, so the path was not kept.
    pub stopped: bool,
    /// A NaN position error or deviation was seen (`f64::max` would drop it from the maxima).
    pub saw_nan: bool,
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
            stopped: false,
            saw_nan: false,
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
        let (sin_angle, cos_angle) = rotation_angle_parts(&sample.rotation, &r);
        // The deviation is only needed where it may be above the largest so far: below it changes
        // neither the maximum nor any failure (a maximum above the limit has failed already).
        let deviation = (!below_angle(sin_angle, cos_angle, self.max_deviation_seen))
            .then(|| wristpass::math::atan2(sin_angle, cos_angle));
        self.max_position_error = self.max_position_error.max(position_error);
        if let Some(deviation) = deviation {
            self.max_deviation_seen = self.max_deviation_seen.max(deviation);
        }
        if position_error.is_nan() || deviation.is_some_and(f64::is_nan) {
            self.saw_nan = true;
        }
        if position_error.is_nan() || position_error > POSITION_KEPT_M {
            self.fail(k, Failure::Position);
            self.first_path_failure.get_or_insert((k, Failure::Position));
        }
        if deviation.is_some_and(|d| d.is_nan() || d > self.max_deviation + DEVIATION_SLACK_RAD) {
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
        self.stopped = true;
    }

    /// Records, at the next sample, that the SAS held the joints at a position limit.
    pub fn out_of_limits(&mut self) {
        let k = self.samples;
        self.fail(k, Failure::Limits);
        self.first_bound_violation.get_or_insert((k, Failure::Limits));
        self.stopped = true;
    }

    /// Samples judged.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// Position within [`LOOSE_POSITION_M`] and deviation within the maximum at every sample so far.
    pub fn path_within_loose(&self) -> bool {
        !self.saw_nan
            && self.max_position_error <= LOOSE_POSITION_M
            && self.max_deviation_seen <= self.max_deviation + DEVIATION_SLACK_RAD
    }

    /// True while nothing failed.
    pub fn success(&self) -> bool {
        self.first_failure.is_none()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit, Vector3};
    use proptest::prelude::*;
    use wristpass::kinematics::presets;
    use wristpass::math::{atan2, axis_angle, rotation_angle_between};

    fn axis(x: f64, y: f64, z: f64) -> Unit<Vector3<f64>> {
        Unit::new_normalize(Vector3::new(x, y, z + 1e-3))
    }

    proptest! {
        /// `below_angle` is only true where the angle computed would not exceed the bound.
        #[test]
        fn below_angle_never_hides_a_larger_angle(
            (x, y, z) in (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64),
            exponent in -17.0..0.5f64,
            factor in 0.999_999_99..1.000_000_01f64,
            yaw in -3.0..3.0f64,
        ) {
            let a = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
            let b = a * axis_angle(&axis(x, y, z), 10f64.powf(exponent));
            let (s, c) = rotation_angle_parts(&a, &b);
            let angle = rotation_angle_between(&a, &b);
            prop_assert_eq!(atan2(s, c).to_bits(), angle.to_bits());
            for bound in [angle * factor, angle, angle * (1.0 + 2e-9), angle * (1.0 - 1e-12)] {
                if below_angle(s, c, bound) {
                    prop_assert!(angle <= bound, "{angle:e} above {bound:e}");
                }
            }
            // Well below: skipped, so the test is not vacuous.
            prop_assert!(exponent > -1.0 || below_angle(s, c, angle * 1.01));
        }
    }

    /// The judge's deviation bookkeeping is the direct one: the largest `rotation_angle_between` and the
    /// first sample above the maximum, over a run that rises above the limit, falls and rises again.
    #[test]
    fn deviation_maximum_and_failure_are_the_direct_ones() {
        let robot = presets::comau_smart_six();
        let bounds = JointBounds::symmetric(1e9, 1e9);
        let max_deviation = 0.1;
        let mut judge = Judge::new(robot, bounds, 0.002, max_deviation);
        let (mut max_seen, mut first_above) = (0.0f64, None);
        let turn = axis(0.3, -0.5, 0.8);
        for k in 0..400 {
            let kf = f64::from(k);
            let q = Joints::new(0.1 + 1e-3 * kf, -0.7, 0.2, 0.3, 0.4 + 1e-3 * kf, -0.2);
            let (p, r) = robot.forward_matrix(&q);
            // Deviations: FK noise, a bump to 0.15 rad around k = 150, a smaller one around k = 300.
            let bump = |centre: f64, height: f64| height * (-((kf - centre) / 30.0).powi(2)).exp();
            let theta = bump(150.0, 0.15) + bump(300.0, 0.08);
            let rotation = r * axis_angle(&turn, theta);
            let sample = Sample { position: p, rotation, ..Sample::default() };
            let deviation = rotation_angle_between(&sample.rotation, &r);
            max_seen = max_seen.max(deviation);
            if first_above.is_none() && deviation > max_deviation + DEVIATION_SLACK_RAD {
                first_above = Some(k as usize);
            }
            judge.push(&sample, &q);
            assert_eq!(judge.max_deviation_seen.to_bits(), max_seen.to_bits(), "sample {k}");
        }
        assert!(first_above.is_some());
        assert_eq!(judge.first_path_failure, first_above.map(|k| (k, Failure::Deviation)));
        assert_eq!(judge.first_failure, first_above.map(|k| (k, Failure::Deviation)));
    }
}
