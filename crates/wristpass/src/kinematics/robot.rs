use nalgebra::{Isometry3, Matrix3, UnitQuaternion, Vector3};

use super::{IkError, Joints, RobotError};
use crate::math::{abs, atan2, ceil, floor, round, sqrt, TAU};
use crate::tolerances::{
    JOINT_ANGLE_MAX_RAD, ORTHONORMAL, ROBOT_LENGTH_MAX_M, ROBOT_LENGTH_MIN_M, UNIT_QUATERNION_SLACK,
};

/// Joint position limits (rad, Table-I convention): `lower[i] < upper[i]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower limits (rad).
    pub lower: [f64; 6],
    /// Upper limits (rad).
    pub upper: [f64; 6],
}

impl JointLimits {
    /// Symmetric limits `±bound[i]` (rad).
    pub fn symmetric(bound: [f64; 6]) -> Self {
        Self { lower: bound.map(|b| -b), upper: bound }
    }

    /// Limits given in degrees (for presets and user input at the edges).
    pub fn from_deg(lower_deg: [f64; 6], upper_deg: [f64; 6]) -> Self {
        Self { lower: lower_deg.map(f64::to_radians), upper: upper_deg.map(f64::to_radians) }
    }

    /// Unlimited joints (±∞ is not allowed by validation, so ±[`JOINT_ANGLE_MAX_RAD`] = ±1e6 rad).
    pub fn unlimited() -> Self {
        Self::symmetric([JOINT_ANGLE_MAX_RAD; 6])
    }

    /// The first joint (1-based) outside its limits, as an [`IkError::OutOfLimits`].
    ///
    /// # Errors
    /// [`IkError::OutOfLimits`] naming the first offending joint.
    pub fn check(&self, q: &Joints) -> Result<(), IkError> {
        for i in 0..6 {
            if !(q[i] >= self.lower[i] && q[i] <= self.upper[i]) {
                return Err(IkError::OutOfLimits {
                    joint: i + 1,
                    value: q[i],
                    lower: self.lower[i],
                    upper: self.upper[i],
                });
            }
        }
        Ok(())
    }

    /// `q` with each joint turned by the whole number of turns (2π) of smallest magnitude that brings it
    /// within its limits, or `None` when some joint has no such turn. The same configuration as `q`: for the
    /// principal values of [`Robot::inverse`](super::Robot::inverse) on a joint whose range reaches past ±π
    /// (a wrist joint of ±270°, say), the value inside the limits may be one turn away.
    pub fn turned_within(&self, q: &Joints) -> Option<Joints> {
        self.turned_towards(q, q)
    }

    /// `q` with each joint turned by the whole number of turns (2π) that brings it within its limits and
    /// nearest to `near`'s joint, or `None` when some joint has no such turn. A joint already within its
    /// limits and nearest to `near` unturned is kept bit for bit. `turned_towards(q, q)` is
    /// [`Self::turned_within`].
    pub fn turned_towards(&self, q: &Joints, near: &Joints) -> Option<Joints> {
        let mut out = *q;
        for i in 0..6 {
            let (lo, hi, v) = (self.lower[i], self.upper[i], q[i]);
            // The turns k with lo ≤ v + 2πk ≤ hi (both ends checked below, so the rounding of the division
            // cannot admit a value outside), and of those the one nearest `near`.
            let (first, last) = (ceil((lo - v) / TAU), floor((hi - v) / TAU));
            if !(first <= last) {
                return None;
            }
            let k = round((near[i] - v) / TAU).clamp(first, last);
            if k == 0.0 {
                continue; // first ≤ 0 ≤ last: v itself lies within [lo, hi]
            }
            let turned = v + k * TAU;
            if !(turned >= lo && turned <= hi) {
                return None;
            }
            out[i] = turned;
        }
        Some(out)
    }
}

/// How a manufacturer's joint values map to the Table-I convention: `q_table = sign ⊙ q_maker + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointConvention {
    /// +1 or −1 per joint.
    pub sign: [f64; 6],
    /// Offset (rad) per joint.
    pub offset: [f64; 6],
}

