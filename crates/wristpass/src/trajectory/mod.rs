//! On-the-fly operational-space trajectories: paths, orientation, time laws and the sampler.
//!
//! A [`Segment`] is a geometric [`Path`] `p(s)` parameterised by arc length `s` (m), an [`Orientation`]
//! `R(s)` along it and a [`TimeLaw`] `s(t)`. A [`Program`] chains segments (fixed capacity, no allocation)
//! and is sampled every `Ts` into a [`Sample`] `{t, s, p, v, a, R, ω, α}` in the base frame:
//!
//! * `v = p′ ṡ`, `a = p′ s̈ + p″ ṡ²`,
//! * `ω = w(s) ṡ`, `α = w(s) s̈ + w′(s) ṡ²`, with `w = ` [`OrientationPoint::angular_rate`] (rad/m).
//!
//! Everything is `f64`, SI units and radians. Constructors validate their input and return a
//! [`TrajectoryError`] naming the offending field; evaluation never allocates and never panics (arguments
//! outside the valid range are clamped, NaN propagates).
//!
//! ```
//! use nalgebra::{Rotation3, Vector3};
//! use wristpass::trajectory::{Line, Orientation, Path, Program, Sample, Segment, TimeLaw};
//!
//! # fn main() -> Result<(), wristpass::trajectory::TrajectoryError> {
//! let line = Line::new(Vector3::new(0.5, 0.0, 0.3), Vector3::new(0.5, 0.4, 0.3))?;
//! let length = line.length();
//! let segment = Segment::new(
//!     Path::Line(line),
//!     Orientation::constant(Rotation3::identity()),
//!     TimeLaw::trapezoid(length, 0.2, 1.0)?,
//! )?;
//! let mut program = Program::<4>::new(0.002)?;
//! program.push(segment)?;
//!
//! let mut sample = Sample::default();
//! let mut sampler = program.sampler();
//! while sampler.next_sample(&mut sample) {
//!     assert!(sample.velocity.norm() <= 0.2 + 1e-12);
//! }
//! // The last sample is exactly at the end of the program, at rest.
//! assert!((sample.t - program.duration()).abs() < 1e-15);
//! assert!((sample.position - Vector3::new(0.5, 0.4, 0.3)).norm() < 1e-12);
//! assert_eq!(sample.speed, 0.0);
//! # Ok(())
//! # }
//! ```

mod orientation;
mod path;
mod sampler;
mod time_law;

pub use orientation::{rotation_from_quaternion_wxyz, Orientation, OrientationPoint, Slerp};
pub use path::{Arc, Line, Path, PathPoint};
pub use sampler::{Program, Sample, Sampler, Segment, SegmentGrid};
pub use time_law::{ConstantSpeed, DoubleS, PathState, TimeLaw, Trapezoid};

use crate::math::Shown;
use core::fmt;

pub use crate::tolerances::{
    ARC_MAX_RADIUS_M, ARC_PLANE_RELATIVE, COLLINEAR_SINE, JUNCTION_ORIENTATION_RAD, JUNCTION_POSITION_M,
    JUNCTION_SPEED_RELATIVE, LENGTH_AGREEMENT_RELATIVE, MIN_PATH_LENGTH_M, SAMPLE_SNAP_RELATIVE,
    SLERP_MAX_ANGLE_MARGIN_RAD,
};

