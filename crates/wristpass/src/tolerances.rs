//! Every floating-point tolerance of the project, in one place, with its unit and its reason.

/// IK: the wrist is treated as singular (q5 := 0, only q4 + q6 defined) when `√(m12² + m32²) = |sin q5|` is at most
/// this (dimensionless). Below it, q4 and q6 separately are numerically meaningless while the pose error of setting q5
/// = 0 is at most this value (rad).
pub const WRIST_SINGULAR_SIN_Q5: f64 = 1e-10;

/// Need test (`Detection::needs_avoidance`): the detector's march resolves a |q5| minimum, and so bounds the
/// nominal wrist rates around it, only when its half-width w is at least this many march steps (dimensionless).
/// The wrist's second derivative peaks over about w; with w ≥ 4 steps a sample lies within w/8 of the peak.
pub const NEED_TEST_RESOLVED_STEPS: f64 = 4.0;

/// IK: a candidate solution is kept only if FK reproduces the requested position within this (m).
pub const IK_VERIFY_POSITION_M: f64 = 1e-8;

/// IK: a candidate solution is kept only if FK reproduces the requested orientation within this (rad).
pub const IK_VERIFY_ORIENTATION_RAD: f64 = 1e-8;

/// IK: the wrist centre is considered on the shoulder axis (q1 undefined) when its distance from the base z axis is at
/// most this (m).
pub const SHOULDER_AXIS_M: f64 = 1e-9;

/// IK: reach test slack on the cosine of the elbow angle, so that poses exactly at full stretch are accepted despite
/// rounding (dimensionless).
pub const REACH_COSINE_SLACK: f64 = 1e-12;

/// Validation: a quaternion given by a user must have norm 1 within this (dimensionless).
pub const UNIT_QUATERNION_NORM: f64 = 1e-6;

/// Robot frames (`Robot::new`): a base, flange or tool quaternion whose squared norm is within this of 1
/// is used as given; farther (but still within [`ORTHONORMAL`]) it is normalised first.
pub const UNIT_QUATERNION_SLACK: f64 = 1e-14;

/// Validation (`Robot::new`): the largest robot length or frame translation (m). Far beyond any arm, and
/// small enough that squares and sums of lengths stay exact to rounding (1e155 m overflowed them).
pub const ROBOT_LENGTH_MAX_M: f64 = 1e3;

/// Validation (`Robot::new`): the shortest upper arm L2 and forearm L4 (m). Shorter ones made the IK's
/// reach cosine underflow (1e-160 m squared is 0).
pub const ROBOT_LENGTH_MIN_M: f64 = 1e-6;

/// Validation (`Robot::new`): the largest magnitude of a joint limit or joint-convention offset (rad): that
/// of `JointLimits::unlimited()`, far beyond any joint (1e300 was accepted).
pub const JOINT_ANGLE_MAX_RAD: f64 = 1e6;

/// `Sas::override_plan`: a plan's axis must be a unit vector within this (dimensionless).
pub const PLAN_AXIS_UNIT: f64 = 1e-9;

/// Validation: a rotation matrix given by a user must satisfy ‖RᵀR − I‖ ≤ this.
pub const ORTHONORMAL: f64 = 1e-6;

/// IK: the requested rotation R must satisfy ‖RᵀR − I‖_F ≤ this, or the IK refuses it
/// ([`crate::kinematics::IkError::NotARotation`]). The solution's rotation is the orthonormal one nearest
/// to the atan2 results, so a non-orthonormal R would move the TCP by about (L5 + tool length)·‖RᵀR − I‖:
/// at 1e-10 that stays far below [`POSITION_KEPT_M`]. Rotations built from unit quaternions or products
/// of rotations are orthonormal to about 1e-15.
pub const IK_ROTATION_ORTHONORMAL: f64 = 1e-10;

/// IK: the largest |previous joint| (rad) accepted as a continuity hint. The solution is unwrapped by
/// multiples of 2π to the hint, so its rounding grows with the hint's magnitude (1e3 rad: about 1e-13 rad);
/// larger hints are refused ([`crate::kinematics::IkError::HintOutOfRange`]). 1e3 rad is about 160 turns,
/// far beyond any real joint's range.
pub const IK_HINT_MAX_RAD: f64 = 1e3;

