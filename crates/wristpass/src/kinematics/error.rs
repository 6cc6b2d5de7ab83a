use crate::math::Shown;
use core::fmt;

/// A robot description that cannot be used. Every variant names the offending field and value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RobotError {
    /// A parameter is NaN or infinite.
    NonFinite {
        /// Field name, e.g. `"l2"` or `"limits.lower[3]"`.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A length that must be strictly positive is not (m).
    NonPositiveLength {
        /// Field name.
        field: &'static str,
        /// The value given (m).
        value: f64,
    },
    /// A length that must be non-negative is negative (m).
    NegativeLength {
        /// Field name.
        field: &'static str,
        /// The value given (m).
        value: f64,
    },
    /// A joint's lower limit is not below its upper limit.
    InconsistentLimits {
        /// Joint number, 1..=6.
        joint: usize,
        /// Lower limit (rad).
        lower: f64,
        /// Upper limit (rad).
        upper: f64,
    },
    /// A transform's rotation is not orthonormal (‖RᵀR − I‖ too large).
    NotARotation {
        /// Field name, e.g. `"tool"`.
        field: &'static str,
        /// ‖RᵀR − I‖ (Frobenius).
        error: f64,
    },
    /// A finite value outside its physical range: a length or translation beyond
    /// [`crate::tolerances::ROBOT_LENGTH_MAX_M`], L2 or L4 below [`crate::tolerances::ROBOT_LENGTH_MIN_M`], a
    /// joint limit or offset beyond [`crate::tolerances::JOINT_ANGLE_MAX_RAD`].
    OutOfRange {
        /// Field name, e.g. `"l2"`, `"tool"`, `"limits.upper[6]"`.
        field: &'static str,
        /// The value given (for a frame, its translation's norm).
        value: f64,
        /// Smallest accepted value.
        min: f64,
        /// Largest accepted value.
        max: f64,
        /// `"m"` or `"rad"`.
        unit: &'static str,
    },
    /// A joint-convention sign is not ±1.
    InvalidSign {
        /// Joint number, 1..=6.
        joint: usize,
        /// The value given.
        value: f64,
    },
}

impl fmt::Display for RobotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NonFinite { field, value } => write!(f, "robot field `{field}` is not finite ({})", Shown(value)),
            Self::NonPositiveLength { field, value } => {
                write!(f, "robot field `{field}` must be a positive length in metres, got {}", Shown(value))
            }
            Self::NegativeLength { field, value } => {
                write!(f, "robot field `{field}` must be a non-negative length in metres, got {}", Shown(value))
            }
            Self::InconsistentLimits { joint, lower, upper } => {
                write!(f, "joint {joint} limits are inconsistent: lower {lower} rad must be below upper {upper} rad")
            }
            Self::NotARotation { field, error } => {
                write!(f, "robot field `{field}` is not a rotation (‖RᵀR − I‖ = {error:e})")
            }
            Self::OutOfRange { field, value, min, max, unit } => {
                write!(
                    f,
                    "robot field `{field}` must lie in [{}, {}] {unit}, got {}",
                    Shown(min),
                    Shown(max),
                    Shown(value)
                )
            }
            Self::InvalidSign { joint, value } => {
                write!(f, "joint convention sign of joint {joint} must be +1 or -1, got {value}")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for RobotError {}

/// Why inverse kinematics has no (acceptable) solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IkError {
    /// The requested pose contains NaN or infinite values.
    NonFinitePose,
    /// The requested rotation matrix is not a rotation: ‖RᵀR − I‖_F exceeds
    /// [`crate::tolerances::IK_ROTATION_ORTHONORMAL`], or it is a reflection (det R = −1).
    NotARotation {
        /// ‖RᵀR − I‖_F, or |det R − 1| for a reflection (dimensionless).
        error: f64,
    },
    /// A continuity hint (previous joints) is beyond [`crate::tolerances::IK_HINT_MAX_RAD`] in magnitude.
    HintOutOfRange {
        /// Joint number, 1..=6.
        joint: usize,
        /// The hint given (rad).
        value: f64,
    },
    /// The wrist centre is out of reach of the arm: `reach_cosine` is the cosine of the elbow angle that
    /// the pose would need (|D| > 1, dimensionless), `wrist_distance` the distance from joint 2 (m).
    Unreachable {
        /// D of `docs/kinematics.md`, IK step 4; out of [−1, 1].
        reach_cosine: f64,
        /// Distance of the wrist centre from the shoulder (joint 2) axis point in the arm plane (m).
        wrist_distance: f64,
    },
    /// No candidate passed the forward-kinematics verification (numerical breakdown).
    VerificationFailed {
        /// Smallest position error among the candidates (m).
        position_error: f64,
    },
    /// The chosen solution violates a joint position limit.
    OutOfLimits {
        /// Joint number, 1..=6.
        joint: usize,
        /// The joint value (rad).
        value: f64,
        /// Lower limit (rad).
        lower: f64,
        /// Upper limit (rad).
        upper: f64,
    },
}

impl fmt::Display for IkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NonFinitePose => write!(f, "the pose contains NaN or infinite values"),
            Self::NotARotation { error } => {
                write!(f, "the rotation is not orthonormal or is a reflection (distance {error:e})")
            }
            Self::HintOutOfRange { joint, value } => write!(
                f,
                "the previous value of joint {joint} ({value:e} rad) is beyond ±{:e} rad and cannot guide the IK",
                crate::tolerances::IK_HINT_MAX_RAD
            ),
            Self::Unreachable { reach_cosine, wrist_distance } => write!(
                f,
                "pose unreachable: the wrist centre is {wrist_distance:.6} m from the shoulder, elbow cosine {reach_cosine:.6} is outside [-1, 1]"
            ),
            Self::VerificationFailed { position_error } => {
                write!(f, "no IK candidate reproduced the pose (best position error {position_error:e} m)")
            }
            Self::OutOfLimits { joint, value, lower, upper } => write!(
                f,
                "joint {joint} value {value:.6} rad is outside its limits [{lower:.6}, {upper:.6}] rad"
            ),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for IkError {}