/// Why a trajectory could not be built. Every variant names the offending field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TrajectoryError {
    /// A value is NaN or infinite.
    NonFinite {
        /// The offending field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A value that must be strictly positive (a length, speed, acceleration, jerk or sample time) is not.
    NonPositive {
        /// The offending field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A value lies outside its admissible range `[min, max]`.
    OutOfRange {
        /// The offending field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// Lowest admissible value.
        min: f64,
        /// Highest admissible value.
        max: f64,
    },
    /// The path is degenerate (zero length, coincident or collinear points, zero radius, ...).
    DegeneratePath {
        /// The offending field.
        field: &'static str,
        /// Why it is degenerate.
        reason: &'static str,
    },
    /// An arc's radius exceeds [`ARC_MAX_RADIUS_M`]: its points are nearly collinear, and a line is meant.
    ArcTooLarge {
        /// The offending field.
        field: &'static str,
        /// The arc's radius (m).
        radius: f64,
        /// The largest radius (m).
        max: f64,
    },
    /// A SLERP turn is larger than `π −` [`SLERP_MAX_ANGLE_MARGIN_RAD`]: at π its direction is ambiguous.
    TurnTooLarge {
        /// The offending field.
        field: &'static str,
        /// The turn's angle (rad).
        angle: f64,
        /// The largest angle (rad).
        max: f64,
    },
    /// A quaternion's norm differs from 1 by more than [`crate::tolerances::UNIT_QUATERNION_NORM`].
    NonUnitQuaternion {
        /// The offending field.
        field: &'static str,
        /// The quaternion's norm.
        norm: f64,
    },
    /// A rotation matrix is not orthonormal: `‖RᵀR − I‖ > ` [`crate::tolerances::ORTHONORMAL`].
    NotOrthonormal {
        /// The offending field.
        field: &'static str,
        /// `‖RᵀR − I‖` (Frobenius norm).
        error: f64,
    },
    /// A time law cannot reach a requested speed within its segment.
    SpeedNotReachable {
        /// The offending field.
        field: &'static str,
        /// The requested speed (m/s).
        requested: f64,
        /// The speed that can be reached (m/s).
        reachable: f64,
    },
    /// The path, orientation and time law of a segment disagree on its length.
    LengthMismatch {
        /// The field whose length disagrees with the path's.
        field: &'static str,
        /// The path length (m).
        expected: f64,
        /// The disagreeing length (m).
        found: f64,
    },
    /// [`Program::push`] on a full program.
    ProgramFull {
        /// The program's capacity (segments).
        capacity: usize,
    },
    /// A segment does not start where (`"position"`, m), as (`"orientation"`, rad) or as fast
    /// (`"speed"`, m/s) as the previous one ends.
    Discontinuity {
        /// Index the rejected segment would have had in the program.
        segment: usize,
        /// `"position"`, `"orientation"` or `"speed"`.
        field: &'static str,
        /// The size of the jump (m, rad or m/s).
        gap: f64,
        /// The admissible jump (same unit).
        tolerance: f64,
    },
}

impl fmt::Display for TrajectoryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NonFinite { field, value } => write!(f, "`{field}` must be finite, got {}", Shown(value)),
            Self::NonPositive { field, value } => {
                write!(f, "`{field}` must be strictly positive, got {}", Shown(value))
            }
            Self::OutOfRange { field, value, min, max } => {
                write!(f, "`{field}` must lie in [{}, {}], got {}", Shown(min), Shown(max), Shown(value))
            }
            Self::DegeneratePath { field, reason } => write!(f, "degenerate path: `{field}` {reason}"),
            Self::ArcTooLarge { field, radius, max } => write!(
                f,
                "`{field}` gives an arc of radius {} m, more than {} m: the points are nearly collinear (use a line)",
                Shown(radius),
                Shown(max)
            ),
            Self::TurnTooLarge { field, angle, max } => write!(
                f,
                "`{field}` is a turn of {} rad ({}°), more than {} rad: near π its direction is ambiguous (split the \
                 turn)",
                Shown(angle),
                Shown(angle.to_degrees()),
                Shown(max)
            ),
            Self::NonUnitQuaternion { field, norm } => {
                write!(f, "quaternion `{field}` must have unit norm, got norm {norm}")
            }
            Self::NotOrthonormal { field, error } => {
                write!(f, "rotation `{field}` is not orthonormal: ‖RᵀR − I‖ = {error}")
            }
            Self::SpeedNotReachable { field, requested, reachable } => write!(
                f,
                "`{field}` = {requested} m/s cannot be reached within the segment (reachable: {reachable} m/s)"
            ),
            Self::LengthMismatch { field, expected, found } => {
                write!(f, "`{field}` has length {found} m but the path is {expected} m long")
            }
            Self::ProgramFull { capacity } => write!(f, "the program is full ({capacity} segments)"),
            Self::Discontinuity { segment, field, gap, tolerance } => write!(
                f,
                "segment {segment} does not continue the previous one: `{field}` jumps by {gap} (tolerance {tolerance})"
            ),
        }
    }
}

impl core::error::Error for TrajectoryError {}

/// `Err(NonFinite)` unless `value` is finite.
pub(crate) fn check_finite(field: &'static str, value: f64) -> Result<f64, TrajectoryError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(TrajectoryError::NonFinite { field, value })
    }
}

/// `Err(NonFinite)` or `Err(NonPositive)` unless `value` is finite and `> 0`.
pub(crate) fn check_positive(field: &'static str, value: f64) -> Result<f64, TrajectoryError> {
    check_finite(field, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(TrajectoryError::NonPositive { field, value })
    }
}

/// `Err(NonFinite)` naming `field` (the first non-finite component is reported) unless all are finite.
pub(crate) fn check_finite_vector(
    field: &'static str,
    v: &nalgebra::Vector3<f64>,
) -> Result<nalgebra::Vector3<f64>, TrajectoryError> {
    for &value in v.iter() {
        check_finite(field, value)?;
    }
    Ok(*v)
}