/// Strict feasibility checker (`docs/campaign.md`, success criterion): a joint rate or acceleration is within its bound
/// when `|value| ≤ bound · (1 + STRICT_BOUND_RATIO)`; this is floating-point noise only.
pub const STRICT_BOUND_RATIO: f64 = 1e-9;

/// Strict checker: the tool position must be kept within this (m).
pub const POSITION_KEPT_M: f64 = 1e-9;

/// Pseudo-inverse / near-singular guard on a 3×3 determinant (m³ for the arm, dimensionless for the wrist).
pub const SINGULAR_DETERMINANT: f64 = 1e-12;

/// Controller: a segment whose first sample lies less than this fraction of the sample time after the segment's start
/// counts as starting on the grid (offset 0), so that rounding of the start time does not turn the look-ahead's grid
/// sampling into an offset one (dimensionless).
pub const GRID_OFFSET_SNAP_RELATIVE: f64 = 1e-9;

/// Controller: the initial joints must put the tool on the program's start position within this (m); a larger gap would
/// be a jump at the first sample.
pub const INITIAL_POSE_POSITION_M: f64 = 1e-6;

/// Controller: the initial joints must give the program's start orientation within this angle (rad).
pub const INITIAL_POSE_ORIENTATION_RAD: f64 = 1e-6;

// Trajectories (also re-exported by `crate::trajectory`).

/// A path shorter than this (m) is degenerate: a line whose end coincides with its start, an arc whose radius or chord
/// is below it.
pub const MIN_PATH_LENGTH_M: f64 = 1e-9;

/// Three arc points are collinear when the sine of the angle they form at the start point is at most this
/// (dimensionless). Above it the circle is well defined, although its radius may be large.
pub const COLLINEAR_SINE: f64 = 1e-9;

/// Arcs ([`Arc::through_points`](crate::trajectory::Arc::through_points),
/// [`Arc::from_center`](crate::trajectory::Arc::from_center)): the largest radius (m). An arc gives its start and
/// end as `c + r·(…)` from its centre, so their rounding grows like `r·ε`: about 2e-12 m at this radius, far below
/// [`JUNCTION_POSITION_M`]. Three points just short of collinear ([`COLLINEAR_SINE`]) made a radius of 1e8 m whose
/// recomputed start missed the real one by 7e-9 m, and the next segment was refused as discontinuous. 10 km is far
/// beyond any robot's arc: such a path is a line.
pub const ARC_MAX_RADIUS_M: f64 = 1e4;

/// [`Orientation::slerp`](crate::trajectory::Orientation::slerp): the largest turn is π minus this (rad). At π the
/// direction of the turn is ambiguous, and just below it the direction depends on the rounding of the two
/// orientations (a quaternion rounded to 16 digits moves them by about 1e-16 rad); 1e-6 rad is far above that and
/// far below any turn a user means.
pub const SLERP_MAX_ANGLE_MARGIN_RAD: f64 = 1e-6;

/// [`Arc::from_center`](crate::trajectory::Arc::from_center): the start point must lie in the plane through the centre
/// perpendicular to the axis within this fraction of the radius (dimensionless).
pub const ARC_PLANE_RELATIVE: f64 = 1e-9;

/// [`Segment::new`](crate::trajectory::Segment::new): the lengths of the path, of the time law and of a SLERP
/// orientation must agree within this fraction of the path length (dimensionless).
pub const LENGTH_AGREEMENT_RELATIVE: f64 = 1e-9;

/// [`Program::push`](crate::trajectory::Program::push): a segment must start where the previous one ends within this
/// distance (m).
pub const JUNCTION_POSITION_M: f64 = 1e-9;

/// [`Program::push`](crate::trajectory::Program::push): a segment must start with the orientation at which the previous
/// one ends within this angle (rad).
pub const JUNCTION_ORIENTATION_RAD: f64 = 1e-9;

/// [`Program::push`](crate::trajectory::Program::push): a segment must start at the path speed at which the previous
/// one ends within this fraction of the larger of the two speeds (dimensionless), so that `ṡ` is continuous.
pub const JUNCTION_SPEED_RELATIVE: f64 = 1e-9;

/// [`Program`](crate::trajectory::Program): when the program duration exceeds a multiple of the sample time `m·Ts` by
/// at most this fraction of `Ts`, sample `m` is moved to the end instead of adding a sample one instant later.
pub const SAMPLE_SNAP_RELATIVE: f64 = 1e-6;

