//! Every floating-point tolerance of the project, in one place, with its unit and its reason.

/// IK: the wrist is treated as singular (q5 := 0, only q4 + q6 defined) when
/// `√(m12² + m32²) = |sin q5|` is at most this (dimensionless). Below it, q4 and q6 separately are
/// numerically meaningless while the pose error of setting q5 = 0 is at most this value (rad).
pub const WRIST_SINGULAR_SIN_Q5: f64 = 1e-10;

/// IK: a candidate solution is kept only if FK reproduces the requested position within this (m).
pub const IK_VERIFY_POSITION_M: f64 = 1e-8;

/// IK: a candidate solution is kept only if FK reproduces the requested orientation within this (rad).
pub const IK_VERIFY_ORIENTATION_RAD: f64 = 1e-8;

/// IK: the wrist centre is considered on the shoulder axis (q1 undefined) when its distance from the
/// base z axis is at most this (m).
pub const SHOULDER_AXIS_M: f64 = 1e-9;

/// IK: reach test slack on the cosine of the elbow angle, so that poses exactly at full stretch are
/// accepted despite rounding (dimensionless).
pub const REACH_COSINE_SLACK: f64 = 1e-12;

/// Validation: a quaternion given by a user must have norm 1 within this (dimensionless).
pub const UNIT_QUATERNION_NORM: f64 = 1e-6;

/// Validation: a rotation matrix given by a user must satisfy ‖RᵀR − I‖ ≤ this.
pub const ORTHONORMAL: f64 = 1e-6;

/// Strict feasibility checker (evaluation protocol §5.4): a joint rate or acceleration is within its bound
/// when `|value| ≤ bound · (1 + STRICT_BOUND_RATIO)`; this is floating-point noise only.
pub const STRICT_BOUND_RATIO: f64 = 1e-9;

/// Strict checker: the tool position must be kept within this (m).
pub const POSITION_KEPT_M: f64 = 1e-9;

/// Pseudo-inverse / near-singular guard on a 3×3 determinant (m³ for the arm, dimensionless for the wrist).
pub const SINGULAR_DETERMINANT: f64 = 1e-12;

/// Controller: a segment whose first sample lies less than this fraction of the sample time after the
/// segment's start counts as starting on the grid (offset 0), so that rounding of the start time does not
/// turn the look-ahead's grid sampling into an offset one (dimensionless).
pub const GRID_OFFSET_SNAP_RELATIVE: f64 = 1e-9;

/// Controller: the initial joints must put the tool on the program's start position within this (m); a
/// larger gap would be a jump at the first sample.
pub const INITIAL_POSE_POSITION_M: f64 = 1e-6;

/// Controller: the initial joints must give the program's start orientation within this angle (rad).
pub const INITIAL_POSE_ORIENTATION_RAD: f64 = 1e-6;