impl JointConvention {
    /// The identity convention (the manufacturer uses Table I's).
    pub const IDENTITY: Self = Self { sign: [1.0; 6], offset: [0.0; 6] };

    /// Manufacturer joints → Table-I joints.
    pub fn to_table(&self, q_maker: &Joints) -> Joints {
        Joints::from_fn(|i, _| self.sign[i] * q_maker[i] + self.offset[i])
    }

    /// Table-I joints → manufacturer joints.
    pub fn to_maker(&self, q_table: &Joints) -> Joints {
        Joints::from_fn(|i, _| (q_table[i] - self.offset[i]) * self.sign[i])
    }
}

/// Geometry and limits of a Table-I robot, before validation. All lengths in metres.
///
/// Table I (Craig modified DH, `ⁱ⁻¹Tᵢ = RotX(α) TransX(a) RotZ(θ) TransZ(d)`):
///
/// | i | α_{i−1} | a_{i−1} | θᵢ | dᵢ |
/// |---|---|---|---|---|
/// | 1 | 0 | 0 | q1 | 0 |
/// | 2 | −π/2 | L1 | q2 | 0 |
/// | 3 | 0 | L2 | q3 | 0 |
/// | 4 | −π/2 | L3 | q4 | L4 |
/// | 5 | +π/2 | 0 | q5 | 0 |
/// | 6 | −π/2 | 0 | q6 | L5 |
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotParameters {
    /// Shoulder offset L1 = a₁ (m), ≥ 0.
    pub l1: f64,
    /// Upper-arm length L2 = a₂ (m), > 0.
    pub l2: f64,
    /// Elbow offset L3 = a₃ (m), ≥ 0.
    pub l3: f64,
    /// Forearm length L4 = d₄ (m), > 0.
    pub l4: f64,
    /// Wrist centre → flange L5 = d₆ (m), ≥ 0.
    pub l5: f64,
    /// Joint position limits (rad, Table-I convention).
    pub limits: JointLimits,
    /// World → Table-I frame 0.
    pub base: Isometry3<f64>,
    /// Table-I frame 6 → the manufacturer's flange frame (fixed by the model, not by the user).
    pub flange: Isometry3<f64>,
    /// Flange → tool centre point (TCP).
    pub tool: Isometry3<f64>,
    /// Manufacturer joint convention.
    pub convention: JointConvention,
}

/// A validated robot: build with [`Robot::new`] or take a preset from [`super::presets`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robot {
    pub(crate) p: RobotParameters,
    /// ρ = √(L3² + L4²) (m).
    pub(crate) rho: f64,
    /// φ = atan2(L4, L3) (rad).
    pub(crate) phi: f64,
    /// Frame-6 → TCP (= flange · tool), cached.
    pub(crate) six_to_tcp: Isometry3<f64>,
    /// True when `six_to_tcp` is the identity (fast paths).
    pub(crate) tcp_is_frame6: bool,
    /// True when `base` is the identity.
    pub(crate) base_is_identity: bool,
    /// The inverses the IK applies to every pose, computed once: `base⁻¹` and `six_to_tcp⁻¹`.
    pub(crate) inverses: Inverses,
}

/// `base⁻¹` (world → Table-I frame 0) and `six_to_tcp⁻¹` (TCP → frame 6) in the forms the IK applies them
/// (`Robot::arm_target`): the same values it would compute from `base` and `six_to_tcp` at every call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Inverses {
    /// Rotation of `base⁻¹` (applied to the position as a quaternion).
    pub base_rotation: UnitQuaternion<f64>,
    /// The same rotation as a matrix (applied to the rotation matrix).
    pub base_rotation_matrix: Matrix3<f64>,
    /// Translation of `base⁻¹` (m).
    pub base_translation: Vector3<f64>,
    /// Rotation of `six_to_tcp⁻¹` as a matrix.
    pub tcp_rotation_matrix: Matrix3<f64>,
    /// Translation of `six_to_tcp⁻¹` (m).
    pub tcp_translation: Vector3<f64>,
}