/// Time laws: relative slack (dimensionless) on the reachability tests of
/// [`TimeLaw::trapezoid_with_speeds`](crate::trajectory::TimeLaw::trapezoid_with_speeds) and
/// [`TimeLaw::require_max_speed`](crate::trajectory::TimeLaw::require_max_speed), so that data computed to be
/// exactly feasible is not rejected for rounding.
pub const TIME_LAW_REACH_SLACK_RELATIVE: f64 = 1e-12;

/// SAS, discrete enforcement: a secant through the exact IK is taken only when the two filter accelerations
/// differ by more than this (rad/s²); closer, the slope is kept (a secant would divide rounding noise).
pub const SECANT_MIN_STEP: f64 = 1e-12;

/// Arc from centre and axis ([`Arc::from_center`](crate::trajectory::Arc::from_center)): an axis vector whose
/// norm is at most this (m, or whatever unit the caller gives it in) is refused as having zero length. The axis
/// is only normalised, so any larger finite norm gives a well-defined direction; the guard only keeps the
/// division by the norm from overflowing (a subnormal norm).
pub const ARC_AXIS_MIN_NORM: f64 = 1e-300;

/// Bound evaluator (paper eq. 20): a joint i with |gᵢ| = |∂q̇ᵢ/∂θ̃̇| below this (rad per rad) does not depend on
/// θ̃ and gives no constraint on it. Rounding of `J⁻¹[0; k₀]` for a joint that is truly independent of the turn
/// is about 1e-15; a constraint with so small a gain would give an interval of width bound/|gᵢ| > 1e12, far
/// beyond the evaluator's clamp, so ignoring it loses nothing.
pub const G_NEGLIGIBLE: f64 = 1e-12;

/// Bound evaluator: damping λ of the least-squares solve `Jᵀ(JJᵀ + λ²I)⁻¹` used when the Jacobian is singular
/// (the decoupled solve fails). Large enough that `JJᵀ + λ²I` is well conditioned (λ² = 1e-6 against entries
/// of order 1 m² for an industrial arm), small enough that away from the singular direction the result is the
/// exact solve to about λ²/σ² of it.
pub const FALLBACK_DAMPING: f64 = 1e-3;

/// Second-order filter: guard on the braking capacity `U_b` (rad/s²) that normalises the switching curve
/// (`docs/filter.md`, naive law step 2). When the bound on the braking side is zero or has the wrong sign
/// (the acceleration interval does not contain 0), braking is impossible; the guard keeps the arithmetic
/// finite and makes the law brake as hard as the bounds allow. 1e-9 rad/s² is the strict checker's noise
/// level on a bound of 1 rad/s² ([`STRICT_BOUND_RATIO`]), far below any real joint's acceleration bound.
pub const MIN_BRAKING_ACCELERATION: f64 = 1e-9;

/// Orientation modifier, `arm-jacobian` axis rule: the joint-rate cost of a turn about an axis in frame 6's
/// xy-plane is treated as isotropic (a round ellipse: no cheapest direction, the rule keeps the wrist's axis)
/// when the spread of the 2×2 cost matrix's eigenvalues is at most this fraction of its trace
/// (dimensionless): below it the direction of the eigenvector is rounding noise.
pub const ISOTROPIC_COST_RELATIVE: f64 = 1e-12;

/// Look-ahead, joint position limits: a joint is clear of its limits when it can move by the remaining travel
/// enlarged by this fraction (dimensionless) plus [`LIMIT_TRAVEL_SLACK_RAD`], which covers the rounding of the
/// sums of per-sample travels the look-ahead accumulates.
pub const LIMIT_TRAVEL_SLACK_RELATIVE: f64 = 1e-9;

/// Look-ahead, joint position limits: absolute part of the travel slack (rad), for travels near zero.
pub const LIMIT_TRAVEL_SLACK_RAD: f64 = 1e-12;

/// IK, nearest solution: the fast path's solution is proven nearest only when every other branch is farther by
/// more than this fraction of its squared distance (dimensionless), so that the proof holds whatever order the
/// enumeration sums the squares in (a rounding of a few ulps).
pub const NEAREST_PROOF_MARGIN_RELATIVE: f64 = 1e-12;