impl Inverses {
    fn new(base: &Isometry3<f64>, six_to_tcp: &Isometry3<f64>) -> Self {
        let (bi, ti) = (base.inverse(), six_to_tcp.inverse());
        Self {
            base_rotation: bi.rotation,
            base_rotation_matrix: *bi.rotation.to_rotation_matrix().matrix(),
            base_translation: bi.translation.vector,
            tcp_rotation_matrix: *ti.rotation.to_rotation_matrix().matrix(),
            tcp_translation: ti.translation.vector,
        }
    }
}

fn check_finite(field: &'static str, value: f64) -> Result<(), RobotError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(RobotError::NonFinite { field, value })
    }
}

/// A finite `value` within `[min, max]`, or [`RobotError::OutOfRange`].
fn check_range(field: &'static str, value: f64, (min, max): (f64, f64), unit: &'static str) -> Result<(), RobotError> {
    if (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(RobotError::OutOfRange { field, value, min, max, unit })
    }
}

/// `q` normalised, unless it is a unit quaternion to rounding already (then kept bit for bit).
fn unit_rotation(q: UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    let inner = q.into_inner();
    if abs(inner.norm_squared() - 1.0) <= UNIT_QUATERNION_SLACK {
        q
    } else {
        UnitQuaternion::new_normalize(inner)
    }
}

fn check_isometry(field: &'static str, iso: &Isometry3<f64>) -> Result<(), RobotError> {
    let r = iso.rotation.to_rotation_matrix();
    let m: &Matrix3<f64> = r.matrix();
    for v in m.iter().chain(iso.translation.vector.iter()) {
        check_finite(field, *v)?;
    }
    check_range(field, iso.translation.vector.norm(), (0.0, ROBOT_LENGTH_MAX_M), "m")?;
    let q = iso.rotation.quaternion();
    for v in q.coords.iter() {
        check_finite(field, *v)?;
    }
    let error = (m.transpose() * m - Matrix3::identity()).norm();
    if error > ORTHONORMAL {
        return Err(RobotError::NotARotation { field, error });
    }
    Ok(())
}

const LOWER_FIELDS: [&str; 6] =
    ["limits.lower[1]", "limits.lower[2]", "limits.lower[3]", "limits.lower[4]", "limits.lower[5]", "limits.lower[6]"];
const UPPER_FIELDS: [&str; 6] =
    ["limits.upper[1]", "limits.upper[2]", "limits.upper[3]", "limits.upper[4]", "limits.upper[5]", "limits.upper[6]"];
const OFFSET_FIELDS: [&str; 6] = [
    "convention.offset[1]",
    "convention.offset[2]",
    "convention.offset[3]",
    "convention.offset[4]",
    "convention.offset[5]",
    "convention.offset[6]",
];

impl Robot {
    /// Validates `parameters` and builds the robot.
    ///
    /// # Errors
    /// A [`RobotError`] naming the first bad field: non-finite values, L2 or L4 not positive, L1, L3 or
    /// L5 negative, a value outside its physical range ([`RobotError::OutOfRange`]: lengths and frame
    /// translations up to [`ROBOT_LENGTH_MAX_M`], L2 and L4 from [`ROBOT_LENGTH_MIN_M`], joint limits and
    /// offsets within ±[`JOINT_ANGLE_MAX_RAD`]), a lower limit not below its upper limit, a
    /// non-orthonormal rotation, a sign not ±1.
    pub fn new(parameters: RobotParameters) -> Result<Self, RobotError> {
        let p = parameters;
        for (field, value) in [("l1", p.l1), ("l2", p.l2), ("l3", p.l3), ("l4", p.l4), ("l5", p.l5)] {
            check_finite(field, value)?;
        }
        for (field, value) in [("l2", p.l2), ("l4", p.l4)] {
            if value <= 0.0 {
                return Err(RobotError::NonPositiveLength { field, value });
            }
        }
        for (field, value) in [("l1", p.l1), ("l3", p.l3), ("l5", p.l5)] {
            if value < 0.0 {
                return Err(RobotError::NegativeLength { field, value });
            }
        }
        for (field, value) in [("l1", p.l1), ("l2", p.l2), ("l3", p.l3), ("l4", p.l4), ("l5", p.l5)] {
            let min = if field == "l2" || field == "l4" { ROBOT_LENGTH_MIN_M } else { 0.0 };
            check_range(field, value, (min, ROBOT_LENGTH_MAX_M), "m")?;
        }
        for i in 0..6 {
            check_finite(LOWER_FIELDS[i], p.limits.lower[i])?;
            check_finite(UPPER_FIELDS[i], p.limits.upper[i])?;
            if p.limits.lower[i] >= p.limits.upper[i] {
                return Err(RobotError::InconsistentLimits {
                    joint: i + 1,
                    lower: p.limits.lower[i],
                    upper: p.limits.upper[i],
                });
            }
            let sign = p.convention.sign[i];
            if sign != 1.0 && sign != -1.0 {
                return Err(RobotError::InvalidSign { joint: i + 1, value: sign });
            }
            check_finite(OFFSET_FIELDS[i], p.convention.offset[i])?;
            let angle = (-JOINT_ANGLE_MAX_RAD, JOINT_ANGLE_MAX_RAD);
            check_range(LOWER_FIELDS[i], p.limits.lower[i], angle, "rad")?;
            check_range(UPPER_FIELDS[i], p.limits.upper[i], angle, "rad")?;
            check_range(OFFSET_FIELDS[i], p.convention.offset[i], angle, "rad")?;
        }
        check_isometry("base", &p.base)?;
        check_isometry("flange", &p.flange)?;
        check_isometry("tool", &p.tool)?;
        // Accepted within `ORTHONORMAL`, but used as exact rotations: a quaternion given to 7 digits would
        // otherwise scale the TCP offset and shift every IK solution by more than its verification sees.
        let mut p = p;
        for iso in [&mut p.base, &mut p.flange, &mut p.tool] {
            iso.rotation = unit_rotation(iso.rotation);
        }
        let six_to_tcp = p.flange * p.tool;
        let tcp_is_frame6 = six_to_tcp.translation.vector.norm() == 0.0 && six_to_tcp.rotation.angle() == 0.0;
        let base_is_identity = p.base.translation.vector.norm() == 0.0 && p.base.rotation.angle() == 0.0;
        Ok(Self {
            p,
            rho: sqrt(p.l3 * p.l3 + p.l4 * p.l4),
            phi: atan2(p.l4, p.l3),
            six_to_tcp,
            tcp_is_frame6,
            base_is_identity,
            inverses: Inverses::new(&p.base, &six_to_tcp),
        })
    }

    /// The validated parameters.
    pub fn parameters(&self) -> &RobotParameters {
        &self.p
    }

    /// Joint position limits (rad, Table-I convention).
    pub fn limits(&self) -> &JointLimits {
        &self.p.limits
    }

    /// The same robot with another tool (flange → TCP) transform.
    ///
    /// # Errors
    /// [`RobotError::NonFinite`], [`RobotError::NotARotation`] or [`RobotError::OutOfRange`] (a translation
    /// beyond [`ROBOT_LENGTH_MAX_M`]) for field `tool`.
    pub fn with_tool(&self, tool: Isometry3<f64>) -> Result<Self, RobotError> {
        Self::new(RobotParameters { tool, ..self.p })
    }

    /// The same robot with another base (world → Table-I frame 0) transform.
    ///
    /// # Errors
    /// [`RobotError::NonFinite`], [`RobotError::NotARotation`] or [`RobotError::OutOfRange`] (a translation
    /// beyond [`ROBOT_LENGTH_MAX_M`]) for field `base`.
    pub fn with_base(&self, base: Isometry3<f64>) -> Result<Self, RobotError> {
        Self::new(RobotParameters { base, ..self.p })
    }

    /// The same robot with other joint limits.
    ///
    /// # Errors
    /// As [`Robot::new`] for the limit fields.
    pub fn with_limits(&self, limits: JointLimits) -> Result<Self, RobotError> {
        Self::new(RobotParameters { limits, ..self.p })
    }

    /// Frame 6 → TCP (flange transform followed by the tool transform).
    pub fn six_to_tcp(&self) -> &Isometry3<f64> {
        &self.six_to_tcp
    }
}
